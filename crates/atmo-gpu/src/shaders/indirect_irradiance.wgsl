// Indirect ground irradiance of one order (reference::solver::indirect_irradiance_table):
// E_n(r, mu_s) = ∫_{2pi} L_n(r, w) w_z dw over a midpoint grid of the upper hemisphere.

struct IndirectIrradiancePass {
    // irradiance width, height; directions over theta, over phi
    size: vec4<u32>,
}

@group(0) @binding(4) var<uniform> pass_params: IndirectIrradiancePass;
@group(0) @binding(5) var irradiance_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = pass_params.size.xy;
    if id.x >= size.x || id.y >= size.y { return; }
    let r_mu_s = irradiance_r_mu_s((vec2<f32>(id.xy) + 0.5) / vec2<f32>(size), size);
    let r = r_mu_s.x;
    let mu_s = r_mu_s.y;
    let alt = unit_from_texcoord((f32(id.y) + 0.5) / f32(size.y), size.y) * (top_radius() - bottom_radius());
    let s = sun_vector(mu_s);
    let theta_count = pass_params.size.z;
    let phi_count = pass_params.size.w;
    let d_theta = 0.5 * PI / f32(theta_count);
    let d_phi = 2.0 * PI / f32(phi_count);
    var e = vec4<f32>(0.0);
    for (var j = 0u; j < theta_count; j++) {
        let theta = (f32(j) + 0.5) * d_theta;
        let st = sin(theta);
        let ct = cos(theta);
        for (var i = 0u; i < phi_count; i++) {
            let phi = (f32(i) + 0.5) * d_phi;
            let w = vec3<f32>(cos(phi) * st, sin(phi) * st, ct);
            e += previous_radiance(r, alt, ct, mu_s, dot(w, s), false) * ct * st * d_theta * d_phi;
        }
    }
    textureStore(irradiance_out, id.xy, e);
}
