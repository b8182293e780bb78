// Single scattering pass: for every texel of the 4D table (parameterisation::
// scattering_texel_params), E_sun ∫ T(x, y) T_sun(y) beta_R(y) dy and the same with beta_M,
// kept apart (the phase functions are applied when the table is read). The march is the
// CPU reference's (reference::march::march_all): trapezoid weights on nodes shared by the
// channels, steps min(d / n_min, max_dtau / max beta), channels whose transmittance fell
// below 1e-12 no longer counted, and the march ends when all have; the lit and shadowed
// parts of the ray are marched apart, so the sun's light is continuous on each.
// CPU reference: reference::solver::single_scattering_tables.

struct SingleScatteringPass {
    // table r, mu, mu_s, nu
    size: vec4<u32>,
    // transmittance width, height; least steps per ray; unused
    settings: vec4<u32>,
    // largest optical depth of a step
    max_step_optical_depth: vec4<f32>,
}

@group(0) @binding(1) var<uniform> pass_params: SingleScatteringPass;
@group(0) @binding(2) var transmittance_table: texture_2d<f32>;
@group(0) @binding(3) var rayleigh_out: texture_storage_3d<rgba32float, write>;
@group(0) @binding(4) var mie_out: texture_storage_3d<rgba32float, write>;

const CUTOFF_DEPTH: f32 = 27.631021; // -ln(1e-12)

fn rayleigh_scattering_at_altitude(h: f32) -> vec4<f32> {
    if h > top_radius() - bottom_radius() { return vec4<f32>(0.0); }
    return atmosphere.rayleigh_scattering * profile_density(atmosphere.rayleigh_profile, h);
}

fn mie_scattering_at_altitude(h: f32) -> vec4<f32> {
    if h > top_radius() - bottom_radius() { return vec4<f32>(0.0); }
    var s = vec4<f32>(0.0);
    for (var k = 0u; k < atmosphere.counts.x; k++) {
        s += atmosphere.mie_scattering[k] * profile_density(atmosphere.mie_profile[k], h);
    }
    return s;
}

// Marches the part t0..t1 of the texel's view ray (reference::march::march_all on that
// part: its own least steps, its own cutoff), adding single scattering when `lit`, and
// returns the part's optical depth (1e30 for a channel that fell below the cutoff).
fn march_segment(p: ScatteringParams, t0: f32, t1: f32, lit: bool, prefix: vec4<f32>, sums: ptr<function, array<vec4<f32>, 2>>) -> vec4<f32> {
    let length = t1 - t0;
    var tau = vec4<f32>(0.0);
    if !(length > 0.0) { return tau; }
    let t_size = pass_params.settings.xy;
    let max_step = length / f32(max(pass_params.settings.z, 1u));
    let used = vec4<u32>(0u, 1u, 2u, 3u) < vec4<u32>(atmosphere.counts.w);
    var d = 0.0;
    var h = altitude_along_ray_b(p.r, p.h, p.b, t0);
    var e = extinction_at_altitude(h);
    var previous_step = 0.0;
    for (var i = 0u; i < 65536u; i++) {
        let open = (tau <= vec4<f32>(CUTOFF_DEPTH)) & used;
        let live = select(vec4<f32>(0.0), e, open);
        let max_e = max(max(live.x, live.y), max(live.z, live.w));
        let remaining = length - d;
        var step = 0.0;
        if remaining > 0.0 {
            step = max_step;
            if max_e > 0.0 { step = min(step, pass_params.max_step_optical_depth.x / max_e); }
            step = min(max(step, length * 1e-9), remaining);
            if remaining - step < 1e-6 * step { step = remaining; }
        }
        if lit {
            let t = t0 + d;
            let r_t = sqrt(max(t * t + 2.0 * p.b * t + p.r * p.r, 0.0));
            var mu_s_t = p.mu_s;
            if r_t > 0.0 { mu_s_t = clamp((p.r * p.mu_s + t * p.nu) / r_t, -1.0, 1.0); }
            let sun = transmittance_unoccluded_at_altitude(transmittance_table, t_size, h, mu_s_t);
            let weight = 0.5 * (previous_step + step) * prefix * select(vec4<f32>(0.0), exp(-tau), open) * sun;
            (*sums)[0] += weight * rayleigh_scattering_at_altitude(h);
            (*sums)[1] += weight * mie_scattering_at_altitude(h);
        }
        if step <= 0.0 || !any(open) { break; }
        var d_next = d + step;
        if step == remaining { d_next = length; }
        let h_next = altitude_along_ray_b(p.r, p.h, p.b, t0 + d_next);
        let e_next = extinction_at_altitude(h_next);
        tau += 0.5 * (e + e_next) * (d_next - d);
        previous_step = d_next - d;
        d = d_next;
        h = h_next;
        e = e_next;
    }
    return select(vec4<f32>(1e30), tau, tau <= vec4<f32>(CUTOFF_DEPTH));
}

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = pass_params.size;
    let extent = vec3<u32>(size.w * size.z, size.y, size.x);
    if any(id >= extent) { return; }
    let p = scattering_texel_params(vec3<f32>(id) + 0.5, size);
    var sums = array<vec4<f32>, 2>(vec4<f32>(0.0), vec4<f32>(0.0));
    // The lit and shadowed parts of the ray, marched apart (reference::solver::lit_segments).
    let shadow = planet_shadow_interval(p.r, p.mu, p.mu_s, p.nu, p.d_end);
    var prefix = vec4<f32>(1.0);
    if shadow.y > shadow.x {
        prefix *= exp(-march_segment(p, 0.0, shadow.x, true, prefix, &sums));
        prefix *= exp(-march_segment(p, shadow.x, shadow.y, false, prefix, &sums));
        march_segment(p, shadow.y, p.d_end, true, prefix, &sums);
    } else {
        march_segment(p, 0.0, p.d_end, true, prefix, &sums);
    }
    textureStore(rayleigh_out, id, atmosphere.solar_irradiance * sums[0]);
    textureStore(mie_out, id, atmosphere.solar_irradiance * sums[1]);
}
