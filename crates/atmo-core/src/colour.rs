//! From spectral radiance to what people see: CIE XYZ, luminance and linear sRGB.
//!
//! A spectrum known at a few wavelengths `λ_i` is turned into a continuous one,
//! `L(λ) = Σ_i h_i(λ) L_i s(λ)/s(λ_i)`, where `h_i` are the piecewise-linear "hat" functions
//! of the samples (constant beyond the ends) and `s` is a spectral shape (1 for the plain
//! interpolation; the solar spectrum times `λ^p` for the fast 3-wavelength path, after
//! Bruneton 2017). Then
//!
//! `X = K_m ∫ L(λ) x̄(λ) dλ`, `Y = K_m ∫ L(λ) ȳ(λ) dλ`, `Z = K_m ∫ L(λ) z̄(λ) dλ`,
//!
//! with the CIE 1931 2-degree observer and `K_m = 683 lm/W`, so that `Y` is the luminance
//! in cd/m^2 when `L` is in W/(m^2 sr nm). Linear sRGB is `M · XYZ` with the IEC 61966-2-1
//! matrix (D65 white), in the same cd/m^2 scale.

use crate::spectrum::{TabulatedSpectrum, solar_irradiance_band};
use std::sync::OnceLock;

/// Maximum luminous efficacy of radiation at 555 nm, in lm/W (the `K_m` of photometry).
pub const LUMINOUS_EFFICACY_LM_PER_W: f64 = 683.0;

/// The CIE 1931 2-degree colour matching functions, 1 nm steps, 360..830 nm.
#[derive(Debug, Clone)]
pub struct ColourMatchingFunctions {
    /// x̄(λ).
    pub x: TabulatedSpectrum,
    /// ȳ(λ), the photopic luminous efficiency.
    pub y: TabulatedSpectrum,
    /// z̄(λ).
    pub z: TabulatedSpectrum,
}

impl ColourMatchingFunctions {
    /// `[x̄, ȳ, z̄]` at `wavelength_nm` (zero outside 360..830 nm).
    pub fn at(&self, wavelength_nm: f64) -> [f64; 3] {
        [self.x.sample(wavelength_nm), self.y.sample(wavelength_nm), self.z.sample(wavelength_nm)]
    }
}

/// The CIE 1931 2-degree standard observer (colour-science 0.4.7's 1 nm tabulation).
pub fn cie1931() -> &'static ColourMatchingFunctions {
    static TABLE: OnceLock<ColourMatchingFunctions> = OnceLock::new();
    TABLE.get_or_init(|| {
        let text = include_str!("../data/cie1931_2deg_cmf_1nm.csv");
        ColourMatchingFunctions {
            x: TabulatedSpectrum::from_csv(text, 0),
            y: TabulatedSpectrum::from_csv(text, 1),
            z: TabulatedSpectrum::from_csv(text, 2),
        }
    })
}

/// How the spectrum is reconstructed between the sampled wavelengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpectralShape {
    /// Piecewise-linear between samples: right for many wavelengths (15, 48).
    Linear,
    /// Piecewise-linear in `L(λ) / (S(λ) λ^p)`, with `S` the solar spectrum: exact when the
    /// radiance is the sun's spectrum times a power law, as sky light nearly is (`p` = -4 for
    /// pure Rayleigh sky, 0 for direct and Mie-dominated light). The approximate
    /// 3-wavelength conversion of the fast path.
    SolarPowerLaw {
        /// The exponent `p`.
        exponent: f64,
    },
}

/// A linear map from radiance sampled at a set of wavelengths to CIE XYZ (cd/m^2).
#[derive(Debug, Clone, PartialEq)]
pub struct SpectralToColour {
    /// The sampled wavelengths, in nm, in the order radiances are given.
    pub wavelengths_nm: Vec<f64>,
    /// For each wavelength, its contribution `[X, Y, Z]` per W/(m^2 sr nm) of radiance.
    pub weights_xyz: Vec<[f64; 3]>,
}

