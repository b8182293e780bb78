//! The sky pass and the render-side WGSL module (`shaders/sky.wgsl`,
//! `shaders/aerial_perspective.wgsl`): radiance from the precomputed tables for any camera
//! from the ground to deep space, rendered headless into an HDR texture and read back, or
//! evaluated for a list of directions; aerial perspective and surface irradiance for a list
//! of points.

use crate::context::{GpuContext, GpuError};
use crate::kernel::COMMON_WGSL;
use crate::tables::AtmosphereTables;
use atmo_core::geometry::Radii;
use atmo_core::parameterisation::{SkyViewTableSize, sky_view_zenith_range};
pub use atmo_core::reference::aerial::ShadowInterval;
use glam::DVec3;
use wgpu::util::DeviceExt;

/// The render-side module: `common.wgsl` + `sky.wgsl` + `aerial_perspective.wgsl`, for
/// renderers that draw the sky, and objects seen through the air, themselves (bindings 0..6
/// of group 0, see `sky.wgsl`): `sky_radiance`, `sun_disc_radiance`, `radiance_to_point`,
/// `surface_irradiance_at_point`. Every table read with `textureLoad` and filtered by hand,
/// as the CPU twins filter (any layout, any precision).
pub fn sky_module_wgsl() -> String {
    format!("{COMMON_WGSL}\n{}\n{AERIAL_PERSPECTIVE_WGSL}", include_str!("shaders/sky.wgsl"))
}

/// `aerial_perspective.wgsl`: the light between the camera and a point, light shafts, and a
/// surface's sun and sky irradiance (part of both modules).
const AERIAL_PERSPECTIVE_WGSL: &str = include_str!("shaders/aerial_perspective.wgsl");

/// [`sky_module_wgsl`] with the combined layout's f16 tables read through a linear sampler
/// at binding 7 (the adapter's filtering: two samples instead of 16 loads a table read).
pub fn sky_module_wgsl_filtered() -> String {
    let sky = include_str!("shaders/sky.wgsl");
    let (begin, end) = (sky.find("// LOOKUP_COMBINED_BEGIN").unwrap(), sky.find("// LOOKUP_COMBINED_END").unwrap());
    format!(
        "{COMMON_WGSL}\n{}{}{}\n{AERIAL_PERSPECTIVE_WGSL}",
        &sky[..begin],
        include_str!("shaders/sky_filtered.wgsl"),
        &sky[end..]
    )
}

/// Whether the render reads the tables through the adapter's filtering: asked for, and the
/// combined layout in f16 (32-bit float textures are not filterable on every adapter).
fn filtered(tables: &AtmosphereTables, render: &RenderSettings) -> bool {
    render.hardware_filtering && tables.combined_scattering.as_ref().is_some_and(|t| t.bytes_per_texel() == 8)
}

/// The module for `tables` and `render`.
fn module_for(tables: &AtmosphereTables, render: &RenderSettings) -> String {
    if filtered(tables, render) { sky_module_wgsl_filtered() } else { sky_module_wgsl() }
}

/// The declarations of the atmosphere's and the tables' parameters (`common.wgsl`'s
/// `atmosphere`, `sky.wgsl`'s `sky_tables`) in the render-side module.
const PARAMETER_UNIFORMS: [&str; 2] = ["var<uniform> atmosphere: Atmosphere;", "var<uniform> sky_tables: SkyTables;"];

/// `source` (holding [`sky_module_wgsl`] or [`sky_module_wgsl_filtered`]) with the
/// atmosphere's and the tables' parameters read from read-only storage buffers instead of
/// uniform buffers, for a pass dispatched every frame (the sky-view table). Why: lavapipe
/// (Mesa 22.3) specialises a shader on the uniform-buffer values that steer its branches,
/// again at every dispatch that binds them (the shader's NIR cloned and re-optimised): a
/// fixed ~3 ms a frame for the sky-view table at any size. It does not do so for storage
/// buffers; the values read are the same.
fn with_parameters_in_storage(source: &str) -> String {
    PARAMETER_UNIFORMS.iter().fold(source.to_owned(), |s, declaration| {
        debug_assert!(s.contains(declaration), "the module declares `{declaration}`");
        s.replace(declaration, &declaration.replace("var<uniform>", "var<storage, read>"))
    })
}

