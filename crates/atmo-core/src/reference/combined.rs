//! The combined scattering table of Bruneton 2017 (`COMBINED_SCATTERING_TEXTURES`): one 4D
//! table that a renderer reads once a sample instead of three, a quarter of the memory of
//! the separate Rayleigh, Mie and multiple-scattering tables.
//!
//! Texel by texel, for `n <= 3` wavelengths `c`:
//!
//! ```text
//! C_c = S_R,c + L_ms,c / P_R(nu_k)      (c < n)      C_3 = S_M,0
//! ```
//!
//! with `S_R`, `S_M` single scattering without phase, `L_ms` all orders >= 2 (phase
//! included) read at the texel's parameters, and `nu_k` the texel's `nu` slice
//! ([`slice_nu`]). The renderer multiplies the first channels by `P_R(nu)`, which gives back
//! `P_R S_R + L_ms` exactly on the slices and within 0.3% of the noon sky between them. Mie's other
//! wavelengths come from a small colour table `M` (Mie single scattering resampled at a
//! coarser size, its colour being smooth):
//!
//! ```text
//! S_M,c ≈ C_3 M_c / M_0
//! ```
//!
//! exact at the colour table's texels. (Bruneton 2017 instead scales Rayleigh's colour,
//! `S_M,c ≈ C_c (C_3 / C_0) (β_M,c β_R,0) / (β_R,c β_M,0)`, which needs no second table but is
//! wrong by up to 4% of the sky's radiance around the sun, measured: Rayleigh, mixed with the
//! orders 2+, is not attenuated like Mie's low layer.)

use super::solver::at_texel_centres;
use super::table::{SunAxisRead, Table4};
use crate::geometry::Radii;
use crate::parameterisation::{
    ScatteringAxes, ScatteringParams, ScatteringTableSize, nu_axis_unit, nu_from_axis_unit, scattering_texel_params,
    scattering_texel_uvwz, scattering_uvw_in_table,
};
use crate::phase::rayleigh_phase;

/// Values a combined texel holds: up to three wavelengths, then Mie's first.
pub const COMBINED_CHANNELS: usize = 4;

/// One combined texel from the single-scattering values `rayleigh[c]`, Mie's first value
/// `mie_first` and the multiple scattering `multiple[c]` at a texel whose scattering angle
/// cosine is `nu`.
pub fn combined_texel(rayleigh: &[f64], mie_first: f64, multiple: &[f64], nu: f64) -> [f64; COMBINED_CHANNELS] {
    let mut out = [0.0; COMBINED_CHANNELS];
    let pr = rayleigh_phase(nu);
    for (c, o) in out.iter_mut().take(rayleigh.len().min(3)).enumerate() {
        *o = rayleigh[c] + multiple[c] / pr;
    }
    out[3] = mie_first;
    out
}

/// Mie single scattering (no phase) rebuilt from a combined value `combined` and the colour
/// table's value `colour` at the same parameters: `S_M,c = C_3 M_c / M_0`, 0 where `M_0 = 0`.
pub fn mie_from_combined(combined: &[f64; COMBINED_CHANNELS], colour: &[f64], out: &mut [f64]) {
    let ratio = if colour[0] > 0.0 { combined[3] / colour[0] } else { 0.0 };
    for (o, m) in out.iter_mut().zip(colour).take(3) {
        *o = ratio * m;
    }
}

/// `table` read at the texels of a table of `size` (`read_in`; a resampling: the Mie colour
/// table is single Mie scattering resampled this way).
pub fn resampled_table(radii: &Radii, axes: ScatteringAxes, table: &Table4, size: ScatteringTableSize) -> Table4 {
    let mut out = Table4::zeros(size, table.channels);
    let n = table.channels;
    for (k, (p, uvwz)) in texel_params_and_uvwz(radii, size, axes).iter().enumerate() {
        let uvwz = read_in(axes, size, table.size, p, *uvwz);
        table.lookup_all_at_with(axes, uvwz, SunAxisRead::SteepInLog, &mut out.data[k * n..(k + 1) * n]);
    }
    out
}

