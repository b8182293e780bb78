// Render-side module, part 2: aerial perspective (what the air between the camera and a
// point adds to the point's light and takes from it, with an obstacle's shadow on the segment
// for light shafts) and the sun's and sky's irradiance of a surface. Twins:
// atmo_core::reference::aerial (the maths and the choices are documented there). Needs
// sky.wgsl (its bindings and scattering_from_tables). Camera-relative inputs: the camera's
// altitude, unit directions and points in its local frame (z up), metres.

// Twin: aerial::HORIZON_BAND_MU.
const HORIZON_BAND_MU: f32 = 0.004;

// What the segment does to the point's light: L = transmittance * L_point + radiance.
struct PointRadiance {
    // W/(m^2 sr nm) per channel, scattered towards the camera by the segment.
    radiance: vec4<f32>,
    // From the camera to the point.
    transmittance: vec4<f32>,
}

// A surface's irradiance, W/(m^2 nm) per channel.
struct SurfaceIrradiance {
    sun: vec4<f32>,
    sky: vec4<f32>,
}

// Twin: geometry::atmosphere_segment with the altitude. (enter, exit) distances of the ray
// from altitude alt along mu within the atmosphere; enter < 0 when it misses it.
fn atmosphere_segment_h(alt: f32, mu: f32) -> vec2<f32> {
    let enter = atmosphere_entry_distance(alt, mu);
    if enter < 0.0 { return vec2<f32>(-1.0, -1.0); }
    let entry = entry_at_distance(alt, mu, mu, 1.0, enter);
    let r_in = entry.x;
    let h_in = entry.y;
    let mu_in = entry.z;
    if ray_intersects_ground_h(r_in, h_in, mu_in) { return vec2<f32>(enter, enter + distance_to_bottom_boundary_h(r_in, h_in, mu_in)); }
    return vec2<f32>(enter, enter + distance_to_top_boundary(r_in, mu_in));
}

// Twin: aerial::horizon_band. The band (lo, hi) of mu around the horizon's where the
// segment of length d from (r, alt) has its tables' difference interpolated, lo >= hi when
// mu is outside it or the point lies beyond the horizon's distance.
fn horizon_band(r: f32, alt: f32, d: f32, mu: f32) -> vec2<f32> {
    let none = vec2<f32>(1.0, 0.0);
    let horizon_d2 = max(alt, 0.0) * (r + bottom_radius());
    if d * d >= horizon_d2 { return none; }
    let mu_h = -sqrt(horizon_d2) / r;
    let mu_g = -(horizon_d2 + d * d) / (2.0 * r * d);
    let band = vec2<f32>(max(mu_h - HORIZON_BAND_MU, mu_g), mu_h + HORIZON_BAND_MU);
    if mu > band.x && mu < band.y { return band; }
    return none;
}

// The light the tables give a segment's difference: all of it, or with single scattering
// marched (SKY_MARCH_SINGLE_SCATTERING, separate layout) the orders 2+ alone.
fn segment_light_from_tables(r: f32, h: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool) -> vec4<f32> {
    if SKY_MARCH_SINGLE_SCATTERING {
        return lookup_scattering(multiple_scattering_table, sky_tables.multiple_size, r, h, mu, mu_s, nu, hits_ground);
    }
    return scattering_from_tables(r, h, mu, mu_s, nu, hits_ground);
}

// Twin: ReferenceSolution::table_difference. S(x, v) - T S(p, v) for the segment's ray of p
// with its mu set to mu: both read from that ray's half of the tables; at least 0. A point
// on_ground is read at the bottom radius itself: recomputed from d, f32 puts it centimetres
// off, which the tables' ground rows (a square root of the altitude) turn into 1e-4.
fn table_difference(p: ScatteringParams, mu: f32, d: f32, on_ground: bool, t: vec4<f32>) -> vec4<f32> {
    let hits_ground = ray_intersects_ground_h(p.r, p.h, mu);
    let range = nu_range(mu, p.mu_s);
    let nu = clamp(p.nu, range.x, range.y);
    let s_camera = segment_light_from_tables(p.r, p.h, mu, p.mu_s, nu, hits_ground);
    let b = p.r * mu;
    var r_d = radius_along_ray_b(p.r, b, d);
    var h_d = clamp(altitude_along_ray_b(p.r, p.h, b, d), 0.0, top_radius() - bottom_radius());
    if on_ground {
        r_d = bottom_radius();
        h_d = 0.0;
    }
    let mu_d = mu_at_radius(b, d, r_d);
    let mu_s_d = clamp(mu_s_at_radius(p.r, p.mu_s, nu, d, r_d), -1.0, 1.0);
    let range_d = nu_range(mu_d, mu_s_d);
    let s_point = segment_light_from_tables(bottom_radius() + h_d, h_d, mu_d, mu_s_d, clamp(nu, range_d.x, range_d.y), hits_ground);
    return max(s_camera - t * s_point, vec4<f32>(0.0));
}