/// Values of the `override` constants of `sky.wgsl` and `common.wgsl` for `tables` and
/// `render` (the path in use compiled in, the rest out): a renderer using
/// the module sets the same in its pipeline's compilation options.
pub fn sky_constants(tables: &AtmosphereTables, render: &RenderSettings) -> [(&'static str, f64); 3] {
    [
        ("SKY_MARCH_SINGLE_SCATTERING", f64::from(u8::from(render.march_single_scattering))),
        ("SKY_COMBINED_LAYOUT", f64::from(u8::from(tables.combined_scattering.is_some()))),
        tables.atmosphere.refined_axes_constant(),
    ]
}

/// A pinhole camera in the local frame of a point on the planet (x east, y north, z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkyCamera {
    /// Altitude above the ground, m (negative: clamped to the ground). Default 0.
    pub altitude_m: f64,
    /// Zenith angle of the view's centre, degrees. Default 80 (10 deg above the horizon).
    pub look_zenith_deg: f64,
    /// Azimuth of the view's centre, degrees clockwise from north. Default 180 (south).
    pub look_azimuth_deg: f64,
    /// Vertical field of view, degrees in (0, 180). Default 60.
    pub fov_y_deg: f64,
    /// Image width, pixels. Default 1280.
    pub width: u32,
    /// Image height, pixels. Default 720.
    pub height: u32,
    /// Unit vector towards the sun, local frame. Default 45 deg up in the south.
    pub sun_direction: DVec3,
    /// The sun's angular radius, radians. Default 4.65e-3 (0.2666 deg).
    pub sun_angular_radius_rad: f64,
}

impl Default for SkyCamera {
    fn default() -> Self {
        Self {
            altitude_m: 0.0,
            look_zenith_deg: 80.0,
            look_azimuth_deg: 180.0,
            fov_y_deg: 60.0,
            width: 1280,
            height: 720,
            sun_direction: atmo_core::place::direction_from_zenith_azimuth(45.0, 180.0),
            sun_angular_radius_rad: 4.65e-3,
        }
    }
}

impl SkyCamera {
    /// `(right, up, forward)` unit vectors of the camera.
    pub fn basis(&self) -> (DVec3, DVec3, DVec3) {
        let forward = atmo_core::place::direction_from_zenith_azimuth(self.look_zenith_deg, self.look_azimuth_deg);
        // Looking straight up or down, "up" on the image is north (or south).
        let reference = if forward.z.abs() > 0.999_999 { DVec3::Y } else { DVec3::Z };
        let right = forward.cross(reference).normalize();
        let up = right.cross(forward);
        (right, up, forward)
    }

    /// `tan(fov_y / 2)` as the full-screen passes take it (`camera.params.y`), the field of
    /// view held within 1e-3..179 deg.
    fn tan_half_fov_y(&self) -> f64 {
        (0.5 * self.fov_y_deg.clamp(1e-3, 179.0).to_radians()).tan()
    }

    /// The unit view direction through pixel `(x, y)` (continuous, from the top left corner).
    pub fn ray(&self, x: f64, y: f64) -> DVec3 {
        let (right, up, forward) = self.basis();
        let t = (0.5 * self.fov_y_deg.to_radians()).tan();
        let aspect = self.width as f64 / self.height as f64;
        let nx = 2.0 * x / self.width as f64 - 1.0;
        let ny = 1.0 - 2.0 * y / self.height as f64;
        (forward + nx * t * aspect * right + ny * t * up).normalize()
    }
}

/// How the render module evaluates the sky.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderSettings {
    /// March single scattering along each view ray (as the reference does) instead of
    /// reading its tables: exact in twilight and in Mie's forward peak, a march a pixel;
    /// in `radiance_to_point` on the segment's lit parts (exact for short segments and in
    /// shadows; orders 2+ from the tables). Needs the separate layout and the RGB wavelength
    /// mode. Default false.
    pub march_single_scattering: bool,
    /// Least steps of that march (summed by Simpson's rule, as the table's). Default 50.
    pub single_scattering_steps: u32,
    /// Largest optical depth of one of its steps. Default 0.05.
    pub max_step_optical_depth: f32,
    /// Read the combined layout's f16 tables through the adapter's linear filtering (2
    /// samples a table read instead of 16 loads; the filter weights' precision is the
    /// adapter's). Default true; ignored for other layouts, and for an atmosphere whose
    /// tables are interpolated in their log along the altitude (a thin layer:
    /// `ScatteringAxes::altitude_interpolation_in_log`), which the filter cannot do.
    pub hardware_filtering: bool,
    /// Draw the sky pass from a sky-view table of this size, rebuilt every frame for the
    /// camera (Hillaire 2020): the tables are read once a texel instead of once a pixel,
    /// and each pixel filters the table. Default `Some(192 x 128)`; `None`: per pixel.
    /// Ignored when single scattering is marched. Per-direction queries
    /// ([`sky_radiance_directions`]) always evaluate each direction.
    pub sky_view: Option<SkyViewTableSize>,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            march_single_scattering: false,
            single_scattering_steps: 50,
            max_step_optical_depth: 0.05,
            hardware_filtering: true,
            sky_view: Some(SkyViewTableSize::default()),
        }
    }
}

/// A rendered sky: radiance per pixel and channel, W/(m^2 sr nm), rows from the top.
#[derive(Debug, Clone)]
pub struct SkyImage {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// One value per channel of the atmosphere (unused channels 0).
    pub radiance: Vec<[f32; 4]>,
    /// Wall-clock seconds of the frame on the GPU (submit to finished, read-back excluded).
    pub render_seconds: f64,
    /// GPU seconds of the frame's passes from timestamp queries (`None` without them).
    pub render_gpu_seconds: Option<f64>,
}

