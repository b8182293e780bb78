// Aerial perspective and surface irradiance for a list of points (atmo_gpu::sky::aerial_perspective_points):
// the render module's radiance_to_point and surface_irradiance_at_point. Each query is three
// vec4: (view xyz, distance m), (shadow start m, shadow end m, 0, 0), (surface normal xyz, 0);
// each result four: radiance, transmittance, sun irradiance, sky irradiance of the point.
// Params: camera altitude, sun xyz.

@group(0) @binding(8) var<uniform> query: vec4<f32>;
@group(0) @binding(9) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read_write> point_out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= arrayLength(&points) / 3u { return; }
    let view = points[3u * id.x];
    let shadow = points[3u * id.x + 1u].xy;
    let normal = points[3u * id.x + 2u].xyz;
    let sun = query.yzw;
    let seen = radiance_to_point(query.x, view.xyz, sun, view.w, shadow);
    let e = surface_irradiance_at_point(query.x, view.xyz * view.w, normal, sun);
    point_out[4u * id.x] = seen.radiance;
    point_out[4u * id.x + 1u] = seen.transmittance;
    point_out[4u * id.x + 2u] = e.sun;
    point_out[4u * id.x + 3u] = e.sky;
}