// Twin: ReferenceSolution::banded_difference. table_difference for the segment of p (length
// d, transmittance t, ending on the ground when on_ground), interpolated across the horizon's
// band (horizon_band; the band's two rays end in the air).
fn banded_difference(p: ScatteringParams, d: f32, on_ground: bool, t: vec4<f32>) -> vec4<f32> {
    let band = horizon_band(p.r, p.h, d, p.mu);
    if band.x < band.y {
        return mix(table_difference(p, band.x, d, false, t), table_difference(p, band.y, d, false, t), (p.mu - band.x) / (band.y - band.x));
    }
    return table_difference(p, p.mu, d, on_ground, t);
}

// Twin: aerial::lit_parts with ReferenceSolution's single_scattering_on. Single scattering
// (no E_sun, no phase) into sums over the lit parts of the first d metres of the ray of p,
// split at the planet's shadow and the obstacle's (s0, s1); returns the transmittance over d.
fn march_lit_parts(p: ScatteringParams, d: f32, s: vec2<f32>, steps: u32, max_dtau: f32, sums: ptr<function, array<vec4<f32>, 2>>) -> vec4<f32> {
    let planet = planet_shadow_interval(p.r, p.h, p.mu, p.mu_s, p.nu, d);
    let s0 = clamp(s.x, 0.0, d);
    let s1 = clamp(s.y, 0.0, d);
    var b = array<f32, 6>(0.0, clamp(planet.x, 0.0, d), clamp(planet.y, 0.0, d), s0, s1, d);
    // Sort b[1..4] (a network of five compare-exchanges).
    for (var k = 0u; k < 5u; k++) {
        let pairs = array<vec2<u32>, 5>(vec2<u32>(1u, 2u), vec2<u32>(3u, 4u), vec2<u32>(1u, 3u), vec2<u32>(2u, 4u), vec2<u32>(2u, 3u));
        let i = pairs[k].x;
        let j = pairs[k].y;
        let lo = min(b[i], b[j]);
        let hi = max(b[i], b[j]);
        b[i] = lo;
        b[j] = hi;
    }
    var prefix = vec4<f32>(1.0);
    for (var k = 0u; k < 5u; k++) {
        let m = 0.5 * (b[k] + b[k + 1u]);
        let lit = !(m > planet.x && m < planet.y) && !(m > s0 && m < s1);
        prefix *= exp(-march_single_scattering_segment(transmittance_table, sky_tables.sizes_2d.xy, p, b[k], b[k + 1u], lit, prefix, steps, max_dtau, sums));
    }
    return prefix;
}