fn f4(v: DVec3, w: f64) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w as f32]
}

/// `sky.wgsl`'s `SkyTables` uniform.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct SkyTablesUniform {
    sizes_2d: [u32; 4],
    single_size: [u32; 4],
    multiple_size: [u32; 4],
    values: [f32; 4],
}

fn size_words(s: atmo_core::parameterisation::ScatteringTableSize) -> [u32; 4] {
    [s.r, s.mu, s.mu_s, s.nu]
}

/// Bindings 1..7 of `sky.wgsl` (binding 0, the atmosphere, is the caller's).
struct TableResources {
    /// The `SkyTables` uniform (1).
    sizes: wgpu::Buffer,
    /// The table views (2..6).
    views: Vec<wgpu::TextureView>,
    /// The linear sampler of the filtered module (7).
    sampler: Option<wgpu::Sampler>,
}

/// The resources of `tables` for `render`.
fn table_resources(ctx: &GpuContext, tables: &AtmosphereTables, render: &RenderSettings) -> TableResources {
    let s = &tables.settings;
    let uniform = SkyTablesUniform {
        sizes_2d: [
            tables.transmittance.extent[0],
            tables.transmittance.extent[1],
            tables.indirect_irradiance.extent[0],
            tables.indirect_irradiance.extent[1],
        ],
        single_size: size_words(s.scattering_size),
        // The combined layout's second table is the Mie colour table.
        multiple_size: size_words(if tables.combined_scattering.is_some() {
            s.mie_colour_size
        } else {
            s.multiple_scattering_size
        }),
        values: [
            render.single_scattering_steps.max(1) as f32,
            render.max_step_optical_depth,
            1.0 / tables.combined_scale,
            0.0,
        ],
    };
    let sizes = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("sky tables"),
        contents: bytemuck::bytes_of(&uniform),
        // A uniform for the full-screen pass, read-only storage for the sky-view table's.
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::STORAGE,
    });
    // Bindings 4..6: the separate tables, or the combined table, its Mie colour table (the
    // combined table again without aerosols) and the combined table (unread).
    let scattering = match (&tables.combined_scattering, &tables.single_rayleigh, &tables.multiple_scattering) {
        (Some(c), _, _) => [c, tables.mie_colour.as_ref().unwrap_or(c), c],
        (None, Some(r), Some(m)) => [r, tables.single_mie.as_ref().unwrap_or(r), m],
        _ => unreachable!("AtmosphereTables holds the combined or the separate tables"),
    };
    let views = [&tables.transmittance, &tables.indirect_irradiance]
        .into_iter()
        .chain(scattering)
        .map(|t| t.texture.create_view(&Default::default()))
        .collect();
    let sampler = filtered(tables, render).then(|| linear_sampler(&ctx.device, "sky tables"));
    TableResources { sizes, views, sampler }
}

/// A linear-filtering, clamp-to-edge sampler.
fn linear_sampler(device: &wgpu::Device, label: &str) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some(label),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    })
}

/// The marched single scattering replaces the single-scattering tables' part of the sky,
/// which the combined table holds mixed with orders 2+.
fn check_render_settings(tables: &AtmosphereTables, render: &RenderSettings) -> Result<(), GpuError> {
    if render.march_single_scattering && tables.combined_scattering.is_some() {
        return Err(GpuError::Settings(
            "RenderSettings::march_single_scattering needs tables of the separate layout \
             (PrecomputeSettings::layout = ScatteringLayout::Separate)"
                .into(),
        ));
    }
    if render.march_single_scattering && tables.settings.wavelength_mode == crate::WavelengthMode::Spectral {
        return Err(GpuError::Settings(
            "RenderSettings::march_single_scattering marches 3 wavelengths, which would undo the spectral mode's \
             colour: read the tables (march_single_scattering = false) or precompute with WavelengthMode::Rgb"
                .into(),
        ));
    }
    Ok(())
}

fn entries<'a>(
    atmosphere: &'a wgpu::Buffer,
    resources: &'a TableResources,
    extra: &[&'a wgpu::Buffer],
) -> Vec<wgpu::BindGroupEntry<'a>> {
    let mut e = vec![
        wgpu::BindGroupEntry { binding: 0, resource: atmosphere.as_entire_binding() },
        wgpu::BindGroupEntry { binding: 1, resource: resources.sizes.as_entire_binding() },
    ];
    for (k, v) in resources.views.iter().enumerate() {
        e.push(wgpu::BindGroupEntry { binding: 2 + k as u32, resource: wgpu::BindingResource::TextureView(v) });
    }
    if let Some(sampler) = &resources.sampler {
        e.push(wgpu::BindGroupEntry { binding: 7, resource: wgpu::BindingResource::Sampler(sampler) });
    }
    for (k, b) in extra.iter().enumerate() {
        e.push(wgpu::BindGroupEntry { binding: 8 + k as u32, resource: b.as_entire_binding() });
    }
    e
}

