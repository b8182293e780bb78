//! Precompute passes: each fills one table of the Bruneton method on the GPU, in the
//! layout of its CPU twin in `atmo_core::reference`.

use crate::context::{GpuContext, GpuError};
use crate::kernel::COMMON_WGSL;
use crate::uniforms::AtmosphereUniform;
use atmo_core::parameterisation::{IrradianceTableSize, ScatteringTableSize, TransmittanceTableSize};
use wgpu::util::DeviceExt;

/// Least steps per transmittance texel (Bruneton 2017 uses 500 uniform samples); steps are
/// also no thicker than 0.02 optically (see `optical_depth_march` in `common.wgsl`).
pub const TRANSMITTANCE_STEPS: u32 = 500;

/// A table on the GPU: its texture and what it holds.
#[derive(Debug)]
pub struct GpuTable {
    /// The texture (rgba32float; one channel per wavelength of the group).
    pub texture: wgpu::Texture,
    /// Width, height and depth in texels.
    pub extent: [u32; 3],
}

impl GpuTable {
    /// Bytes on the GPU.
    pub fn byte_size(&self) -> u64 {
        self.extent.iter().map(|&e| e as u64).product::<u64>() * 16
    }

    /// Reads the table back: `[x, y, z]`-ordered texels of 4 f32 channels.
    pub fn read(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>, GpuError> {
        let bytes = ctx.read_texture(&self.texture, 16)?;
        Ok(bytemuck::cast_slice(&bytes).to_vec())
    }
}

fn storage_texture(ctx: &GpuContext, label: &str, extent: [u32; 3]) -> wgpu::Texture {
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: extent[0], height: extent[1], depth_or_array_layers: extent[2] },
        mip_level_count: 1,
        sample_count: 1,
        dimension: if extent[2] > 1 { wgpu::TextureDimension::D3 } else { wgpu::TextureDimension::D2 },
        format: wgpu::TextureFormat::Rgba32Float,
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
    let device = &ctx.device;
    let (pipeline, bind_group) = ctx.validated(|| {
        let (pipeline, uniform) = ctx.compute_pipeline(label, format!("{COMMON_WGSL}\n{pass_wgsl}"), atmosphere);
        let buffers: Vec<Option<wgpu::Buffer>> = bindings
            .iter()
            .map(|b| match b {
                Binding::Uniform(bytes) => Some(device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents: bytes,
                    usage: wgpu::BufferUsages::UNIFORM,
                })),
                Binding::Texture(_) => None,
            })
            .collect();
        let views: Vec<Option<wgpu::TextureView>> = bindings
            .iter()
            .map(|b| match b {
                Binding::Texture(t) => Some(t.create_view(&Default::default())),
                Binding::Uniform(_) => None,
            })
            .collect();
        let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() }];
        for (k, (buffer, view)) in buffers.iter().zip(&views).enumerate() {
            let resource = match (buffer, view) {
                (Some(b), _) => b.as_entire_binding(),
                (None, Some(v)) => wgpu::BindingResource::TextureView(v),
                (None, None) => unreachable!("every binding is a buffer or a view"),
            };
            entries.push(wgpu::BindGroupEntry { binding: k as u32 + 1, resource });
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        (pipeline, bind_group)
    })?;
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
    {
        let mut pass =
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes: None });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(workgroups[0], workgroups[1], workgroups[2]);
    }
    ctx.queue.submit([encoder.finish()]);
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

/// March settings of the single-scattering pass: at least 50 steps a ray (the CPU
/// reference's default) and none thicker than 0.02 optically.
pub const SINGLE_SCATTERING_STEPS: u32 = 200;
/// See [`SINGLE_SCATTERING_STEPS`].
pub const SINGLE_SCATTERING_MAX_STEP_OPTICAL_DEPTH: f32 = 0.02;

/// Computes the single-scattering tables `(Rayleigh, Mie)`, without phase functions, in the
/// 3D layout `[nu * mu_s, mu, r]`; the Mie table is `None` without aerosols (no Mie work).
pub fn single_scattering(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    transmittance: &GpuTable,
    size: ScatteringTableSize,
) -> Result<(GpuTable, Option<GpuTable>), GpuError> {
    let extent = size.extent_3d();
    let rayleigh = storage_texture(ctx, "single scattering rayleigh", extent);
    let mie = storage_texture(ctx, "single scattering mie", extent);
    let mut params = [0u8; 48];
    params[..16].copy_from_slice(bytemuck::cast_slice(&[size.r, size.mu, size.mu_s, size.nu]));
    params[16..32].copy_from_slice(bytemuck::cast_slice(&[
        transmittance.extent[0],
        transmittance.extent[1],
        SINGLE_SCATTERING_STEPS,
        0,
    ]));
    params[32..48].copy_from_slice(bytemuck::cast_slice(&[SINGLE_SCATTERING_MAX_STEP_OPTICAL_DEPTH, 0.0, 0.0, 0.0]));
    run_pass(
        ctx,
        "single scattering",
        include_str!("shaders/single_scattering.wgsl"),
        atmosphere,
        &[
            Binding::Uniform(&params),
            Binding::Texture(&transmittance.texture),
            Binding::Texture(&rayleigh),
            Binding::Texture(&mie),
        ],
        [extent[0].div_ceil(4), extent[1].div_ceil(4), extent[2].div_ceil(4)],
    )?;
    let has_mie = atmosphere.counts[0] > 0;
    Ok((GpuTable { texture: rayleigh, extent }, has_mie.then_some(GpuTable { texture: mie, extent })))
}