impl SpectralToColour {
    /// Builds the map for `wavelengths_nm` (any order, distinct) with a reconstruction shape.
    pub fn new(wavelengths_nm: &[f64], shape: SpectralShape) -> Self {
        let cmf = cie1931();
        let n = wavelengths_nm.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| wavelengths_nm[a].total_cmp(&wavelengths_nm[b]));
        let sorted: Vec<f64> = order.iter().map(|&i| wavelengths_nm[i]).collect();
        let shape_at = |l: f64| match shape {
            SpectralShape::Linear => 1.0,
            SpectralShape::SolarPowerLaw { exponent } => solar_irradiance_band(l, 10.0) * l.powf(exponent),
        };
        let shape_at_samples: Vec<f64> = sorted.iter().map(|&l| shape_at(l)).collect();
        let mut weights_sorted = vec![[0.0; 3]; n];
        if n > 0 {
            for (k, &l) in cmf.x.wavelengths_nm.iter().enumerate() {
                let bar = [cmf.x.values[k], cmf.y.values[k], cmf.z.values[k]];
                let s = shape_at(l);
                for (i, h) in hat_weights(&sorted, l) {
                    for c in 0..3 {
                        // 1 nm table: the integral is the sum.
                        weights_sorted[i][c] += LUMINOUS_EFFICACY_LM_PER_W * h * s / shape_at_samples[i] * bar[c];
                    }
                }
            }
        }
        let mut weights_xyz = vec![[0.0; 3]; n];
        for (k, &i) in order.iter().enumerate() {
            weights_xyz[i] = weights_sorted[k];
        }
        Self { wavelengths_nm: wavelengths_nm.to_vec(), weights_xyz }
    }

    /// The map atmo uses for sky radiance at `wavelengths_nm`: with 3 wavelengths the spectrum
    /// between them is taken as the sun's times `λ^-4` (a Rayleigh sky,
    /// [`SpectralShape::SolarPowerLaw`]), otherwise piecewise linear.
    pub fn for_sky(wavelengths_nm: &[f64]) -> Self {
        let shape = if wavelengths_nm.len() == 3 {
            SpectralShape::SolarPowerLaw { exponent: -4.0 }
        } else {
            SpectralShape::Linear
        };
        Self::new(wavelengths_nm, shape)
    }

    /// CIE XYZ of a radiance spectrum (W/(m^2 sr nm) per wavelength); Y is in cd/m^2.
    pub fn xyz(&self, radiance: &[f64]) -> [f64; 3] {
        let mut xyz = [0.0; 3];
        for (w, &l) in self.weights_xyz.iter().zip(radiance) {
            for c in 0..3 {
                xyz[c] += w[c] * l;
            }
        }
        xyz
    }

    /// Luminance in cd/m^2 of a radiance spectrum.
    pub fn luminance_cd_m2(&self, radiance: &[f64]) -> f64 {
        self.xyz(radiance)[1]
    }

    /// Linear sRGB (D65 white) of a radiance spectrum, scaled so that white of luminance
    /// `Y` cd/m^2 is `(Y, Y, Y)`.
    pub fn srgb_linear(&self, radiance: &[f64]) -> [f64; 3] {
        xyz_to_linear_srgb(self.xyz(radiance))
    }

    /// For each wavelength, its contribution to linear sRGB per W/(m^2 sr nm) of radiance
    /// (`xyz_to_linear_srgb` of its XYZ weights; the map is linear, so
    /// `srgb_linear(L) = sum_i L_i weights_srgb_linear()[i]`): how the spectral precompute
    /// sums groups of wavelengths into one colour table.
    pub fn weights_srgb_linear(&self) -> Vec<[f64; 3]> {
        self.weights_xyz.iter().map(|&w| xyz_to_linear_srgb(w)).collect()
    }
}