/// The camera as `full_screen.wgsl`'s `Camera` uniform, with the sky-view table's
/// `1 / scale` and zenith range `(theta_min, theta_h)`.
fn camera_uniform(camera: &SkyCamera, range: (f64, f64), inverse_scale: f32) -> [[f32; 4]; 7] {
    let (right, up, forward) = camera.basis();
    let t = camera.tan_half_fov_y();
    let (theta_min, theta_h) = range;
    [
        [
            camera.altitude_m.max(0.0) as f32,
            t as f32,
            (camera.width as f64 / camera.height as f64) as f32,
            camera.sun_angular_radius_rad as f32,
        ],
        f4(right, 0.0),
        f4(up, 0.0),
        f4(forward, 0.0),
        f4(camera.sun_direction.normalize(), 0.0),
        [camera.width as f32, camera.height as f32, inverse_scale, 0.0],
        [
            theta_min as f32,
            theta_h as f32,
            camera.sun_direction.normalize().z.clamp(-1.0, 1.0).acos() as f32,
            camera.sun_angular_radius_rad.sin().powi(2) as f32,
        ],
    ]
}

/// The camera, the screen's triangle and each pixel's ray, shared by the full-screen passes.
const FULL_SCREEN_WGSL: &str = include_str!("shaders/full_screen.wgsl");

/// The shader module of a full-screen pass from `source`.
fn full_screen_module(device: &wgpu::Device, source: String) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("sky pass"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}

