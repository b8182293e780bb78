//! Precompute passes: each fills one table of the Bruneton method on the GPU, in the
//! layout of its CPU twin in `atmo_core::reference`.

use crate::context::{GpuContext, GpuError};
use crate::kernel::COMMON_WGSL;
use crate::uniforms::{AtmosphereUniform, axis_flags};
use atmo_core::AtmosphereModel;
use atmo_core::geometry::{sun_vector, view_vector};
use atmo_core::parameterisation::{
    IrradianceTableSize, ScatteringTableSize, TransmittanceTableSize, scattering_texel_params,
};
use atmo_core::reference::solver::{MULTIPLE_SCATTERING_CUTOFF, density_directions};
use atmo_core::reference::table::{Table2, Table4};
use wgpu::util::DeviceExt;

/// Least steps per transmittance texel (Bruneton 2017 uses 500 uniform samples); steps are
/// also no thicker than 0.02 optically (see `optical_depth_march` in `common.wgsl`).
pub const TRANSMITTANCE_STEPS: u32 = 500;

/// A table on the GPU: its texture and what it holds. Cloning shares the texture.
#[derive(Debug, Clone)]
pub struct GpuTable {
    /// The texture (rgba32float, or rgba16float for a [`Precision::F16`] table; one channel
    /// per wavelength of the group).
    pub texture: wgpu::Texture,
    /// Width, height and depth in texels.
    pub extent: [u32; 3],
}

/// Storage precision of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// 32-bit float: 16 bytes a texel.
    F32,
    /// 16-bit float (11-bit mantissa: rounding error <= 4.9e-4; normal down to 6.1e-5 of
    /// the stored unit): 8 bytes a texel, filterable by every adapter.
    F16,
}

impl Precision {
    /// The texture format of a 4-channel table of this precision.
    pub fn format(self) -> wgpu::TextureFormat {
        match self {
            Precision::F32 => wgpu::TextureFormat::Rgba32Float,
            Precision::F16 => wgpu::TextureFormat::Rgba16Float,
        }
    }

    /// The WGSL storage-texture format name.
    fn wgsl(self) -> &'static str {
        match self {
            Precision::F32 => "rgba32float",
            Precision::F16 => "rgba16float",
        }
    }
}

impl GpuTable {
    /// Bytes a texel of the table.
    pub fn bytes_per_texel(&self) -> u32 {
        if self.texture.format() == wgpu::TextureFormat::Rgba16Float { 8 } else { 16 }
    }

    /// Bytes on the GPU.
    pub fn byte_size(&self) -> u64 {
        self.extent.iter().map(|&e| e as u64).product::<u64>() * self.bytes_per_texel() as u64
    }