/// The hat-function weights of the samples around `l`: `(index, weight)` pairs that sum to 1,
/// linear between neighbours and constant beyond the ends.
fn hat_weights(sorted: &[f64], l: f64) -> Vec<(usize, f64)> {
    let n = sorted.len();
    if n == 1 || l <= sorted[0] {
        return vec![(0, 1.0)];
    }
    if l >= sorted[n - 1] {
        return vec![(n - 1, 1.0)];
    }
    let i = sorted.partition_point(|&x| x <= l).clamp(1, n - 1);
    let t = (l - sorted[i - 1]) / (sorted[i] - sorted[i - 1]);
    vec![(i - 1, 1.0 - t), (i, t)]
}

/// CIE XYZ to linear sRGB (IEC 61966-2-1, D65 white point).
pub fn xyz_to_linear_srgb(xyz: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = xyz;
    [
        3.2404542 * x - 1.5371385 * y - 0.4985314 * z,
        -0.9692660 * x + 1.8760108 * y + 0.0415560 * z,
        0.0556434 * x - 0.2040259 * y + 1.0572252 * z,
    ]
}

/// Chromaticity `(x, y) = (X, Y) / (X + Y + Z)`.
pub fn chromaticity(xyz: [f64; 3]) -> (f64, f64) {
    let s = xyz[0] + xyz[1] + xyz[2];
    (xyz[0] / s, xyz[1] / s)
}

