// Sky-view pass (Hillaire 2020's sky-view LUT): sky_radiance for every texel direction of a
// table around one camera (common.wgsl's sky_view_angles), in the frame where the sun lies
// in the x-z plane; rebuilt every frame, read by sky_view_pass.wgsl. Twin: the same
// sky_radiance per direction.

struct SkyView {
    // camera altitude (m); sun zenith cosine; scale of the stored values; the sun's angular radius
    camera: vec4<f32>,
    // the zenith angles (theta_min, theta_h) above the horizon (sky_view_zenith_range); unused x2
    range: vec4<f32>,
    // table width, height; unused x2
    size: vec4<u32>,
}

@group(0) @binding(8) var<uniform> sky_view: SkyView;
@group(0) @binding(9) var sky_view_out: texture_storage_2d<rgba16float, write>;
// The transmittance towards the sun's centre T_0 and the fit ln(T / T_0) = b d + c d^2 in
// the elevation offset d (radians) across the disc: the full-screen pass reads it instead
// of the transmittance table per pixel.
@group(0) @binding(10) var<storage, read_write> sun_transmittance: array<vec4<f32>, 3>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = sky_view.size.xy;
    if all(id.xy == vec2<u32>(0u)) {
        // ln T at the disc's centre and at elevation offsets d1 = +delta and d2 = -delta (or
        // less, to stay above the horizon), fitted by ln T_0 + b d + c d^2.
        let theta_s = acos(clamp(sky_view.camera.y, -1.0, 1.0));
        let delta = sky_view.camera.w;
        let d1 = delta;
        let d2 = -max(min(delta, sky_view.range.y - theta_s - 1e-6), 1e-6);
        let alt = sky_view.camera.x;
        let tiny = vec4<f32>(1e-30);
        let t0 = transmittance_towards(alt, vec3<f32>(sin(theta_s), 0.0, cos(theta_s)));
        let l1 = log(max(transmittance_towards(alt, vec3<f32>(sin(theta_s - d1), 0.0, cos(theta_s - d1))), tiny) / max(t0, tiny));
        let l2 = log(max(transmittance_towards(alt, vec3<f32>(sin(theta_s - d2), 0.0, cos(theta_s - d2))), tiny) / max(t0, tiny));
        // l(d) = b d + c d^2 through (d1, l1) and (d2, l2).
        let c = (l1 / d1 - l2 / d2) / (d1 - d2);
        let b = l1 / d1 - c * d1;
        let lit = t0 > vec4<f32>(0.0);
        sun_transmittance[0] = t0;
        sun_transmittance[1] = select(vec4<f32>(0.0), b, lit);
        sun_transmittance[2] = select(vec4<f32>(0.0), c, lit);
    }
    if id.x >= size.x || id.y >= size.y { return; }
    let uv = sky_view_texel_uv(size, id.xy);
    let angles = sky_view_angles(size, sky_view.range.xy, uv);
    let st = sin(angles.x);
    let view = vec3<f32>(st * cos(angles.y), st * sin(angles.y), cos(angles.x));
    let mu_s = sky_view.camera.y;
    let sun = vec3<f32>(sqrt(max(1.0 - mu_s * mu_s, 0.0)), 0.0, mu_s);
    textureStore(sky_view_out, id.xy, sky_radiance(sky_view.camera.x, view, sun) * sky_view.camera.z);
}