    /// Reads the table back: `[x, y, z]`-ordered texels of 4 channels (f16 tables widened).
    pub fn read(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>, GpuError> {
        let bytes = ctx.read_texture(&self.texture, self.bytes_per_texel())?;
        if self.bytes_per_texel() == 8 {
            // Copied, not cast: read-back bytes need not be aligned for wider types.
            let halves: Vec<u16> = bytemuck::pod_collect_to_vec(&bytes);
            return Ok(halves
                .chunks_exact(4)
                .map(|t| std::array::from_fn(|c| half::f16::from_bits(t[c]).to_f32()))
                .collect());
        }
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// Reads a 2D table back as a CPU table of the reference's layout with `channels` values
    /// a texel (the first of the 4).
    pub fn to_table2(&self, ctx: &GpuContext, channels: usize) -> Result<Table2, GpuError> {
        let data = self.read_channels(ctx, channels)?;
        Ok(Table2 { width: self.extent[0], height: self.extent[1], channels, data })
    }

    /// Reads a 3D table of `size` back as a CPU table of the reference's layout.
    pub fn to_table4(&self, ctx: &GpuContext, size: ScatteringTableSize, channels: usize) -> Result<Table4, GpuError> {
        Ok(Table4 { size, channels, data: self.read_channels(ctx, channels)? })
    }

    /// The first `channels` values of every texel, as f64, texel after texel.
    fn read_channels(&self, ctx: &GpuContext, channels: usize) -> Result<Vec<f64>, GpuError> {
        let channels = channels.min(4);
        Ok(self.read(ctx)?.iter().flat_map(|t| t[..channels].iter().map(|&v| v as f64)).collect())
    }
}

fn storage_texture(ctx: &GpuContext, label: &str, extent: [u32; 3]) -> wgpu::Texture {
    storage_texture_of(ctx, label, extent, Precision::F32)
}

fn storage_texture_of(ctx: &GpuContext, label: &str, extent: [u32; 3], precision: Precision) -> wgpu::Texture {
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: extent[0], height: extent[1], depth_or_array_layers: extent[2] },
        mip_level_count: 1,
        sample_count: 1,
        dimension: if extent[2] > 1 { wgpu::TextureDimension::D3 } else { wgpu::TextureDimension::D2 },
        format: precision.format(),
        usage: wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// What a pass binds after the atmosphere (binding 0), in binding order from 1.
pub enum Binding<'a> {
    /// A uniform block of plain data.
    Uniform(&'a [u8]),
    /// A texture read with `textureLoad`, or written as a storage texture.
    Texture(&'a wgpu::Texture),
    /// A storage buffer.
    Buffer(&'a wgpu::Buffer),
}

/// A binding's resource in `run_pass`: a buffer or view it created, or the caller's buffer.
enum Resource<'a> {
    Buffer(wgpu::Buffer),
    View(wgpu::TextureView),
    Shared(&'a wgpu::Buffer),
}

/// Compiles `common.wgsl` + `pass_wgsl`, binds the atmosphere and `bindings`, and
/// dispatches `workgroups`.
pub fn run_pass(
    ctx: &GpuContext,
    label: &str,
    pass_wgsl: &str,
    atmosphere: &AtmosphereUniform,
    bindings: &[Binding],
    workgroups: [u32; 3],
) -> Result<(), GpuError> {
    run_pass_source(ctx, label, format!("{COMMON_WGSL}\n{pass_wgsl}"), atmosphere, bindings, workgroups, false)
}

/// The tables a pass reads that [`GpuContext::filtered_precompute_reads`] can read through
/// the hardware's filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TableRead {
    /// The sun's transmittance along a march (`transmittance_unoccluded_at_altitude`).
    Transmittance,
    /// 4D scattering tables (`lookup_scattering_uvwz_steep_in_log`).
    Scattering,
}

impl TableRead {
    /// The `common.wgsl` function the filtered read replaces, the file that replaces it, and
    /// the atmosphere flag ([`crate::uniforms::axis_flags`]) under which the table is read in
    /// its logarithm, which a filter cannot do.
    fn filtered(self) -> (&'static str, &'static str, u32) {
        match self {
            TableRead::Transmittance => (
                "transmittance_unoccluded_at_altitude",
                include_str!("shaders/filtered_transmittance.wgsl"),
                axis_flags::TRANSMITTANCE_IN_OPTICAL_DEPTH,
            ),
            TableRead::Scattering => (
                "lookup_scattering_uvwz_steep_in_log",
                include_str!("shaders/filtered_scattering.wgsl"),
                axis_flags::ALTITUDE_IN_LOG,
            ),
        }
    }
}

/// `common.wgsl` + `pass_wgsl` for a pass making `read`, and whether it binds the filter's
/// sampler. Filtered where [`GpuContext::filtered_precompute_reads`] and the atmosphere reads
/// the table linearly: the loaded read renamed `*_loaded` and the filtered one of its name
/// appended. Chosen here, not by a branch in the shader: on lavapipe a pass holding both
/// reads took as long as the loaded one.
fn table_reading_source(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    read: TableRead,
    pass_wgsl: &str,
) -> (String, bool) {
    let (name, filtered_wgsl, log_flag) = read.filtered();
    let in_log = atmosphere.axis_flags() & log_flag != 0;
    if !ctx.filtered_precompute_reads || in_log {
        return (format!("{COMMON_WGSL}\n{pass_wgsl}"), false);
    }
    let definition = format!("fn {name}(");
    debug_assert_eq!(COMMON_WGSL.matches(&definition).count(), 1, "{name} defined once in common.wgsl");
    let common = COMMON_WGSL.replace(&definition, &format!("fn {name}_loaded("));
    (format!("{common}\n{filtered_wgsl}\n{pass_wgsl}"), true)
}

/// [`run_pass`] for a pass making `read`: through the hardware's filter where
/// [`table_reading_source`] says (its sampler bound at group 1).
#[allow(clippy::too_many_arguments)]
fn run_table_pass(
    ctx: &GpuContext,
    read: TableRead,
    label: &str,
    pass_wgsl: &str,
    atmosphere: &AtmosphereUniform,
    bindings: &[Binding],
    workgroups: [u32; 3],
) -> Result<(), GpuError> {
    let (source, filtered) = table_reading_source(ctx, atmosphere, read, pass_wgsl);
    run_pass_source(ctx, label, source, atmosphere, bindings, workgroups, filtered)
}

/// Compiles `source`, binds the atmosphere and `bindings` (group 0) and, with `sampler`,
/// [`GpuContext::linear_sampler`] (group 1), and dispatches `workgroups`.
fn run_pass_source(
    ctx: &GpuContext,
    label: &str,
    source: String,
    atmosphere: &AtmosphereUniform,
    bindings: &[Binding],
    workgroups: [u32; 3],
    sampler: bool,
) -> Result<(), GpuError> {
    let device = &ctx.device;
    let (pipeline, bind_group, sampler_group) = ctx.validated(|| {
        let (pipeline, uniform) = ctx.compute_pipeline(label, source, atmosphere);
        // A buffer for each uniform block, a view for each texture.
        let resources: Vec<Resource> = bindings
            .iter()
            .map(|b| match b {
                Binding::Uniform(bytes) => {
                    Resource::Buffer(device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some(label),
                        contents: bytes,
                        usage: wgpu::BufferUsages::UNIFORM,
                    }))
                }
                Binding::Texture(t) => Resource::View(t.create_view(&Default::default())),
                Binding::Buffer(b) => Resource::Shared(b),
            })
            .collect();
        let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() }];
        for (k, r) in resources.iter().enumerate() {
            let resource = match r {
                Resource::Buffer(b) => b.as_entire_binding(),
                Resource::View(v) => wgpu::BindingResource::TextureView(v),
                Resource::Shared(b) => b.as_entire_binding(),
            };
            entries.push(wgpu::BindGroupEntry { binding: k as u32 + 1, resource });
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        let sampler_group = sampler.then(|| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &pipeline.get_bind_group_layout(1),
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Sampler(ctx.linear_sampler()),
                }],
            })
        });
        (pipeline, bind_group, sampler_group)
    })?;
    let mut groups = vec![&bind_group];
    groups.extend(sampler_group.as_ref());
    ctx.dispatch_groups(label, &pipeline, &groups, workgroups);
    Ok(())
}