/// The sRGB transfer function: linear `[0, 1]` to the encoded value stored in an 8-bit PNG.
pub fn srgb_encode(linear: f64) -> f64 {
    let v = if linear.is_nan() { 0.0 } else { linear.clamp(0.0, 1.0) };
    if v <= 0.0031308 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::{illuminant_d65, rgb_wavelengths, spectral_wavelengths};

    fn integrate_xyz(spectrum: impl Fn(f64) -> f64) -> [f64; 3] {
        let cmf = cie1931();
        let mut xyz = [0.0; 3];
        for l in 360..=830 {
            let bar = cmf.at(l as f64);
            for c in 0..3 {
                xyz[c] += LUMINOUS_EFFICACY_LM_PER_W * spectrum(l as f64) * bar[c];
            }
        }
        xyz
    }

    #[test]
    fn cmf_peaks_where_the_cie_says() {
        let cmf = cie1931();
        assert!((cmf.at(555.0)[1] - 1.0).abs() < 2e-3);
        assert_eq!(cmf.at(900.0), [0.0; 3]);
    }

    #[test]
    fn d65_integrates_to_the_srgb_white_point() {
        let d65 = illuminant_d65();
        let (x, y) = chromaticity(integrate_xyz(|l| d65.sample(l)));
        assert!((x - 0.3127).abs() < 1e-3 && (y - 0.3290).abs() < 1e-3, "({x}, {y})");
        // D65 in linear sRGB is grey.
        let rgb = xyz_to_linear_srgb(integrate_xyz(|l| d65.sample(l)));
        assert!((rgb[0] / rgb[1] - 1.0).abs() < 5e-3 && (rgb[2] / rgb[1] - 1.0).abs() < 5e-3, "{rgb:?}");
    }

    #[test]
    fn hat_weights_sum_to_one() {
        let s = [400.0, 500.0, 600.0];
        for l in [300.0, 400.0, 450.0, 599.0, 700.0] {
            let w: f64 = hat_weights(&s, l).iter().map(|p| p.1).sum();
            assert!((w - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn spectral_map_is_exact_for_piecewise_linear_spectra() {
        // A spectrum linear in λ is reproduced exactly by 48 samples.
        let w = spectral_wavelengths(48);
        let f = |l: f64| 0.5 + 0.001 * (l - 360.0);
        let map = SpectralToColour::new(&w, SpectralShape::Linear);
        let radiance: Vec<f64> = w.iter().map(|&l| f(l)).collect();
        let got = map.xyz(&radiance);
        let want = integrate_xyz(f);
        for c in 0..3 {
            assert!((got[c] / want[c] - 1.0).abs() < 1e-12, "{got:?} {want:?}");
        }
        assert_eq!(map.luminance_cd_m2(&radiance), got[1]);
        assert_eq!(map.srgb_linear(&radiance), xyz_to_linear_srgb(got));
    }

    #[test]
    fn srgb_weights_sum_like_the_map() {
        let w = crate::spectrum::spectral_wavelengths(15);
        let map = SpectralToColour::new(&w, SpectralShape::Linear);
        let radiance: Vec<f64> = w.iter().map(|l| 1e-3 * (l / 500.0).powi(-4) + 2e-4 * (l / 600.0)).collect();
        let weights = map.weights_srgb_linear();
        let mut summed = [0.0; 3];
        for (wi, l) in weights.iter().zip(&radiance) {
            for c in 0..3 {
                summed[c] += wi[c] * l;
            }
        }
        let direct = map.srgb_linear(&radiance);
        for c in 0..3 {
            assert!((summed[c] - direct[c]).abs() <= 1e-12 * direct[c].abs().max(1.0), "{summed:?} {direct:?}");
        }
    }

    #[test]
    fn sample_order_does_not_matter() {
        let a = SpectralToColour::new(&[440.0, 550.0, 680.0], SpectralShape::Linear);
        let b = SpectralToColour::new(&[680.0, 550.0, 440.0], SpectralShape::Linear);
        assert_eq!(a.xyz(&[1.0, 2.0, 3.0]), b.xyz(&[3.0, 2.0, 1.0]));
    }

    #[test]
    fn three_wavelength_solar_shape_is_exact_for_its_own_shape_and_close_for_rayleigh_sky() {
        let w = rgb_wavelengths();
        let sky = |l: f64| solar_irradiance_band(l, 10.0) * l.powf(-4.0) * 1e10;
        let exact = integrate_xyz(sky);
        let radiance: Vec<f64> = w.iter().map(|&l| sky(l)).collect();
        let shaped = SpectralToColour::new(&w, SpectralShape::SolarPowerLaw { exponent: -4.0 }).xyz(&radiance);
        for c in 0..3 {
            assert!((shaped[c] / exact[c] - 1.0).abs() < 1e-9);
        }
        // The plain linear reconstruction from 3 samples is off for the same sky: the
        // reason the fast path uses the solar shape.
        let linear = SpectralToColour::new(&w, SpectralShape::Linear).xyz(&radiance);
        let linear_error = (0..3).map(|c| (linear[c] / exact[c] - 1.0).abs()).fold(0.0, f64::max);
        eprintln!("3-sample linear reconstruction error on a Rayleigh sky: {linear_error}");
        assert!(linear_error > 0.01, "{linear_error}");
        // A sky with a different power law (Mie-rich, p = -1) stays within 5% in luminance.
        let hazy = |l: f64| solar_irradiance_band(l, 10.0) * l.powf(-1.0);
        let r: Vec<f64> = w.iter().map(|&l| hazy(l)).collect();
        let approx = SpectralToColour::new(&w, SpectralShape::SolarPowerLaw { exponent: -4.0 }).luminance_cd_m2(&r);
        let e = integrate_xyz(hazy)[1];
        assert!((approx / e - 1.0).abs() < 0.05, "{approx} vs {e}");
    }

    #[test]
    fn srgb_encoding_endpoints_and_knee() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-12);
        assert!((srgb_encode(0.0031308) - 0.04045).abs() < 1e-4);
        assert_eq!(srgb_encode(2.0), srgb_encode(1.0));
        assert_eq!(srgb_encode(f64::NAN), 0.0);
    }

    #[test]
    fn chromaticity_of_equal_energy_is_one_third() {
        assert_eq!(chromaticity([1.0, 1.0, 1.0]), (1.0 / 3.0, 1.0 / 3.0));
    }
}