/// A full-screen render pipeline of `module` (entry points `vertex_main` and
/// `fragment_entry`).
fn full_screen_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    fragment_entry: &str,
    constants: &[(&str, f64)],
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    let options = || wgpu::PipelineCompilationOptions { constants, ..Default::default() };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("sky pass"),
        layout: None,
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vertex_main"),
            compilation_options: options(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fragment_entry),
            compilation_options: options(),
            targets: &[Some(wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The per-frame sky-view table of a [`SkyPass`]: its compute pass and uniform, and the
/// full-screen pass with the sun's disc, drawn over the disc's pixels ([`sun_disc_pixels`]).
struct SkyViewTable {
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    uniform: wgpu::Buffer,
    size: SkyViewTableSize,
    scale: f32,
    disc_pipeline: wgpu::RenderPipeline,
    disc_bind_group: wgpu::BindGroup,
}

/// The sky pass for one set of tables, built once (pipelines, bind groups) and drawn every
/// frame into a render target of the format it was built for: each pixel the scattered
/// radiance of its view ray and the sun's disc, per channel, W/(m^2 sr nm); per pixel, or
/// (with [`RenderSettings::sky_view`]) read from a sky-view table rebuilt each frame.
pub struct SkyPass {
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    camera: wgpu::Buffer,
    radii: Radii,
    sky_view: Option<SkyViewTable>,
}

impl SkyPass {
    /// Builds the pass reading `tables`, drawing into targets of `format` (an HDR float
    /// format: `Rgba32Float`, or `Rgba16Float` for a renderer's HDR buffer).
    pub fn new(
        ctx: &GpuContext,
        tables: &AtmosphereTables,
        render: &RenderSettings,
        format: wgpu::TextureFormat,
    ) -> Result<Self, GpuError> {
        check_render_settings(tables, render)?;
        let device = &ctx.device;
        let constants = sky_constants(tables, render);
        let radii = Radii { bottom_m: tables.atmosphere.radii[0] as f64, top_m: tables.atmosphere.radii[1] as f64 };
        ctx.validated(|| {
            let atmosphere = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("atmosphere"),
                contents: bytemuck::bytes_of(&tables.atmosphere),
                // A uniform for the full-screen pass, read-only storage for the sky-view table's.
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::STORAGE,
            });
            let resources = table_resources(ctx, tables, render);
            let camera = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("camera"),
                size: std::mem::size_of::<[[f32; 4]; 7]>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let module = module_for(tables, render);
            let Some(size) = render.sky_view.filter(|_| !render.march_single_scattering) else {
                let source = format!("{module}\n{FULL_SCREEN_WGSL}\n{}", include_str!("shaders/sky_pass.wgsl"));
                let module = full_screen_module(device, source);
                let pipeline = full_screen_pipeline(device, &module, "fragment_main", &constants, format);
                let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("sky pass"),
                    layout: &pipeline.get_bind_group_layout(0),
                    entries: &entries(&atmosphere, &resources, &[&camera]),
                });
                return Self { pipeline, bind_group, camera, radii, sky_view: None };
            };
            // The table, filled by a compute pass each frame; f16 values scaled like the
            // combined table's, so that twilight stays in f16's normal range.
            let size = SkyViewTableSize { width: size.width.max(2), height: (size.height.max(4) / 2) * 2 };
            let scale = crate::tables::f16_scale(&tables.atmosphere);
            let table = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("sky view"),
                size: wgpu::Extent3d { width: size.width, height: size.height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba16Float,
                usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            let table_view = table.create_view(&Default::default());
            let uniform = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sky view"),
                size: 48,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let source = with_parameters_in_storage(&format!("{module}\n{}", include_str!("shaders/sky_view.wgsl")));
            let (compute, _) = ctx.compute_pipeline_with_constants("sky view", source, &tables.atmosphere, &constants);
            let sun_transmittance = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sun transmittance"),
                size: 48,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            });
            let mut compute_entries = entries(&atmosphere, &resources, &[&uniform]);
            compute_entries
                .push(wgpu::BindGroupEntry { binding: 9, resource: wgpu::BindingResource::TextureView(&table_view) });
            compute_entries.push(wgpu::BindGroupEntry { binding: 10, resource: sun_transmittance.as_entire_binding() });
            let compute_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("sky view"),
                layout: &compute.get_bind_group_layout(0),
                entries: &compute_entries,
            });
            // The full-screen pass reads the table; the sun disc's, drawn over the disc's
            // pixels only, the sun's transmittance too.
            let source = format!("{module}\n{FULL_SCREEN_WGSL}\n{}", include_str!("shaders/sky_view_pass.wgsl"));
            let module = full_screen_module(device, source);
            let sampler = linear_sampler(device, "sky view");
            let entries = [
                wgpu::BindGroupEntry { binding: 0, resource: atmosphere.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 8, resource: camera.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 9, resource: wgpu::BindingResource::TextureView(&table_view) },
                wgpu::BindGroupEntry { binding: 10, resource: wgpu::BindingResource::Sampler(&sampler) },
                wgpu::BindGroupEntry { binding: 11, resource: sun_transmittance.as_entire_binding() },
            ];
            // The sky alone binds all but the last entry, the sun's transmittance.
            let [(pipeline, bind_group), (disc_pipeline, disc_bind_group)] =
                [("fragment_main", &entries[..4]), ("fragment_with_sun_disc", &entries[..])].map(|(entry, entries)| {
                    let pipeline = full_screen_pipeline(device, &module, entry, &constants, format);
                    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("sky view pass"),
                        layout: &pipeline.get_bind_group_layout(0),
                        entries,
                    });
                    (pipeline, bind_group)
                });
            let sky_view = SkyViewTable {
                pipeline: compute,
                bind_group: compute_group,
                uniform,
                size,
                scale,
                disc_pipeline,
                disc_bind_group,
            };
            Self { pipeline, bind_group, camera, radii, sky_view: Some(sky_view) }
        })
    }

    /// Records the pass for `camera` into `encoder` (with a sky-view table: its compute pass
    /// first, and the sun's disc drawn last over [`sun_disc_pixels`]), drawing over all of
    /// `target`, whose size must be the camera's width and height (the disc's scissor
    /// rectangle is in the camera's pixels).
    pub fn draw(
        &self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        camera: &SkyCamera,
    ) {
        let inverse_scale = self.sky_view.as_ref().map_or(1.0, |v| 1.0 / v.scale);
        let alt = camera.altitude_m.max(0.0);
        let range = sky_view_zenith_range(&self.radii, self.radii.bottom_m + alt);
        ctx.queue.write_buffer(&self.camera, 0, bytemuck::cast_slice(&camera_uniform(camera, range, inverse_scale)));
        if let Some(v) = &self.sky_view {
            let (theta_min, theta_h) = range;
            let mu_s = camera.sun_direction.normalize().z;
            let f = |x: f64| (x as f32).to_bits();
            // The disc's transmittance is fitted over its radius (at least 1e-4 rad).
            let radius = camera.sun_angular_radius_rad.max(1e-4);
            let uniform: [u32; 12] = [
                f(alt),
                f(mu_s),
                v.scale.to_bits(),
                f(radius),
                f(theta_min),
                f(theta_h),
                0,
                0,
                v.size.width,
                v.size.height,
                0,
                0,
            ];
            ctx.queue.write_buffer(&v.uniform, 0, bytemuck::cast_slice(&uniform));
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sky view"),
                timestamp_writes: ctx.compute_timestamp_writes(),
            });
            pass.set_pipeline(&v.pipeline);
            pass.set_bind_group(0, &v.bind_group, &[]);
            pass.dispatch_workgroups(v.size.width.div_ceil(8), v.size.height.div_ceil(8), 1);
        }
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("sky pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                // Loaded, not cleared: the triangle writes every pixel (a software rasteriser
                // would spend ~2 ms of a 1280 x 720 frame clearing it).
                ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: ctx.render_timestamp_writes(),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.draw(0..3, 0..1);
        // From the table, the sun's disc drawn again over its own pixels.
        if let Some(v) = &self.sky_view
            && let Some([x, y, width, height]) = sun_disc_pixels(camera)
        {
            pass.set_pipeline(&v.disc_pipeline);
            pass.set_bind_group(0, &v.disc_bind_group, &[]);
            pass.set_scissor_rect(x, y, width, height);
            pass.draw(0..3, 0..1);
        }
    }
}