/// Computes the transmittance table (T to the top boundary, `TRANSMITTANCE_STEPS`
/// steps a texel at least) for the channels of `atmosphere`.
pub fn transmittance(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    size: TransmittanceTableSize,
) -> Result<GpuTable, GpuError> {
    let extent = [size.width, size.height, 1];
    let texture = storage_texture(ctx, "transmittance", extent);
    let params = [size.width, size.height, TRANSMITTANCE_STEPS, 0];
    run_pass(
        ctx,
        "transmittance",
        include_str!("shaders/transmittance.wgsl"),
        atmosphere,
        &[Binding::Uniform(bytemuck::cast_slice(&params)), Binding::Texture(&texture)],
        [size.width.div_ceil(8), size.height.div_ceil(8), 1],
    )?;
    Ok(GpuTable { texture, extent })
}

/// Computes the direct ground irradiance table `E_sun T_sun max(mu_s, 0)` (a point sun)
/// from `transmittance`.
pub fn direct_irradiance(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    transmittance: &GpuTable,
    size: IrradianceTableSize,
) -> Result<GpuTable, GpuError> {
    let extent = [size.width, size.height, 1];
    let texture = storage_texture(ctx, "direct irradiance", extent);
    let params = [size.width, size.height, transmittance.extent[0], transmittance.extent[1]];
    run_pass(
        ctx,
        "direct irradiance",
        include_str!("shaders/direct_irradiance.wgsl"),
        atmosphere,
        &[
            Binding::Uniform(bytemuck::cast_slice(&params)),
            Binding::Texture(&transmittance.texture),
            Binding::Texture(&texture),
        ],
        [size.width.div_ceil(8), size.height.div_ceil(8), 1],
    )?;
    Ok(GpuTable { texture, extent })
}

