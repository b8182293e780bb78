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

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = pass_params.size;
    let extent = vec3<u32>(size.w * size.z, size.y, size.x);
    if any(id >= extent) { return; }
    let v = views[(id.z * extent.y + id.y) * extent.x + id.x].xyz;
    let count = pass_params.directions.x;
    let first_direction = id.z * count;
    let first_field = (id.z * size.z + id.x % size.z) * count;
    let has_mie = atmosphere.counts.x > 0u;
    let g = atmosphere.radii.w;
    var sum_r = vec4<f32>(0.0);
    var sum_m = vec4<f32>(0.0);
    var norm_r = 0.0;
    var norm_m = 0.0;
    for (var k = 0u; k < count; k++) {
        let dir = directions[first_direction + k];
        let l = field[first_field + k];
        let c = dot(v, dir.xyz);
        let pr = (1.0 + c * c) * dir.w;
        sum_r += pr * l;
        norm_r += pr;
        if has_mie {
            let x = max(1.0 + g * g - 2.0 * g * c, 1e-30);
            let pm = pr / (x * sqrt(x));
            sum_m += pm * l;
            norm_m += pm;
        }
    }
    textureStore(rayleigh_out, id, sum_r / norm_r);
    var mie = vec4<f32>(0.0);
    if has_mie { mie = sum_m / norm_m; }
    textureStore(mie_out, id, mie);
}
