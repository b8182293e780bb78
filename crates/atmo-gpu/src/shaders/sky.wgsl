// Render-side module: radiance of the sky and the ground seen through the atmosphere, read
// from the precomputed tables (Bruneton 2017's GetSkyRadiance). Twin:
// reference::ReferenceSolution::radiance_from_tables. Inputs are camera-relative: the
// camera's altitude above the ground (m) and unit directions in its local frame (z up),
// so it works at planet scale in f32. From space (above the top boundary) the ray is moved
// to where it enters the atmosphere; rays that miss it see black. Bindings 1..6 (7 free).

struct SkyTables {
    // transmittance width, height; irradiance width, height
    sizes_2d: vec4<u32>,
    // single-scattering table r, mu, mu_s, nu
    single_size: vec4<u32>,
    // multiple-scattering table r, mu, mu_s, nu (combined layout: the Mie colour table's)
    multiple_size: vec4<u32>,
    // the march of single scattering along the ray: least steps, largest optical depth of a
    // step; 1 / the combined table's scale (the layout is SKY_COMBINED_LAYOUT: binding 4, its
    // Mie colour table 5, 6 unread); unused
    values: vec4<f32>,
}

// Which path the pipeline compiles in (a software rasteriser such as lavapipe runs both sides
// of every branch, so the unused paths are compiled out rather than skipped): single
// scattering marched per ray (separate layout), and the combined layout.
override SKY_MARCH_SINGLE_SCATTERING: bool = false;
override SKY_COMBINED_LAYOUT: bool = true;

@group(0) @binding(1) var<uniform> sky_tables: SkyTables;
@group(0) @binding(2) var transmittance_table: texture_2d<f32>;
@group(0) @binding(3) var indirect_irradiance_table: texture_2d<f32>;
@group(0) @binding(4) var single_rayleigh_table: texture_3d<f32>; // or the combined table
@group(0) @binding(5) var single_mie_table: texture_3d<f32>; // or the Mie colour table
@group(0) @binding(6) var multiple_scattering_table: texture_3d<f32>;

// Twin: geometry::atmosphere_segment's d_enter. The distance along mu from altitude alt to
// where the ray enters the atmosphere: 0 inside it, -1 when the ray misses it.
fn atmosphere_entry_distance(alt: f32, mu: f32) -> f32 {
    let top_alt = top_radius() - bottom_radius();
    if alt <= top_alt { return 0.0; }
    let r = bottom_radius() + alt;
    // |p + t v| = r_top: t = -r mu -+ sqrt(disc), disc = (r mu)^2 - (r - r_top)(r + r_top).
    let disc = (r * mu) * (r * mu) - (alt - top_alt) * (r + top_radius());
    if mu >= 0.0 || disc < 0.0 { return -1.0; }
    // The near root, cancellation-free: c / q with q = -r mu + sqrt(disc).
    return (alt - top_alt) * (r + top_radius()) / (-r * mu + sqrt(disc));
}

// (r, alt, mu, mu_s) of the ray from altitude alt after it has gone t = its entry distance
// (atmosphere_entry_distance) into the atmosphere; alt < 0 when t < 0 (the ray misses it).
fn entry_at_distance(alt: f32, mu: f32, mu_s: f32, nu: f32, t: f32) -> vec4<f32> {
    if t < 0.0 { return vec4<f32>(0.0, -1.0, 0.0, 0.0); }
    if t == 0.0 { return vec4<f32>(bottom_radius() + alt, alt, mu, mu_s); }
    let r = bottom_radius() + alt;
    let r_top = top_radius();
    return vec4<f32>(r_top, r_top - bottom_radius(), clamp((r * mu + t) / r_top, -1.0, 1.0), clamp((r * mu_s + t * nu) / r_top, -1.0, 1.0));
}

