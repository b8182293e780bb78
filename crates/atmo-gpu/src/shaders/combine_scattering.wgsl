// Combine pass: the renderer's one scattering table (reference::combined): per texel of the
// single-scattering size, rgb = S_R + L_ms / P_R(nu_k) (orders 2+ read at the texel's
// coordinates moved to their coarser table, scattering_uvw_in_table; nu_k the texel's nu slice on the table's nu axis
// before clamping, twin reference::combined::slice_nu), a = S_M of the first channel, all
// times a scale that keeps f16 values normal. Twin: reference::combined::combined_scattering_table.

struct CombinePass {
    // single-scattering table r, mu, mu_s, nu
    single_size: vec4<u32>,
    // multiple-scattering table r, mu, mu_s, nu
    multiple_size: vec4<u32>,
    // stored = value * scale; unused x3
    scale: vec4<f32>,
}

@group(0) @binding(1) var<uniform> pass_params: CombinePass;
@group(0) @binding(2) var single_rayleigh: texture_3d<f32>;
@group(0) @binding(3) var single_mie: texture_3d<f32>;
@group(0) @binding(4) var multiple_table: texture_3d<f32>;
@group(0) @binding(5) var combined_out: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if any(id >= textureDimensions(single_rayleigh)) { return; }
    let p = scattering_texel_params(vec3<f32>(id) + 0.5, pass_params.single_size);
    // At the texel's own coordinates moved to the orders' table (from its f32 parameters,
    // ground rays from the top boundary, where the mu axis is steep, read 2e-3 off).
    let uvwz = texel_read_in(id, p, pass_params.single_size, pass_params.multiple_size);
    let ms = lookup_scattering_uvwz_steep_in_log(multiple_table, pass_params.multiple_size, uvwz);
    let size = pass_params.single_size;
    let slice_nu = nu_from_axis_unit(p.mu, p.mu_s, f32(id.x / size.z) / f32(max(size.w, 2u) - 1u));
    var c = used_channels(textureLoad(single_rayleigh, id, 0) + ms / rayleigh_phase(slice_nu));
    c.w = 0.0;
    if atmosphere.counts.x > 0u { c.w = textureLoad(single_mie, id, 0).x; }
    textureStore(combined_out, id, c * pass_params.scale.x);
}