// Twin: ReferenceSolution::radiance_to_point_from_tables (or _from_combined_table, or with
// single scattering marched _marched). The
// light the air between a camera at altitude alt and the point distance_m away along view
// adds (radiance) and the transmittance to it, with the sun along sun; shadow = (start, end)
// metres from the camera of the segment's part in an obstacle's shadow (light shafts: its
// single scattering is taken out, the sky's light stays); (0, 0) for none.
fn radiance_to_point(alt_in: f32, view: vec3<f32>, sun: vec3<f32>, distance_m: f32, shadow: vec2<f32>) -> PointRadiance {
    var result: PointRadiance;
    result.radiance = vec4<f32>(0.0);
    result.transmittance = vec4<f32>(1.0);
    let alt = max(alt_in, 0.0);
    let segment = atmosphere_segment_h(alt, view.z);
    let end = min(distance_m, segment.y);
    if !(distance_m > 0.0) || segment.x < 0.0 || end <= segment.x { return result; }
    let nu_in = clamp(dot(view, sun), -1.0, 1.0);
    let entry = entry_at_distance(alt, view.z, sun.z, nu_in, segment.x);
    let d = end - segment.x;
    var p: ScatteringParams;
    p.r = entry.x;
    p.h = entry.y;
    p.mu = entry.z;
    p.mu_s = entry.w;
    let range = nu_range(p.mu, p.mu_s);
    p.nu = clamp(nu_in, range.x, range.y);
    p.b = p.r * p.mu;
    p.hits_ground = ray_intersects_ground_h(p.r, p.h, p.mu);
    p.d_end = d;
    // Twin: SegmentInAtmosphere::ends_on_ground.
    let ends_on_ground = p.hits_ground && distance_m >= segment.y;
    let steps = u32(sky_tables.values.x);
    let max_dtau = sky_tables.values.y;
    var sums = array<vec4<f32>, 2>(vec4<f32>(0.0), vec4<f32>(0.0));
    let shadow_here = shadow - vec2<f32>(segment.x);
    if SKY_MARCH_SINGLE_SCATTERING {
        // Twin: ReferenceSolution::radiance_to_point_marched.
        let t = used_channels(march_lit_parts(p, d, shadow_here, steps, max_dtau, &sums));
        result.transmittance = t;
        let l = banded_difference(p, d, ends_on_ground, t) + atmosphere.solar_irradiance * (rayleigh_phase(p.nu) * sums[0] + mie_phase(p.nu) * sums[1]);
        result.radiance = used_channels(max(l, vec4<f32>(0.0)));
        return result;
    }
    let t = used_channels(exp(-march_single_scattering_segment(transmittance_table, sky_tables.sizes_2d.xy, p, 0.0, d, false, vec4<f32>(1.0), steps, max_dtau, &sums)));
    result.transmittance = t;
    var l = banded_difference(p, d, ends_on_ground, t);
    // Twin: aerial::obstacle_shadow_segments and single_scattering_on: the shadow's single
    // scattering, marched after an unlit part to it, the planet's own shadow left out.
    let s0 = clamp(shadow_here.x, 0.0, d);
    let s1 = clamp(shadow_here.y, s0, d);
    if s1 > s0 {
        let planet = planet_shadow_interval(p.r, p.h, p.mu, p.mu_s, p.nu, d);
        let c1 = clamp(planet.x, s0, s1);
        let c2 = clamp(planet.y, c1, s1);
        var prefix = exp(-march_single_scattering_segment(transmittance_table, sky_tables.sizes_2d.xy, p, 0.0, s0, false, vec4<f32>(1.0), steps, max_dtau, &sums));
        prefix *= exp(-march_single_scattering_segment(transmittance_table, sky_tables.sizes_2d.xy, p, s0, c1, true, prefix, steps, max_dtau, &sums));
        prefix *= exp(-march_single_scattering_segment(transmittance_table, sky_tables.sizes_2d.xy, p, c1, c2, false, prefix, steps, max_dtau, &sums));
        _ = march_single_scattering_segment(transmittance_table, sky_tables.sizes_2d.xy, p, c2, s1, true, prefix, steps, max_dtau, &sums);
        l -= atmosphere.solar_irradiance * (rayleigh_phase(p.nu) * sums[0] + mie_phase(p.nu) * sums[1]);
    }
    result.radiance = used_channels(max(l, vec4<f32>(0.0)));
    return result;
}

// Twin: ReferenceSolution::surface_irradiance_from_tables. The irradiance of a surface at
// altitude alt whose normal has cosines normal_dot_up with the zenith and normal_dot_sun
// with the sun (at mu_s): E_sun T_sun max(n.s, 0), and the sky's E_sky (1 + n.up) / 2.
fn surface_irradiance(alt: f32, mu_s: f32, normal_dot_up: f32, normal_dot_sun: f32) -> SurfaceIrradiance {
    var e: SurfaceIrradiance;
    let h = clamp(alt, 0.0, top_radius() - bottom_radius());
    let r = bottom_radius() + h;
    e.sun = used_channels(atmosphere.solar_irradiance * max(normal_dot_sun, 0.0)
        * transmittance_to_sun(transmittance_table, sky_tables.sizes_2d.xy, r, mu_s));
    let uv = irradiance_uv(r, mu_s, sky_tables.sizes_2d.zw);
    e.sky = used_channels(sample_table_2d(indirect_irradiance_table, sky_tables.sizes_2d.zw, uv) * 0.5 * (1.0 + clamp(normal_dot_up, -1.0, 1.0)));
    return e;
}

// surface_irradiance at a point given from a camera at altitude alt_camera (camera-relative
// metres, the camera's local frame) with the surface's unit normal in the same frame.
fn surface_irradiance_at_point(alt_camera: f32, point: vec3<f32>, normal: vec3<f32>, sun: vec3<f32>) -> SurfaceIrradiance {
    let r = bottom_radius() + max(alt_camera, 0.0);
    let d = length(point);
    var alt = max(alt_camera, 0.0);
    if d > 0.0 { alt = altitude_along_ray_b(r, max(alt_camera, 0.0), r * point.z / d, d); }
    let up = normalize(point + vec3<f32>(0.0, 0.0, r));
    return surface_irradiance(alt, clamp(dot(up, sun), -1.0, 1.0), dot(normal, up), dot(normal, sun));
}
