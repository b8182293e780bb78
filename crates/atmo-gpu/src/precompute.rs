//! Precompute passes: each fills one table of the Bruneton method on the GPU, in the
//! layout of its CPU twin in `atmo_core::reference`.

use crate::context::{GpuContext, GpuError};
use crate::kernel::COMMON_WGSL;
use crate::uniforms::AtmosphereUniform;
use atmo_core::parameterisation::TransmittanceTableSize;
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

/// Computes the transmittance table (T to the top boundary, `TRANSMITTANCE_STEPS`
/// steps a texel at least) for the channels of `atmosphere`.
pub fn transmittance(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    size: TransmittanceTableSize,
) -> Result<GpuTable, GpuError> {
    let device = &ctx.device;
    let extent = [size.width, size.height, 1];
    let texture = storage_texture(ctx, "transmittance", extent);
    let (pipeline, bind_group) = ctx.validated(|| {
        let source = format!("{COMMON_WGSL}\n{}", include_str!("shaders/transmittance.wgsl"));
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("transmittance"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("transmittance"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("atmosphere"),
            contents: bytemuck::bytes_of(atmosphere),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let params = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("transmittance pass"),
            contents: bytemuck::cast_slice(&[size.width, size.height, TRANSMITTANCE_STEPS, 0]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let view = texture.create_view(&Default::default());
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("transmittance"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: params.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&view) },
            ],
        });
        (pipeline, bind_group)
    })?;
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("transmittance") });
    {
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("transmittance"), timestamp_writes: None });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(size.width.div_ceil(8), size.height.div_ceil(8), 1);
    }
    ctx.queue.submit([encoder.finish()]);
    Ok(GpuTable { texture, extent })
}
