//! Generated heightmaps with known properties, for tests, benchmarks and examples
//! (no third-party data of unclear licence): fractal relief, a ridge with an analytic
//! shadow, terraces with vertical cliffs.

use crate::heightmap::{GeoReference, Heightmap, Spacing};

/// A well-mixed 64-bit hash of a lattice point and a seed (SplitMix64 finaliser).
fn hash(x: i64, y: i64, seed: u64) -> u64 {
    let mut z = (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F) ^ seed;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Value noise in [-1, 1]: random values on the integer lattice, blended by the quintic
/// fade `6t⁵ − 15t⁴ + 10t³` (continuous slope).
fn value_noise(x: f64, y: f64, seed: u64) -> f64 {
    let (x0, y0) = (x.floor(), y.floor());
    let (tx, ty) = (x - x0, y - y0);
    let fade = |t: f64| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let (fx, fy) = (fade(tx), fade(ty));
    let v =
        |dx: i64, dy: i64| (hash(x0 as i64 + dx, y0 as i64 + dy, seed) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
    let top = v(0, 0) + fx * (v(1, 0) - v(0, 0));
    let bottom = v(0, 1) + fx * (v(1, 1) - v(0, 1));
    top + fy * (bottom - top)
}

/// Fractal (fBm) heights, m: `Σₖ aᵏ noise(2ᵏ x / λ)` over `octaves`, with persistence
/// `a = 0.5`, the largest feature `wavelength_samples` samples wide, scaled so the relief
/// spans about `relief_m`; heights start at 0 m.
pub fn fractal_heights(
    width: usize,
    height: usize,
    relief_m: f64,
    wavelength_samples: f64,
    octaves: u32,
    seed: u64,
) -> Vec<f32> {
    let mut out = Vec::with_capacity(width * height);
    for j in 0..height {
        for i in 0..width {
            let (mut sum, mut amp, mut freq) = (0.0, 1.0, 1.0 / wavelength_samples);
            for k in 0..octaves {
                sum += amp * value_noise(i as f64 * freq, j as f64 * freq, seed.wrapping_add(k as u64));
                amp *= 0.5;
                freq *= 2.0;
            }
            out.push(sum);
        }
    }
    let (lo, hi) = out.iter().fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let scale = if hi > lo { relief_m / (hi - lo) } else { 0.0 };
    out.into_iter().map(|v| ((v - lo) * scale) as f32).collect()
}

/// A fractal heightmap at `spacing_m` (see [`fractal_heights`]; 6 octaves, largest
/// features a quarter of the map wide).
pub fn fractal(width: usize, height: usize, spacing_m: f64, relief_m: f64, seed: u64) -> Heightmap {
    let heights = fractal_heights(width, height, relief_m, width.max(height) as f64 / 4.0, 6, seed);
    Heightmap::from_samples(width, height, heights, metres(spacing_m)).expect("generated heights are valid")
}

/// A straight north-south ridge of triangular cross-section on flat ground at 0 m: crest
/// `crest_height_m` high at column `crest_column`, falling linearly to 0 m at
/// `half_width_m` either side.
pub fn ridge(
    width: usize,
    height: usize,
    spacing_m: f64,
    crest_column: usize,
    crest_height_m: f64,
    half_width_m: f64,
) -> Heightmap {
    let heights = (0..height)
        .flat_map(|_| 0..width)
        .map(|i| {
            let dx = (i as f64 - crest_column as f64).abs() * spacing_m;
            (crest_height_m * (1.0 - dx / half_width_m)).max(0.0) as f32
        })
        .collect();
    Heightmap::from_samples(width, height, heights, metres(spacing_m)).expect("generated heights are valid")
}

/// Terraces: fractal relief plus `step_m` metres every `step_every` columns, so the map has
/// vertical cliffs of at least `step_m` between neighbouring samples.
pub fn cliffs(
    width: usize,
    height: usize,
    spacing_m: f64,
    relief_m: f64,
    step_m: f64,
    step_every: usize,
    seed: u64,
) -> Heightmap {
    let mut heights = fractal_heights(width, height, relief_m, width.max(height) as f64 / 4.0, 6, seed);
    for (k, h) in heights.iter_mut().enumerate() {
        *h += ((k % width) / step_every) as f32 * step_m as f32;
    }
    Heightmap::from_samples(width, height, heights, metres(spacing_m)).expect("generated heights are valid")
}

fn metres(spacing_m: f64) -> GeoReference {
    GeoReference { latitude_deg: 45.0, longitude_deg: 6.0, spacing: Spacing::Metres(spacing_m) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fractal_spans_the_relief_and_is_seeded() {
        let a = fractal_heights(65, 33, 500.0, 16.0, 6, 1);
        let (lo, hi) = a.iter().fold((f32::MAX, f32::MIN), |(l, h), &v| (l.min(v), h.max(v)));
        assert!(lo.abs() < 1e-3 && (hi - 500.0).abs() < 1e-2);
        assert_eq!(a, fractal_heights(65, 33, 500.0, 16.0, 6, 1));
        assert_ne!(a, fractal_heights(65, 33, 500.0, 16.0, 6, 2));
    }

    #[test]
    fn value_noise_is_continuous_and_bounded() {
        for k in 0..1000 {
            let x = k as f64 * 0.0137;
            let (a, b) = (value_noise(x, 0.3, 7), value_noise(x + 1e-6, 0.3, 7));
            assert!(a.abs() <= 1.0 && (a - b).abs() < 1e-4);
        }
    }

    #[test]
    fn ridge_and_cliffs_have_their_shapes() {
        let r = ridge(101, 3, 10.0, 50, 100.0, 200.0);
        assert_eq!(r.height_m(50, 1), 100.0);
        assert_eq!(r.height_m(40, 1), 50.0);
        assert_eq!(r.height_m(0, 1), 0.0);
        let c = cliffs(64, 8, 10.0, 5.0, 50.0, 16, 3);
        assert!(c.height_m(16, 0) - c.height_m(15, 0) > 40.0);
    }
}
