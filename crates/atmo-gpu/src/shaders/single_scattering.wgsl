// Single scattering pass: for every texel of the 4D table (parameterisation::
// scattering_texel_params), E_sun ∫ T(x, y) T_sun(y) beta_R(y) dy and the same with beta_M,
// kept apart (the phase functions are applied when the table is read). The march is the
// CPU reference's (reference::march::march_all, the source summed by Simpson's rule on
// pairs of intervals, reference::march::SimpsonSums): nodes shared by the
// channels, steps min(d / n_min, max_dtau / max beta), channels whose transmittance fell
// below 1e-12 no longer counted, and the march ends when all have; the lit and shadowed
// parts of the ray are marched apart, so the sun's light is continuous on each.
// CPU reference: reference::solver::single_scattering_tables.

struct SingleScatteringPass {
    // table r, mu, mu_s, nu
    size: vec4<u32>,
    // transmittance width, height; least steps per ray; unused
    settings: vec4<u32>,
    // largest optical depth of a step
    max_step_optical_depth: vec4<f32>,
}

@group(0) @binding(1) var<uniform> pass_params: SingleScatteringPass;
@group(0) @binding(2) var transmittance_table: texture_2d<f32>;
@group(0) @binding(3) var rayleigh_out: texture_storage_3d<rgba32float, write>;
@group(0) @binding(4) var mie_out: texture_storage_3d<rgba32float, write>;

// One workgroup along nu and mu_s: its rays share (r, mu), so their marches take about as
// many steps (a SIMD group waits for its longest ray).
@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = pass_params.size;
    let extent = vec3<u32>(size.w * size.z, size.y, size.x);
    if any(id >= extent) { return; }
    let p = scattering_texel_params(vec3<f32>(id) + 0.5, size);
    var sums = array<vec4<f32>, 2>(vec4<f32>(0.0), vec4<f32>(0.0));
    // The lit and shadowed parts of the ray, marched apart (reference::solver::lit_segments).
    single_scattering_along_ray(transmittance_table, pass_params.settings.xy, p, pass_params.settings.z, pass_params.max_step_optical_depth.x, &sums);
    textureStore(rayleigh_out, id, atmosphere.solar_irradiance * sums[0]);
    textureStore(mie_out, id, atmosphere.solar_irradiance * sums[1]);
}
