// The sky pass: one full-screen triangle; each pixel the scattered radiance of its view ray
// and the sun's disc, per channel (W/(m^2 sr nm)), into an HDR target. The camera is its
// altitude and its basis in the local frame (x east, y north, z up).

struct Camera {
    // altitude (m), tan(fov_y / 2), aspect (width / height), sun angular radius (rad)
    params: vec4<f32>,
    right: vec4<f32>,
    up: vec4<f32>,
    forward: vec4<f32>,
    sun: vec4<f32>,
    // viewport width, height (pixels); unused x2
    viewport: vec4<f32>,
}

@group(0) @binding(8) var<uniform> camera: Camera;

@vertex
fn vertex_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    return vec4<f32>(xy, 0.0, 1.0);
}

@fragment
fn fragment_main(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let ndc = vec2<f32>(2.0 * position.x / camera.viewport.x - 1.0, 1.0 - 2.0 * position.y / camera.viewport.y);
    let t = camera.params.y;
    let view = normalize(camera.forward.xyz + ndc.x * t * camera.params.z * camera.right.xyz + ndc.y * t * camera.up.xyz);
    let alt = camera.params.x;
    let sun = camera.sun.xyz;
    return sky_radiance(alt, view, sun) + sun_disc_radiance(alt, view, sun, camera.params.w);
}
