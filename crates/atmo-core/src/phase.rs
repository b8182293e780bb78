//! Phase functions: the angular distribution of scattered light, normalised so that
//! `∫_{4π} P dω = 1` (units: 1/sr).

use std::f64::consts::PI;

/// Rayleigh phase function `P_R(nu) = 3 / (16 π) (1 + nu²)`, `nu` the cosine of the
/// scattering angle.
pub fn rayleigh_phase(nu: f64) -> f64 {
    3.0 / (16.0 * PI) * (1.0 + nu * nu)
}

/// Cornette-Shanks phase function
/// `P_M(nu) = 3 / (8 π) (1 - g²) (1 + nu²) / ((2 + g²) (1 + g² - 2 g nu)^(3/2))`,
/// a Henyey-Greenstein lobe with a Rayleigh-like `(1 + nu²)` term, for `|g| < 1`.
pub fn cornette_shanks_phase(g: f64, nu: f64) -> f64 {
    let k = 3.0 / (8.0 * PI) * (1.0 - g * g) / (2.0 + g * g);
    k * (1.0 + nu * nu) / (1.0 + g * g - 2.0 * g * nu).max(f64::MIN_POSITIVE).powf(1.5)
}

/// The isotropic phase function `1 / (4 π)`.
pub fn isotropic_phase() -> f64 {
    1.0 / (4.0 * PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `2 π ∫_{-1}^{1} P(nu) dnu`, by Simpson's rule in `t` with `nu = 1 - 2 t²` to resolve a
    /// forward peak.
    fn integral(p: impl Fn(f64) -> f64) -> f64 {
        let n = 200_000;
        let h = 1.0 / n as f64;
        let f = |t: f64| p(1.0 - 2.0 * t * t) * 4.0 * t; // dnu = 4 t dt
        let mut s = f(0.0) + f(1.0);
        for i in 1..n {
            s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        2.0 * PI * s * h / 3.0
    }

    #[test]
    fn rayleigh_is_normalised_and_symmetric() {
        assert!((integral(rayleigh_phase) - 1.0).abs() < 1e-12);
        assert_eq!(rayleigh_phase(0.5), rayleigh_phase(-0.5));
        assert!((rayleigh_phase(1.0) / rayleigh_phase(0.0) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn cornette_shanks_is_normalised_for_any_g() {
        for g in [0.0, 0.5, 0.8, 0.95, 0.999, -0.7, -0.999] {
            // The substitution resolves a forward peak; a backward one is mirrored onto it.
            let i = integral(|nu| cornette_shanks_phase(g, if g < 0.0 { -nu } else { nu }));
            assert!((i - 1.0).abs() < 1e-6, "g = {g}: {i}");
        }
        // g = 0 reduces to 3/(8π) (1 + nu²)/2 = Rayleigh's.
        assert!((cornette_shanks_phase(0.0, 0.3) - rayleigh_phase(0.3)).abs() < 1e-15);
        assert!(cornette_shanks_phase(0.8, 1.0) > 100.0 * cornette_shanks_phase(0.8, -1.0));
        assert!(cornette_shanks_phase(0.999, 1.0).is_finite());
    }

    #[test]
    fn isotropic_is_normalised() {
        assert!((integral(|_| isotropic_phase()) - 1.0).abs() < 1e-12);
    }
}
