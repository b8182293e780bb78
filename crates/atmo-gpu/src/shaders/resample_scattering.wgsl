// Resample pass: a 4D table read at the texels of a table of another size (texel_read_in), times a
// scale (the combined layout's Mie colour table: single Mie scattering, coarser). Twin:
// reference::combined::resampled_table.

struct ResamplePass {
    // source table r, mu, mu_s, nu
    source_size: vec4<u32>,
    // resampled table r, mu, mu_s, nu
    size: vec4<u32>,
    // stored = value * scale; unused x3
    scale: vec4<f32>,
}

@group(0) @binding(1) var<uniform> pass_params: ResamplePass;
@group(0) @binding(2) var source_table: texture_3d<f32>;
@group(0) @binding(3) var resampled_out: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if any(id >= textureDimensions(resampled_out)) { return; }
    let p = scattering_texel_params(vec3<f32>(id) + 0.5, pass_params.size);
    let uvwz = texel_read_in(id, p, pass_params.size, pass_params.source_size);
    let v = lookup_scattering_uvwz_steep_in_log(source_table, pass_params.source_size, uvwz);
    textureStore(resampled_out, id, used_channels(v) * pass_params.scale.x);
}
