// The precompute's reads of its 4D tables through the hardware's bilinear filter
// (GpuContext::filtered_precompute_reads; precompute.rs renames common.wgsl's
// lookup_scattering_uvwz_steep_in_log to *_loaded and appends this file): each of the four
// mu_s columns a read takes (two nu slices, two suns) one filtered sample, bilinear in mu and
// the altitude, where the loaded read takes four textureLoad taps. The same twin and, on an
// adapter that filters in f32, the same values (lavapipe: within 2e-6 relative,
// tests/tables.rs); an adapter with 8-bit filter weights is off by at most 1/512 of the
// difference between neighbouring texels. On lavapipe the multiple-scattering pass takes
// 0.52..0.60x the time. Not used where the tables are interpolated in their logarithm along
// the altitude (a fog, flag bit 3): a filter interpolates the values.

@group(1) @binding(0) var linear_sampler: sampler;

// Texel column x of the 3D texture (one mu_s of one nu slice) at the mu and altitude
// coordinates uvw.yz: slice_column's value, the filter's x weight 0 at the texel's centre.
fn filtered_slice_column(table: texture_3d<f32>, size: vec4<u32>, x: u32, uvw: vec3<f32>) -> vec4<f32> {
    return textureSampleLevel(table, linear_sampler, vec3<f32>((f32(x) + 0.5) / f32(size.z * size.w), uvw.y, uvw.z), 0.0);
}

fn lookup_scattering_uvwz_steep_in_log(table: texture_3d<f32>, size: vec4<u32>, uvwz: vec4<f32>) -> vec4<f32> {
    let n = nu_slice(size, uvwz.x);
    let a = slice_taps(size, n.slice, uvwz.yzw);
    let b = slice_taps(size, n.slice + 1u, uvwz.yzw);
    let lower = mix(filtered_slice_column(table, size, a.x0, uvwz.yzw), filtered_slice_column(table, size, b.x0, uvwz.yzw), n.t);
    let upper = mix(filtered_slice_column(table, size, a.x1, uvwz.yzw), filtered_slice_column(table, size, b.x1, uvwz.yzw), n.t);
    return between_suns(lower, upper, a.f.x, true);
}
