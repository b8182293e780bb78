// The combined layout's f16 tables read with the adapter's linear filtering (binding 7): two
// trilinear samples in the nu slices around u_nu instead of 16 loads. Twin: Table4::lookup_all
// (the same taps; the adapter's filter weights may be quantised, to 1/256 of a texel on
// many GPUs). Where the tables are interpolated in their log along the altitude, the loads.
@group(0) @binding(7) var table_sampler: sampler;

fn lookup_combined(table: texture_3d<f32>, size: vec4<u32>, r: f32, alt: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool) -> vec4<f32> {
    let uvwz = scattering_uvwz(r, alt, mu, mu_s, nu, hits_ground, size);
    // The adapter's filter is linear in the altitude: a thin layer's log reads load by hand.
    if altitude_interpolation_in_log() {
        return lookup_scattering_uvwz(table, size, uvwz);
    }
    let ns = nu_slice(size, uvwz.x);
    let slice = f32(ns.slice);
    let n = f32(size.w);
    let a = textureSampleLevel(table, table_sampler, vec3<f32>((slice + uvwz.y) / n, uvwz.z, uvwz.w), 0.0);
    let b = textureSampleLevel(table, table_sampler, vec3<f32>((slice + 1.0 + uvwz.y) / n, uvwz.z, uvwz.w), 0.0);
    return mix(a, b, ns.t);
}