/// A fine march of the single-scattering pass (the `accurate` preset's): at least 200 steps
/// a ray, none thicker than 0.02 optically.
pub const SINGLE_SCATTERING_STEPS: u32 = 200;
/// See [`SINGLE_SCATTERING_STEPS`].
pub const SINGLE_SCATTERING_MAX_STEP_OPTICAL_DEPTH: f32 = 0.02;

/// Computes the single-scattering tables `(Rayleigh, Mie)`, without phase functions, in the
/// 3D layout `[nu * mu_s, mu, r]`, marching each ray with at least `min_steps` steps, none
/// thicker than `max_step_optical_depth`; the Mie table is `None` without aerosols.
pub fn single_scattering(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    transmittance: &GpuTable,
    size: ScatteringTableSize,
    min_steps: u32,
    max_step_optical_depth: f32,
) -> Result<(GpuTable, Option<GpuTable>), GpuError> {
    let extent = size.extent_3d();
    let rayleigh = storage_texture(ctx, "single scattering rayleigh", extent);
    let mie = storage_texture(ctx, "single scattering mie", extent);
    let mut params = [0u8; 48];
    params[..16].copy_from_slice(bytemuck::cast_slice(&[size.r, size.mu, size.mu_s, size.nu]));
    params[16..32].copy_from_slice(bytemuck::cast_slice(&[
        transmittance.extent[0],
        transmittance.extent[1],
        min_steps,
        0,
    ]));
    params[32..48].copy_from_slice(bytemuck::cast_slice(&[max_step_optical_depth, 0.0, 0.0, 0.0]));
    run_table_pass(
        ctx,
        TableRead::Transmittance,
        "single scattering",
        include_str!("shaders/single_scattering.wgsl"),
        atmosphere,
        &[
            Binding::Uniform(&params),
            Binding::Texture(&transmittance.texture),
            Binding::Texture(&rayleigh),
            Binding::Texture(&mie),
        ],
        [extent[0].div_ceil(64), extent[1], extent[2]],
    )?;
    let has_mie = atmosphere.counts[0] > 0;
    Ok((GpuTable { texture: rayleigh, extent }, has_mie.then_some(GpuTable { texture: mie, extent })))
}

/// The light of the previous order, as the scattering density and indirect irradiance
/// passes read it (twin: `atmo_core::reference::solver::PreviousOrder`).
#[derive(Clone, Copy)]
pub enum PreviousOrder<'a> {
    /// Single scattering: its Rayleigh table and, with aerosols, its Mie table (no phase).
    Single {
        /// Rayleigh single scattering.
        rayleigh: &'a GpuTable,
        /// Mie single scattering (`None` without aerosols).
        mie: Option<&'a GpuTable>,
        /// Their size.
        size: ScatteringTableSize,
    },
    /// A multiple-scattering table of order >= 2 (phase included).
    Multiple {
        /// The table.
        table: &'a GpuTable,
        /// Its size.
        size: ScatteringTableSize,
    },
}

impl<'a> PreviousOrder<'a> {
    /// The bindings 1..3 of `previous_order.wgsl` (its uniform block, then the tables).
    fn bindings(&self, uniform: &'a mut [u8; 32]) -> [Binding<'a>; 3] {
        let (a, b, size, mode) = match *self {
            PreviousOrder::Single { rayleigh, mie, size } => (rayleigh, mie.unwrap_or(rayleigh), size, 1u32),
            PreviousOrder::Multiple { table, size } => (table, table, size, 0),
        };
        uniform.copy_from_slice(bytemuck::cast_slice(&[size.r, size.mu, size.mu_s, size.nu, mode, 0, 0, 0]));
        [Binding::Uniform(uniform), Binding::Texture(&a.texture), Binding::Texture(&b.texture)]
    }
}

/// The shader of a pass that reads the previous order: `previous_order.wgsl` + `pass_wgsl`.
fn with_previous_order(pass_wgsl: &str) -> String {
    format!("{}\n{pass_wgsl}", include_str!("shaders/previous_order.wgsl"))
}

