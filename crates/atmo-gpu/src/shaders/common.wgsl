// Shared functions of every atmo pass. Each has an f64 twin in atmo-core, named in its
// comment, and a test that runs it here and compares (crates/atmo-gpu/tests/twins.rs).
// Convention: binding 0 of group 0 is the atmosphere.

struct Atmosphere {
    // bottom radius, top radius (m), mu_s_min, mie g
    radii: vec4<f32>,
    // aerosol layers, has rayleigh, has ozone, channels
    counts: vec4<u32>,
    solar_irradiance: vec4<f32>,
    ground_albedo: vec4<f32>,
    rayleigh_scattering: vec4<f32>,
    rayleigh_profile: vec4<f32>,
    ozone_absorption: vec4<f32>,
    ozone_profile: vec4<f32>,
    mie_scattering: array<vec4<f32>, 4>,
    mie_extinction: array<vec4<f32>, 4>,
    mie_profile: array<vec4<f32>, 4>,
}

@group(0) @binding(0) var<uniform> atmosphere: Atmosphere;

fn bottom_radius() -> f32 { return atmosphere.radii.x; }
fn top_radius() -> f32 { return atmosphere.radii.y; }

// Twin: DensityProfile::density. p = [kind, a, b, c]; negative altitudes count as 0.
fn profile_density(p: vec4<f32>, altitude_m: f32) -> f32 {
    let h = max(altitude_m, 0.0);
    let kind = u32(p.x);
    if kind == 1u {
        return exp(-h / p.y);
    } else if kind == 2u {
        if h <= p.y || h >= p.w { return 0.0; }
        if h <= p.z { return (h - p.y) / (p.z - p.y); }
        return (p.w - h) / (p.w - p.z);
    } else if kind == 3u {
        if h <= p.y { return 1.0; }
        return exp(-(h - p.y) / p.z);
    }
    return 0.0;
}

// Twin: Medium::at_altitude(h).extinction, per channel; zero above the top boundary.
fn extinction_at_altitude(altitude_m: f32) -> vec4<f32> {
    if altitude_m > top_radius() - bottom_radius() { return vec4<f32>(0.0); }
    var e = atmosphere.rayleigh_scattering * profile_density(atmosphere.rayleigh_profile, altitude_m);
    for (var k = 0u; k < atmosphere.counts.x; k++) {
        e += atmosphere.mie_extinction[k] * profile_density(atmosphere.mie_profile[k], altitude_m);
    }
    e += atmosphere.ozone_absorption * profile_density(atmosphere.ozone_profile, altitude_m);
    return e;
}

// Twin: geometry::sphere_discriminant. (R - r)(R + r) + (r mu)^2.
fn sphere_discriminant(r: f32, mu: f32, sphere_radius: f32) -> f32 {
    return (sphere_radius - r) * (sphere_radius + r) + (r * mu) * (r * mu);
}

// The two roots d0 <= d1 of |p + d v| = R with the discriminant clamped at 0 (grazing
// rays), by the cancellation-free q = -(b + sign(b) sqrt(disc)), roots q and c / q.
fn grazing_roots(r: f32, mu: f32, sphere_radius: f32) -> vec2<f32> {
    let disc = max(sphere_discriminant(r, mu, sphere_radius), 0.0);
    let b = r * mu;
    let s = select(-1.0, 1.0, b >= 0.0);
    let q = -(b + s * sqrt(disc));
    let c = (r - sphere_radius) * (r + sphere_radius);
    var other = 0.0;
    if q != 0.0 { other = c / q; }
    return vec2<f32>(min(q, other), max(q, other));
}

// Twin: geometry::distance_to_top_boundary.
fn distance_to_top_boundary(r: f32, mu: f32) -> f32 {
    return max(grazing_roots(r, mu, top_radius()).y, 0.0);
}

// Twin: geometry::distance_to_bottom_boundary.
fn distance_to_bottom_boundary(r: f32, mu: f32) -> f32 {
    return max(grazing_roots(r, mu, bottom_radius()).x, 0.0);
}

// Twin: geometry::ray_intersects_ground.
fn ray_intersects_ground(r: f32, mu: f32) -> bool {
    return mu < 0.0 && sphere_discriminant(r, mu, bottom_radius()) >= 0.0;
}

// Twin: geometry::radius_along_ray. sqrt(d^2 + 2 r mu d + r^2).
fn radius_along_ray(r: f32, mu: f32, d: f32) -> f32 {
    return sqrt(max(d * d + 2.0 * r * mu * d + r * r, 0.0));
}

// Twin: parameterisation::texcoord_from_unit. u = 1/(2n) + x (1 - 1/n).
fn texcoord_from_unit(x: f32, n: u32) -> f32 {
    return 0.5 / f32(n) + x * (1.0 - 1.0 / f32(n));
}

// Twin: parameterisation::unit_from_texcoord.
fn unit_from_texcoord(u: f32, n: u32) -> f32 {
    return (u - 0.5 / f32(n)) / (1.0 - 1.0 / f32(n));
}

