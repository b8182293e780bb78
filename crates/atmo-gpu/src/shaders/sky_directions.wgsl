// Sky radiance for a list of view directions (atmo sky --method lut): the render module's
// sky_radiance, no sun disc. Inputs: (view xyz, unused); params: altitude, sun xyz.

@group(0) @binding(8) var<uniform> query: vec4<f32>;
@group(0) @binding(9) var<storage, read> directions: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read_write> radiance_out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= arrayLength(&directions) { return; }
    radiance_out[id.x] = sky_radiance(query.x, directions[id.x].xyz, query.yzw);
}