// Twin: geometry::move_to_atmosphere_entry. (r, alt, mu, mu_s) where the ray enters the
// atmosphere (as they are inside it); alt < 0 when the ray misses it.
fn atmosphere_entry(alt: f32, mu: f32, mu_s: f32, nu: f32) -> vec4<f32> {
    return entry_at_distance(alt, mu, mu_s, nu, atmosphere_entry_distance(alt, mu));
}

// The combined layout's tables at (r, mu, mu_s, nu), filtered by hand (sky_module_wgsl_filtered
// puts the adapter's filtering here).
// LOOKUP_COMBINED_BEGIN
fn lookup_combined(table: texture_3d<f32>, size: vec4<u32>, r: f32, alt: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool) -> vec4<f32> {
    return lookup_scattering(table, size, r, alt, mu, mu_s, nu, hits_ground);
}
// LOOKUP_COMBINED_END

// Twin: reference::combined::mie_from_combined. Mie single scattering (no phase) rebuilt
// from a combined value c and the Mie colour table's m: S_M,c = c_a m_c / m_r, 0 where m_r = 0.
fn mie_from_combined(c: vec4<f32>, m: vec4<f32>) -> vec4<f32> {
    if m.x <= 0.0 { return vec4<f32>(0.0); }
    return vec4<f32>(m.xyz * (c.w / m.x), 0.0);
}

// Twin: ReferenceSolution::scattered_from_combined / scattered_from_tables. The scattered
// light (all orders, phase functions applied, no ground reflection) the tables hold for the
// ray (r, alt, mu) with the sun at mu_s, nu, in the pipeline's layout.
fn scattering_from_tables(r: f32, h: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool) -> vec4<f32> {
    var l: vec4<f32>;
    if SKY_COMBINED_LAYOUT {
        let c = lookup_combined(single_rayleigh_table, sky_tables.single_size, r, h, mu, mu_s, nu, hits_ground) * sky_tables.values.z;
        l = rayleigh_phase(nu) * vec4<f32>(c.xyz, 0.0);
        if atmosphere.counts.x > 0u {
            let m = lookup_combined(single_mie_table, sky_tables.multiple_size, r, h, mu, mu_s, nu, hits_ground);
            l += mie_phase(nu) * mie_from_combined(c, m);
        }
    } else {
        l = rayleigh_phase(nu) * lookup_scattering(single_rayleigh_table, sky_tables.single_size, r, h, mu, mu_s, nu, hits_ground);
        if atmosphere.counts.x > 0u {
            l += mie_phase(nu) * lookup_scattering(single_mie_table, sky_tables.single_size, r, h, mu, mu_s, nu, hits_ground);
        }
        l += lookup_scattering(multiple_scattering_table, sky_tables.multiple_size, r, h, mu, mu_s, nu, hits_ground);
    }
    return l;
}

