// The single-scattering pass's read of the sun's transmittance through the hardware's bilinear
// filter (GpuContext::filtered_precompute_reads; precompute.rs renames common.wgsl's
// transmittance_unoccluded_at_altitude to *_loaded and appends this file): one filtered
// sample where the loaded read takes four textureLoad taps. The same twin and, on an adapter
// that filters in f32, the same values (lavapipe: within 1e-6 relative, tests/tables.rs); an
// adapter with 8-bit filter weights is off by at most 1/512 of the difference between
// neighbouring texels. On lavapipe the pass takes 0.64..0.76x the time. Not used where the
// table is read in its optical depth (a fog, flag bit 2): a filter interpolates T, not ln T.

@group(1) @binding(0) var linear_sampler: sampler;

fn transmittance_unoccluded_at_altitude(table: texture_2d<f32>, size: vec2<u32>, h: f32, mu_s: f32) -> vec4<f32> {
    return textureSampleLevel(table, linear_sampler, transmittance_uv_at_altitude(h, mu_s, size), 0.0);
}
