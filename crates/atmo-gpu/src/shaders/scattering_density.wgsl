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

// One workgroup convolves one (r, mu_s) pair, each lane 8 texels along mu of one nu slice
// (two blocks of 4, a row a vector component), every lane the same direction at a time: the
// direction and its light are loaded once for the 8 rows, at addresses that come from the
// workgroup alone (a CPU adapter loads them once for all its SIMD lanes), and the rows'
// sums are vectors and matrices indexed by constants, not arrays (which a CPU adapter keeps
// in memory). On lavapipe, Earth's order-2 convolution at the default sizes took 2.9 s with
// workgroups of 4 x 4 x 4 texel blocks and array sums, 1.45 s with a workgroup a pair, and
// 0.55 s so: the same values to the bit. Each texel sums its directions in order, as the
// CPU twin does. Dispatch: (mu_s, r, 1) workgroups of WORKGROUP.

const WORKGROUP: u32 = 32u;
// The rows of one RowSums (a vector's components), and of a lane's group: main's two
// blocks, a and b.
const BLOCK_ROWS: u32 = 4u;
const ROWS: u32 = 2u * BLOCK_ROWS;

// The sums of 4 rows: Rayleigh and Mie light, column j for row j, and the phase functions'
// own sums, component j for row j.
struct RowSums {
    rayleigh: mat4x4<f32>,
    mie: mat4x4<f32>,
    rayleigh_norm: vec4<f32>,
    mie_norm: vec4<f32>,
}

// Adds direction dir (xyz, solid angle w) with light l to the sums of the 4 rows whose views
// are the columns of views.
fn add_direction(sums: ptr<function, RowSums>, views: mat4x3<f32>, dir: vec4<f32>, l: vec4<f32>, has_mie: bool, g: f32) {
    let c = dir.xyz * views;
    let pr = (1.0 + c * c) * dir.w;
    (*sums).rayleigh += mat4x4<f32>(pr.x * l, pr.y * l, pr.z * l, pr.w * l);
    (*sums).rayleigh_norm += pr;
    if has_mie {
        let x = max(1.0 + g * g - 2.0 * g * c, vec4<f32>(1e-30));
        let pm = pr / (x * sqrt(x));
        (*sums).mie += mat4x4<f32>(pm.x * l, pm.y * l, pm.z * l, pm.w * l);
        (*sums).mie_norm += pm;
    }
}

// The views of rows first_row.. first_row + 3 of column x (rows past the table's last repeat
// its view; they are not stored).
fn row_views(r_texel: u32, first_row: u32, x: u32, extent: vec3<u32>) -> mat4x3<f32> {
    var m: mat4x3<f32>;
    m[0] = views[(r_texel * extent.y + min(first_row, extent.y - 1u)) * extent.x + x].xyz;
    m[1] = views[(r_texel * extent.y + min(first_row + 1u, extent.y - 1u)) * extent.x + x].xyz;
    m[2] = views[(r_texel * extent.y + min(first_row + 2u, extent.y - 1u)) * extent.x + x].xyz;
    m[3] = views[(r_texel * extent.y + min(first_row + 3u, extent.y - 1u)) * extent.x + x].xyz;
    return m;
}

// Stores the 4 rows of sums from first_row on (those inside the table).
fn store_rows(sums: RowSums, first_row: u32, x: u32, r_texel: u32, rows: u32, has_mie: bool) {
    for (var j = 0u; j < BLOCK_ROWS; j++) {
        let row = first_row + j;
        if row >= rows { break; }
        let texel = vec3<u32>(x, row, r_texel);
        textureStore(rayleigh_out, texel, sums.rayleigh[j] / sums.rayleigh_norm[j]);
        var mie = vec4<f32>(0.0);
        if has_mie { mie = sums.mie[j] / sums.mie_norm[j]; }
        textureStore(mie_out, texel, mie);
    }
}

@compute @workgroup_size(WORKGROUP, 1, 1)
fn main(@builtin(workgroup_id) pair: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let size = pass_params.size;
    let extent = vec3<u32>(size.w * size.z, size.y, size.x);
    let mu_s_texel = pair.x;
    let r_texel = pair.y;
    if mu_s_texel >= size.z || r_texel >= size.x { return; }
    let row_groups = (size.y + ROWS - 1u) / ROWS;
    let groups = row_groups * size.w;
    let count = pass_params.directions.x;
    let first_direction = r_texel * count;
    let first_field = (r_texel * size.z + mu_s_texel) * count;
    let has_mie = atmosphere.counts.x > 0u;
    let g = atmosphere.radii.w;
    // As many rounds for every lane (uniform control flow, so the loads stay shared); a lane
    // past the last group repeats the last one and stores nothing.
    for (var base = 0u; base < groups; base += WORKGROUP) {
        let group = min(base + lane, groups - 1u);
        let x = (group % size.w) * size.z + mu_s_texel;
        let first_row = (group / size.w) * ROWS;
        let views_a = row_views(r_texel, first_row, x, extent);
        let views_b = row_views(r_texel, first_row + BLOCK_ROWS, x, extent);
        var a = RowSums(mat4x4<f32>(), mat4x4<f32>(), vec4<f32>(0.0), vec4<f32>(0.0));
        var b = a;
        for (var k = 0u; k < count; k++) {
            let dir = directions[first_direction + k];
            let l = field[first_field + k];
            add_direction(&a, views_a, dir, l, has_mie, g);
            add_direction(&b, views_b, dir, l, has_mie, g);
        }
        if base + lane < groups {
            store_rows(a, first_row, x, r_texel, extent.y, has_mie);
            store_rows(b, first_row + BLOCK_ROWS, x, r_texel, extent.y, has_mie);
        }
    }
}
