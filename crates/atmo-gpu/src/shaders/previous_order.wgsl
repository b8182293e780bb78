// The light of the previous order, as the scattering density and indirect irradiance passes
// read it (reference::solver::PreviousOrder and Context::previous_radiance_all): single
// scattering from its Rayleigh and Mie tables with the phase functions applied, or a
// multiple-scattering table of order >= 2 (phase included). Bindings 1..3 of the pass.

struct PreviousOrder {
    // table r, mu, mu_s, nu
    size: vec4<u32>,
    // 1: single scattering (a Rayleigh, b Mie), 0: multiple scattering (a); unused x3
    mode: vec4<u32>,
}

@group(0) @binding(1) var<uniform> previous_order: PreviousOrder;
@group(0) @binding(2) var previous_a: texture_3d<f32>;
@group(0) @binding(3) var previous_b: texture_3d<f32>;

fn previous_radiance(r: f32, alt: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool) -> vec4<f32> {
    return previous_radiance_uvwz(scattering_uvwz(r, alt, mu, mu_s, nu, hits_ground, previous_order.size), nu);
}

// The same at table coordinates uvwz of the previous order's table.
fn previous_radiance_uvwz(uvwz: vec4<f32>, nu: f32) -> vec4<f32> {
    let size = previous_order.size;
    let a = lookup_scattering_uvwz_steep_in_log(previous_a, size, uvwz);
    if previous_order.mode.x == 0u { return a; }
    var l = rayleigh_phase(nu) * a;
    if atmosphere.counts.x > 0u {
        l += mie_phase(nu) * lookup_scattering_uvwz_steep_in_log(previous_b, size, uvwz);
    }
    return l;
}
