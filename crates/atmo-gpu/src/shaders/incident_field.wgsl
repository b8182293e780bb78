// Scattering density, first stage (reference::solver::Context::incident_field): the light
// L_in(r, w) arriving at every (r, mu_s) texel pair of the multiple-scattering table from
// every direction w of the horizon-graded sphere grid
// (quadrature::sphere_directions_horizon_graded):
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
// Per r texel: the directions (xyz) and their solid angles (w), sr.
@group(0) @binding(6) var<storage, read_write> directions_out: array<vec4<f32>>;
// Per (r, mu_s) pair: the incident light of every direction.
@group(0) @binding(7) var<storage, read_write> field_out: array<vec4<f32>>;

// Twin: quadrature::sphere_directions_horizon_graded. Direction k of theta_count x phi_count
// over the sphere, the sky band [0, theta_h] and the ground band [theta_h, pi] each with
// rows in proportion to their size (one at least), graded towards the horizon:
// theta = theta_h + (theta_end - theta_h) y^2 at y = (row + 1/2) / rows, each band's weights
// scaled to its exact solid angle 2 pi |cos theta_h - cos theta_end|; (x, y, z, solid angle).
fn split_sphere_direction(k: u32, theta_count: u32, phi_count: u32, horizon_theta: f32) -> vec4<f32> {
    let h = clamp(horizon_theta, 1e-6, PI - 1e-6);
    let rows_total = max(theta_count, 2u);
    let sky = clamp(u32(round(f32(theta_count) * h / PI)), 1u, rows_total - 1u);
    let j = k / phi_count;
    let i = k % phi_count;
    var rows = sky;
    var row = j;
    var theta_end = 0.0;
    if j >= sky {
        rows = rows_total - sky;
        row = j - sky;
        theta_end = PI;
    }
    let span = theta_end - h;
    // The band's midpoint sum of sin(theta) |dtheta/dy| / rows, for the normalisation.
    var sum = 0.0;
    for (var m = 0u; m < rows; m++) {
        let ym = (f32(m) + 0.5) / f32(rows);
        sum += sin(h + span * ym * ym) * ym;
    }
    let y = (f32(row) + 0.5) / f32(rows);
    let theta = h + span * y * y;
    let d_phi = 2.0 * PI / f32(phi_count);
    let exact = 2.0 * PI * abs(cos(h) - cos(theta_end));
    let st = sin(theta);
    let phi = (f32(i) + 0.5) * d_phi;
    return vec4<f32>(cos(phi) * st, sin(phi) * st, cos(theta), exact * st * y / (sum * f32(phi_count)));
}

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
    var horizon_mu = 0.0;
    if p.h > 0.0 { horizon_mu = -sqrt(p.h * (r + bottom_radius())) / r; }
    let dir = split_sphere_direction(id.x, pass_params.directions.x, pass_params.directions.y, acos(horizon_mu));
    if id.y == 0u { directions_out[id.z * count + id.x] = dir; }
    let w = dir.xyz;
    let s = sun_vector(p.mu_s);
    let hits_ground = ray_intersects_ground_h(r, p.h, w.z);
    let nu = dot(w, s);
    var uvwz = scattering_uvwz(r, p.h, w.z, p.mu_s, nu, hits_ground, previous_order.size);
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