/// The pixels of `camera`'s image that can show the sun's disc, as `[x, y, width, height]`
/// (from the top left): the bounding box of the disc's outline projected at 1.1 times its
/// angular radius, a pixel wider on each side, within the image; the whole image when part
/// of that outline lies behind the camera; `None` when the box misses the image, the
/// outline lies wholly behind the camera or the disc has no radius.
pub fn sun_disc_pixels(camera: &SkyCamera) -> Option<[u32; 4]> {
    let alpha = camera.sun_angular_radius_rad;
    let (width, height) = (camera.width as f64, camera.height as f64);
    if alpha.is_nan() || alpha <= 0.0 || camera.width == 0 || camera.height == 0 {
        return None;
    }
    let (right, up, forward) = camera.basis();
    let t = camera.tan_half_fov_y();
    let sun = camera.sun_direction.normalize();
    let a = sun.any_orthonormal_vector();
    let b = sun.cross(a);
    let radius = (1.1 * alpha).min(0.5 * std::f64::consts::PI);
    let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    // 64 points of the outline: their polygon's box is within 0.12% of the outline's.
    let mut behind = 0;
    for k in 0..64 {
        let phi = std::f64::consts::TAU * k as f64 / 64.0;
        let d = sun * radius.cos() + (a * phi.cos() + b * phi.sin()) * radius.sin();
        let z = d.dot(forward);
        if z <= 1e-9 {
            behind += 1;
            continue;
        }
        // Pixel coordinates of d: camera_ray (full_screen.wgsl) inverted.
        let x = 0.5 * (1.0 + d.dot(right) / (z * t * width / height)) * width;
        let y = 0.5 * (1.0 - d.dot(up) / (z * t)) * height;
        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
    }
    match behind {
        0 => {}
        64 => return None,
        _ => return Some([0, 0, camera.width, camera.height]),
    }
    let (x0, y0) = ((x0 - 1.0).floor().max(0.0), (y0 - 1.0).floor().max(0.0));
    let (x1, y1) = ((x1 + 1.0).ceil().min(width), (y1 + 1.0).ceil().min(height));
    (x0 < x1 && y0 < y1).then_some([x0 as u32, y0 as u32, (x1 - x0) as u32, (y1 - y0) as u32])
}

/// An `Rgba32Float` render target of `width` x `height` that can be read back.
pub fn hdr_target(ctx: &GpuContext, width: u32, height: u32) -> wgpu::Texture {
    hdr_target_of(ctx, width, height, wgpu::TextureFormat::Rgba32Float)
}

/// A render target of `format` (`Rgba32Float` or `Rgba16Float`) that can be read back.
pub fn hdr_target_of(ctx: &GpuContext, width: u32, height: u32, format: wgpu::TextureFormat) -> wgpu::Texture {
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("sky"),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// Draws `pass` for `camera` into `target` and waits for the GPU; returns the seconds.
pub fn draw_and_wait(
    ctx: &GpuContext,
    pass: &SkyPass,
    target: &wgpu::Texture,
    camera: &SkyCamera,
) -> Result<f64, GpuError> {
    let view = target.create_view(&Default::default());
    let start = std::time::Instant::now();
    let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sky pass") });
    pass.draw(ctx, &mut encoder, &view, camera);
    ctx.queue.submit([encoder.finish()]);
    ctx.wait()?;
    Ok(start.elapsed().as_secs_f64())
}

/// The time of one frame: [`draw_and_time`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTiming {
    /// Wall-clock seconds from recording the frame to the GPU having finished it.
    pub seconds: f64,
    /// Seconds the GPU spent in the frame's passes (the sky-view table, when there is one,
    /// and the sky pass), from timestamp queries; `None` where the adapter has none, or
    /// when a pass could not be timed (the sky-view table's compute pass on a CPU adapter:
    /// [`GpuContext::compute_timestamp_writes`]).
    pub gpu_seconds: Option<f64>,
}

/// [`draw_and_wait`] with the frame's passes timed by timestamp queries too.
pub fn draw_and_time(
    ctx: &GpuContext,
    pass: &SkyPass,
    target: &wgpu::Texture,
    camera: &SkyCamera,
) -> Result<FrameTiming, GpuError> {
    ctx.start_gpu_timing();
    let seconds = draw_and_wait(ctx, pass, target, camera);
    let gpu_seconds = ctx.gpu_seconds()?;
    Ok(FrameTiming { seconds: seconds?, gpu_seconds })
}

