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
    // the tables' axes: the altitude axis's ground refinement k; flags (bit 0: mu_s uniform
    // in the chord, bit 1: nu in its range, bit 2: transmittance read in its optical depth,
    // bit 3: scattering tables interpolated in their log along the altitude);
    // the ground rays' exponent p0 and its height H_p
    axes: vec4<f32>,
    // the sky rays' exponent q0 (its height is axes.w), then zeros
    sky_axes: vec4<f32>,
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

// Twin: Radii::empty_above_altitude_m. The media are empty above the top boundary plus
// TOP_BOUNDARY_ROUNDING (1e-6) r_top; below that a point reads the top's density at most
// (a march's last node, rounded a hair past the boundary, is on it).
fn empty_above_altitude() -> f32 {
    return (top_radius() - bottom_radius()) + 1e-6 * top_radius();
}

// The altitude at which a point reads the media: capped at the top boundary.
fn altitude_in_media(altitude_m: f32) -> f32 {
    return min(altitude_m, top_radius() - bottom_radius());
}

// Twin: Medium::at_altitude(h).extinction, per channel; zero above the top boundary.
fn extinction_at_altitude(altitude_in: f32) -> vec4<f32> {
    return coefficients_at_altitude(altitude_in).extinction;
}

// What a march needs of the media at one altitude, per channel: the extinction and the
// Rayleigh and Mie scattering coefficients, each profile evaluated once for the three.
struct Coefficients {
    extinction: vec4<f32>,
    rayleigh: vec4<f32>,
    mie: vec4<f32>,
}

