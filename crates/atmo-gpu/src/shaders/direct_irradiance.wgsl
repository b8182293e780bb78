// Direct irradiance pass: E_0(r, mu_s) = E_sun T_sun(r, mu_s) max(mu_s, 0) on a horizontal
// surface, a point sun, for every (r, mu_s) of the irradiance table
// (parameterisation::irradiance_uv). CPU reference: reference::solver::direct_irradiance_table.

struct DirectIrradiancePass {
    // irradiance width (mu_s), height (r); transmittance width, height
    size: vec4<u32>,
}

@group(0) @binding(1) var<uniform> pass_params: DirectIrradiancePass;
@group(0) @binding(2) var transmittance_table: texture_2d<f32>;
@group(0) @binding(3) var irradiance_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = pass_params.size.xy;
    if id.x >= size.x || id.y >= size.y { return; }
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(size);
    let r_mu_s = irradiance_r_mu_s(uv, size);
    let t = transmittance_to_sun(transmittance_table, pass_params.size.zw, r_mu_s.x, r_mu_s.y);
    textureStore(irradiance_out, id.xy, atmosphere.solar_irradiance * t * max(r_mu_s.y, 0.0));
}
