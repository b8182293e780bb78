// a + W b for two 3D tables texel by texel, W a 4 x 4 matrix (column c: what channel c of b
// adds to each channel), unused channels kept at 0. W diagonal: the
// orders of scattering into their total, W = 1; the geometric tail
// after the last order. W full: a group of wavelengths into linear sRGB (the spectral mode).

@group(0) @binding(1) var<uniform> weight: mat4x4<f32>;
@group(0) @binding(2) var a: texture_3d<f32>;
@group(0) @binding(3) var b: texture_3d<f32>;
@group(0) @binding(4) var sum_out: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if any(id >= textureDimensions(a)) { return; }
    textureStore(sum_out, id, used_channels(textureLoad(a, id, 0) + weight * textureLoad(b, id, 0)));
}
