// The sky pass (after full_screen.wgsl): each pixel the scattered radiance of its view ray
// and the sun's disc, per channel (W/(m^2 sr nm)), into an HDR target.

@fragment
fn fragment_main(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let view = camera_ray(position);
    let alt = camera.params.x;
    let sun = camera.sun.xyz;
    return sky_radiance(alt, view, sun) + sun_disc_radiance(alt, view, sun, camera.params.w);
}