// Scattered radiance (no direct sun) along view from a camera at altitude alt with the sun
// along sun, per channel, W/(m^2 sr nm): single scattering (Rayleigh and Mie with their phase
// functions), multiple scattering, and for rays that hit the ground its reflection of the
// sun and the sky.
fn sky_radiance(alt: f32, view: vec3<f32>, sun: vec3<f32>) -> vec4<f32> {
    let nu = clamp(dot(view, sun), -1.0, 1.0);
    let entry = atmosphere_entry(max(alt, 0.0), view.z, sun.z, nu);
    if entry.y < 0.0 { return vec4<f32>(0.0); }
    let r = entry.x;
    let h = entry.y;
    let mu = entry.z;
    let mu_s = entry.w;
    let range = nu_range(mu, mu_s);
    let nu_c = clamp(nu, range.x, range.y);
    let hits_ground = ray_intersects_ground_h(r, h, mu);
    var l = vec4<f32>(0.0);
    // Transmittance to the ground along the view ray; from the march when it runs.
    var t_ground = vec4<f32>(-1.0);
    if SKY_MARCH_SINGLE_SCATTERING {
        // Marched on the view ray as the reference does (twin: ReferenceSolution::radiance's
        // single term): exact in twilight and in Mie's forward peak, where the tables'
        // 32 mu_s and 8 nu texels are coarse; costs a march a pixel.
        var p: ScatteringParams;
        p.r = r;
        p.h = h;
        p.mu = mu;
        p.mu_s = mu_s;
        p.nu = nu_c;
        p.b = r * mu;
        p.hits_ground = hits_ground;
        if hits_ground { p.d_end = distance_to_bottom_boundary_h(r, h, mu); } else { p.d_end = distance_to_top_boundary(r, mu); }
        var sums = array<vec4<f32>, 2>(vec4<f32>(0.0), vec4<f32>(0.0));
        t_ground = single_scattering_along_ray(transmittance_table, sky_tables.sizes_2d.xy, p, u32(sky_tables.values.x), sky_tables.values.y, &sums);
        l = atmosphere.solar_irradiance * (rayleigh_phase(nu_c) * sums[0] + mie_phase(nu_c) * sums[1]);
        l += lookup_scattering(multiple_scattering_table, sky_tables.multiple_size, r, h, mu, mu_s, nu_c, hits_ground);
    } else {
        l = scattering_from_tables(r, h, mu, mu_s, nu_c, hits_ground);
    }
    if hits_ground {
        let d = distance_to_bottom_boundary_h(r, h, mu);
        let v = view_vector(mu, mu_s, nu_c);
        let normal = normalize(vec3<f32>(0.0, 0.0, r) + v * d);
        let mu_s_ground = clamp(dot(normal, sun_vector(mu_s)), -1.0, 1.0);
        // The direct sun from the transmittance table, not the 64 x 16 irradiance table, whose
        // linear interpolation in mu_s cannot follow sunrise on the ground (0 to full in a
        // few texels); the sky's light from the indirect irradiance table.
        let uv = irradiance_uv(bottom_radius(), mu_s_ground, sky_tables.sizes_2d.zw);
        let e_sun = atmosphere.solar_irradiance * max(mu_s_ground, 0.0)
            * transmittance_to_sun(transmittance_table, sky_tables.sizes_2d.xy, bottom_radius(), mu_s_ground);
        let e = e_sun + sample_table_2d(indirect_irradiance_table, sky_tables.sizes_2d.zw, uv);
        var t = t_ground;
        if t.x < 0.0 { t = transmittance_between(transmittance_table, sky_tables.sizes_2d.xy, r, mu, d, true); }
        l += t * atmosphere.ground_albedo / PI * e;
    }
    return used_channels(l);
}

// Radiance of the sun's disc along view (W/(m^2 sr nm)): common.wgsl's sun_disc_limb (the
// disc above the atmosphere, darkened towards its limb) times T_sun, 0 off the disc or
// behind the ground.
fn sun_disc_radiance(alt: f32, view: vec3<f32>, sun: vec3<f32>, angular_radius: f32) -> vec4<f32> {
    // The angle from the centre from its sine: cos and acos lose f32's precision within the
    // disc's quarter of a degree.
    let sine = length(cross(view, sun));
    if dot(view, sun) <= 0.0 || sine > sin(angular_radius) { return vec4<f32>(0.0); }
    let r = bottom_radius() + max(alt, 0.0);
    if ray_intersects_ground_h(r, max(alt, 0.0), view.z) { return vec4<f32>(0.0); }
    return sun_disc_limb(asin(sine) / angular_radius, angular_radius) * transmittance_towards(alt, view);
}

// The transmittance from a camera at altitude alt to space along view (1 from space when the
// ray misses the atmosphere; rays into the ground are the caller's).
fn transmittance_towards(alt: f32, view: vec3<f32>) -> vec4<f32> {
    let entry = atmosphere_entry(max(alt, 0.0), view.z, view.z, 1.0);
    if entry.y < 0.0 { return vec4<f32>(1.0); }
    return transmittance_to_top(transmittance_table, sky_tables.sizes_2d.xy, entry.x, entry.z);
}