/// The CPU's march to the ground ([`atmo_core::reference::solver::GROUND_RAY_MARCH`],
/// `GROUND_RAY_TAU_STOP`) as WGSL constants for `incident_field.wgsl`: one source for both.
fn ground_ray_march_wgsl() -> String {
    use atmo_core::reference::solver::{GROUND_RAY_MARCH, GROUND_RAY_TAU_STOP};
    format!(
        "const GROUND_RAY_MIN_STEPS: u32 = {}u;\nconst GROUND_RAY_MAX_DTAU: f32 = {:?};\nconst GROUND_RAY_TAU_STOP: f32 = {:?};\n",
        GROUND_RAY_MARCH.min_steps, GROUND_RAY_MARCH.max_step_optical_depth as f32, GROUND_RAY_TAU_STOP as f32
    )
}

/// A read-only storage buffer holding `words` (a shader's `array<vec4<f32>>`).
fn storage_buffer_of(ctx: &GpuContext, label: &str, words: &[[f32; 4]]) -> wgpu::Buffer {
    ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(words),
        usage: wgpu::BufferUsages::STORAGE,
    })
}

fn scattering_size_words(size: ScatteringTableSize) -> [u32; 4] {
    [size.r, size.mu, size.mu_s, size.nu]
}

/// What the scattering density pass takes from the CPU (made in f64, rounded once to f32):
/// the directions per `r` texel ([`atmo_core::reference::solver::density_directions`], at
/// the first `mu` row's `r`, as the CPU gathers: direction xyz and solid angle), the sun per
/// `mu_s` texel and the view per texel in the frame of its sun. They depend only on the
/// model's radii and axes, the table's size and the direction counts: a precompute makes them
/// once for all its orders (44 ms at the default preset's 16 x 64 x 64 x 4 here).
#[derive(Debug)]
pub struct DensityGeometry {
    size: ScatteringTableSize,
    directions: [u32; 2],
    direction_buffer: wgpu::Buffer,
    sun_buffer: wgpu::Buffer,
    view_buffer: wgpu::Buffer,
}

impl DensityGeometry {
    /// The geometry of `model`'s tables of `size` with `directions` = `[theta, phi]` of the
    /// horizon-graded sphere grid.
    pub fn new(ctx: &GpuContext, model: &AtmosphereModel, size: ScatteringTableSize, directions: [u32; 2]) -> Self {
        let directions = [directions[0].max(2), directions[1].max(1)];
        let axes = model.scattering_axes();
        let mut direction_words: Vec<[f32; 4]> = Vec::with_capacity((size.r * directions[0] * directions[1]) as usize);
        for z in 0..size.r {
            let p = scattering_texel_params(&model.radii, size, axes, [0.5, 0.5, z as f64 + 0.5]);
            let set = density_directions(&model.radii, p.r, directions.map(|d| d as usize));
            direction_words
                .extend(set.iter().map(|d| d.direction.as_vec3().extend(d.solid_angle_sr as f32).to_array()));
        }
        // Per mu_s texel: the sun (sin, 0, mu_s). Near the zenith f32 holds mu_s to 6e-8, which
        // its sine, sqrt(1 - mu_s^2), turns into a tilt of 3.5e-4 rad.
        let sun_words: Vec<[f32; 4]> = (0..size.mu_s)
            .map(|m| {
                let mu_s = scattering_texel_params(&model.radii, size, axes, [m as f64 + 0.5, 0.5, 0.5]).mu_s;
                sun_vector(mu_s).as_vec3().extend(0.0).to_array()
            })
            .collect();
        // Per texel: its view (xyz) in the frame of its sun. Near the zenith and the nadir f32
        // holds mu to 6e-8, which sqrt(1 - mu^2) turns into a tilt of 3.5e-4 rad, and the Mie
        // peak's sum over the directions moves by 1e-3 with it.
        let extent = size.extent_3d();
        let views: Vec<[f32; 4]> = (0..extent[2])
            .flat_map(|z| (0..extent[1]).flat_map(move |y| (0..extent[0]).map(move |x| [x, y, z])))
            .map(|[x, y, z]| {
                let centre = [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5];
                let p = scattering_texel_params(&model.radii, size, axes, centre);
                view_vector(p.mu, p.mu_s, p.nu).as_vec3().extend(0.0).to_array()
            })
            .collect();
        DensityGeometry {
            size,
            directions,
            direction_buffer: storage_buffer_of(ctx, "density directions", &direction_words),
            sun_buffer: storage_buffer_of(ctx, "density suns", &sun_words),
            view_buffer: storage_buffer_of(ctx, "density views", &views),
        }
    }
}

