//! Integration along a ray: a trapezoid rule on nodes placed by optical depth.
//!
//! `∫_0^D T(0, d) S(d) dd ≈ Σ_i w_i T_i S_i`, with the step after node `i`
//! `Δ_i = min(D / n_min, Δτ_max / β^e(d_i))`: at least `n_min` steps, and no step thicker than
//! `Δτ_max` optically, so a 100 m fog layer seen edge-on is resolved as finely as a clear
//! vertical path. `T_i = exp(-τ_i)` accumulates the trapezoid optical depth on the same nodes.
//! The march stops early once `T < 1e-12` (what lies beyond cannot contribute more than that
//! fraction of the source).

use super::medium::{LocalCoefficients, Medium};
use crate::geometry::radius_along_ray;

/// How finely a ray is sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarchSettings {
    /// Least number of steps over the ray.
    pub min_steps: usize,
    /// Largest optical thickness of one step.
    pub max_step_optical_depth: f64,
}

impl MarchSettings {
    /// `n` steps at least, 0.05 optical depth at most per step.
    pub const fn steps(n: usize) -> Self {
        Self { min_steps: n, max_step_optical_depth: 0.05 }
    }
}

/// A node of the march.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarchNode {
    /// Distance from the ray's origin, m.
    pub distance_m: f64,
    /// Distance to the planet's centre, m.
    pub r: f64,
    /// Trapezoid weight, m.
    pub weight_m: f64,
    /// Transmittance from the origin to this node.
    pub transmittance: f64,
    /// The medium's coefficients at the node.
    pub coefficients: LocalCoefficients,
}

/// Marches from radius `r` along `mu` over `length_m`, calling `visit` at each node. Returns
/// the transmittance over the whole length (0 once it fell below 1e-12).
pub fn march(
    medium: &Medium,
    r: f64,
    mu: f64,
    length_m: f64,
    settings: &MarchSettings,
    mut visit: impl FnMut(&MarchNode),
) -> f64 {
    const CUTOFF: f64 = 1e-12;
    if length_m.is_nan() || length_m <= 0.0 {
        return 1.0;
    }
    let max_step = length_m / settings.min_steps.max(1) as f64;
    let step_after = |c: &LocalCoefficients| {
        let by_depth = if c.extinction > 0.0 { settings.max_step_optical_depth / c.extinction } else { f64::INFINITY };
        max_step.min(by_depth).max(length_m * 1e-9)
    };
    let mut d: f64 = 0.0;
    let mut c = medium.at_radius(r);
    let mut tau: f64 = 0.0;
    let mut previous_step: f64 = 0.0;
    loop {
        let transmittance = (-tau).exp();
        let remaining = length_m - d;
        let step = if remaining <= 0.0 { 0.0 } else { step_after(&c).min(remaining) };
        // Avoid a sliver of a last step: stretch this one to the end.
        let step = if remaining - step < 1e-6 * step { remaining } else { step };
        let node = MarchNode {
            distance_m: d,
            r: radius_along_ray(r, mu, d),
            weight_m: 0.5 * (previous_step + step),
            transmittance,
            coefficients: c,
        };
        visit(&node);
        if step <= 0.0 {
            return transmittance;
        }
        if transmittance < CUTOFF {
            return 0.0;
        }
        let d_next = if step == remaining { length_m } else { d + step };
        let c_next = medium.at_radius(radius_along_ray(r, mu, d_next));
        tau += 0.5 * (c.extinction + c_next.extinction) * (d_next - d);
        previous_step = d_next - d;
        d = d_next;
        c = c_next;
    }
}

/// A node of a march over several channels at once.
#[derive(Debug)]
pub struct MultiNode<'a> {
    /// Distance from the ray's origin, m.
    pub distance_m: f64,
    /// Distance to the planet's centre, m.
    pub r: f64,
    /// Trapezoid weight, m.
    pub weight_m: f64,
    /// Transmittance from the origin, per channel.
    pub transmittance: &'a [f64],
    /// Coefficients per channel.
    pub coefficients: &'a [LocalCoefficients],
}

