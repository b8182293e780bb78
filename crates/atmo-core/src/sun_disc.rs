//! The sun's disc as a renderer draws it: the solar irradiance spread over the disc's solid
//! angle and darkened towards the limb (the CPU twins of `sun_disc_limb` and
//! `limb_darkening` in `atmo-gpu`'s `common.wgsl`).
//!
//! The disc is small (0.27° for the Earth's sun), so its solid angle is taken as `π α²` for an
//! angular radius `α`: the exact cap, `2π (1 - cos α)`, differs by `α² / 4` of it (5e-6 for
//! the sun; 6% at the largest radius an atmosphere accepts, 0.5 rad).

use std::f64::consts::PI;

/// The linear limb-darkening coefficient `u` of the sun at 550 nm (Neckel & Labs 1994): the
/// radiance at the angle `θ` on the solar surface from its normal is `I(1) (1 - u (1 - cos θ))`.
pub const LIMB_DARKENING_U: f64 = 0.6;

/// The limb darkening at `x` = (angle from the disc's centre) / (its angular radius), `x`
/// held to `[0, 1]`:
///
/// `D(x) = (1 - u (1 - √(1 - x²))) / (1 - u / 3)`
///
/// where `√(1 - x²)` is the cosine on the solar surface of the point seen at `x`. The
/// divisor is the mean of the numerator over the disc, `∫_0^1 (1 - u + u √(1 - x²)) 2x dx
/// = 1 - u / 3`: `D` averages to 1 over the disc, so darkening the limb brightens the centre
/// and keeps the disc's irradiance (`D(0)` = 1.25, `D(1)` = 0.5 for `u` = 0.6).
pub fn limb_darkening(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    (1.0 - LIMB_DARKENING_U * (1.0 - (1.0 - x * x).sqrt())) / (1.0 - LIMB_DARKENING_U / 3.0)
}

/// The radiance of the disc outside the atmosphere, W/(m² sr nm), at `x` = (angle from its
/// centre) / `angular_radius_rad`: `E_sun D(x) / (π α²)` for `x` in `[0, 1]` (`x` held to
/// it, as the shader's twin does: its callers test whether a direction is on the disc).
/// Times the transmittance towards the sun, it is what the sky pass draws.
pub fn sun_disc_radiance_above_atmosphere(solar_irradiance: f64, x: f64, angular_radius_rad: f64) -> f64 {
    solar_irradiance * limb_darkening(x) / (PI * angular_radius_rad * angular_radius_rad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limb_darkening_averages_to_one_over_the_disc() {
        // ∫_0^1 D(x) 2x dx by the midpoint rule in s = x² (ds = 2x dx), where D is smooth
        // but at the limb (√(1 - s)).
        let n = 200_000;
        let mean: f64 = (0..n).map(|i| limb_darkening(((i as f64 + 0.5) / n as f64).sqrt())).sum::<f64>() / n as f64;
        assert!((mean - 1.0).abs() < 1e-6, "{mean}");
    }

    #[test]
    fn the_limb_darkening_falls_from_the_centre_to_the_limb() {
        let u = LIMB_DARKENING_U;
        assert!((limb_darkening(0.0) - 1.0 / (1.0 - u / 3.0)).abs() < 1e-15);
        assert!((limb_darkening(1.0) - (1.0 - u) / (1.0 - u / 3.0)).abs() < 1e-15);
        let values: Vec<f64> = (0..=100).map(|i| limb_darkening(i as f64 / 100.0)).collect();
        assert!(values.windows(2).all(|w| w[1] < w[0]), "{values:?}");
        // Held to [0, 1] beyond it.
        assert_eq!(limb_darkening(-0.5), limb_darkening(0.0));
        assert_eq!(limb_darkening(1.5), limb_darkening(1.0));
    }

    #[test]
    fn the_disc_holds_the_solar_irradiance() {
        // ∫ L dω over the disc (small: dω = α² 2π x dx) is E_sun.
        let (e_sun, alpha) = (1.87, 0.004675);
        let n = 100_000;
        let irradiance: f64 = (0..n)
            .map(|i| {
                let x = (i as f64 + 0.5) / n as f64;
                sun_disc_radiance_above_atmosphere(e_sun, x, alpha) * 2.0 * PI * x * alpha * alpha / n as f64
            })
            .sum();
        assert!((irradiance / e_sun - 1.0).abs() < 1e-6, "{irradiance}");
    }
}