/// Scattering density of the next order (twin:
/// `atmo_core::reference::solver::incident_light_tables`): the phase-convolved incident light
/// `(I_R, I_M)` on every texel of a table of `size`, from the light of `previous` and the
/// ground irradiance of the order before it (`ground_irradiance`: the direct irradiance for
/// order 2). `directions` = `[theta, phi]` of the horizon-graded sphere grid (the ground's
/// reflection attenuated by a march to it, not the transmittance table). Two stages: the incident field
/// gathered once per `(r, mu_s)` texel pair, then convolved per texel. `I_M` is `None`
/// without aerosols (no Mie work). Makes its [`DensityGeometry`]; a precompute of several
/// orders makes it once and calls [`scattering_density_with`].
#[allow(clippy::too_many_arguments)]
pub fn scattering_density(
    ctx: &GpuContext,
    model: &AtmosphereModel,
    atmosphere: &AtmosphereUniform,
    ground_irradiance: &GpuTable,
    previous: PreviousOrder,
    size: ScatteringTableSize,
    directions: [u32; 2],
) -> Result<(GpuTable, Option<GpuTable>), GpuError> {
    let geometry = DensityGeometry::new(ctx, model, size, directions);
    scattering_density_with(ctx, &geometry, atmosphere, ground_irradiance, previous)
}

/// [`scattering_density`] with the geometry made beforehand.
pub fn scattering_density_with(
    ctx: &GpuContext,
    geometry: &DensityGeometry,
    atmosphere: &AtmosphereUniform,
    ground_irradiance: &GpuTable,
    previous: PreviousOrder,
) -> Result<(GpuTable, Option<GpuTable>), GpuError> {
    let DensityGeometry { size, directions, direction_buffer, sun_buffer, view_buffer } = geometry;
    let (size, directions) = (*size, *directions);
    let count = directions[0] * directions[1];
    let storage = |label: &str, n: u64| {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: n * 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        })
    };
    let field = storage("incident field", size.r as u64 * size.mu_s as u64 * count as u64);
    let mut previous_uniform = [0u8; 32];
    let [b1, b2, b3] = previous.bindings(&mut previous_uniform);
    let mut params = Vec::with_capacity(12);
    params.extend(scattering_size_words(size));
    params.extend([ground_irradiance.extent[0], ground_irradiance.extent[1], 0, 0]);
    params.extend([directions[0], directions[1], 0, 0]);
    run_table_pass(
        ctx,
        TableRead::Scattering,
        "incident field",
        &with_previous_order(&format!("{}{}", ground_ray_march_wgsl(), include_str!("shaders/incident_field.wgsl"))),
        atmosphere,
        &[
            b1,
            b2,
            b3,
            Binding::Uniform(bytemuck::cast_slice(&params)),
            Binding::Texture(&ground_irradiance.texture),
            Binding::Buffer(direction_buffer),
            Binding::Buffer(&field),
            Binding::Buffer(sun_buffer),
        ],
        [count.div_ceil(64), size.mu_s, size.r],
    )?;
    let extent = size.extent_3d();
    let rayleigh = storage_texture(ctx, "scattering density rayleigh", extent);
    let mie = storage_texture(ctx, "scattering density mie", extent);
    let mut params = scattering_size_words(size).to_vec();
    params.extend([count, 0, 0, 0]);
    run_pass(
        ctx,
        "scattering density",
        include_str!("shaders/scattering_density.wgsl"),
        atmosphere,
        &[
            Binding::Uniform(bytemuck::cast_slice(&params)),
            Binding::Buffer(direction_buffer),
            Binding::Buffer(&field),
            Binding::Texture(&rayleigh),
            Binding::Texture(&mie),
            Binding::Buffer(view_buffer),
        ],
        [size.mu_s, size.r, 1],
    )?;
    let has_mie = atmosphere.counts[0] > 0;
    Ok((GpuTable { texture: rayleigh, extent }, has_mie.then_some(GpuTable { texture: mie, extent })))
}

