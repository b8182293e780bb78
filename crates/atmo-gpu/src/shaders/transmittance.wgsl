// Transmittance pass: T to the top boundary for every (r, mu) of the table
// (parameterisation::transmittance_uv), one texel per invocation.
// CPU reference: reference::transmittance::TransmittanceTable.

struct TransmittancePass {
    // width (mu), height (r), least steps per ray, unused
    size: vec4<u32>,
}

// No step thicker than this, optically: a steep fog top (tens of metres) needs it finer than
// the CPU march's default 0.05.
const MAX_STEP_OPTICAL_DEPTH: f32 = 0.02;

@group(0) @binding(1) var<uniform> pass_params: TransmittancePass;
@group(0) @binding(2) var transmittance_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = pass_params.size.xy;
    if id.x >= size.x || id.y >= size.y { return; }
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(size);
    // The texel's ray, as transmittance_r_mu defines it, but kept as (rho, d): r mu and the
    // altitude come from them without the cancellation of mu near the horizon.
    let h = horizon_distance();
    let rho = h * altitude_axis_rho(unit_from_texcoord(uv.y, size.y), atmosphere.axes.x);
    let r = sqrt(rho * rho + bottom_radius() * bottom_radius());
    let h0 = rho * rho / (r + bottom_radius());
    let d_min = top_radius() - r;
    let d_max = rho + h;
    let d = d_min + unit_from_texcoord(uv.x, size.x) * (d_max - d_min);
    // r mu = (r_top^2 - r^2 - d^2) / (2 d), with r_top^2 - r^2 = H^2 - rho^2.
    var b = r;
    if d > 0.0 { b = ((h - rho) * (h + rho) - d * d) / (2.0 * d); }
    // Past tau = 30 (T < 1e-13) the march ends: such rays are black.
    let tau = optical_depth_march_b(r, h0, b, d, pass_params.size.z, MAX_STEP_OPTICAL_DEPTH, 30.0);
    textureStore(transmittance_out, id.xy, exp(-tau));
}
