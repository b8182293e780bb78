//! Tabulated spectra and wavelength sets.
//!
//! The physical tables shipped with the crate (in `data/`, copied from the project's shared
//! data with their sources in the file headers):
//! - ASTM G173-03 extraterrestrial solar spectral irradiance at 1 AU, W/(m^2 nm), 280..4000 nm;
//! - the CIE 1931 2-degree colour matching functions, 1 nm steps, 360..830 nm;
//! - CIE standard illuminant D65, relative power, 5 nm steps, 300..830 nm;
//! - the ozone absorption cross-section at 233 K (Serdyuchenko et al. 2014, Gorshelev et al.
//!   2014), m^2 per molecule, 10 nm bins, 360..830 nm.

use std::sync::OnceLock;

/// Shortest wavelength the colour and ozone tables cover, in nm.
pub const MIN_WAVELENGTH_NM: f64 = 360.0;
/// Longest wavelength the colour and ozone tables cover, in nm.
pub const MAX_WAVELENGTH_NM: f64 = 830.0;

/// A spectrum tabulated at increasing wavelengths, linearly interpolated between samples and
/// zero outside them.
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedSpectrum {
    /// Sample wavelengths in nm, strictly increasing.
    pub wavelengths_nm: Vec<f64>,
    /// One value per wavelength, in the table's unit.
    pub values: Vec<f64>,
}

impl TabulatedSpectrum {
    /// Parses a CSV table of `wavelength,value[,value...]` lines (lines starting with `#`
    /// and a header line are skipped), keeping column `column` (0 = the first value).
    pub fn from_csv(text: &str, column: usize) -> Self {
        let mut wavelengths_nm = Vec::new();
        let mut values = Vec::new();
        for line in text.lines() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let mut fields = line.split(',');
            let (Some(w), Some(v)) = (fields.next(), fields.nth(column)) else {
                continue;
            };
            let (Ok(w), Ok(v)) = (w.trim().parse::<f64>(), v.trim().parse::<f64>()) else {
                continue; // the header line
            };
            wavelengths_nm.push(w);
            values.push(v);
        }
        Self { wavelengths_nm, values }
    }

    /// The value at `wavelength_nm`: linear interpolation between the two nearest samples,
    /// zero outside the table.
    pub fn sample(&self, wavelength_nm: f64) -> f64 {
        let w = &self.wavelengths_nm;
        if w.is_empty() || !(wavelength_nm >= w[0] && wavelength_nm <= w[w.len() - 1]) {
            return 0.0;
        }
        let i = w.partition_point(|&x| x <= wavelength_nm).clamp(1, w.len() - 1);
        let (w0, w1) = (w[i - 1], w[i]);
        let t = if w1 > w0 { (wavelength_nm - w0) / (w1 - w0) } else { 0.0 };
        self.values[i - 1] + t * (self.values[i] - self.values[i - 1])
    }

    /// Mean value over `[from_nm, to_nm]`: the integral of the interpolated spectrum, by the
    /// trapezoid rule on a 0.1 nm grid, divided by the band width.
    pub fn mean_over(&self, from_nm: f64, to_nm: f64) -> f64 {
        if to_nm <= from_nm {
            return self.sample(from_nm);
        }
        let steps = (((to_nm - from_nm) / 0.1).ceil() as usize).max(1);
        let h = (to_nm - from_nm) / steps as f64;
        let mut sum = 0.5 * (self.sample(from_nm) + self.sample(to_nm));
        for k in 1..steps {
            sum += self.sample(from_nm + k as f64 * h);
        }
        sum * h / (to_nm - from_nm)
    }
}

/// ASTM G173-03 extraterrestrial solar spectral irradiance at 1 AU, in W/(m^2 nm).
pub fn solar_irradiance_astm_g173() -> &'static TabulatedSpectrum {
    static TABLE: OnceLock<TabulatedSpectrum> = OnceLock::new();
    TABLE.get_or_init(|| TabulatedSpectrum::from_csv(include_str!("../data/astm_g173_extraterrestrial.csv"), 0))
}

/// CIE standard illuminant D65, relative spectral power (100 at 560 nm).
pub fn illuminant_d65() -> &'static TabulatedSpectrum {
    static TABLE: OnceLock<TabulatedSpectrum> = OnceLock::new();
    TABLE.get_or_init(|| TabulatedSpectrum::from_csv(include_str!("../data/cie_d65_5nm.csv"), 0))
}

/// Ozone absorption cross-section at 233 K, in m^2 per molecule, one value per 10 nm bin,
/// placed at the bin's first wavelength (360, 370, ... 830 nm) as in Bruneton's 2017 demo,
/// so that the standard Earth's absorption matches the literature values.
pub fn ozone_cross_section_m2() -> &'static TabulatedSpectrum {
    static TABLE: OnceLock<TabulatedSpectrum> = OnceLock::new();
    TABLE.get_or_init(|| TabulatedSpectrum::from_csv(include_str!("../data/ozone_cross_section_233K_10nm.csv"), 0))
}

/// Mean extraterrestrial solar irradiance over a band `band_nm` wide centred on
/// `wavelength_nm`, in W/(m^2 nm). A band mean rather than a point sample, because the
/// 0.5 nm table is full of Fraunhofer lines that a point sample would alias.
pub fn solar_irradiance_band(wavelength_nm: f64, band_nm: f64) -> f64 {
    solar_irradiance_astm_g173().mean_over(wavelength_nm - 0.5 * band_nm, wavelength_nm + 0.5 * band_nm)
}

