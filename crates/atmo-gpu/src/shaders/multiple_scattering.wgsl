// Multiple scattering of one order (reference::solver::multiple_scattering_table):
// L_n(x, v) = ∫_0^D T(x, y) J_n(y, v) dy with J_n = beta_R(y) I_R + beta_M(y) I_M, the
// phase-convolved incident light read from the scattering density pass's tables at each
// node and the coefficients exact at the node. The march is the CPU's march_all: trapezoid
// weights on shared nodes, steps min(D / n_min, max_dtau / max beta), ending once every
// channel's transmittance fell below the solver's MULTIPLE_SCATTERING_CUTOFF (1e-9, given
// as its optical depth).

struct MultipleScatteringPass {
    // table r, mu, mu_s, nu
    size: vec4<u32>,
    // least steps a ray; unused x3
    settings: vec4<u32>,
    // x: the largest optical depth of a step; y: the optical depth at which a ray stops
    // (-ln MULTIPLE_SCATTERING_CUTOFF); unused x2
    optical_depths: vec4<f32>,
}

@group(0) @binding(1) var<uniform> pass_params: MultipleScatteringPass;
@group(0) @binding(2) var incident_rayleigh: texture_3d<f32>;
@group(0) @binding(3) var incident_mie: texture_3d<f32>;
@group(0) @binding(4) var multiple_out: texture_storage_3d<rgba32float, write>;

// One workgroup along nu and mu_s: its rays share (r, mu), so their marches take about as
// many steps (a SIMD group waits for its longest ray).
@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = pass_params.size;
    let extent = vec3<u32>(size.w * size.z, size.y, size.x);
    if any(id >= extent) { return; }
    let ray = scattering_texel_ray(vec3<f32>(id) + 0.5, size);
    let p = ray.p;
    let length = p.d_end;
    var sum = vec4<f32>(0.0);
    if length > 0.0 {
        let used = vec4<u32>(0u, 1u, 2u, 3u) < vec4<u32>(atmosphere.counts.w);
        let has_mie = atmosphere.counts.x > 0u;
        let max_step = length / f32(max(pass_params.settings.x, 1u));
        var tau = vec4<f32>(0.0);
        var d = 0.0;
        var h = p.h;
        var coefficients = coefficients_at_altitude(h);
        var previous_step = 0.0;
        for (var i = 0u; i < 65536u; i++) {
            let e = coefficients.extinction;
            let open = (tau <= vec4<f32>(pass_params.optical_depths.y)) & used;
            let live = select(vec4<f32>(0.0), e, open);
            let max_e = max(max(live.x, live.y), max(live.z, live.w));
            let step = march_step(length, d, max_step, max_e, pass_params.optical_depths.x);
            let weight = 0.5 * (previous_step + step);
            let beta_r = coefficients.rayleigh;
            let beta_m = coefficients.mie;
            if any(beta_r + beta_m > vec4<f32>(0.0)) {
                // One mapping for both tables (they share the size), along the texel's ray:
                // a view near the zenith or the nadir keeps its mu row and nu coordinate.
                let uvwz = scattering_uvwz_along_ray(ray, d, radius_along_ray_b(p.r, p.b, d), h, size);
                var j = beta_r * lookup_scattering_uvwz_steep_in_log(incident_rayleigh, size, uvwz);
                if has_mie {
                    j += beta_m * lookup_scattering_uvwz_steep_in_log(incident_mie, size, uvwz);
                }
                sum += weight * exp(-tau) * j;
            }
            if step <= 0.0 || !any(open) { break; }
            var d_next = d + step;
            if step == length - d { d_next = length; }
            let h_next = altitude_along_ray_b(p.r, p.h, p.b, d_next);
            let next = coefficients_at_altitude(h_next);
            tau += 0.5 * (e + next.extinction) * (d_next - d);
            previous_step = d_next - d;
            d = d_next;
            h = h_next;
            coefficients = next;
        }
    }
    textureStore(multiple_out, id, sum);
}
