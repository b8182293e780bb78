// What both full-screen sky passes share (sky_pass.wgsl, sky_view_pass.wgsl): the camera
// uniform (its altitude and basis in the local frame, x east, y north, z up), one triangle
// over the screen, and each pixel's view ray.

struct Camera {
    // altitude (m), tan(fov_y / 2), aspect (width / height), sun angular radius (rad)
    params: vec4<f32>,
    right: vec4<f32>,
    up: vec4<f32>,
    forward: vec4<f32>,
    sun: vec4<f32>,
    // viewport width, height (pixels); 1 / the sky-view table's scale; unused
    viewport: vec4<f32>,
    // the sky-view table's zenith angles (theta_min, theta_h) above the horizon; the sun's
    // zenith angle; sin^2(the sun's angular radius)
    range: vec4<f32>,
}

@group(0) @binding(8) var<uniform> camera: Camera;

@vertex
fn vertex_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    return vec4<f32>(xy, 0.0, 1.0);
}

// The unit view ray through the pixel at framebuffer position `position`.
fn camera_ray(position: vec4<f32>) -> vec3<f32> {
    let ndc = vec2<f32>(2.0 * position.x / camera.viewport.x - 1.0, 1.0 - 2.0 * position.y / camera.viewport.y);
    let t = camera.params.y;
    return normalize(camera.forward.xyz + ndc.x * t * camera.params.z * camera.right.xyz + ndc.y * t * camera.up.xyz);
}