/// The wavelengths of Bruneton's 3-wavelength fast path, in nm: red, green, blue.
pub const RGB_WAVELENGTHS_NM: [f64; 3] = [680.0, 550.0, 440.0];

/// The 3 wavelengths of the fast path: 680, 550 and 440 nm.
pub fn rgb_wavelengths() -> Vec<f64> {
    RGB_WAVELENGTHS_NM.to_vec()
}

/// `count` wavelengths evenly spaced over 360..830 nm, both ends included
/// (48 gives the 10 nm grid of the reference; 15 the demo's spectral mode).
/// `count` = 1 gives 550 nm.
pub fn spectral_wavelengths(count: usize) -> Vec<f64> {
    match count {
        0 => Vec::new(),
        1 => vec![550.0],
        n => (0..n)
            .map(|i| MIN_WAVELENGTH_NM + (MAX_WAVELENGTH_NM - MIN_WAVELENGTH_NM) * i as f64 / (n - 1) as f64)
            .collect(),
    }
}

/// The width of the band each wavelength of a set stands for, in nm: the distance between
/// its neighbours' midpoints (10 nm for a set with one wavelength).
pub fn band_widths_nm(wavelengths_nm: &[f64]) -> Vec<f64> {
    let n = wavelengths_nm.len();
    if n < 2 {
        return vec![10.0; n];
    }
    let mut sorted: Vec<(usize, f64)> = wavelengths_nm.iter().copied().enumerate().collect();
    sorted.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut widths = vec![0.0; n];
    for k in 0..n {
        let lo = if k == 0 { sorted[1].1 - sorted[0].1 } else { sorted[k].1 - sorted[k - 1].1 };
        let hi = if k == n - 1 { sorted[k].1 - sorted[k - 1].1 } else { sorted[k + 1].1 - sorted[k].1 };
        widths[sorted[k].0] = 0.5 * (lo + hi);
    }
    widths
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_parsing_skips_comments_and_header() {
        let t = TabulatedSpectrum::from_csv("# c\nwavelength,a,b\n400,1,10\n500,3,30\n", 1);
        assert_eq!(t.wavelengths_nm, vec![400.0, 500.0]);
        assert_eq!(t.values, vec![10.0, 30.0]);
    }

    #[test]
    fn sample_interpolates_and_is_zero_outside() {
        let t = TabulatedSpectrum { wavelengths_nm: vec![400.0, 500.0], values: vec![1.0, 3.0] };
        assert_eq!(t.sample(450.0), 2.0);
        assert_eq!(t.sample(400.0), 1.0);
        assert_eq!(t.sample(500.0), 3.0);
        assert_eq!(t.sample(399.0), 0.0);
        assert_eq!(t.sample(f64::NAN), 0.0);
    }

    #[test]
    fn mean_over_a_linear_ramp_is_its_midpoint() {
        let t = TabulatedSpectrum { wavelengths_nm: vec![400.0, 500.0], values: vec![1.0, 3.0] };
        assert!((t.mean_over(420.0, 480.0) - 2.0).abs() < 1e-12);
        assert_eq!(t.mean_over(450.0, 450.0), 2.0);
    }

    #[test]
    fn data_tables_load_with_their_documented_ranges() {
        let s = solar_irradiance_astm_g173();
        assert_eq!(s.wavelengths_nm[0], 280.0);
        assert_eq!(*s.wavelengths_nm.last().unwrap(), 4000.0);
        let d = illuminant_d65();
        assert!((d.sample(560.0) - 100.0).abs() < 1e-9);
        let o = ozone_cross_section_m2();
        assert_eq!(o.wavelengths_nm.len(), 48);
        assert!(o.values.iter().all(|&v| v > 0.0 && v < 1e-23));
    }

    #[test]
    fn solar_band_mean_matches_known_magnitude() {
        // The extraterrestrial spectrum peaks near 1.9..2.1 W/(m^2 nm) in the blue-green.
        let s550 = solar_irradiance_band(550.0, 10.0);
        assert!(s550 > 1.8 && s550 < 2.0, "{s550}");
        // 280..4000 nm holds 1348 W/m^2 of the 1366 W/m^2 solar constant (ASTM G173-03).
        let total = solar_irradiance_astm_g173().mean_over(280.0, 4000.0) * 3720.0;
        assert!((total - 1348.0).abs() < 5.0, "{total}");
    }

    #[test]
    fn wavelength_sets() {
        assert_eq!(rgb_wavelengths(), vec![680.0, 550.0, 440.0]);
        let w48 = spectral_wavelengths(48);
        assert_eq!(w48.len(), 48);
        assert!((w48[1] - 370.0).abs() < 1e-12 && (w48[47] - 830.0).abs() < 1e-12);
        assert_eq!(spectral_wavelengths(15).len(), 15);
        assert_eq!(spectral_wavelengths(1), vec![550.0]);
        assert!(spectral_wavelengths(0).is_empty());
    }

    #[test]
    fn band_widths_of_even_and_unsorted_sets() {
        let w = band_widths_nm(&spectral_wavelengths(48));
        assert!(w.iter().all(|&x| (x - 10.0).abs() < 1e-9));
        assert_eq!(band_widths_nm(&[680.0, 550.0, 440.0]), vec![130.0, 120.0, 110.0]);
        assert_eq!(band_widths_nm(&[550.0]), vec![10.0]);
    }
}