/// Indirect ground irradiance of one order (twin:
/// `atmo_core::reference::solver::indirect_irradiance_table`) from the light of `previous`,
/// over `directions` = `[theta, phi]` of the upper hemisphere.
pub fn indirect_irradiance(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    previous: PreviousOrder,
    size: IrradianceTableSize,
    directions: [u32; 2],
) -> Result<GpuTable, GpuError> {
    let extent = [size.width, size.height, 1];
    let texture = storage_texture(ctx, "indirect irradiance", extent);
    let mut previous_uniform = [0u8; 32];
    let [b1, b2, b3] = previous.bindings(&mut previous_uniform);
    let params = [size.width, size.height, directions[0].max(1), directions[1].max(1)];
    run_table_pass(
        ctx,
        TableRead::Scattering,
        "indirect irradiance",
        &with_previous_order(include_str!("shaders/indirect_irradiance.wgsl")),
        atmosphere,
        &[b1, b2, b3, Binding::Uniform(bytemuck::cast_slice(&params)), Binding::Texture(&texture)],
        [size.width.div_ceil(8), size.height.div_ceil(8), 1],
    )?;
    Ok(GpuTable { texture, extent })
}

/// Multiple scattering of one order (twin:
/// `atmo_core::reference::solver::multiple_scattering_table`) from the scattering density's
/// tables, marched with at least `min_steps` steps a ray and none thicker than
/// `max_step_optical_depth`, each ray stopping where its transmittance falls below the
/// reference's `MULTIPLE_SCATTERING_CUTOFF`.
pub fn multiple_scattering(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    density: (&GpuTable, Option<&GpuTable>),
    size: ScatteringTableSize,
    min_steps: u32,
    max_step_optical_depth: f32,
) -> Result<GpuTable, GpuError> {
    let extent = size.extent_3d();
    let texture = storage_texture(ctx, "multiple scattering", extent);
    let mut params = [0u8; 48];
    params[..16].copy_from_slice(bytemuck::cast_slice(&scattering_size_words(size)));
    params[16..32].copy_from_slice(bytemuck::cast_slice(&[min_steps, 0, 0, 0]));
    let cutoff_depth = -MULTIPLE_SCATTERING_CUTOFF.ln() as f32;
    params[32..48].copy_from_slice(bytemuck::cast_slice(&[max_step_optical_depth, cutoff_depth, 0.0, 0.0]));
    run_table_pass(
        ctx,
        TableRead::Scattering,
        "multiple scattering",
        include_str!("shaders/multiple_scattering.wgsl"),
        atmosphere,
        &[
            Binding::Uniform(&params),
            Binding::Texture(&density.0.texture),
            Binding::Texture(&density.1.unwrap_or(density.0).texture),
            Binding::Texture(&texture),
        ],
        [extent[0].div_ceil(64), extent[1], extent[2]],
    )?;
    Ok(GpuTable { texture, extent })
}

/// `a + b`, texel by texel, as a new table of the same extent (2D or 3D).
pub fn accumulate(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    a: &GpuTable,
    b: &GpuTable,
) -> Result<GpuTable, GpuError> {
    accumulate_weighted(ctx, atmosphere, a, b, [1.0; 4])
}

/// `a + w b` texel by texel, `w` per channel (twin: `Table4::add_weighted` /
/// `Table2::add_weighted`): the geometric tail of the orders.
pub fn accumulate_weighted(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    a: &GpuTable,
    b: &GpuTable,
    weight: [f32; 4],
) -> Result<GpuTable, GpuError> {
    let mut matrix = [[0.0f32; 4]; 4];
    for (c, w) in weight.into_iter().enumerate() {
        matrix[c][c] = w;
    }
    accumulate_mixed(ctx, atmosphere, a, b, matrix)
}