/// Each texel's parameters and its coordinates, in table order.
pub(crate) fn texel_params_and_uvwz(
    radii: &Radii,
    size: ScatteringTableSize,
    axes: ScatteringAxes,
) -> Vec<(ScatteringParams, [f64; 4])> {
    at_texel_centres(size, |centre| {
        (scattering_texel_params(radii, size, axes, centre), scattering_texel_uvwz(size, centre))
    })
}

/// Where a texel of a table of size `size` (parameters `p`, coordinates `uvwz`) reads a table
/// of size `other` with the same axes: its own `mu_s`, `mu` and altitude coordinates moved
/// to `other`'s texel centres ([`scattering_uvw_in_table`]; through its parameters in f32,
/// ground rays from the top boundary, where the `mu` axis is steep, read 2e-3 off) and the
/// `nu` coordinate of its parameters (a `nu` clamped to what the view and the sun allow).
pub(crate) fn read_in(
    axes: ScatteringAxes,
    size: ScatteringTableSize,
    other: ScatteringTableSize,
    p: &ScatteringParams,
    uvwz: [f64; 4],
) -> [f64; 4] {
    let [u_mu_s, u_mu, u_r] = scattering_uvw_in_table(size, other, uvwz);
    [nu_axis_unit(axes, p.mu, p.mu_s, p.nu), u_mu_s, u_mu, u_r]
}

/// The cosine `nu_k` of the `nu` slice of texel `k` (x fastest) of a table of `size` whose
/// texel has the cosines `mu` and `mu_s`, on the table's `nu` axis
/// ([`crate::parameterisation::nu_from_axis_unit`] at `x = i / (N_nu - 1)` of slice `i`),
/// before the texel parameters clamp it to the range `(mu, mu_s)` allow: the one the
/// combined texel divides by.
///
/// On Bruneton's axis that is `nu_k = -1 + 2 i / (N_nu - 1)`. (Dividing by the Rayleigh
/// phase at the clamped `nu` would mismatch the `P_R(nu)` the renderer multiplies by for
/// every neighbour clamped differently: 4% of the noon sky, measured.) On the axis over each
/// `(mu, mu_s)`'s own range (a fog's) it is `mu mu_s + s (2 i / (N_nu - 1) - 1)`, inside the
/// range: dividing by Bruneton's `nu_k` there instead left the fog's orders 2+ off by the
/// ratio of two Rayleigh phases (the sky 15..25% RMS off the reference, measured).
pub fn slice_nu(axes: ScatteringAxes, size: ScatteringTableSize, k: usize, mu: f64, mu_s: f64) -> f64 {
    let nu_index = (k % (size.nu * size.mu_s) as usize) / size.mu_s as usize;
    nu_from_axis_unit(axes, mu, mu_s, nu_index as f64 / (size.nu.max(2) - 1) as f64)
}

