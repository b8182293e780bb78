// The sky pass read from the sky-view table (sky_view.wgsl): each pixel's direction mapped
// to the table (its zenith angle, its azimuth from the sun's vertical plane), the radiance
// filtered by the adapter from the half of the table on the pixel's side of the horizon.
// The sun's disc is drawn again over the pixels around it only (fragment_with_sun_disc,
// under a scissor rectangle: SkyPass::draw), so the rest of the screen never runs its
// test (a software rasteriser pays for it at every pixel). After full_screen.wgsl (the
// camera).

@group(0) @binding(9) var sky_view_table: texture_2d<f32>;
@group(0) @binding(10) var sky_view_sampler: sampler;
// sky_view.wgsl's transmittance towards the sun's centre T_0 and its fit
// ln(T / T_0) = b d + c d^2 in the elevation offset d across the disc.
@group(0) @binding(11) var<storage, read> sun_transmittance: array<vec4<f32>, 3>;

// sky.wgsl's sun_disc_radiance with T = T_0 exp(b d + c d^2), d = theta_s - theta, across
// the disc, and the angle from the centre from its sine (x^2 = sin^2 / sin^2 alpha: exact
// to 1e-5).
fn sun_disc_interpolated(alt: f32, view: vec3<f32>, theta: f32, sun: vec3<f32>) -> vec4<f32> {
    let c = cross(view, sun);
    let sin2 = dot(c, c);
    if dot(view, sun) <= 0.0 || sin2 > camera.range.w { return vec4<f32>(0.0); }
    if ray_intersects_ground_h(bottom_radius() + max(alt, 0.0), max(alt, 0.0), view.z) { return vec4<f32>(0.0); }
    let d = camera.range.z - theta;
    let t = sun_transmittance[0] * exp((sun_transmittance[1] + sun_transmittance[2] * d) * d);
    // common.wgsl's disc above the atmosphere, at x = sqrt(x^2).
    return sun_disc_limb(sqrt(clamp(sin2 / camera.range.w, 0.0, 1.0)), camera.params.w) * t;
}

// Azimuth of view from the sun's vertical plane, in [0, pi] (0 when either is vertical).
fn azimuth_from_sun(view: vec3<f32>, sun: vec3<f32>) -> f32 {
    let c = view.x * sun.x + view.y * sun.y;
    let s = abs(view.x * sun.y - view.y * sun.x);
    if c == 0.0 && s == 0.0 { return 0.0; }
    return atan2(s, c);
}

// The scattered radiance towards view, at zenith angle theta, from the table.
fn sky_from_table(view: vec3<f32>, theta: f32) -> vec4<f32> {
    let size = textureDimensions(sky_view_table);
    let uv = sky_view_uv(size, camera.range.xy, theta, azimuth_from_sun(view, camera.sun.xyz));
    // Above the table's range (space, over the limb) nothing but the sun is seen.
    let seen = select(1.0, 0.0, theta < camera.range.x);
    let l = textureSampleLevel(sky_view_table, sky_view_sampler, uv, 0.0);
    return seen * used_channels(l) * camera.viewport.z;
}

// The sky, over the whole screen.
@fragment
fn fragment_main(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let view = camera_ray(position);
    return sky_from_table(view, acos(clamp(view.z, -1.0, 1.0)));
}

// The sky and the sun's disc, over the pixels around the disc.
@fragment
fn fragment_with_sun_disc(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let view = camera_ray(position);
    let theta = acos(clamp(view.z, -1.0, 1.0));
    return sky_from_table(view, theta) + sun_disc_interpolated(camera.params.x, view, theta, camera.sun.xyz);
}