/// Renders the sky seen by `camera` into an `Rgba32Float` texture (one channel a
/// wavelength of the tables) and reads it back.
pub fn render_sky(
    ctx: &GpuContext,
    tables: &AtmosphereTables,
    camera: &SkyCamera,
    render: &RenderSettings,
) -> Result<SkyImage, GpuError> {
    if camera.width == 0 || camera.height == 0 || camera.width > 16384 || camera.height > 16384 {
        return Err(GpuError::Validation(format!(
            "image size {} x {} outside 1..=16384 pixels a side",
            camera.width, camera.height
        )));
    }
    let pass = SkyPass::new(ctx, tables, render, wgpu::TextureFormat::Rgba32Float)?;
    let target = hdr_target(ctx, camera.width, camera.height);
    let timing = draw_and_time(ctx, &pass, &target, camera)?;
    let bytes = ctx.read_texture(&target, 16)?;
    Ok(SkyImage {
        width: camera.width,
        height: camera.height,
        radiance: bytemuck::pod_collect_to_vec(&bytes),
        render_seconds: timing.seconds,
        render_gpu_seconds: timing.gpu_seconds,
    })
}

/// Scattered radiance (no direct sun) for each unit view direction (local frame), seen from
/// `altitude_m` with the sun along `sun_direction`: the render module's `sky_radiance`.
pub fn sky_radiance_directions(
    ctx: &GpuContext,
    tables: &AtmosphereTables,
    altitude_m: f64,
    sun_direction: DVec3,
    directions: &[DVec3],
    render: &RenderSettings,
) -> Result<Vec<[f32; 4]>, GpuError> {
    let inputs: Vec<[f32; 4]> = directions.iter().map(|d| f4(d.normalize(), 0.0)).collect();
    let shader = include_str!("shaders/sky_directions.wgsl");
    run_queries(ctx, tables, render, "sky directions", shader, altitude_m, sun_direction, &inputs, (1, 1))
}

/// A point seen by the camera, for [`aerial_perspective_points`]: camera-relative, in the
/// camera's local frame (x east, y north, z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointQuery {
    /// Unit direction from the camera to the point.
    pub view: DVec3,
    /// Distance from the camera to the point, m.
    pub distance_m: f64,
    /// The part of the segment in an obstacle's shadow (light shafts), metres from the camera;
    /// empty by default.
    pub shadow: ShadowInterval,
    /// The surface's unit normal at the point, for its irradiance.
    pub normal: DVec3,
}

/// What the render module gives for a [`PointQuery`], per channel: the camera sees
/// `transmittance * L_point + radiance`, where a Lambertian surface of albedo `a` has
/// `L_point = a / pi * (sun_irradiance + sky_irradiance)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointResult {
    /// Light scattered towards the camera by the segment, W/(m^2 sr nm).
    pub radiance: [f32; 4],
    /// Transmittance from the camera to the point.
    pub transmittance: [f32; 4],
    /// The sun's irradiance of the surface (a point sun), W/(m^2 nm).
    pub sun_irradiance: [f32; 4],
    /// The sky's irradiance of the surface, W/(m^2 nm).
    pub sky_irradiance: [f32; 4],
}

/// Aerial perspective and surface irradiance for each point, seen from `altitude_m` with the
/// sun along `sun_direction`: the render module's `radiance_to_point` and
/// `surface_irradiance_at_point` (`shaders/aerial_perspective.wgsl`).
pub fn aerial_perspective_points(
    ctx: &GpuContext,
    tables: &AtmosphereTables,
    altitude_m: f64,
    sun_direction: DVec3,
    points: &[PointQuery],
    render: &RenderSettings,
) -> Result<Vec<PointResult>, GpuError> {
    let mut inputs = Vec::with_capacity(3 * points.len());
    for q in points {
        inputs.push(f4(q.view.normalize(), q.distance_m));
        inputs.push([q.shadow.start_m as f32, q.shadow.end_m as f32, 0.0, 0.0]);
        inputs.push(f4(q.normal.normalize(), 0.0));
    }
    let shader = include_str!("shaders/aerial_points.wgsl");
    let out =
        run_queries(ctx, tables, render, "aerial perspective", shader, altitude_m, sun_direction, &inputs, (3, 4))?;
    Ok(out
        .chunks_exact(4)
        .map(|v| PointResult { radiance: v[0], transmittance: v[1], sun_irradiance: v[2], sky_irradiance: v[3] })
        .collect())
}