/// The combined table at the single-scattering tables' size, the multiple scattering read at
/// each texel (its table may be coarser; `read_in`).
pub fn combined_scattering_table(
    radii: &Radii,
    axes: ScatteringAxes,
    single_rayleigh: &Table4,
    single_mie: Option<&Table4>,
    multiple: &Table4,
) -> Table4 {
    let n = single_rayleigh.channels.min(3);
    let size = single_rayleigh.size;
    let mut table = Table4::zeros(size, COMBINED_CHANNELS);
    let mut ms = vec![0.0; multiple.channels];
    for (k, (p, uvwz)) in texel_params_and_uvwz(radii, size, axes).iter().enumerate() {
        multiple.lookup_all_at_with(
            axes,
            read_in(axes, size, multiple.size, p, *uvwz),
            SunAxisRead::SteepInLog,
            &mut ms,
        );
        let base = k * single_rayleigh.channels;
        let rayleigh = &single_rayleigh.data[base..base + n];
        let mie_first = single_mie.map_or(0.0, |m| m.data[k * m.channels]);
        let texel = combined_texel(rayleigh, mie_first, &ms, slice_nu(axes, size, k, p.mu, p.mu_s));
        table.data[k * COMBINED_CHANNELS..(k + 1) * COMBINED_CHANNELS].copy_from_slice(&texel);
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::solver::texel_params;

    #[test]
    fn texel_gives_back_the_phased_sum_exactly() {
        let (r, m, nu) = ([0.1, 0.2, 0.3], [0.01, 0.02, 0.03], 0.3);
        let t = combined_texel(&r, 0.5, &m, nu);
        for c in 0..3 {
            let phased = rayleigh_phase(nu) * t[c];
            assert!((phased - (rayleigh_phase(nu) * r[c] + m[c])).abs() < 1e-15);
        }
        assert_eq!(t[3], 0.5);
    }

    #[test]
    fn mie_rebuilt_exactly_where_the_colour_table_holds_the_same_light() {
        let s_m = [0.04, 0.05, 0.07];
        let t = combined_texel(&[0.1, 0.2, 0.3], s_m[0], &[0.0; 3], 0.0);
        let mut out = [0.0; 3];
        // A colour table holding the same light at any scale.
        mie_from_combined(&t, &s_m.map(|v| 3.0 * v), &mut out);
        for c in 0..3 {
            assert!((out[c] / s_m[c] - 1.0).abs() < 1e-12, "{c}: {} vs {}", out[c], s_m[c]);
        }
    }

    #[test]
    fn resampling_at_the_same_size_gives_the_table_back() {
        let radii = Radii { bottom_m: 6_360_000.0, top_m: 6_420_000.0 };
        let size = ScatteringTableSize { r: 4, mu: 8, mu_s: 4, nu: 2 };
        // Varying along mu only: the texel parameters' 1/100-texel shift of degenerate r rows
        // and their clamped nu leave such a table unchanged, so the mapping round trip shows.
        let mut table = Table4::zeros(size, 1);
        let [w, h, _] = size.extent_3d();
        for (k, v) in table.data.iter_mut().enumerate() {
            *v = 1.0 + ((k / w as usize) % h as usize) as f64;
        }
        let back = resampled_table(&radii, ScatteringAxes::uniform(-0.2), &table, size);
        // Neighbouring texels differ by 1: within 1e-3 of a texel.
        for (a, b) in back.data.iter().zip(&table.data) {
            assert!((a - b).abs() < 1e-3, "{a} vs {b}");
        }
    }

    #[test]
    fn the_slice_nu_is_the_one_the_renderer_multiplies_by_on_either_axis() {
        let radii = Radii { bottom_m: 6_360_000.0, top_m: 6_420_000.0 };
        let size = ScatteringTableSize { r: 4, mu: 8, mu_s: 4, nu: 4 };
        // Bruneton's axis: the grid's nu, -1 + 2 i / (N - 1), whatever the texel's range.
        let bruneton = ScatteringAxes::uniform(-0.2);
        for (k, p) in texel_params(&radii, size, bruneton).iter().enumerate() {
            let i = (k % 16) / 4;
            assert_eq!(slice_nu(bruneton, size, k, p.mu, p.mu_s), -1.0 + 2.0 * i as f64 / 3.0);
        }
        // The axis over each (mu, mu_s)'s range: the texel's own nu (inside its range, so
        // unclamped), which the renderer's P_R(nu) then meets exactly at the texel; it
        // differs from the grid's in most texels.
        let in_range = ScatteringAxes { nu_axis_in_range: true, ..bruneton };
        let mut differ = 0;
        for (k, p) in texel_params(&radii, size, in_range).iter().enumerate() {
            let nu = slice_nu(in_range, size, k, p.mu, p.mu_s);
            assert!((nu - p.nu).abs() < 1e-12, "texel {k}: {nu} vs {}", p.nu);
            differ += usize::from((nu - slice_nu(bruneton, size, k, p.mu, p.mu_s)).abs() > 1e-3);
        }
        assert!(differ > texel_params(&radii, size, in_range).len() / 2, "{differ}");
    }

    #[test]
    fn no_mie_light_gives_no_mie_and_no_nan() {
        let mut out = [1.0; 3];
        mie_from_combined(&[0.0, 0.0, 0.0, 0.2], &[0.0, 0.0, 0.0], &mut out);
        assert_eq!(out, [0.0; 3]);
    }
}