/// `a + W b` texel by texel, `W` a 4 x 4 matrix given by columns (`columns[c]`: what channel
/// `c` of `b` adds to each channel of the sum), channels past `atmosphere`'s count kept at 0:
/// the spectral mode's sum of a group of wavelengths into linear sRGB.
pub fn accumulate_mixed(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    a: &GpuTable,
    b: &GpuTable,
    columns: [[f32; 4]; 4],
) -> Result<GpuTable, GpuError> {
    let extent = a.extent;
    let texture = storage_texture(ctx, "sum of orders", extent);
    let (source, groups) = if extent[2] > 1 {
        (
            include_str!("shaders/accumulate_3d.wgsl"),
            [extent[0].div_ceil(4), extent[1].div_ceil(4), extent[2].div_ceil(4)],
        )
    } else {
        (include_str!("shaders/accumulate_2d.wgsl"), [extent[0].div_ceil(8), extent[1].div_ceil(8), 1])
    };
    run_pass(
        ctx,
        "accumulate",
        source,
        atmosphere,
        &[
            Binding::Uniform(bytemuck::cast_slice(&columns)),
            Binding::Texture(&a.texture),
            Binding::Texture(&b.texture),
            Binding::Texture(&texture),
        ],
        groups,
    )?;
    Ok(GpuTable { texture, extent })
}

/// A table of zeros of `extent`.
pub fn zeros(ctx: &GpuContext, extent: [u32; 3]) -> Result<GpuTable, GpuError> {
    Ok(GpuTable { texture: storage_texture(ctx, "zeros", extent), extent })
}

/// The combined scattering table ([`atmo_core::reference::combined`], twin
/// `combined_scattering_table`) at the single-scattering size: `(S_R + L_ms / P_R, S_M,0)`
/// times `scale`, stored at `precision`; `multiple` (of `multiple_size`) is read at each
/// texel's parameters.
#[allow(clippy::too_many_arguments)]
pub fn combine_scattering(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    single: (&GpuTable, Option<&GpuTable>),
    single_size: ScatteringTableSize,
    multiple: &GpuTable,
    multiple_size: ScatteringTableSize,
    precision: Precision,
    scale: f32,
) -> Result<GpuTable, GpuError> {
    let extent = single_size.extent_3d();
    let texture = storage_texture_of(ctx, "combined scattering", extent, precision);
    let mut params = [0u8; 48];
    params[..16].copy_from_slice(bytemuck::cast_slice(&scattering_size_words(single_size)));
    params[16..32].copy_from_slice(bytemuck::cast_slice(&scattering_size_words(multiple_size)));
    params[32..48].copy_from_slice(bytemuck::cast_slice(&[scale, 0.0, 0.0, 0.0]));
    let source = include_str!("shaders/combine_scattering.wgsl").replace("rgba32float", precision.wgsl());
    run_table_pass(
        ctx,
        TableRead::Scattering,
        "combine scattering",
        &source,
        atmosphere,
        &[
            Binding::Uniform(&params),
            Binding::Texture(&single.0.texture),
            Binding::Texture(&single.1.unwrap_or(single.0).texture),
            Binding::Texture(&multiple.texture),
            Binding::Texture(&texture),
        ],
        [extent[0].div_ceil(4), extent[1].div_ceil(4), extent[2].div_ceil(4)],
    )?;
    Ok(GpuTable { texture, extent })
}

/// `source` (of `source_size`) read at the texel parameters of a table of `size`, times
/// `scale`, stored at `precision` (twin: `atmo_core::reference::combined::resampled_table`).
pub fn resample_scattering(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    source: &GpuTable,
    source_size: ScatteringTableSize,
    size: ScatteringTableSize,
    precision: Precision,
    scale: f32,
) -> Result<GpuTable, GpuError> {
    let extent = size.extent_3d();
    let texture = storage_texture_of(ctx, "resampled scattering", extent, precision);
    let mut params = [0u8; 48];
    params[..16].copy_from_slice(bytemuck::cast_slice(&scattering_size_words(source_size)));
    params[16..32].copy_from_slice(bytemuck::cast_slice(&scattering_size_words(size)));
    params[32..48].copy_from_slice(bytemuck::cast_slice(&[scale, 0.0, 0.0, 0.0]));
    let source_wgsl = include_str!("shaders/resample_scattering.wgsl").replace("rgba32float", precision.wgsl());
    run_table_pass(
        ctx,
        TableRead::Scattering,
        "resample scattering",
        &source_wgsl,
        atmosphere,
        &[Binding::Uniform(&params), Binding::Texture(&source.texture), Binding::Texture(&texture)],
        [extent[0].div_ceil(4), extent[1].div_ceil(4), extent[2].div_ceil(4)],
    )?;
    Ok(GpuTable { texture, extent })
}
