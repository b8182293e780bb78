// Scattering density, first stage (reference::solver::Context::incident_field): the light
// L_in(r, w) arriving at every (r, mu_s) texel pair of the multiple-scattering table from
// every direction w of the horizon-graded sphere grid of its r texel
// (reference::solver::density_directions, given):
// the previous order's radiance, plus, for w towards the ground, the ground's reflection
// T(y, y_g) (albedo / pi) E_{n-2}(y_g) of the irradiance of the order before. The incident
// light does not depend on the view direction, so it is gathered once per pair and
// convolved with the phase functions for every (mu, nu) texel by scattering_density.wgsl.
// Dispatch: (directions, mu_s, r).

struct IncidentFieldPass {
    // multiple-scattering table r, mu, mu_s, nu
    size: vec4<u32>,
    // irradiance width, height; unused x2
    tables: vec4<u32>,
    // directions over theta, over phi; unused x2
    directions: vec4<u32>,
}

@group(0) @binding(4) var<uniform> pass_params: IncidentFieldPass;
@group(0) @binding(5) var ground_irradiance: texture_2d<f32>;
// Per r texel: the directions (xyz) and their solid angles (w), sr: the horizon-graded
// sphere grid (quadrature::sphere_directions_horizon_graded), made on the CPU in f64 (the
// rows crowd at the horizon, where f32 acos / sin / cos would move them measurably).
@group(0) @binding(6) var<storage, read> directions: array<vec4<f32>>;
// Per (r, mu_s) pair: the incident light of every direction.
@group(0) @binding(7) var<storage, read_write> field_out: array<vec4<f32>>;
// Per mu_s texel: the sun (sin, 0, mu_s), made on the CPU in f64 (near the zenith f32's
// sqrt(1 - mu_s^2) would tilt it by 3.5e-4 rad).
@group(0) @binding(8) var<storage, read> suns: array<vec4<f32>>;

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = pass_params.size;
    let count = pass_params.directions.x * pass_params.directions.y;
    if id.x >= count || id.y >= size.z || id.z >= size.x { return; }
    // The pair's r and mu_s: those of its texel in the first mu row (as the CPU gathers).
    let p = scattering_texel_params(vec3<f32>(f32(id.y) + 0.5, 0.5, f32(id.z) + 0.5), size);
    // Its r texel coordinate (scattering_texel_params takes the ground row 1/100 inside).
    var gather_r_texel = f32(id.z) + 0.5;
    if id.z == 0u { gather_r_texel = 0.51; }
    let r = p.r;
    let w = directions[id.z * count + id.x].xyz;
    let s = suns[id.y].xyz;
    let hits_ground = ray_intersects_ground_h(r, p.h, w.z);
    let nu = dot(w, s);
    var uvwz = scattering_uvwz(r, p.h, w.z, s.z, nu, hits_ground, previous_order.size);
    if all(previous_order.size == size) {
        // The point is on a texel centre of the previous table in r and mu_s: read it there
        // exactly. Twilight mu_s texels differ by orders of magnitude, and the f32 mapping's
        // 1e-6 of a texel off the centre would mix in a percent of the neighbour.
        uvwz.y = (f32(id.y) + 0.5) / f32(size.z);
        uvwz.w = gather_r_texel / f32(size.x);
    }
    var l = previous_radiance_uvwz(uvwz, nu);
    if hits_ground {
        let d_ground = distance_to_bottom_boundary_h(r, p.h, w.z);
        let normal = (vec3<f32>(0.0, 0.0, r) + w * d_ground) / bottom_radius();
        let mu_s_ground = clamp(dot(normal, s), -1.0, 1.0);
        // Marched, as the CPU (solver::GROUND_RAY_MARCH; the constants are written from it
        // in precompute.rs): the table's quotient of two grazing values is ill-conditioned.
        let t = exp(-optical_depth_march(r, p.h, w.z, d_ground, GROUND_RAY_MIN_STEPS, GROUND_RAY_MAX_DTAU, GROUND_RAY_TAU_STOP));
        let e = sample_table_2d(ground_irradiance, pass_params.tables.xy, irradiance_uv(bottom_radius(), mu_s_ground, pass_params.tables.xy));
        l += t * atmosphere.ground_albedo / PI * e;
    }
    field_out[(id.z * size.z + id.y) * count + id.x] = l;
}
