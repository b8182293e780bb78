//! Altitude profiles of the number density of each constituent, relative to a reference
//! value (1 at sea level for exponential and fog layers, 1 at the peak for a tent).

use crate::error::{InvalidField, check_above, check_range};
use serde::{Deserialize, Serialize};

/// Largest altitude, scale height or layer size accepted, in metres (10^9 m, beyond any
/// planet's atmosphere).
pub const MAX_PROFILE_LENGTH_M: f64 = 1e9;

/// Relative density as a function of altitude `h` above the ground, in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum DensityProfile {
    /// `ρ(h) = exp(-h / H)`: a well-mixed gas or aerosol in hydrostatic balance.
    Exponential {
        /// The scale height `H`, m (8000 for Earth's air, 1200 for its aerosols).
        scale_height_m: f64,
    },
    /// `ρ(h) = max(0, 1 - |h - h_peak| / w)` with the half width `w` on each side: 0 below
    /// `bottom_m`, rising linearly to 1 at `peak_m`, falling to 0 at `top_m` (the ozone layer).
    Tent {
        /// Altitude where the density starts rising, m.
        bottom_m: f64,
        /// Altitude of the peak, m.
        peak_m: f64,
        /// Altitude where it is back to 0, m.
        top_m: f64,
    },
    /// `ρ(h) = 1` up to `depth_m`, then `exp(-(h - depth) / falloff)`: a ground fog with a
    /// soft top.
    Fog {
        /// Thickness of the uniform part, m.
        depth_m: f64,
        /// Scale height of the fall-off above it, m.
        falloff_m: f64,
    },
}

impl DensityProfile {
    /// Relative density at altitude `altitude_m` (negative altitudes count as 0: rounding
    /// below the ground must not raise the density above its ground value).
    pub fn density(&self, altitude_m: f64) -> f64 {
        let h = altitude_m.max(0.0);
        match *self {
            DensityProfile::Exponential { scale_height_m } => (-h / scale_height_m).exp(),
            DensityProfile::Tent { bottom_m, peak_m, top_m } => {
                if h <= bottom_m || h >= top_m {
                    0.0
                } else if h <= peak_m {
                    (h - bottom_m) / (peak_m - bottom_m)
                } else {
                    (top_m - h) / (top_m - peak_m)
                }
            }
            DensityProfile::Fog { depth_m, falloff_m } => {
                if h <= depth_m {
                    1.0
                } else {
                    (-(h - depth_m) / falloff_m).exp()
                }
            }
        }
    }

    /// `max_{h >= h_min} ρ(h)`: the largest density at or above `altitude_m` (a majorant
    /// for free-path sampling along a ray that stays above that altitude).
    pub fn max_density_above(&self, altitude_m: f64) -> f64 {
        match *self {
            DensityProfile::Tent { peak_m, .. } if altitude_m <= peak_m => 1.0,
            _ => self.density(altitude_m),
        }
    }

    /// `∫_0^∞ ρ(h) dh`, m: the column of the profile, which turns a column amount (an optical
    /// depth, Dobson units) into the reference density.
    pub fn column_m(&self) -> f64 {
        match *self {
            DensityProfile::Exponential { scale_height_m } => scale_height_m,
            DensityProfile::Tent { bottom_m, top_m, .. } => 0.5 * (top_m - bottom_m),
            DensityProfile::Fog { depth_m, falloff_m } => depth_m + falloff_m,
        }
    }

