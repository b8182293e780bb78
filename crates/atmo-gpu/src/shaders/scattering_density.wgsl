// Scattering density, second stage (reference::solver::Context::convolve): for every texel
// of the multiple-scattering table, the incident light of its (r, mu_s) pair convolved with
// each phase function and normalised by the quadrature's own integral of it,
// I_i = sum P_i(v.w) L_in(w) dw / sum P_i(v.w) dw. The density is J = beta_R I_R + beta_M I_M,
// formed with the exact local coefficients where the multiple-scattering pass reads it.
// No Mie work without aerosols.

struct ScatteringDensityPass {
    // multiple-scattering table r, mu, mu_s, nu
    size: vec4<u32>,
    // directions per r texel; unused x3
    directions: vec4<u32>,
}

@group(0) @binding(1) var<uniform> pass_params: ScatteringDensityPass;
@group(0) @binding(2) var<storage, read> directions: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> field: array<vec4<f32>>;
@group(0) @binding(4) var rayleigh_out: texture_storage_3d<rgba32float, write>;
@group(0) @binding(5) var mie_out: texture_storage_3d<rgba32float, write>;
// Per texel: its view in the frame of its sun (geometry::view_vector of its parameters),
// made on the CPU in f64: near the zenith f32's sqrt(1 - mu^2) would tilt it by 3.5e-4 rad.
@group(0) @binding(6) var<storage, read> views: array<vec4<f32>>;

// ROWS (written before this file by precompute.rs, DENSITY_ROWS_PER_INVOCATION): the texels
// along mu one invocation convolves. They share their (r, mu_s) pair, so each direction's
// light and solid angle is loaded once for all of them: the loads, not the arithmetic, bound
// the loop on lavapipe. Each texel sums its directions in order, as the CPU twin does.
// Dispatch: (nu * mu_s, mu / ROWS, r).

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = pass_params.size;
    let extent = vec3<u32>(size.w * size.z, size.y, size.x);
    let first_row = id.y * ROWS;
    if id.x >= extent.x || first_row >= extent.y || id.z >= extent.z { return; }
    var v: array<vec3<f32>, ROWS>;
    for (var j = 0u; j < ROWS; j++) {
        // Rows past the table's last repeat its view; they are not stored.
        let row = min(first_row + j, extent.y - 1u);
        v[j] = views[(id.z * extent.y + row) * extent.x + id.x].xyz;
    }
    let count = pass_params.directions.x;
    let first_direction = id.z * count;
    let first_field = (id.z * size.z + id.x % size.z) * count;
    let has_mie = atmosphere.counts.x > 0u;
    let g = atmosphere.radii.w;
    var sum_r: array<vec4<f32>, ROWS>;
    var sum_m: array<vec4<f32>, ROWS>;
    var norm_r: array<f32, ROWS>;
    var norm_m: array<f32, ROWS>;
    for (var k = 0u; k < count; k++) {
        let dir = directions[first_direction + k];
        let l = field[first_field + k];
        for (var j = 0u; j < ROWS; j++) {
            let c = dot(v[j], dir.xyz);
            let pr = (1.0 + c * c) * dir.w;
            sum_r[j] += pr * l;
            norm_r[j] += pr;
            if has_mie {
                let x = max(1.0 + g * g - 2.0 * g * c, 1e-30);
                let pm = pr / (x * sqrt(x));
                sum_m[j] += pm * l;
                norm_m[j] += pm;
            }
        }
    }
    for (var j = 0u; j < ROWS; j++) {
        let row = first_row + j;
        if row >= extent.y { break; }
        let texel = vec3<u32>(id.x, row, id.z);
        textureStore(rayleigh_out, texel, sum_r[j] / norm_r[j]);
        var mie = vec4<f32>(0.0);
        if has_mie { mie = sum_m[j] / norm_m[j]; }
        textureStore(mie_out, texel, mie);
    }
}