/// [`march`] for every medium of `media` at once, on shared nodes (placed by the largest
/// extinction of any channel), so that geometry and table reads are shared. Writes the
/// transmittance over the whole length of each channel into `transmittance_out`.
pub fn march_all(
    media: &[Medium],
    r: f64,
    mu: f64,
    length_m: f64,
    settings: &MarchSettings,
    transmittance_out: &mut [f64],
    mut visit: impl FnMut(&MultiNode),
) {
    const CUTOFF: f64 = 1e-12;
    let n = media.len();
    transmittance_out.iter_mut().for_each(|t| *t = 1.0);
    if length_m.is_nan() || length_m <= 0.0 {
        return;
    }
    let max_step = length_m / settings.min_steps.max(1) as f64;
    let bottom = media[0].radii.bottom_m;
    let d0 = media[0].densities(r - bottom);
    let mut coefficients: Vec<LocalCoefficients> = media.iter().map(|m| m.coefficients(&d0)).collect();
    let mut next = coefficients.clone();
    let mut tau = vec![0.0f64; n];
    let mut transmittance = vec![1.0f64; n];
    let (mut d, mut previous_step): (f64, f64) = (0.0, 0.0);
    loop {
        let mut max_extinction: f64 = 0.0;
        for c in 0..n {
            transmittance[c] = (-tau[c]).exp();
            if transmittance[c] >= CUTOFF {
                max_extinction = max_extinction.max(coefficients[c].extinction);
            }
        }
        let remaining = length_m - d;
        let by_depth =
            if max_extinction > 0.0 { settings.max_step_optical_depth / max_extinction } else { f64::INFINITY };
        let step = if remaining <= 0.0 { 0.0 } else { max_step.min(by_depth).max(length_m * 1e-9).min(remaining) };
        let step = if remaining - step < 1e-6 * step { remaining } else { step };
        visit(&MultiNode {
            distance_m: d,
            r: radius_along_ray(r, mu, d),
            weight_m: 0.5 * (previous_step + step),
            transmittance: &transmittance,
            coefficients: &coefficients,
        });
        if step <= 0.0 || transmittance.iter().all(|&t| t < CUTOFF) {
            for c in 0..n {
                transmittance_out[c] = if transmittance[c] < CUTOFF { 0.0 } else { transmittance[c] };
            }
            return;
        }
        let d_next = if step == remaining { length_m } else { d + step };
        let densities = media[0].densities(radius_along_ray(r, mu, d_next) - bottom);
        for c in 0..n {
            next[c] = media[c].coefficients(&densities);
            tau[c] += 0.5 * (coefficients[c].extinction + next[c].extinction) * (d_next - d);
        }
        std::mem::swap(&mut coefficients, &mut next);
        previous_step = d_next - d;
        d = d_next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atmosphere::{Atmosphere, AtmosphereModel};

    fn uniform_medium(extinction: f64) -> Medium {
        let mut a = Atmosphere::earth();
        a.mie = None;
        a.ozone = None;
        a.rayleigh = Some(crate::atmosphere::Rayleigh {
            scattering_per_m_at_550nm: extinction,
            wavelength_exponent: 0.0,
            density: crate::density::DensityProfile::Exponential { scale_height_m: 1e9 },
        });
        Medium::from_model(&AtmosphereModel::new(&a).unwrap())[0]
    }

    #[test]
    fn integrates_a_uniform_medium_exactly() {
        let m = uniform_medium(1e-4);
        let r = m.radii.bottom_m + 100.0;
        let mut weights = 0.0;
        let mut in_scatter = 0.0;
        let t = march(&m, r, 1.0, 10_000.0, &MarchSettings::steps(100), |n| {
            weights += n.weight_m;
            in_scatter += n.weight_m * n.transmittance * n.coefficients.extinction;
        });
        assert!((weights - 10_000.0).abs() < 1e-6);
        let tau = 1e-4 * 1e9 * ((-100.0f64 / 1e9).exp() - (-10_100.0f64 / 1e9).exp());
        assert!((t - (-tau).exp()).abs() < 1e-12, "{t}");
        // ∫ β T = 1 - T, to the trapezoid's accuracy.
        assert!((in_scatter - (1.0 - t)).abs() < 1e-4, "{in_scatter}");
    }

    #[test]
    fn thick_media_take_short_steps_and_stop_early() {
        let m = uniform_medium(1.0);
        let mut nodes = 0;
        let t = march(&m, m.radii.bottom_m, 0.0, 1e6, &MarchSettings::steps(50), |_| nodes += 1);
        assert_eq!(t, 0.0);
        assert!(nodes > 500 && nodes < 2000, "{nodes}");
    }

    #[test]
    fn shared_march_matches_single_channel_marches() {
        let media = [uniform_medium(1e-4), uniform_medium(3e-4)];
        let r = media[0].radii.bottom_m;
        let mut t = [0.0; 2];
        let mut sums = [0.0; 2];
        march_all(&media, r, 0.5, 20_000.0, &MarchSettings::steps(200), &mut t, |n| {
            for c in 0..2 {
                sums[c] += n.weight_m * n.transmittance[c] * n.coefficients[c].extinction;
            }
        });
        for c in 0..2 {
            let single = march(&media[c], r, 0.5, 20_000.0, &MarchSettings::steps(200), |_| {});
            assert!((t[c] - single).abs() < 1e-6, "{} {single}", t[c]);
            assert!((sums[c] - (1.0 - t[c])).abs() < 1e-4);
        }
    }

    #[test]
    fn empty_ray_is_transparent() {
        let m = uniform_medium(1.0);
        assert_eq!(march(&m, m.radii.bottom_m, 0.0, 0.0, &MarchSettings::steps(50), |_| panic!("no nodes")), 1.0);
    }
}