// Twin: Medium::at_altitude(h) (extinction, rayleigh_scattering, mie_scattering); zero
// above the top boundary.
fn coefficients_at_altitude(altitude_in: f32) -> Coefficients {
    var c = Coefficients(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
    if altitude_in > empty_above_altitude() { return c; }
    let altitude_m = altitude_in_media(altitude_in);
    c.rayleigh = atmosphere.rayleigh_scattering * profile_density(atmosphere.rayleigh_profile, altitude_m);
    c.extinction = c.rayleigh;
    for (var k = 0u; k < atmosphere.counts.x; k++) {
        let density = profile_density(atmosphere.mie_profile[k], altitude_m);
        c.extinction += atmosphere.mie_extinction[k] * density;
        c.mie += atmosphere.mie_scattering[k] * density;
    }
    c.extinction += atmosphere.ozone_absorption * profile_density(atmosphere.ozone_profile, altitude_m);
    return c;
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

// Twin: parameterisation::transmittance_uv (size = texels along mu, r): transmittance_uv_h
// with the altitude r - r_bottom (pass the altitude itself near the ground).
fn transmittance_uv(r: f32, mu: f32, size: vec2<u32>) -> vec2<f32> {
    return transmittance_uv_h(r, r - bottom_radius(), mu, size);
}

// Twin: parameterisation::transmittance_r_mu (the altitude axis refined by
// atmosphere.axes.x, as the scattering tables'). Returns (r, mu).
fn transmittance_r_mu(uv: vec2<f32>, size: vec2<u32>) -> vec2<f32> {
    let h = horizon_distance();
    let rho = h * altitude_axis_rho(unit_from_texcoord(uv.y, size.y), atmosphere.axes.x);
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
    return numerator / (radius_along_ray_b(r, b, d) + bottom_radius());
}

fn altitude_along_ray(r: f32, h0: f32, mu: f32, d: f32) -> f32 {
    return altitude_along_ray_b(r, h0, r * mu, d);
}

// Twin: reference::transmittance::optical_depth_march. Optical depths (4 channels) along
// the ray from altitude h0 (radius r, b = r mu) over length_m: the trapezoid rule on shared
// nodes, each step min(length / min_steps, max_dtau / max_c beta_c), channels past tau_stop
// no longer shortening the steps, the march ending when all have. A node rounded a hair past
// the top boundary reads the top's density through extinction_at_altitude. At most 65536 steps.
fn optical_depth_march_b(r: f32, h0: f32, b: f32, length_m: f32, min_steps: u32, max_dtau: f32, tau_stop: f32) -> vec4<f32> {
    var tau = vec4<f32>(0.0);
    if !(length_m > 0.0) { return tau; }
    let max_step = length_m / f32(max(min_steps, 1u));
    var e = extinction_at_altitude(h0);
    var d = 0.0;
    for (var i = 0u; i < 65536u; i++) {
        // Channels past tau_stop, and unused ones, no longer count.
        let open = (tau <= vec4<f32>(tau_stop)) & (vec4<u32>(0u, 1u, 2u, 3u) < vec4<u32>(atmosphere.counts.w));
        if d >= length_m || !any(open) { break; }
        let live = select(vec4<f32>(0.0), e, open);
        let max_e = max(max(live.x, live.y), max(live.z, live.w));
        let step = march_step(length_m, d, max_step, max_e, max_dtau);
        var d_next = d + step;
        if step == length_m - d { d_next = length_m; }
        let e_next = extinction_at_altitude(altitude_along_ray_b(r, h0, b, d_next));
        tau += 0.5 * (e + e_next) * (d_next - d);
        d = d_next;
        e = e_next;
    }
    return tau;
}

fn optical_depth_march(r: f32, h0: f32, mu: f32, length_m: f32, min_steps: u32, max_dtau: f32, tau_stop: f32) -> vec4<f32> {
    return optical_depth_march_b(r, h0, r * mu, length_m, min_steps, max_dtau, tau_stop);
}

// Twin: parameterisation::irradiance_r_mu_s. Returns (r, mu_s).
fn irradiance_r_mu_s(uv: vec2<f32>, size: vec2<u32>) -> vec2<f32> {
    let x_mu_s = unit_from_texcoord(uv.x, size.x);
    let x_r = unit_from_texcoord(uv.y, size.y);
    return vec2<f32>(bottom_radius() + x_r * (top_radius() - bottom_radius()), clamp(2.0 * x_mu_s - 1.0, -1.0, 1.0));
}

// The four texels around uv and the fractions between them, as a GPU sampler's bilinear
// filtering takes them (texel centres at (i + 0.5) / n, clamped to the edge), from
// textureLoad so that results do not depend on the hardware's filtering precision.
struct Taps2d {
    a: vec4<f32>,
    b: vec4<f32>,
    c: vec4<f32>,
    d: vec4<f32>,
    f: vec2<f32>,
}

fn load_taps_2d(table: texture_2d<f32>, size: vec2<u32>, uv: vec2<f32>) -> Taps2d {
    let p = clamp(uv * vec2<f32>(size) - 0.5, vec2<f32>(0.0), vec2<f32>(size - 1u));
    let i0 = vec2<u32>(floor(p));
    let i1 = min(i0 + 1u, size - 1u);
    var t: Taps2d;
    t.a = textureLoad(table, vec2<u32>(i0.x, i0.y), 0);
    t.b = textureLoad(table, vec2<u32>(i1.x, i0.y), 0);
    t.c = textureLoad(table, vec2<u32>(i0.x, i1.y), 0);
    t.d = textureLoad(table, vec2<u32>(i1.x, i1.y), 0);
    t.f = p - floor(p);
    return t;
}

// Twin: reference::table::Table2::sample. Bilinear filtering.
fn sample_table_2d(table: texture_2d<f32>, size: vec2<u32>, uv: vec2<f32>) -> vec4<f32> {
    let t = load_taps_2d(table, size, uv);
    return mix(mix(t.a, t.b, t.f.x), mix(t.c, t.d, t.f.x), t.f.y);
}

// The flags of atmosphere.axes.y, each a bit (twins: uniforms::axis_flags, whose unit test
// reads these four from this file).
const AXIS_MU_S_IN_CHORD: u32 = 1u;
const AXIS_NU_IN_RANGE: u32 = 2u;
const AXIS_TRANSMITTANCE_IN_OPTICAL_DEPTH: u32 = 4u;
const AXIS_ALTITUDE_IN_LOG: u32 = 8u;

// Whether the atmosphere's axis flags hold `flag`.
fn has_axis_flag(flag: u32) -> bool {
    return (u32(atmosphere.axes.y) & flag) != 0u;
}

// Twin: TransmittanceTable's lookups (Table2::sample_all, or sample_all_log where the
// atmosphere reads the transmittance in its optical depth, AXIS_TRANSMITTANCE_IN_OPTICAL_DEPTH):
// bilinear in T, or exp of the bilinear sample of ln max(T, 1e-12) (reference::table::MIN_LOG_SAMPLE).
fn sample_transmittance(table: texture_2d<f32>, size: vec2<u32>, uv: vec2<f32>) -> vec4<f32> {
    if !has_axis_flag(AXIS_TRANSMITTANCE_IN_OPTICAL_DEPTH) {
        return sample_table_2d(table, size, uv);
    }
    let t = load_taps_2d(table, size, uv);
    let floor_t = vec4<f32>(1e-12);
    let a = log(max(t.a, floor_t));
    let b = log(max(t.b, floor_t));
    let c = log(max(t.c, floor_t));
    let d = log(max(t.d, floor_t));
    return exp(mix(mix(a, b, t.f.x), mix(c, d, t.f.x), t.f.y));
}

// Twin: TransmittanceTable::to_sun. T to the sun (a point) from r at mu_s: 0 when the
// ground hides it, else the table's value.
fn transmittance_to_sun(table: texture_2d<f32>, size: vec2<u32>, r: f32, mu_s: f32) -> vec4<f32> {
    if ray_intersects_ground(r, mu_s) { return vec4<f32>(0.0); }
    return sample_transmittance(table, size, transmittance_uv(r, mu_s, size));
}

// (x - x_min) / (x_max - x_min), 0 when the range is empty.
fn unit_range(x: f32, x_min: f32, x_max: f32) -> f32 {
    if x_max > x_min { return (x - x_min) / (x_max - x_min); }
    return 0.0;
}

// mu from the distance d to the top boundary at radius r; 1 for d = 0.
fn mu_from_distance_to_top(r: f32, d: f32) -> f32 {
    if d == 0.0 { return 1.0; }
    return clamp(((top_radius() - r) * (top_radius() + r) - d * d) / (2.0 * r * d), -1.0, 1.0);
}

// A scattering table entry: the view ray (r, mu), the sun (mu_s), their angle (nu), and,
// for marching without cancellation, the altitude h, b = r mu and the distance d_end to
// where the ray leaves the atmosphere (the ground when hits_ground).
struct ScatteringParams {
    r: f32,
    mu: f32,
    mu_s: f32,
    nu: f32,
    hits_ground: bool,
    h: f32,
    b: f32,
    d_end: f32,
}

// Whether the tables may use axes and reads beyond Bruneton's (a thin aerosol layer's:
// AtmosphereUniform::uses_refined_axes): true (the default) reads the atmosphere uniform's
// flags and exponents at run time; a pipeline for an atmosphere on Bruneton's axes sets it
// false and those paths compile out. A software rasteriser such as lavapipe runs both sides
// of a branch, so the fog's paths (the chord mu_s axis, the nu range, the bent ground half,
// the log along the altitude, the axis exponents' exp) cost every Earth read: per pixel the
// sky took 1.7x the time with them (229..246 -> 135..140 ms a 1280 x 720 frame here).
override REFINED_TABLE_AXES: bool = true;

// Twin: parameterisation::altitude_axis_rho. rho / H = (1 - k) x + k x^2.
fn altitude_axis_rho(x: f32, k: f32) -> f32 {
    return x * ((1.0 - k) + k * x);
}

// Twin: parameterisation::altitude_axis_unit. x = 2 g / ((1 - k) + sqrt((1 - k)^2 + 4 k g)).
fn altitude_axis_unit(rho_over_h: f32, k: f32) -> f32 {
    let g = max(rho_over_h, 0.0);
    return 2.0 * g / ((1.0 - k) + sqrt((1.0 - k) * (1.0 - k) + 4.0 * k * g));
}

// Twin: parameterisation::ground_ray_exponent_under_bend (atmosphere.axes.z = p0, 1 for
// Bruneton's axis): p_drawn = 1 - (1 - p0) exp(-h / H_p), and on the bent half (bend > 0,
// ground_half_bend) 1 - (1 - p_drawn)(1 - bend).
fn ground_ray_exponent_under_bend(alt: f32, bend: f32) -> f32 {
    let drawn = mu_half_exponent(atmosphere.axes.z, alt);
    if bend == 0.0 { return drawn; }
    return 1.0 - (1.0 - drawn) * (1.0 - bend);
}

// Twin: parameterisation::ground_half_in_direction (atmosphere.sky_axes.y = H_c, 0 for
// Bruneton's half at every altitude).
fn ground_half_in_direction() -> bool {
    return REFINED_TABLE_AXES && atmosphere.sky_axes.y > 0.0;
}

// Twin: parameterisation::ground_half_bend. exp(-h / H_c) on the bent half, 0 on Bruneton's
// (the CPU's None).
fn ground_half_bend(alt: f32) -> f32 {
    if !ground_half_in_direction() { return 0.0; }
    return exp(-max(alt, 0.0) / atmosphere.sky_axes.y);
}

// Twin: parameterisation::ground_half_axis_unit. x = M^p of a ray e past the nadir's of a
// range E at altitude h: Bruneton's M = s = e / E, bent M = s (1 + l) / (1 + l s) with
// l = (E / h) exp(-h / H_c); at_ground where h or E is 0.
fn ground_half_axis_unit(alt: f32, e: f32, range: f32, at_ground: f32) -> f32 {
    let bend = ground_half_bend(alt);
    var m = at_ground;
    if alt > 0.0 && range > 0.0 {
        let s = e / range;
        m = s;
        if ground_half_in_direction() {
            let l = range / alt * bend;
            m = s * (1.0 + l) / (1.0 + l * s);
        }
    }
    return mu_half_axis_unit(clamp(m, 0.0, 1.0), ground_ray_exponent_under_bend(alt, bend));
}

// Twin: parameterisation::ground_half_axis_fraction. s = M / (1 + l (1 - M)), M = x^(1/p)
// (Bruneton's s = M); 0 at h = 0 on the bent half.
fn ground_half_axis_fraction(alt: f32, x: f32, range: f32) -> f32 {
    let bend = ground_half_bend(alt);
    let m = clamp(mu_half_axis_fraction(x, ground_ray_exponent_under_bend(alt, bend)), 0.0, 1.0);
    if !ground_half_in_direction() { return m; }
    if alt <= 0.0 || range <= 0.0 { return 0.0; }
    return m / (1.0 + range / alt * bend * (1.0 - m));
}

// Twin: parameterisation::sky_ray_exponent (atmosphere.sky_axes.x = q0, 1 for Bruneton's axis).
fn sky_ray_exponent(alt: f32) -> f32 {
    return mu_half_exponent(atmosphere.sky_axes.x, alt);
}

// Twin: parameterisation::mu_half_exponent. 1 - (1 - e0) exp(-h / H_p) (atmosphere.axes.w = H_p).
fn mu_half_exponent(at_ground: f32, alt: f32) -> f32 {
    // Bruneton's exponent 1 at every altitude (at_ground = 1) without the exp.
    if !REFINED_TABLE_AXES { return 1.0; }
    return 1.0 - (1.0 - at_ground) * exp(-max(alt, 0.0) / atmosphere.axes.w);
}

// Twin: parameterisation::mu_half_axis_unit. x = a^p.
fn mu_half_axis_unit(a: f32, p: f32) -> f32 {
    if a <= 0.0 || p == 1.0 {
        return max(a, 0.0);
    }
    return pow(a, p);
}

// Twin: parameterisation::mu_half_axis_fraction. a = x^(1/p).
fn mu_half_axis_fraction(x: f32, p: f32) -> f32 {
    if x <= 0.0 || p == 1.0 {
        return max(x, 0.0);
    }
    return pow(x, 1.0 / p);
}

// Twin: parameterisation::CoordinateRay. The view ray that a scattering table's altitude and
// mu coordinates stand for, before its cosine is formed.
struct CoordinateRay {
    r: f32,
    // sqrt(r^2 - r_bottom^2), and the altitude rho^2 / (r + r_bottom)
    rho: f32,
    h: f32,
    hits_ground: bool,
    // the coordinate's fraction a of its half's [d_min, d_max]; e = a (d_max - d_min); d = d_min + e
    a: f32,
    e: f32,
    d: f32,
}

// Twin: parameterisation::coordinate_ray. On the ground half d_min = h, d_max = rho; on the
// sky half d_min = r_top - r (as (r_top - r_bottom) - h), d_max = rho + H.
// Table size as vec4<u32>(r, mu, mu_s, nu).
fn coordinate_ray(u_mu: f32, u_r: f32, size: vec4<u32>) -> CoordinateRay {
    var c: CoordinateRay;
    let big_h = horizon_distance();
    c.rho = big_h * altitude_axis_rho(unit_from_texcoord(u_r, size.x), atmosphere.axes.x);
    c.r = sqrt(c.rho * c.rho + bottom_radius() * bottom_radius());
    c.h = c.rho * c.rho / (c.r + bottom_radius());
    let half_mu = size.y / 2u;
    c.hits_ground = u_mu < 0.5;
    var d_min: f32;
    var d_max: f32;
    if c.hits_ground {
        c.a = ground_half_axis_fraction(c.h, unit_from_texcoord(1.0 - 2.0 * u_mu, half_mu), c.rho - c.h);
        d_min = c.h;
        d_max = c.rho;
    } else {
        c.a = mu_half_axis_fraction(unit_from_texcoord(2.0 * u_mu - 1.0, half_mu), sky_ray_exponent(c.h));
        // From the altitude, not r_top - r: r holds 0.5 m in f32 at planet scale, which the
        // zenith ray of the top row (about 130 m long, 1/100 texel inside) would lose 0.4% to.
        d_min = (top_radius() - bottom_radius()) - c.h;
        d_max = c.rho + big_h;
    }
    c.e = c.a * (d_max - d_min);
    c.d = d_min + c.e;
    return c;
}

// Table size as vec4<u32>(r, mu, mu_s, nu).
// Twin: parameterisation::scattering_params.
fn scattering_params(uvwz: vec4<f32>, size: vec4<u32>) -> ScatteringParams {
    return params_on_ray(coordinate_ray(uvwz.z, uvwz.w, size), uvwz, size);
}

// Twin: parameterisation::params_on_ray. scattering_params of uvwz whose ray is c.
fn params_on_ray(c: CoordinateRay, uvwz: vec4<f32>, size: vec4<u32>) -> ScatteringParams {
    var p: ScatteringParams;
    let h = horizon_distance();
    let rho = c.rho;
    let d = c.d;
    p.r = c.r;
    p.h = c.h;
    p.hits_ground = c.hits_ground;
    p.d_end = d;
    // The half's shortest ray (e = 0: the nadir, the zenith) is straight down or up exactly:
    // from the formulas, f32 takes mu 1e-7 off +-1, which sqrt(1 - mu^2) makes a nu range
    // 4.5e-4 wide where it is a point (twilight zenith texels were 1.5e-3 off).
    if c.hits_ground {
        p.mu = -1.0;
        p.b = -p.r;
        if d != 0.0 && c.e != 0.0 {
            p.b = -(rho * rho + d * d) / (2.0 * d);
            p.mu = clamp(p.b / p.r, -1.0, 1.0);
        }
    } else {
        p.mu = 1.0;
        p.b = p.r;
        if d != 0.0 && c.e != 0.0 {
            p.mu = mu_from_distance_to_top(p.r, d);
            p.b = ((h - rho) * (h + rho) - d * d) / (2.0 * d);
        }
    }
    p.mu_s = mu_s_from_axis_unit(unit_from_texcoord(uvwz.y, size.z));
    // nu from b / r: the sky half's mu loses up to 2e-7 to f32 cancellation near the horizon,
    // which the fog's nu axis (over the range mu and mu_s allow) would carry into nu.
    p.nu = nu_from_axis_unit(clamp(p.b / p.r, -1.0, 1.0), p.mu_s, uvwz.x);
    return p;
}

// Whether the mu_s axis is uniform in the chord (ScatteringAxes::mu_s_uniform_in_chord).
fn mu_s_uniform_in_chord() -> bool {
    return REFINED_TABLE_AXES && has_axis_flag(AXIS_MU_S_IN_CHORD);
}

// Whether the nu axis spans each (mu, mu_s)'s range (ScatteringAxes::nu_axis_in_range).
fn nu_axis_in_range() -> bool {
    return REFINED_TABLE_AXES && has_axis_flag(AXIS_NU_IN_RANGE);
}

// Twin: parameterisation::nu_axis_unit. Bruneton's x = (nu + 1) / 2, or in range
// x = clamp(1/2 + (nu - mu mu_s) / (2 s), 0, 1) (1/2 where s = 0).
fn nu_axis_unit(mu: f32, mu_s: f32, nu: f32) -> f32 {
    if !nu_axis_in_range() {
        return 0.5 * (nu + 1.0);
    }
    let s = nu_range_half_width(mu, mu_s);
    if s > 0.0 {
        return clamp(0.5 + (nu - mu * mu_s) / (2.0 * s), 0.0, 1.0);
    }
    return 0.5;
}

// Twin: parameterisation::nu_from_axis_unit, the inverse of nu_axis_unit.
fn nu_from_axis_unit(mu: f32, mu_s: f32, x: f32) -> f32 {
    if !nu_axis_in_range() {
        return clamp(2.0 * x - 1.0, -1.0, 1.0);
    }
    let s = nu_range_half_width(mu, mu_s);
    return clamp(mu * mu_s + s * (2.0 * clamp(x, 0.0, 1.0) - 1.0), -1.0, 1.0);
}

// Twin: parameterisation::nu_range_half_width. sqrt((1 - mu^2)(1 - mu_s^2)) as products of
// (1 - c)(1 + c).
fn nu_range_half_width(mu: f32, mu_s: f32) -> f32 {
    return sqrt(max((1.0 - mu) * (1.0 + mu) * (1.0 - mu_s) * (1.0 + mu_s), 0.0));
}

// Twin: parameterisation::mu_s_chord_axis_unit. The chord axis's x = 1 - sqrt(q),
// q = (1 - mu_s) / (1 - mu_s_min), of the sun's mu_s - mu_s_min and 1 - mu_s, as
// (1 - q) / (1 + sqrt(q)) with 1 - q = (mu_s - mu_s_min) / (1 - mu_s_min): relative
// precision at both ends (1 - sqrt(q) near mu_s_min was 6e-8 absolute, 4e-7 of a texel,
// where the fog's twilight light grows up to 1e4-fold a texel).
fn mu_s_chord_axis_unit(mu_s_past_min: f32, one_minus_mu_s: f32) -> f32 {
    let width = 1.0 - atmosphere.radii.z;
    let q = max(one_minus_mu_s, 0.0) / width;
    return min(max(mu_s_past_min, 0.0) / width / (1.0 + sqrt(q)), 1.0);
}

// Twin: parameterisation::mu_s_axis_unit. Bruneton's x = max(1 - a/A, 0) / (1 + a), or
// (mu_s_uniform_in_chord) uniform in the chord from the zenith to the sun,
// x = max(1 - sqrt((1 - mu_s) / (1 - mu_s_min)), 0) (mu_s_chord_axis_unit).
fn mu_s_axis_unit(mu_s: f32) -> f32 {
    if mu_s_uniform_in_chord() {
        return mu_s_chord_axis_unit(mu_s - atmosphere.radii.z, 1.0 - mu_s);
    }
    let d_min = top_radius() - bottom_radius();
    let h = horizon_distance();
    let a = unit_range(distance_to_top_boundary(bottom_radius(), mu_s), d_min, h);
    let big_a = unit_range(distance_to_top_boundary(bottom_radius(), atmosphere.radii.z), d_min, h);
    return max(1.0 - a / big_a, 0.0) / (1.0 + a);
}

// Twin: parameterisation::mu_s_from_axis_unit, the inverse of mu_s_axis_unit.
fn mu_s_from_axis_unit(x: f32) -> f32 {
    if mu_s_uniform_in_chord() {
        let y = 1.0 - clamp(x, 0.0, 1.0);
        return 1.0 - y * y * (1.0 - atmosphere.radii.z);
    }
    return mu_from_distance_to_top(bottom_radius(), sun_ray_of_axis_unit(x).y);
}

// Twin: parameterisation::sun_ray_of_axis_unit. On Bruneton's mu_s axis, the sun ray of x
// from the ground to the top: (e, d), d = d_min + e, e = min(a, A) (d_max - d_min),
// a = (A - x A) / (1 + x A).
fn sun_ray_of_axis_unit(x: f32) -> vec2<f32> {
    let d_min = top_radius() - bottom_radius();
    let d_max = horizon_distance();
    let big_a = unit_range(distance_to_top_boundary(bottom_radius(), atmosphere.radii.z), d_min, d_max);
    let e = min((big_a - x * big_a) / (1.0 + x * big_a), big_a) * (d_max - d_min);
    return vec2<f32>(e, d_min + e);
}

// Twin: parameterisation::nu_range. mu mu_s -+ sqrt((1 - mu^2)(1 - mu_s^2)).
fn nu_range(mu: f32, mu_s: f32) -> vec2<f32> {
    let s = sqrt(max((1.0 - mu * mu) * (1.0 - mu_s * mu_s), 0.0));
    return vec2<f32>(max(mu * mu_s - s, -1.0), min(mu * mu_s + s, 1.0));
}

// Twin: parameterisation::scattering_texel_params. The degenerate rows (ground rays at the
// ground, sky rays at the top) are taken 1/100 texel inside; nu is clamped to nu_range.
fn scattering_texel_params(texel_centre: vec3<f32>, size: vec4<u32>) -> ScatteringParams {
    var p = scattering_params(scattering_texel_uvwz(texel_centre, size), size);
    let range = nu_range(p.mu, p.mu_s);
    p.nu = clamp(p.nu, range.x, range.y);
    return p;
}

// Twin: parameterisation::scattering_texel_uvwz. The coordinates scattering_texel_params
// reads a texel at: its two degenerate rows 1/100 texel inside.
fn scattering_texel_uvwz(texel_centre: vec3<f32>, size: vec4<u32>) -> vec4<f32> {
    var c = texel_centre;
    let ground_half = c.y < f32(size.y / 2u);
    if ground_half && c.z < 1.0 {
        c.z = 0.51;
    } else if !ground_half && c.z > f32(size.x - 1u) {
        c.z = f32(size.x) - 0.51;
    }
    let nu_index = floor(c.x / f32(size.z));
    let mu_s_coord = c.x - nu_index * f32(size.z);
    return vec4<f32>(nu_index / f32(max(size.w - 1u, 1u)), mu_s_coord / f32(size.z), c.y / f32(size.y), c.z / f32(size.x));
}

// Twin: parameterisation::scattering_uvw_in_table. (u_mu_s, u_mu, u_r) in a table of size
// to_size of the point at uvwz in a table of size from_size (same axes): each unit coordinate kept,
// the texel centres moved, the mu axis per half; no round trip through the parameters.
fn scattering_uvw_in_table(uvwz: vec4<f32>, from_size: vec4<u32>, to_size: vec4<u32>) -> vec3<f32> {
    var u_mu: f32;
    if uvwz.z < 0.5 {
        u_mu = 0.5 - 0.5 * texcoord_from_unit(unit_from_texcoord(1.0 - 2.0 * uvwz.z, from_size.y / 2u), to_size.y / 2u);
    } else {
        u_mu = 0.5 + 0.5 * texcoord_from_unit(unit_from_texcoord(2.0 * uvwz.z - 1.0, from_size.y / 2u), to_size.y / 2u);
    }
    return vec3<f32>(
        texcoord_from_unit(unit_from_texcoord(uvwz.y, from_size.z), to_size.z),
        u_mu,
        texcoord_from_unit(unit_from_texcoord(uvwz.w, from_size.x), to_size.x),
    );
}

// Twin: reference::combined::read_in. Where texel id of a table of size `size` reads a table
// of size `other` with the same axes: its own coordinates moved there and the nu coordinate
// of its clamped nu (p, its parameters).
fn texel_read_in(id: vec3<u32>, p: ScatteringParams, size: vec4<u32>, other: vec4<u32>) -> vec4<f32> {
    let moved = scattering_uvw_in_table(scattering_texel_uvwz(vec3<f32>(id) + 0.5, size), size, other);
    return vec4<f32>(nu_axis_unit(p.mu, p.mu_s, p.nu), moved);
}

// Twin: parameterisation::TexelRay. A scattering texel's view ray, with what reading the
// table along it needs: the squared impact parameter p2 = r^2 (1 - mu^2) and half the chord
// sqrt(R^2 - p2) the ray's line cuts from its boundary sphere (the ground's for a ground
// ray, the top's otherwise), both constant along the ray, and the sun's components along
// the view's horizontal direction at the origin (beta0) and across the ray's vertical
// plane (gamma, constant along the ray).
struct TexelRay {
    p: ScatteringParams,
    p2: f32,
    half_chord: f32,
    beta0: f32,
    gamma: f32,
    // mu_s - mu_s_min at the origin, from the texel's mu_s coordinate (mu_s_past_min_of_texel)
    mu_s_past_min: f32,
}

// Twin: parameterisation::scattering_texel_ray. p2 from the texel's mu coordinate: 1 - mu =
// e (d + r + r_top) / (2 r d) on the sky half, 1 + mu = e (r + r_bottom - d) / (2 r d) on
// the ground half, e = d - d_min (no 1 - |mu| of an f32 mu, which holds it to 6e-8).
fn scattering_texel_ray(texel_centre: vec3<f32>, size: vec4<u32>) -> TexelRay {
    let uvwz = scattering_texel_uvwz(texel_centre, size);
    var ray: TexelRay;
    let c = coordinate_ray(uvwz.z, uvwz.w, size);
    ray.p = params_on_ray(c, uvwz, size);
    let range = nu_range(ray.p.mu, ray.p.mu_s);
    ray.p.nu = clamp(ray.p.nu, range.x, range.y);
    let p = ray.p;
    let h = horizon_distance();
    let rho = c.rho;
    let d = c.d;
    // The half chord from d = -b -/+ chord: (rho - d)(rho + d) / 2d on the ground half, with
    // rho - d = (rho - h)(1 - a), and ((H - rho)(H + rho) + d^2) / 2d on the sky half.
    var small = 0.0;
    if p.hits_ground {
        ray.half_chord = bottom_radius();
        if d > 0.0 {
            small = c.e * (p.r + bottom_radius() - d) / (2.0 * p.r * d);
            ray.half_chord = (rho - p.h) * (1.0 - c.a) * (rho + d) / (2.0 * d);
        }
    } else {
        ray.half_chord = top_radius();
        if d > 0.0 {
            small = c.e * (d + p.r + top_radius()) / (2.0 * p.r * d);
            ray.half_chord = ((h - rho) * (h + rho) + d * d) / (2.0 * d);
        }
    }
    small = clamp(small, 0.0, 2.0);
    ray.p2 = p.r * p.r * small * (2.0 - small);
    let x_mu_s = unit_from_texcoord(uvwz.y, size.z);
    let sin_s = sun_sine_of_texel(x_mu_s);
    ray.mu_s_past_min = mu_s_past_min_of_texel(x_mu_s, p.mu_s);
    // A view straight up or down has no azimuth: beta0 = 0 reads it at the nu axis's middle.
    // nu inside the range the view and the sun allow, its width 2 sin_v sin_s from p2 (from
    // 1 - mu^2 of an f32 mu near the zenith it is a rounding wide: 3.5e-4).
    let sin_v = sqrt(ray.p2) / p.r;
    ray.beta0 = 0.0;
    if ray.p2 > 0.0 {
        if nu_axis_in_range() {
            ray.beta0 = (2.0 * clamp(uvwz.x, 0.0, 1.0) - 1.0) * sin_s;
        } else {
            ray.beta0 = clamp((p.nu - p.mu * p.mu_s) / sin_v, -sin_s, sin_s);
        }
    }
    ray.p.nu = clamp(p.mu * p.mu_s + sin_v * ray.beta0, -1.0, 1.0);
    ray.gamma = sqrt(max((sin_s - ray.beta0) * (sin_s + ray.beta0), 0.0));
    return ray;
}

// Twin: parameterisation::along_ray::mu_s_past_min_of_texel. mu_s - mu_s_min of the mu_s
// axis's unit coordinate x (whose cosine is mu_s): (1 - mu_s_min) x (2 - x) on the chord axis (through an f32 mu_s
// the round trip moved a texel by 3e-7).
fn mu_s_past_min_of_texel(x_in: f32, mu_s: f32) -> f32 {
    if mu_s_uniform_in_chord() {
        let x = clamp(x_in, 0.0, 1.0);
        return (1.0 - atmosphere.radii.z) * x * (2.0 - x);
    }
    return mu_s - atmosphere.radii.z;
}

// Twin: parameterisation::along_ray::sun_sine_of_texel. sqrt(1 - mu_s^2) of the mu_s axis's
// unit coordinate x from 1 - mu_s without forming it from an f32 mu_s (a rounding off the
// zenith: 3.5e-4 rad): (1 - x)^2 (1 - mu_s_min) on the chord axis, on Bruneton's
// e (d + r_top + r_bottom) / (2 r_bottom d), e = d - d_min.
fn sun_sine_of_texel(x: f32) -> f32 {
    var one_minus_mu_s: f32;
    if mu_s_uniform_in_chord() {
        let y = 1.0 - clamp(x, 0.0, 1.0);
        one_minus_mu_s = y * y * (1.0 - atmosphere.radii.z);
    } else {
        let sun = sun_ray_of_axis_unit(x);
        one_minus_mu_s = sun.x * (sun.y + top_radius() + bottom_radius()) / (2.0 * bottom_radius() * sun.y);
    }
    one_minus_mu_s = clamp(one_minus_mu_s, 0.0, 2.0);
    return sqrt(one_minus_mu_s * (2.0 - one_minus_mu_s));
}

// Twin: parameterisation::scattering_uvwz_along_ray. Table coordinates of the point d along
// the texel's ray (radius r_d, and on a sky ray the altitude h_march, as the march has
// them), looking along it, in forms without cancellation (b_d = r mu + d, D - d what
// remains, s and q the ray's half chords of the top and the ground):
//   sky:    d_top - (r_top - r_d) = p2 (A + (D - d)) / ((r_top + s)(r_d + b_d)),
//           A = r_top - r_d = (s + b_d)(D - d) / (r_top + r_d);
//   ground: d_ground - h_d = p2 (h_d + (D - d)) / ((r_b + q)(r_d - b_d)),
//           h_d = (q - b_d)(D - d) / (r_d + r_b);
//   nu:     x = 1/2 + beta / (2 sqrt(beta^2 + gamma^2)), beta = ((r + d mu) beta0 - d (p / r) mu_s) / r_d;
//   mu_s:   on the chord axis 1 - mu_s_d = (beta^2 + gamma^2) / (1 + mu_s_d),
//           mu_s_d - mu_s_min = (r (mu_s - mu_s_min) + d nu - mu_s_min (r_d - r)) / r_d.
// A view straight up or down (p2 = 0) stays on its mu row, a nearly vertical one keeps its
// nu coordinate (from (nu - mu_d mu_s_d) / (2 s_d), a quotient of two roundings, the fog's
// zenith rows were 1.9e-3 off their twin and its nadir row at the ground 1.5e-2), and a
// ray grazing the ground its altitude near the tangent point.
fn scattering_uvwz_along_ray(ray: TexelRay, d: f32, r_d: f32, h_march: f32, size: vec4<u32>) -> vec4<f32> {
    let p = ray.p;
    let rb = bottom_radius();
    let rt = top_radius();
    let horizon = horizon_distance();
    let b_d = p.b + d;
    // What remains of the ray, and from it and the half chord, without r_d - r_bottom: on a
    // ground ray the altitude (q - b_d)(D - d) / (r_d + r_bottom) (0 at its end: the march's
    // is a rounding off it, up to 1e-4 m at the end of a ray from the top), on a sky ray the
    // distance to the top (s + b_d)(D - d) / (r_top + r_d), its altitude the march's.
    let remaining = max(p.d_end - d, 0.0);
    let chord = ray.half_chord;
    var h_d = max(h_march, 0.0);
    var to_top = 0.0;
    if p.hits_ground {
        h_d = (chord - b_d) * remaining / (r_d + rb);
    } else {
        to_top = (chord + b_d) * remaining / (rt + r_d);
    }
    h_d = max(h_d, 0.0);
    let rho = sqrt(max(h_d * (r_d + rb), 0.0));
    let u_r = texcoord_from_unit(altitude_axis_unit(rho / horizon, atmosphere.axes.x), size.x);
    let half_mu = size.y / 2u;
    var u_mu: f32;
    if p.hits_ground {
        var past_nadir = 0.0;
        if ray.p2 > 0.0 { past_nadir = ray.p2 * (h_d + remaining) / ((rb + chord) * (r_d - b_d)); }
        // On the ground (the ray's end) the limit along the ray: on Bruneton's half 0 (a falls
        // as sqrt(D - d)) but for the ray tangent to the ground (q = 0), whose a stays 1; on
        // the bent half the direction's 1 + mu_d = p2 / (r_d (r_d - b_d)).
        var at_ground = select(0.0, 1.0, chord == 0.0);
        if ground_half_in_direction() { at_ground = ray.p2 / (r_d * (r_d - b_d)); }
        u_mu = 0.5 - 0.5 * texcoord_from_unit(ground_half_axis_unit(h_d, past_nadir, max(rho - h_d, 0.0), at_ground), half_mu);
    } else {
        var past_zenith = 0.0;
        if ray.p2 > 0.0 { past_zenith = ray.p2 * (to_top + remaining) / ((rt + chord) * (r_d + b_d)); }
        let range = rho + horizon - to_top;
        var a = 0.0;
        if range > 0.0 { a = past_zenith / range; }
        u_mu = 0.5 + 0.5 * texcoord_from_unit(mu_half_axis_unit(a, sky_ray_exponent(h_d)), half_mu);
    }
    let mu_s_d = mu_s_at_radius(p.r, p.mu_s, p.nu, d, r_d);
    let beta = ((p.r + d * p.mu) * ray.beta0 - d * (sqrt(ray.p2) / p.r) * p.mu_s) / r_d;
    let sin_s_d = length(vec2<f32>(beta, ray.gamma));
    // 1 - mu_s_d as sin^2 / (1 + mu_s_d) for a sun above the horizon: the chord axis reads it
    // through a square root, steepest at the zenith (from an f32 mu_s_d, 2e-3 texel off).
    var one_minus_mu_s = 1.0 - mu_s_d;
    if mu_s_d > 0.0 { one_minus_mu_s = sin_s_d * sin_s_d / (1.0 + mu_s_d); }
    var x_mu_s: f32;
    if mu_s_uniform_in_chord() {
        // mu_s_d - mu_s_min from the origin's, r_d - r = d (2 b + d) / (r + r_d).
        let m = atmosphere.radii.z;
        let past_min = (p.r * ray.mu_s_past_min + d * p.nu - m * d * (2.0 * p.b + d) / (p.r + r_d)) / r_d;
        x_mu_s = mu_s_chord_axis_unit(past_min, one_minus_mu_s);
    } else {
        x_mu_s = mu_s_axis_unit(mu_s_d);
    }
    let u_mu_s = texcoord_from_unit(x_mu_s, size.z);
    var u_nu: f32;
    if nu_axis_in_range() {
        u_nu = 0.5;
        if sin_s_d > 0.0 { u_nu = clamp(0.5 + 0.5 * beta / sin_s_d, 0.0, 1.0); }
    } else {
        u_nu = nu_axis_unit(mu_at_radius(p.b, d, r_d), mu_s_d, p.nu);
    }
    return vec4<f32>(u_nu, u_mu_s, u_mu, u_r);
}

// Twin: geometry::planet_shadow_interval. The part (t_a, t_b) of the ray from r (altitude
// alt) along mu (over 0..d_end) in the planet's shadow for a sun at mu_s, nu; (0, 0) when
// none: where p.s = r mu_s + t nu < 0 and
// f(t) = (1 - nu^2) t^2 + 2 r (mu - mu_s nu) t + r^2 (1 - mu_s^2) - r_b^2 <= 0, its constant
// as alt (r + r_b) - (r mu_s)^2 (from r sqrt(1 - mu_s^2) - r_b, 0.4 m off in f32, the
// single scattering of rays grazing the shadow's edge was 1.4e-3 off its twin).
fn planet_shadow_interval(r: f32, alt: f32, mu: f32, mu_s: f32, nu: f32, d_end: f32) -> vec2<f32> {
    let none = vec2<f32>(0.0, 0.0);
    let qa = (1.0 - nu) * (1.0 + nu);
    let qb = 2.0 * r * (mu - mu_s * nu);
    let r_mu_s = r * mu_s;
    let qc = alt * (r + bottom_radius()) - r_mu_s * r_mu_s;
    let big = 3.0e38;
    var lo = -big;
    var hi = big;
    if qa > 1e-12 {
        let disc = qb * qb - 4.0 * qa * qc;
        if !(disc >= 0.0) { return none; }
        let q = -0.5 * (qb + select(-1.0, 1.0, qb >= 0.0) * sqrt(disc));
        var x = 0.0;
        var y = 0.0;
        if q != 0.0 { x = q / qa; y = qc / q; }
        lo = min(x, y);
        hi = max(x, y);
    } else if qb > 0.0 {
        hi = -qc / qb;
    } else if qb < 0.0 {
        lo = -qc / qb;
    } else if qc > 0.0 {
        return none;
    }
    if nu > 0.0 {
        hi = min(hi, -r * mu_s / nu);
    } else if nu < 0.0 {
        lo = max(lo, -r * mu_s / nu);
    } else if mu_s >= 0.0 {
        return none;
    }
    lo = max(lo, 0.0);
    hi = min(hi, d_end);
    if lo < hi { return vec2<f32>(lo, hi); }
    return none;
}

// Twin: TransmittanceTable::to_sun_unoccluded at altitude h: the table's value without the
// ground test (a point on the lit part of a ray; on the shadow's edge, the grazing limit).
fn transmittance_unoccluded_at_altitude(table: texture_2d<f32>, size: vec2<u32>, h: f32, mu_s: f32) -> vec4<f32> {
    return sample_transmittance(table, size, transmittance_uv_at_altitude(h, mu_s, size));
}

// Twin: parameterisation::transmittance_uv at altitude h (transmittance_uv_h, the altitude
// kept apart from the radius as near the ground).
fn transmittance_uv_at_altitude(h: f32, mu_s: f32, size: vec2<u32>) -> vec2<f32> {
    let r = bottom_radius() + h;
    let hd = horizon_distance();
    let rho = sqrt(max(h * (2.0 * bottom_radius() + h), 0.0));
    let d = distance_to_top_boundary(r, mu_s);
    let x_mu = unit_range(d, top_radius() - r, rho + hd);
    return vec2<f32>(texcoord_from_unit(x_mu, size.x), texcoord_from_unit(altitude_axis_unit(rho / hd, atmosphere.axes.x), size.y));
}

const PI: f32 = 3.14159265358979;

// Twin: phase::rayleigh_phase. 3 / (16 pi) (1 + nu^2).
fn rayleigh_phase(nu: f32) -> f32 {
    return 3.0 / (16.0 * PI) * (1.0 + nu * nu);
}

// Twin: phase::cornette_shanks_phase.
// 3 / (8 pi) (1 - g^2) / (2 + g^2) (1 + nu^2) / (1 + g^2 - 2 g nu)^(3/2).
fn cornette_shanks_phase(g: f32, nu: f32) -> f32 {
    let k = 3.0 / (8.0 * PI) * (1.0 - g * g) / (2.0 + g * g);
    let x = max(1.0 + g * g - 2.0 * g * nu, 1e-30);
    return k * (1.0 + nu * nu) / (x * sqrt(x));
}

// The Mie phase of the atmosphere, 0 without aerosols.
fn mie_phase(nu: f32) -> f32 {
    if atmosphere.counts.x == 0u { return 0.0; }
    return cornette_shanks_phase(atmosphere.radii.w, nu);
}

// Twin: atmo_core::sun_disc::LIMB_DARKENING_U (Neckel & Labs' linear law at 550 nm).
const LIMB_DARKENING_U: f32 = 0.6;

// Twin: atmo_core::sun_disc::limb_darkening. The sun's limb darkening at x = angle / alpha
// from the disc's centre (held to [0, 1]), (1 - u (1 - sqrt(1 - x^2))) / (1 - u / 3):
// its mean over the disc is 1, so the disc keeps the solar irradiance.
fn limb_darkening(x_in: f32) -> f32 {
    let x = clamp(x_in, 0.0, 1.0);
    return (1.0 - LIMB_DARKENING_U * (1.0 - sqrt(1.0 - x * x))) / (1.0 - LIMB_DARKENING_U / 3.0);
}

// Twin: atmo_core::sun_disc::sun_disc_radiance_above_atmosphere, per channel. The disc's
// radiance above the atmosphere, E_sun D(x) / (pi alpha^2), at x = angle / alpha from its
// centre (the disc small: its solid angle pi alpha^2).
fn sun_disc_limb(x: f32, angular_radius: f32) -> vec4<f32> {
    return used_channels(atmosphere.solar_irradiance * limb_darkening(x) / (PI * angular_radius * angular_radius));
}

// Twin: geometry::mu_along_ray with b = r mu. (r mu + d) / r_d.
fn mu_along_ray_b(r: f32, b: f32, d: f32) -> f32 {
    return mu_at_radius(b, d, radius_along_ray_b(r, b, d));
}

// Twin: geometry::mu_s_along_ray with b = r mu. (r mu_s + d nu) / r_d.
fn mu_s_along_ray_b(r: f32, b: f32, mu_s: f32, nu: f32, d: f32) -> f32 {
    return mu_s_at_radius(r, mu_s, nu, d, radius_along_ray_b(r, b, d));
}

// Twin: geometry::radius_along_ray with b = r mu. sqrt(d^2 + 2 b d + r^2).
fn radius_along_ray_b(r: f32, b: f32, d: f32) -> f32 {
    return sqrt(max(d * d + 2.0 * b * d + r * r, 0.0));
}

// mu after moving d along a ray with b = r mu, given the radius r_d reached there (for
// marches that already have it); 1 at the centre.
fn mu_at_radius(b: f32, d: f32, r_d: f32) -> f32 {
    if r_d == 0.0 { return 1.0; }
    return clamp((b + d) / r_d, -1.0, 1.0);
}

// mu_s after moving d along the view ray (cosine nu with the sun), given the radius r_d
// reached there; mu_s itself at the centre.
fn mu_s_at_radius(r: f32, mu_s: f32, nu: f32, d: f32, r_d: f32) -> f32 {
    if r_d == 0.0 { return mu_s; }
    return clamp((r * mu_s + d * nu) / r_d, -1.0, 1.0);
}

// Twin: parameterisation::irradiance_uv (size = texels along mu_s, r).
fn irradiance_uv(r: f32, mu_s: f32, size: vec2<u32>) -> vec2<f32> {
    let x_r = (r - bottom_radius()) / (top_radius() - bottom_radius());
    return vec2<f32>(texcoord_from_unit(0.5 * mu_s + 0.5, size.x), texcoord_from_unit(x_r, size.y));
}

// Twin: TransmittanceTable::to_top. T to the top boundary of a ray that does not hit the ground.
fn transmittance_to_top(table: texture_2d<f32>, size: vec2<u32>, r: f32, mu: f32) -> vec4<f32> {
    return sample_transmittance(table, size, transmittance_uv(r, mu, size));
}

// Twin: TransmittanceTable::between. T over d along (r, mu) from two table reads (Bruneton
// 2017): T_top(r, mu) / T_top(r_d, mu_d) to the sky, T_top(r_d, -mu_d) / T_top(r, -mu) to
// the ground, capped at 1 (0 where the quotient is not finite). Near the ground, where f32
// rounds r - r_bottom to 0.5 m, transmittance_between_h with the altitude.
fn transmittance_between(table: texture_2d<f32>, size: vec2<u32>, r: f32, mu: f32, d: f32, hits_ground: bool) -> vec4<f32> {
    return transmittance_between_h(table, size, r, r - bottom_radius(), mu, d, hits_ground);
}

// Near the ground r - r_bottom is rounded to 0.5 m in f32, which a ray's geometry there
// cannot afford (the distance to the ground from 1 m up would be 25% off): the functions
// below take the altitude alt = r - r_bottom as well, computed without that difference.

// Twin: geometry::ray_intersects_ground, with the altitude: (r mu)^2 >= alt (r + r_bottom).
fn ray_intersects_ground_h(r: f32, alt: f32, mu: f32) -> bool {
    return mu < 0.0 && (r * mu) * (r * mu) >= alt * (r + bottom_radius());
}

// Twin: parameterisation::transmittance_uv, with the altitude: rho = sqrt(alt (r + r_bottom))
// and d_min = (r_top - r_bottom) - alt. The table's lowest rows are ~15 m of altitude
// apart, and a grazing ray's transmittance changes by ~10% a row there: rho from f32 r
// would read up to a tenth of a row off.
fn transmittance_uv_h(r: f32, alt: f32, mu: f32, size: vec2<u32>) -> vec2<f32> {
    let h = horizon_distance();
    let rho = sqrt(max(alt * (r + bottom_radius()), 0.0));
    let d = distance_to_top_boundary(r, mu);
    let d_min = (top_radius() - bottom_radius()) - alt;
    let d_max = rho + h;
    var x_mu = 0.0;
    if d_max > d_min { x_mu = (d - d_min) / (d_max - d_min); }
    return vec2<f32>(texcoord_from_unit(x_mu, size.x), texcoord_from_unit(altitude_axis_unit(rho / h, atmosphere.axes.x), size.y));
}

// transmittance_between with the altitude (transmittance_uv_h at both ends; the far end's
// rho_d^2 = alt (r + r_bottom) + d (2 r mu + d), without r^2).
fn transmittance_between_h(table: texture_2d<f32>, size: vec2<u32>, r: f32, alt: f32, mu: f32, d: f32, hits_ground: bool) -> vec4<f32> {
    let rb = bottom_radius();
    let rho_d2 = max(alt * (r + rb) + d * (2.0 * r * mu + d), 0.0);
    let r_d_raw = radius_along_ray(r, mu, d);
    let alt_d = clamp(rho_d2 / (r_d_raw + rb), 0.0, top_radius() - rb);
    let r_d = rb + alt_d;
    var mu_d = 1.0;
    if r_d_raw != 0.0 { mu_d = clamp((r * mu + d) / r_d_raw, -1.0, 1.0); }
    var num: vec4<f32>;
    var den: vec4<f32>;
    if hits_ground {
        num = sample_transmittance(table, size, transmittance_uv_h(r_d, alt_d, -mu_d, size));
        den = sample_transmittance(table, size, transmittance_uv_h(r, alt, -mu, size));
    } else {
        num = sample_transmittance(table, size, transmittance_uv_h(r, alt, mu, size));
        den = sample_transmittance(table, size, transmittance_uv_h(r_d, alt_d, mu_d, size));
    }
    let t = num / den;
    // Read in the optical depth, a divisor at the floor (1e-12) is a floored read: 0, as a
    // divisor of 0 gives when read in T (the quotient of two floored reads would say 1).
    let floored = vec4<bool>(has_axis_flag(AXIS_TRANSMITTANCE_IN_OPTICAL_DEPTH)) & (den <= vec4<f32>(1.000001e-12));
    let finite = (t == t) & (abs(t) <= vec4<f32>(3.0e38)) & !floored;
    return select(vec4<f32>(0.0), min(t, vec4<f32>(1.0)), finite);
}

// Twin: geometry::distance_to_bottom_boundary, with the altitude:
// alt (r + r_bottom) / (-r mu + sqrt((r mu)^2 - alt (r + r_bottom))), the cancellation-free root.
fn distance_to_bottom_boundary_h(r: f32, alt: f32, mu: f32) -> f32 {
    let c = alt * (r + bottom_radius());
    let b = r * mu;
    let q = -b + sqrt(max(b * b - c, 0.0));
    if q <= 0.0 { return 0.0; }
    return max(c / q, 0.0);
}

// Twin: parameterisation::scattering_uvwz, with the altitude alt of r. Table coordinates
// (u_nu, u_mu_s, u_mu, u_r) of (r, mu, mu_s, nu); hits_ground picks the half of the mu axis.
// size = (r, mu, mu_s, nu).
fn scattering_uvwz(r: f32, alt_in: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool, size: vec4<u32>) -> vec4<f32> {
    // An altitude rounded below the ground (the end node of a ground ray, a point on the
    // ground) is the ground's: there a ground ray's (d - d_min) / (d_max - d_min) is 0, its
    // limit from above (it falls as sqrt(alt)), where a negative alt would give 1 (the
    // half's grazing end: measured, the order-2 multiple scattering of rays from the top to
    // the ground 6.6% off its twin).
    let alt = max(alt_in, 0.0);
    let h = horizon_distance();
    let rho = sqrt(max(alt * (r + bottom_radius()), 0.0));
    let u_r = texcoord_from_unit(altitude_axis_unit(rho / h, atmosphere.axes.x), size.x);
    let half_mu = size.y / 2u;
    var u_mu: f32;
    if hits_ground {
        // On the bent half the limit at the ground is the direction's, 1 + mu.
        let d = distance_to_bottom_boundary_h(r, alt, mu);
        let at_ground = select(0.0, 1.0 + mu, ground_half_in_direction());
        u_mu = 0.5 - 0.5 * texcoord_from_unit(ground_half_axis_unit(alt, d - alt, rho - alt, at_ground), half_mu);
    } else {
        let d = distance_to_top_boundary(r, mu);
        u_mu = 0.5 + 0.5 * texcoord_from_unit(mu_half_axis_unit(unit_range(d, top_radius() - r, rho + h), sky_ray_exponent(alt)), half_mu);
    }
    return vec4<f32>(nu_axis_unit(mu, mu_s, nu), texcoord_from_unit(mu_s_axis_unit(mu_s), size.z), u_mu, u_r);
}

// The taps of one nu slice's sample at uvw = (u_mu_s, u_mu, u_r): the texel space position
// clamped to the edges (texel centres at (i + 0.5) / n), the two texels around it on each
// axis, the fractions between them, and the slice's two mu_s columns in the 3D texture's x.
// The slice is whole texels on top (the 3D texture's x, (slice + u_mu_s) / n_nu, kept its
// fraction to 2e-6 of a texel in f32, and the fog's twilight light grows up to 1e4-fold a
// mu_s texel).
struct SliceTaps {
    i0: vec3<u32>,
    i1: vec3<u32>,
    f: vec3<f32>,
    x0: u32,
    x1: u32,
}

fn slice_taps(size: vec4<u32>, slice: u32, uvw: vec3<f32>) -> SliceTaps {
    let extent = vec3<u32>(size.z, size.y, size.x);
    let p = clamp(uvw * vec3<f32>(extent) - 0.5, vec3<f32>(0.0), vec3<f32>(extent - 1u));
    let i0 = vec3<u32>(floor(p));
    let i1 = min(i0 + 1u, extent - 1u);
    return SliceTaps(i0, i1, p - floor(p), slice * size.z + i0.x, slice * size.z + i1.x);
}

// Twin: Table4::lookup_all's sample in one nu slice (SliceTaps::value). Bilinear in the two
// altitude planes from textureLoad, then between_texels along the altitude.
fn sample_table_slice(table: texture_3d<f32>, size: vec4<u32>, slice: u32, uvw: vec3<f32>) -> vec4<f32> {
    let k = slice_taps(size, slice, uvw);
    let c00 = mix(textureLoad(table, vec3<u32>(k.x0, k.i0.y, k.i0.z), 0), textureLoad(table, vec3<u32>(k.x1, k.i0.y, k.i0.z), 0), k.f.x);
    let c10 = mix(textureLoad(table, vec3<u32>(k.x0, k.i1.y, k.i0.z), 0), textureLoad(table, vec3<u32>(k.x1, k.i1.y, k.i0.z), 0), k.f.x);
    let c01 = mix(textureLoad(table, vec3<u32>(k.x0, k.i0.y, k.i1.z), 0), textureLoad(table, vec3<u32>(k.x1, k.i0.y, k.i1.z), 0), k.f.x);
    let c11 = mix(textureLoad(table, vec3<u32>(k.x0, k.i1.y, k.i1.z), 0), textureLoad(table, vec3<u32>(k.x1, k.i1.y, k.i1.z), 0), k.f.x);
    return between_texels(mix(c00, c10, k.f.y), mix(c01, c11, k.f.y), k.f.z, altitude_interpolation_in_log());
}

// Twin: SliceTaps::column. One mu_s column (texel x of the 3D texture) of a slice's sample:
// linear between the two mu rows, then between_texels along the altitude.
fn slice_column(table: texture_3d<f32>, k: SliceTaps, x: u32) -> vec4<f32> {
    let low = mix(textureLoad(table, vec3<u32>(x, k.i0.y, k.i0.z), 0), textureLoad(table, vec3<u32>(x, k.i1.y, k.i0.z), 0), k.f.y);
    let high = mix(textureLoad(table, vec3<u32>(x, k.i0.y, k.i1.z), 0), textureLoad(table, vec3<u32>(x, k.i1.y, k.i1.z), 0), k.f.y);
    return between_texels(low, high, k.f.z, altitude_interpolation_in_log());
}

// Twin: table::STEEP_SUN_LOG_RATIO (ln 100, ln 1e4).
const STEEP_SUN_LOG_RATIO = vec2<f32>(4.6051702, 9.2103404);

// Twin: table::between_suns. Linear, or with steep_in_log and both texels positive blended
// towards lower (upper / lower)^f by the smoothstep of |ln(upper / lower)| over
// STEEP_SUN_LOG_RATIO: linear where neighbouring suns' light is within 100-fold, geometric
// beyond 1e4-fold (deep twilight, where a linear read is ill-conditioned).
fn between_suns(lower: vec4<f32>, upper: vec4<f32>, f: f32, steep_in_log: bool) -> vec4<f32> {
    let linear = mix(lower, upper, f);
    if !steep_in_log || f <= 0.0 || f >= 1.0 {
        return linear;
    }
    let g = geometric_read(lower, upper);
    let t = clamp((abs(g.log_ratio) - STEEP_SUN_LOG_RATIO.x) / (STEEP_SUN_LOG_RATIO.y - STEEP_SUN_LOG_RATIO.x), vec4<f32>(0.0), vec4<f32>(1.0));
    let w = select(vec4<f32>(0.0), t * t * (3.0 - 2.0 * t), g.positive);
    return (1.0 - w) * linear + w * (g.lower * exp(f * g.log_ratio));
}

// What the geometric read lower (upper / lower)^f of between_suns and between_texels needs:
// where both are positive, lower and ln(upper / lower) (1 and 0 elsewhere). The log of the
// ratio, not of each value, so that values far below 1 (twilight) keep their relative precision.
struct GeometricRead {
    positive: vec4<bool>,
    lower: vec4<f32>,
    log_ratio: vec4<f32>,
}

fn geometric_read(lower: vec4<f32>, upper: vec4<f32>) -> GeometricRead {
    let positive = (lower > vec4<f32>(0.0)) & (upper > vec4<f32>(0.0));
    let safe_lower = select(vec4<f32>(1.0), lower, positive);
    let safe_upper = select(vec4<f32>(1.0), upper, positive);
    return GeometricRead(positive, safe_lower, log(safe_upper / safe_lower));
}

// Whether the scattering tables are interpolated in their logarithm between altitude texels
// (ScatteringAxes::altitude_interpolation_in_log, AXIS_ALTITUDE_IN_LOG).
fn altitude_interpolation_in_log() -> bool {
    return REFINED_TABLE_AXES && has_axis_flag(AXIS_ALTITUDE_IN_LOG);
}

// Twin: table::between_texels. lower + f (upper - lower), or in_log lower^(1-f) upper^f where
// both are positive (an exponential between two texels read exactly).
fn between_texels(lower: vec4<f32>, upper: vec4<f32>, f: f32, in_log: bool) -> vec4<f32> {
    let linear = mix(lower, upper, f);
    if !in_log || f <= 0.0 || f >= 1.0 {
        return linear;
    }
    let g = geometric_read(lower, upper);
    return select(linear, g.lower * exp(f * g.log_ratio), g.positive);
}

// Twin: Table4::lookup_all. The 4D table at (r, mu, mu_s, nu) as the render passes read it:
// trilinear samples in the two nu slices around u_nu, interpolated by hand. alt = r - r_bottom.
fn lookup_scattering(table: texture_3d<f32>, size: vec4<u32>, r: f32, alt: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool) -> vec4<f32> {
    return lookup_scattering_uvwz(table, size, scattering_uvwz(r, alt, mu, mu_s, nu, hits_ground, size));
}

// The 4D table at table coordinates uvwz as the render passes read it (Table4::lookup_all_at:
// in each of the two nu slices around u_nu a trilinear sample, linear in nu).
fn lookup_scattering_uvwz(table: texture_3d<f32>, size: vec4<u32>, uvwz: vec4<f32>) -> vec4<f32> {
    let n = nu_slice(size, uvwz.x);
    let a = sample_table_slice(table, size, n.slice, uvwz.yzw);
    let b = sample_table_slice(table, size, n.slice + 1u, uvwz.yzw);
    return mix(a, b, n.t);
}

// Twin: parameterisation::nu_slice. The lower of the two nu slices a read at u_nu
// interpolates between (at most n_nu - 2) and the weight of the upper one.
struct NuSlice {
    slice: u32,
    t: f32,
}

fn nu_slice(size: vec4<u32>, u_nu: f32) -> NuSlice {
    let coord = u_nu * f32(size.w - 1u);
    let slice = max(min(floor(coord), f32(size.w - 1u) - 1.0), 0.0);
    return NuSlice(u32(slice), coord - slice);
}

// Twin: Table4::lookup_all_at_with(SunAxisRead::SteepInLog). The same table as the precompute
// reads its own tables: each of the two mu_s columns around u_mu_s read in mu, the altitude
// and nu, then between_suns between them (geometric where twilight light falls by orders of
// magnitude from one texel to the next). One between_suns a read: the multiple-scattering
// pass takes 1.17x the linear read's time on lavapipe (1.56x with one in each mu row and
// altitude plane).
fn lookup_scattering_uvwz_steep_in_log(table: texture_3d<f32>, size: vec4<u32>, uvwz: vec4<f32>) -> vec4<f32> {
    let n = nu_slice(size, uvwz.x);
    let a = slice_taps(size, n.slice, uvwz.yzw);
    let b = slice_taps(size, n.slice + 1u, uvwz.yzw);
    let lower = mix(slice_column(table, a, a.x0), slice_column(table, b, b.x0), n.t);
    let upper = mix(slice_column(table, a, a.x1), slice_column(table, b, b.x1), n.t);
    return between_suns(lower, upper, a.f.x, true);
}

// Twin: geometry::sun_vector. The sun in the frame of a scattering texel: (sin, 0, mu_s).
fn sun_vector(mu_s: f32) -> vec3<f32> {
    return vec3<f32>(sqrt(max(1.0 - mu_s * mu_s, 0.0)), 0.0, mu_s);
}

// Twin: geometry::view_vector. The view from its cosines with the zenith (mu) and the sun (nu).
fn view_vector(mu: f32, mu_s: f32, nu: f32) -> vec3<f32> {
    let sin_s = sqrt(max(1.0 - mu_s * mu_s, 0.0));
    var vx = sqrt(max(1.0 - mu * mu, 0.0));
    if sin_s > 1e-12 { vx = (nu - mu * mu_s) / sin_s; }
    vx = clamp(vx, -1.0, 1.0);
    return vec3<f32>(vx, sqrt(max(1.0 - mu * mu - vx * vx, 0.0)), mu);
}

// Twin: reference::march::march_step. The step after a node of a march: min(length / n_min,
// max_dtau / max_e), at least length 1e-9, at most what remains (all of it when the rest
// would be a sliver: under 1e-6 of the step or SLIVER_OF_LENGTH of the ray, which the f32
// sum of the steps can fall short of the length by); 0 at the end.
fn march_step(length_m: f32, d: f32, max_step: f32, max_e: f32, max_dtau: f32) -> f32 {
    let remaining = length_m - d;
    if !(remaining > 0.0) { return 0.0; }
    var step = max_step;
    if max_e > 0.0 { step = min(step, max_dtau / max_e); }
    step = min(max(step, length_m * 1e-9), remaining);
    if remaining - step < max(1e-6 * step, SLIVER_OF_LENGTH * length_m) { step = remaining; }
    return step;
}

// x with the channels past the atmosphere's channel count set to 0.
fn used_channels(x: vec4<f32>) -> vec4<f32> {
    return select(vec4<f32>(0.0), x, vec4<u32>(0u, 1u, 2u, 3u) < vec4<u32>(atmosphere.counts.w));
}

// Twin: reference::march::TRANSMITTANCE_CUTOFF, as the optical depth -ln(1e-12) at which a
// march stops.
const CUTOFF_DEPTH: f32 = 27.631021;

// Twin: reference::march::SLIVER_OF_LENGTH.
const SLIVER_OF_LENGTH: f32 = 1e-5;

// Twin: reference::march::march_all with the single-scattering source of
// reference::solver::single_scattering_tables. Marches the part t0..t1 of the view ray of p (reference::march::march_all on that
// part: its own least steps, its own cutoff), adding single scattering when `lit` (by
// Simpson's rule on pairs of intervals, reference::march::SimpsonSums), and returns the part's optical depth (1e30 for a channel that fell below the cutoff).
fn march_single_scattering_segment(transmittance_table: texture_2d<f32>, t_size: vec2<u32>, p: ScatteringParams, t0: f32, t1: f32, lit: bool, prefix: vec4<f32>, min_steps: u32, max_dtau: f32, sums: ptr<function, array<vec4<f32>, 2>>) -> vec4<f32> {
    let length = t1 - t0;
    var tau = vec4<f32>(0.0);
    if !(length > 0.0) { return tau; }
    let max_step = length / f32(max(min_steps, 1u));
    let used = vec4<u32>(0u, 1u, 2u, 3u) < vec4<u32>(atmosphere.counts.w);
    var d = 0.0;
    var h = altitude_along_ray_b(p.r, p.h, p.b, t0);
    var coefficients = coefficients_at_altitude(h);
    // Simpson's rule on pairs of intervals (reference::march::SimpsonSums): the nodes not
    // yet integrated, their distances and sources (Rayleigh, Mie).
    // (Plain variables, not arrays: a CPU adapter spills dynamically indexed arrays.)
    var pending = 0u;
    var d0 = 0.0;
    var d1 = 0.0;
    var rayleigh0 = vec4<f32>(0.0);
    var rayleigh1 = vec4<f32>(0.0);
    var mie0 = vec4<f32>(0.0);
    var mie1 = vec4<f32>(0.0);
    for (var i = 0u; i < 65536u; i++) {
        let e = coefficients.extinction;
        let open = (tau <= vec4<f32>(CUTOFF_DEPTH)) & used;
        let live = select(vec4<f32>(0.0), e, open);
        let max_e = max(max(live.x, live.y), max(live.z, live.w));
        let remaining = length - d;
        let step = march_step(length, d, max_step, max_e, max_dtau);
        if lit {
            let t = t0 + d;
            let mu_s_t = mu_s_along_ray_b(p.r, p.b, p.mu_s, p.nu, t);
            let sun = transmittance_unoccluded_at_altitude(transmittance_table, t_size, h, mu_s_t);
            let f = prefix * select(vec4<f32>(0.0), exp(-tau), open) * sun;
            let rayleigh = f * coefficients.rayleigh;
            let mie = f * coefficients.mie;
            if pending == 0u {
                d0 = d;
                rayleigh0 = rayleigh;
                mie0 = mie;
                pending = 1u;
            } else if pending == 1u {
                d1 = d;
                rayleigh1 = rayleigh;
                mie1 = mie;
                pending = 2u;
            } else {
                let h0 = d1 - d0;
                let h1 = d - d1;
                if h0 > 0.0 && h1 > 0.0 && h1 <= 2.0 * h0 && h0 <= 2.0 * h1 {
                    let k = (h0 + h1) / 6.0;
                    let w = vec3<f32>(k * (2.0 - h1 / h0), k * (h0 + h1) * (h0 + h1) / (h0 * h1), k * (2.0 - h0 / h1));
                    (*sums)[0] += w.x * rayleigh0 + w.y * rayleigh1 + w.z * rayleigh;
                    (*sums)[1] += w.x * mie0 + w.y * mie1 + w.z * mie;
                    d0 = d;
                    rayleigh0 = rayleigh;
                    mie0 = mie;
                    pending = 1u;
                } else {
                    // Steps more than 2x apart: the first interval by the trapezoid rule.
                    (*sums)[0] += 0.5 * h0 * (rayleigh0 + rayleigh1);
                    (*sums)[1] += 0.5 * h0 * (mie0 + mie1);
                    d0 = d1;
                    rayleigh0 = rayleigh1;
                    mie0 = mie1;
                    d1 = d;
                    rayleigh1 = rayleigh;
                    mie1 = mie;
                }
            }
        }
        if step <= 0.0 || !any(open) { break; }
        var d_next = d + step;
        if step == remaining { d_next = length; }
        let h_next = altitude_along_ray_b(p.r, p.h, p.b, t0 + d_next);
        let next = coefficients_at_altitude(h_next);
        tau += 0.5 * (e + next.extinction) * (d_next - d);
        d = d_next;
        h = h_next;
        coefficients = next;
    }
    // The part's last odd interval by the trapezoid rule.
    if pending == 2u {
        (*sums)[0] += 0.5 * (d1 - d0) * (rayleigh0 + rayleigh1);
        (*sums)[1] += 0.5 * (d1 - d0) * (mie0 + mie1);
    }
    return select(vec4<f32>(1e30), tau, tau <= vec4<f32>(CUTOFF_DEPTH));
}

// Twin: reference::solver::single_scattering (lit_segments + march_lit). Single scattering
// along the whole view ray of p without E_sun and phase functions, (Rayleigh, Mie) into
// sums: the lit and shadowed parts of the ray marched apart, so the sun's light is
// continuous on each. Returns the transmittance over the ray.
fn single_scattering_along_ray(transmittance_table: texture_2d<f32>, t_size: vec2<u32>, p: ScatteringParams, min_steps: u32, max_dtau: f32, sums: ptr<function, array<vec4<f32>, 2>>) -> vec4<f32> {
    var shadow = planet_shadow_interval(p.r, p.h, p.mu, p.mu_s, p.nu, p.d_end);
    // Without a shadow the whole ray is the first part and the other two are empty (no
    // steps): the same three calls for every ray, so that rays with and without a shadow
    // march side by side on a SIMD adapter rather than one kind after the other.
    if !(shadow.y > shadow.x) { shadow = vec2<f32>(p.d_end); }
    var prefix = vec4<f32>(1.0);
    prefix *= exp(-march_single_scattering_segment(transmittance_table, t_size, p, 0.0, shadow.x, true, prefix, min_steps, max_dtau, sums));
    prefix *= exp(-march_single_scattering_segment(transmittance_table, t_size, p, shadow.x, shadow.y, false, prefix, min_steps, max_dtau, sums));
    prefix *= exp(-march_single_scattering_segment(transmittance_table, t_size, p, shadow.y, p.d_end, true, prefix, min_steps, max_dtau, sums));
    return prefix;
}

// Twin: parameterisation::sky_view_uv. Sky-view table coordinates of the direction at zenith
// angle theta and azimuth phi in [0, pi] from the sun's vertical plane, for a table spanning
// range = (theta_min, theta_h) above the horizon: square-root spacing towards the sun's side
// and on both sides of the horizon, which lies between the table's two halves.
fn sky_view_uv(size: vec2<u32>, range: vec2<f32>, theta: f32, phi: f32) -> vec2<f32> {
    let half = max(size.y / 2u, 1u);
    let u = texcoord_from_unit(sqrt(clamp(phi / PI, 0.0, 1.0)), size.x);
    var v: f32;
    if theta < range.y {
        v = 0.5 - 0.5 * texcoord_from_unit(sqrt(clamp((range.y - theta) / max(range.y - range.x, 1e-12), 0.0, 1.0)), half);
    } else {
        v = 0.5 + 0.5 * texcoord_from_unit(sqrt(clamp((theta - range.y) / max(PI - range.y, 1e-12), 0.0, 1.0)), half);
    }
    return vec2<f32>(u, v);
}

// Twin: parameterisation::sky_view_angles. (theta, phi) of sky-view coordinates uv.
fn sky_view_angles(size: vec2<u32>, range: vec2<f32>, uv: vec2<f32>) -> vec2<f32> {
    let half = max(size.y / 2u, 1u);
    let x_phi = clamp(unit_from_texcoord(uv.x, size.x), 0.0, 1.0);
    var theta: f32;
    if uv.y < 0.5 {
        // theta_h - (theta_h - theta_min) x^2 with x = unit_from_texcoord(1 - 2 v), written
        // with 1 - x = (2 v - a) / (1 - 2 a), a = 1 / (2 half): no cancellation near the zenith.
        let a = 0.5 / f32(half);
        let one_minus_x = clamp((2.0 * uv.y - a) / (1.0 - 2.0 * a), 0.0, 1.0);
        theta = range.x + (range.y - range.x) * one_minus_x * (2.0 - one_minus_x);
    } else {
        let x = clamp(unit_from_texcoord(2.0 * uv.y - 1.0, half), 0.0, 1.0);
        theta = range.y + (PI - range.y) * x * x;
    }
    return vec2<f32>(theta, PI * x_phi * x_phi);
}

// Twin: parameterisation::sky_view_texel_uv. Where texel id of a sky-view table is
// evaluated: its centre, the two rows along the horizon 1/10 texel inside their half.
fn sky_view_texel_uv(size: vec2<u32>, id: vec2<u32>) -> vec2<f32> {
    let half = max(size.y / 2u, 1u);
    var row = f32(id.y) + 0.5;
    if id.y + 1u == half { row = f32(id.y) + 0.4; } else if id.y == half { row = f32(id.y) + 0.6; }
    return vec2<f32>((f32(id.x) + 0.5) / f32(size.x), row / f32(size.y));
}
