//! Runs one WGSL function over many inputs in a compute shader: how the tests compare each
//! shader function with its f64 twin in atmo-core.

use crate::context::{GpuContext, GpuError};
use crate::uniforms::AtmosphereUniform;
use wgpu::util::DeviceExt;

/// The WGSL functions shared by every pass.
pub const COMMON_WGSL: &str = include_str!("shaders/common.wgsl");

/// Evaluates `kernel` — WGSL source defining `fn kernel(x: vec4<f32>) -> vec4<f32>`, which
/// may call anything in [`COMMON_WGSL`] — on every input, for `atmosphere`.
pub fn evaluate(
    ctx: &GpuContext,
    atmosphere: &AtmosphereUniform,
    kernel: &str,
    inputs: &[[f32; 4]],
) -> Result<Vec<[f32; 4]>, GpuError> {
    let source = format!(
        "{COMMON_WGSL}\n@group(0) @binding(1) var<storage, read> inputs: array<vec4<f32>>;\n\
         @group(0) @binding(2) var<storage, read_write> outputs: array<vec4<f32>>;\n{kernel}\n\
         @compute @workgroup_size(64)\nfn main(@builtin(global_invocation_id) id: vec3<u32>) {{\n\
         _ = atmosphere.radii;\n let i = id.x + id.y * 65535u * 64u;\n if i >= arrayLength(&inputs) {{ return; }}\n outputs[i] = kernel(inputs[i]);\n}}\n"
    );
    let device = &ctx.device;
    let (pipeline, bind_group, output) = ctx.validated(|| {
        let (pipeline, uniform) = ctx.compute_pipeline("atmo kernel", source, atmosphere);
        let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("inputs"),
            contents: bytemuck::cast_slice(inputs),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let output = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("outputs"),
            size: std::mem::size_of_val(inputs) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("atmo kernel"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: input.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: output.as_entire_binding() },
            ],
        });
        (pipeline, bind_group, output)
    })?;
    let groups = inputs.len().div_ceil(64) as u32;
    ctx.dispatch("atmo kernel", &pipeline, &bind_group, [groups.min(65535), groups.div_ceil(65535), 1]);
    let bytes = ctx.read_buffer(&output)?;
    Ok(bytemuck::pod_collect_to_vec(&bytes))
}