// H = sqrt(r_top^2 - r_bottom^2), the distance to the horizon from the top boundary.
fn horizon_distance() -> f32 {
    return sqrt((top_radius() - bottom_radius()) * (top_radius() + bottom_radius()));
}

// rho = sqrt(r^2 - r_bottom^2).
fn distance_to_horizon(r: f32) -> f32 {
    return sqrt(max((r - bottom_radius()) * (r + bottom_radius()), 0.0));
}

// Twin: parameterisation::transmittance_uv (size = texels along mu, r).
fn transmittance_uv(r: f32, mu: f32, size: vec2<u32>) -> vec2<f32> {
    let h = horizon_distance();
    let rho = distance_to_horizon(r);
    let d = distance_to_top_boundary(r, mu);
    let d_min = top_radius() - r;
    let d_max = rho + h;
    var x_mu = 0.0;
    if d_max > d_min { x_mu = (d - d_min) / (d_max - d_min); }
    return vec2<f32>(texcoord_from_unit(x_mu, size.x), texcoord_from_unit(rho / h, size.y));
}

// Twin: parameterisation::transmittance_r_mu. Returns (r, mu).
fn transmittance_r_mu(uv: vec2<f32>, size: vec2<u32>) -> vec2<f32> {
    let h = horizon_distance();
    let rho = h * unit_from_texcoord(uv.y, size.y);
    let r = sqrt(rho * rho + bottom_radius() * bottom_radius());
    let d_min = top_radius() - r;
    let d_max = rho + h;
    let d = d_min + unit_from_texcoord(uv.x, size.x) * (d_max - d_min);
    var mu = 1.0;
    if d != 0.0 { mu = clamp(((top_radius() - r) * (top_radius() + r) - d * d) / (2.0 * r * d), -1.0, 1.0); }
    return vec2<f32>(r, mu);
}

// Twin: geometry::radius_along_ray(r, mu, d) - r_bottom. The altitude after moving d along
// a ray from altitude h0 (radius r = r_bottom + h0) with b = r mu, as
// (d^2 + 2 b d + h0 (r + r_bottom)) / (r_d + r_bottom): no difference of two radii, so the
// altitude keeps f32's relative precision (r_d - r_bottom would be rounded to 0.5 m).
fn altitude_along_ray_b(r: f32, h0: f32, b: f32, d: f32) -> f32 {
    let numerator = d * d + 2.0 * b * d + h0 * (r + bottom_radius());
    let r_d = sqrt(max(d * d + 2.0 * b * d + r * r, 0.0));
    return numerator / (r_d + bottom_radius());
}

fn altitude_along_ray(r: f32, h0: f32, mu: f32, d: f32) -> f32 {
    return altitude_along_ray_b(r, h0, r * mu, d);
}

// Twin: reference::transmittance::optical_depth_march. Optical depths (4 channels) along
// the ray from altitude h0 (radius r, b = r mu) over length_m: the trapezoid rule on shared
// nodes, each step min(length / min_steps, max_dtau / max_c beta_c), channels past tau_stop
// no longer shortening the steps, the march ending when all have. A point rounded past the
// top boundary takes the top's density (the segment lies inside). At most 65536 steps.
fn optical_depth_march_b(r: f32, h0: f32, b: f32, length_m: f32, min_steps: u32, max_dtau: f32, tau_stop: f32) -> vec4<f32> {
    var tau = vec4<f32>(0.0);
    if !(length_m > 0.0) { return tau; }
    let top = top_radius() - bottom_radius();
    let max_step = length_m / f32(max(min_steps, 1u));
    var e = extinction_at_altitude(min(h0, top));
    var d = 0.0;
    for (var i = 0u; i < 65536u; i++) {
        // Channels past tau_stop, and unused ones, no longer count.
        let open = (tau <= vec4<f32>(tau_stop)) & (vec4<u32>(0u, 1u, 2u, 3u) < vec4<u32>(atmosphere.counts.w));
        if d >= length_m || !any(open) { break; }
        let live = select(vec4<f32>(0.0), e, open);
        let max_e = max(max(live.x, live.y), max(live.z, live.w));
        let remaining = length_m - d;
        var step = max_step;
        if max_e > 0.0 { step = min(step, max_dtau / max_e); }
        step = min(max(step, length_m * 1e-9), remaining);
        if remaining - step < 1e-6 * step { step = remaining; }
        var d_next = d + step;
        if step == remaining { d_next = length_m; }
        let e_next = extinction_at_altitude(min(altitude_along_ray_b(r, h0, b, d_next), top));
        tau += 0.5 * (e + e_next) * (d_next - d);
        d = d_next;
        e = e_next;
    }
    return tau;
}

fn optical_depth_march(r: f32, h0: f32, mu: f32, length_m: f32, min_steps: u32, max_dtau: f32, tau_stop: f32) -> vec4<f32> {
    return optical_depth_march_b(r, h0, r * mu, length_m, min_steps, max_dtau, tau_stop);
}