/// Runs a query shader of the render module on `inputs.len() / vec4s.0` queries (`vec4s.0`
/// vec4s in each, binding 9), with the camera's altitude and the sun at binding 8; `vec4s.1`
/// vec4s out a query at binding 10.
#[allow(clippy::too_many_arguments)]
fn run_queries(
    ctx: &GpuContext,
    tables: &AtmosphereTables,
    render: &RenderSettings,
    label: &str,
    shader: &str,
    altitude_m: f64,
    sun_direction: DVec3,
    inputs: &[[f32; 4]],
    vec4s: (usize, usize),
) -> Result<Vec<[f32; 4]>, GpuError> {
    check_render_settings(tables, render)?;
    if inputs.is_empty() {
        return Ok(Vec::new());
    }
    let device = &ctx.device;
    let s = sun_direction.normalize();
    let query = [altitude_m.max(0.0) as f32, s.x as f32, s.y as f32, s.z as f32];
    let queries = inputs.len() / vec4s.0;
    let outputs = vec4s.1 * queries;
    let (pipeline, bind_group, output) = ctx.validated(|| {
        let source = format!("{}\n{shader}", module_for(tables, render));
        // `sky_module_wgsl` holds common.wgsl, whose atmosphere binding the pipeline's uniform fills.
        let constants = sky_constants(tables, render);
        let (pipeline, atmosphere) = ctx.compute_pipeline_with_constants(label, source, &tables.atmosphere, &constants);
        let resources = table_resources(ctx, tables, render);
        let query_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("query"),
            contents: bytemuck::cast_slice(&query),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(inputs),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let output = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: (outputs * 16) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries(&atmosphere, &resources, &[&query_buffer, &input, &output]),
        });
        (pipeline, bind_group, output)
    })?;
    ctx.dispatch(label, &pipeline, &bind_group, [(queries as u32).div_ceil(64), 1, 1]);
    let bytes = ctx.read_buffer(&output)?;
    Ok(bytemuck::pod_collect_to_vec(&bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sky_view_table_reads_the_parameters_from_storage_buffers() {
        for module in [sky_module_wgsl(), sky_module_wgsl_filtered()] {
            let source = with_parameters_in_storage(&module);
            for declaration in PARAMETER_UNIFORMS {
                assert!(module.contains(declaration), "{declaration}");
                assert!(!source.contains(declaration), "{declaration}");
                assert!(source.contains(&declaration.replace("var<uniform>", "var<storage, read>")), "{declaration}");
            }
            assert_eq!(source.len(), module.len() + 2 * ("storage, read".len() - "uniform".len()));
        }
    }

    /// Whether the pixel centre (x, y) sees the disc, by the test of `sun_disc_interpolated`
    /// (sky_view_pass.wgsl).
    fn sees_the_disc(camera: &SkyCamera, x: u32, y: u32) -> bool {
        let ray = camera.ray(x as f64 + 0.5, y as f64 + 0.5);
        let sun = camera.sun_direction.normalize();
        ray.dot(sun) > 0.0 && ray.cross(sun).length_squared() <= camera.sun_angular_radius_rad.sin().powi(2)
    }

    #[test]
    fn the_sun_disc_pixels_hold_every_pixel_of_the_disc() {
        use atmo_core::place::direction_from_zenith_azimuth;
        let mut seen = 0;
        // Discs from a fraction of a pixel to a quarter of the view, at the centre, the
        // edges, the corners and off the image, for narrow, wide and non-square views.
        for (fov, width, height, radius) in [
            (60.0, 160, 90, 4.65e-3),
            (20.0, 160, 90, 4.65e-3),
            (2.0, 64, 64, 4.65e-3),
            (90.0, 90, 160, 0.05),
            (170.0, 120, 80, 0.3),
            (30.0, 320, 180, 0.02),
        ] {
            for (dz, da) in
                [(0.0, 0.0), (0.3, 0.0), (0.0, 0.45), (0.5, 0.5), (-0.49, 0.49), (0.5, 0.92), (1.3, 0.0), (0.0, 3.0)]
            {
                let camera = SkyCamera {
                    look_zenith_deg: 60.0,
                    look_azimuth_deg: 180.0,
                    fov_y_deg: fov,
                    width,
                    height,
                    sun_angular_radius_rad: radius,
                    sun_direction: direction_from_zenith_azimuth(60.0 + dz * fov, 180.0 + da * fov * 1.8),
                    ..Default::default()
                };
                let rect = sun_disc_pixels(&camera);
                for y in 0..height {
                    for x in 0..width {
                        if !sees_the_disc(&camera, x, y) {
                            continue;
                        }
                        seen += 1;
                        let [x0, y0, w, h] = rect.unwrap_or_else(|| panic!("{camera:?}: ({x}, {y}) sees the disc"));
                        assert!((x0..x0 + w).contains(&x) && (y0..y0 + h).contains(&y), "{camera:?}: ({x}, {y})");
                    }
                }
                if let Some([x0, y0, w, h]) = rect {
                    assert!(x0 + w <= width && y0 + h <= height, "{camera:?}: {rect:?}");
                }
            }
        }
        assert!(seen > 1000, "{seen} disc pixels");
        // The default view with the sun in it: a box of a few pixels around the disc.
        let camera = SkyCamera { look_zenith_deg: 45.0, ..Default::default() };
        let [_, _, w, h] = sun_disc_pixels(&camera).unwrap();
        assert!(w <= 12 && h <= 12, "{w} x {h}");
        // Looking away from the sun, no disc; a disc without a radius, none.
        assert_eq!(
            sun_disc_pixels(&SkyCamera { look_azimuth_deg: 0.0, look_zenith_deg: 135.0, ..Default::default() }),
            None
        );
        assert_eq!(sun_disc_pixels(&SkyCamera { sun_angular_radius_rad: 0.0, ..camera }), None);
    }
}