    /// Checks every length of the profile; `field` is the profile's dotted path.
    pub fn validate(&self, field: &str) -> Result<(), InvalidField> {
        match *self {
            DensityProfile::Exponential { scale_height_m } => {
                check_above(&format!("{field}.scale_height_m"), scale_height_m, 0.0, MAX_PROFILE_LENGTH_M)
            }
            DensityProfile::Tent { bottom_m, peak_m, top_m } => {
                check_range(&format!("{field}.bottom_m"), bottom_m, 0.0, MAX_PROFILE_LENGTH_M)?;
                if !(peak_m.is_finite() && peak_m > bottom_m && peak_m <= MAX_PROFILE_LENGTH_M) {
                    return Err(InvalidField::new(
                        format!("{field}.peak_m"),
                        peak_m,
                        format!("a finite number in (bottom_m = {bottom_m}, {MAX_PROFILE_LENGTH_M}]"),
                    ));
                }
                if !(top_m.is_finite() && top_m > peak_m && top_m <= MAX_PROFILE_LENGTH_M) {
                    return Err(InvalidField::new(
                        format!("{field}.top_m"),
                        top_m,
                        format!("a finite number in (peak_m = {peak_m}, {MAX_PROFILE_LENGTH_M}]"),
                    ));
                }
                Ok(())
            }
            DensityProfile::Fog { depth_m, falloff_m } => {
                check_range(&format!("{field}.depth_m"), depth_m, 0.0, MAX_PROFILE_LENGTH_M)?;
                check_above(&format!("{field}.falloff_m"), falloff_m, 0.0, MAX_PROFILE_LENGTH_M)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numeric_column(p: &DensityProfile) -> f64 {
        // Trapezoid on a 1 m grid up to 200 km.
        let n = 200_000;
        (0..n).map(|i| 0.5 * (p.density(i as f64) + p.density(i as f64 + 1.0))).sum()
    }

    #[test]
    fn exponential_profile() {
        let p = DensityProfile::Exponential { scale_height_m: 8000.0 };
        assert_eq!(p.density(0.0), 1.0);
        assert!((p.density(8000.0) - (-1.0f64).exp()).abs() < 1e-15);
        assert_eq!(p.density(-5.0), 1.0);
        assert!((numeric_column(&p) / p.column_m() - 1.0).abs() < 1e-4);
    }

    #[test]
    fn tent_profile() {
        let p = DensityProfile::Tent { bottom_m: 10_000.0, peak_m: 25_000.0, top_m: 40_000.0 };
        assert_eq!(p.density(5_000.0), 0.0);
        assert_eq!(p.density(25_000.0), 1.0);
        assert!((p.density(17_500.0) - 0.5).abs() < 1e-15);
        assert!((p.density(32_500.0) - 0.5).abs() < 1e-15);
        assert_eq!(p.density(40_000.0), 0.0);
        assert_eq!(p.column_m(), 15_000.0);
        assert!((numeric_column(&p) / p.column_m() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn fog_profile() {
        let p = DensityProfile::Fog { depth_m: 100.0, falloff_m: 50.0 };
        assert_eq!(p.density(0.0), 1.0);
        assert_eq!(p.density(100.0), 1.0);
        assert!((p.density(150.0) - (-1.0f64).exp()).abs() < 1e-15);
        assert!((numeric_column(&p) / p.column_m() - 1.0).abs() < 1e-4);
    }

    #[test]
    fn max_density_above_bounds_the_profile() {
        let profiles = [
            DensityProfile::Exponential { scale_height_m: 8000.0 },
            DensityProfile::Tent { bottom_m: 10_000.0, peak_m: 25_000.0, top_m: 40_000.0 },
            DensityProfile::Fog { depth_m: 100.0, falloff_m: 50.0 },
        ];
        for p in profiles {
            for h_min in [0.0, 50.0, 120.0, 15_000.0, 30_000.0, 50_000.0] {
                let bound = p.max_density_above(h_min);
                for k in 0..1000 {
                    let h = h_min + k as f64 * 60.0;
                    assert!(p.density(h) <= bound + 1e-15, "{p:?} at {h} above {h_min}");
                }
            }
        }
        let tent = profiles[1];
        assert_eq!(tent.max_density_above(0.0), 1.0);
        assert!((tent.max_density_above(32_500.0) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn validation_names_each_length() {
        let bad = |p: DensityProfile| p.validate("mie.layers[0].density").unwrap_err().field;
        assert_eq!(bad(DensityProfile::Exponential { scale_height_m: 0.0 }), "mie.layers[0].density.scale_height_m");
        assert_eq!(
            bad(DensityProfile::Exponential { scale_height_m: f64::NAN }),
            "mie.layers[0].density.scale_height_m"
        );
        assert_eq!(
            bad(DensityProfile::Tent { bottom_m: -1.0, peak_m: 1.0, top_m: 2.0 }),
            "mie.layers[0].density.bottom_m"
        );
        assert_eq!(
            bad(DensityProfile::Tent { bottom_m: 1.0, peak_m: 1.0, top_m: 2.0 }),
            "mie.layers[0].density.peak_m"
        );
        assert_eq!(bad(DensityProfile::Tent { bottom_m: 0.0, peak_m: 1.0, top_m: 1.0 }), "mie.layers[0].density.top_m");
        assert_eq!(bad(DensityProfile::Fog { depth_m: -1.0, falloff_m: 1.0 }), "mie.layers[0].density.depth_m");
        assert_eq!(bad(DensityProfile::Fog { depth_m: 1.0, falloff_m: 0.0 }), "mie.layers[0].density.falloff_m");
        assert!(DensityProfile::Fog { depth_m: 0.0, falloff_m: 1.0 }.validate("x").is_ok());
    }
}
