//! Integration along a ray: a trapezoid rule on nodes placed by optical depth.
//!
//! `∫_0^D T(0, d) S(d) dd ≈ Σ_i w_i T_i S_i`, with the step after node `i`
//! `Δ_i = min(D / n_min, Δτ_max / β^e(d_i))`: at least `n_min` steps, and no step thicker than
//! `Δτ_max` optically, so a 100 m fog layer seen edge-on is resolved as finely as a clear
//! vertical path. `T_i = exp(-τ_i)` accumulates the trapezoid optical depth on the same nodes.
//! The march stops early once `T < 1e-12` ([`TRANSMITTANCE_CUTOFF`]: what lies beyond cannot
//! contribute more than that fraction of the source; [`march_all`] takes its cutoff from the
//! caller). Single scattering integrates its source on the same nodes by
//! Simpson's rule ([`SimpsonSums`]): the trapezoid's error, `(Δ / H)² / 12` of the integral
//! for a profile of scale length `H` along the ray, left the noon sky towards the zenith
//! 1.7% bright in 50 steps (aerosols 1.2 km deep, steps of 1.2 km).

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

/// What may be left after a step before it is stretched to the end of the ray, as a
/// fraction of the ray's length (or 1e-6 of the step, whichever is larger).
///
/// Without it, a march whose steps should end exactly on the ray's end can stop a rounding
/// short of it and take a sliver of a last step: in f32 the sum of `n` steps falls short of
/// the length by up to `n / 2` ulp (3e-8 `n` of it), and the GPU's twin of a march then had
/// one node more than the CPU's, a few micrometres before the end. Where the table read
/// along the ray changes fast near its end (a ground ray's last metres, read through the
/// `sqrt(alt)` of the ground half), that node moved the fog's order-2 multiple scattering by
/// 2e-3. 1e-5 of the length covers `n` up to ~300 steps in the worst case and far more in
/// the typical (a random walk of roundings); a step stretched by it is at most `1e-5 n` of
/// itself longer.
pub const SLIVER_OF_LENGTH: f64 = 1e-5;

/// The step after the node at `d` on a ray of `length_m`: `max_step`, or `by_depth` where
/// that is shorter (the step of [`MarchSettings::max_step_optical_depth`] at the node's
/// extinction; infinite in a vacuum), at least `1e-9` of the length, at most what remains,
/// and stretched to the end when what would remain after it is a sliver
/// ([`SLIVER_OF_LENGTH`]); 0 at the end. Its twin is `march_step` in
/// `atmo-gpu/src/shaders/common.wgsl`.
pub fn march_step(length_m: f64, d: f64, max_step: f64, by_depth: f64) -> f64 {
    let remaining = length_m - d;
    if remaining.is_nan() || remaining <= 0.0 {
        return 0.0;
    }
    let step = max_step.min(by_depth).max(length_m * 1e-9).min(remaining);
    if remaining - step < (1e-6 * step).max(SLIVER_OF_LENGTH * length_m) { remaining } else { step }
}

/// The transmittance below which [`march`] stops, and [`march_all`] where its caller keeps
/// the transmittance it returns: 1e-12, what lies beyond cannot add more than that fraction
/// of a source (of the same order as the one before it) to the integral.
pub const TRANSMITTANCE_CUTOFF: f64 = 1e-12;

/// How a march weighs a source between two consecutive nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StepRule {
    /// The trapezoid rule on `T S`: `∫ ≈ h (T_0 S_0 + T_1 S_1) / 2`. Bright by
    /// `Δτ² / 12` of a step of optical depth `Δτ` (the transmittance is convex): 0.08% a
    /// step at `Δτ = 0.1`. The GPU's rule, so the default of the reference's tables.
    #[default]
    Trapezoid,
    /// The transmittance exact within the step (the extinction taken constant over it, so
    /// `T(t) = T_0 e^{-Δτ t}` for `t` in `[0, 1]`) and the source linear between the nodes:
    /// `∫ = h T_0 (A(Δτ) S_0 + B(Δτ) S_1)` ([`exponential_step_weights`]). Exact for a source
    /// linear along a uniform medium, whatever its optical depth; its error is the source's
    /// curvature alone.
    Exponential,
}

/// The weights `(A, B)` of [`StepRule::Exponential`] for a step of optical depth `x >= 0`:
///
/// ```text
/// A(x) = ∫_0^1 e^{-x t} (1 - t) dt = (x - 1 + e^{-x}) / x²       = Σ (-x)^k / (k! (k+1) (k+2))
/// B(x) = ∫_0^1 e^{-x t} t dt       = (1 - (1 + x) e^{-x}) / x²   = Σ (-x)^k / (k! (k+2))
/// ```
///
/// (the series to `k = 4` below `x = 0.01`, where the closed forms cancel). `A + B = (1 - e^{-x}) / x`;
/// both are `1/2` at `x = 0`, the trapezoid's weights.
pub fn exponential_step_weights(x: f64) -> (f64, f64) {
    if x < 1e-2 {
        let x = x.max(0.0);
        // Σ (-x)^k / (k! (k + 1) (k + 2)) and Σ (-x)^k / (k! (k + 2)), to k = 4.
        let a = 0.5 + x * (-1.0 / 6.0 + x * (1.0 / 24.0 + x * (-1.0 / 120.0 + x / 720.0)));
        let b = 0.5 + x * (-1.0 / 3.0 + x * (1.0 / 8.0 + x * (-1.0 / 30.0 + x / 144.0)));
        (a, b)
    } else {
        // e^{-x} - 1 as expm1: the differences of nearly equal terms lose 2 ε / x, not ε / x².
        let em1 = (-x).exp_m1();
        ((x + em1) / (x * x), (-em1 - x * (-x).exp()) / (x * x))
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
    if length_m.is_nan() || length_m <= 0.0 {
        return 1.0;
    }
    let max_step = length_m / settings.min_steps.max(1) as f64;
    let by_depth = |c: &LocalCoefficients| {
        if c.extinction > 0.0 { settings.max_step_optical_depth / c.extinction } else { f64::INFINITY }
    };
    let mut d: f64 = 0.0;
    let mut c = medium.at_radius(r);
    let mut tau: f64 = 0.0;
    let mut previous_step: f64 = 0.0;
    loop {
        let transmittance = (-tau).exp();
        let remaining = length_m - d;
        let step = march_step(length_m, d, max_step, by_depth(&c));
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
        if transmittance < TRANSMITTANCE_CUTOFF {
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
/// extinction of any channel), so that geometry and table reads are shared, stopping once
/// every channel's transmittance is below `cutoff` (a channel below it no longer places the
/// nodes). Writes the transmittance over the whole length of each channel into
/// `transmittance_out` (0 for a channel below `cutoff`).
#[allow(clippy::too_many_arguments)]
pub fn march_all(
    media: &[Medium],
    r: f64,
    mu: f64,
    length_m: f64,
    settings: &MarchSettings,
    cutoff: f64,
    transmittance_out: &mut [f64],
    mut visit: impl FnMut(&MultiNode),
) {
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
            if transmittance[c] >= cutoff {
                max_extinction = max_extinction.max(coefficients[c].extinction);
            }
        }
        let remaining = length_m - d;
        let by_depth =
            if max_extinction > 0.0 { settings.max_step_optical_depth / max_extinction } else { f64::INFINITY };
        let step = march_step(length_m, d, max_step, by_depth);
        visit(&MultiNode {
            distance_m: d,
            r: radius_along_ray(r, mu, d),
            weight_m: 0.5 * (previous_step + step),
            transmittance: &transmittance,
            coefficients: &coefficients,
        });
        if step <= 0.0 || transmittance.iter().all(|&t| t < cutoff) {
            for c in 0..n {
                transmittance_out[c] = if transmittance[c] < cutoff { 0.0 } else { transmittance[c] };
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

/// Simpson's rule on consecutive pairs of a march's intervals, which need not be equal:
/// for steps `h0`, `h1` and values `f0`, `f1`, `f2`,
/// `∫ ≈ (h0 + h1) / 6 [(2 - h1/h0) f0 + (h0 + h1)² / (h0 h1) f1 + (2 - h0/h1) f2]`
/// (exact for quadratics, and for cubics with equal steps: `h/3 (f0 + 4 f1 + f2)`), for several integrands at
/// once. A pair whose steps differ by more than 2x (the march's last step, a shorter
/// remainder) takes the trapezoid rule for its first interval instead and goes on from the
/// second; so does a part's last odd interval. Parts of a ray marched apart (lit and
/// shadowed) are summed apart: nothing is integrated across the gap between them.
#[derive(Debug, Clone, PartialEq)]
pub struct SimpsonSums {
    /// The integrals so far, one per integrand (complete after [`SimpsonSums::finish`]).
    sums: Vec<f64>,
    /// Distances of the nodes not yet integrated (up to 3).
    pending_t: [f64; 3],
    /// Their values, `[node][integrand]` (allocated once: the march calls `add` per node).
    pending: Vec<f64>,
    /// How many nodes are pending.
    count: usize,
}

impl SimpsonSums {
    /// `n` integrands, nothing added yet.
    pub fn new(n: usize) -> Self {
        Self { sums: vec![0.0; n], pending_t: [0.0; 3], pending: vec![0.0; 3 * n], count: 0 }
    }

    /// Adds the node at distance `t` with the integrands' `values`; `starts_part` begins a
    /// new part of the ray (the previous part is finished first).
    pub fn add(&mut self, starts_part: bool, t: f64, values: &[f64]) {
        let n = self.sums.len();
        if starts_part {
            self.finish_part();
        }
        self.pending_t[self.count] = t;
        self.pending[self.count * n..(self.count + 1) * n].copy_from_slice(values);
        self.count += 1;
        if self.count < 3 {
            return;
        }
        let [t0, t1, t2] = self.pending_t;
        let (h0, h1) = (t1 - t0, t2 - t1);
        if h0 > 0.0 && h1 > 0.0 && h1 <= 2.0 * h0 && h0 <= 2.0 * h1 {
            let k = (h0 + h1) / 6.0;
            let w = [k * (2.0 - h1 / h0), k * (h0 + h1) * (h0 + h1) / (h0 * h1), k * (2.0 - h0 / h1)];
            for (i, sum) in self.sums.iter_mut().enumerate() {
                *sum += w[0] * self.pending[i] + w[1] * self.pending[n + i] + w[2] * self.pending[2 * n + i];
            }
            self.drop_first(2);
        } else {
            self.trapezoid_first();
        }
    }

    /// Drops the first `k` pending nodes.
    fn drop_first(&mut self, k: usize) {
        let n = self.sums.len();
        self.pending.copy_within(k * n..self.count * n, 0);
        self.pending_t.copy_within(k..self.count, 0);
        self.count -= k;
    }

    /// Integrates the interval between the first two pending nodes by the trapezoid rule and
    /// drops the first.
    fn trapezoid_first(&mut self) {
        let n = self.sums.len();
        let h = self.pending_t[1] - self.pending_t[0];
        for (i, sum) in self.sums.iter_mut().enumerate() {
            *sum += 0.5 * h * (self.pending[i] + self.pending[n + i]);
        }
        self.drop_first(1);
    }

    /// Ends the current part: its last odd interval by the trapezoid rule.
    fn finish_part(&mut self) {
        if self.count == 2 {
            self.trapezoid_first();
        }
        self.count = 0;
    }

    /// Ends the last part and returns the integrals.
    pub fn finish(mut self) -> Vec<f64> {
        self.finish_part();
        self.sums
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
        march_all(&media, r, 0.5, 20_000.0, &MarchSettings::steps(200), TRANSMITTANCE_CUTOFF, &mut t, |n| {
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
    fn a_shared_march_stops_at_its_cutoff() {
        // A uniform layer 100 optical depths thick: ∫ T β dy = 1 - T at the stop.
        let media = [uniform_medium(1e-2)];
        let r = media[0].radii.bottom_m;
        for cutoff in [1e-12, 1e-9, 1e-6] {
            let (mut t, mut sum, mut nodes, mut last) = ([0.0], 0.0, 0, 1.0);
            march_all(&media, r, 0.5, 1e4, &MarchSettings::steps(50), cutoff, &mut t, |n| {
                assert!(last >= cutoff, "a node after one below the cutoff");
                sum += n.weight_m * n.transmittance[0] * n.coefficients[0].extinction;
                nodes += 1;
                last = n.transmittance[0];
            });
            assert!(last < cutoff && last > 0.5 * cutoff, "{cutoff:e}: stopped at {last:e}");
            assert_eq!(t[0], 0.0, "the transmittance past the cutoff reads 0");
            // The trapezoid's own error on steps of 0.05: 2e-4 of the integral.
            assert!((sum - (1.0 - last)).abs() < 3e-4, "{cutoff:e}: {sum}");
            // Nodes at 0.05 optically each, up to -ln(cutoff).
            let expected = -cutoff.ln() / 0.05;
            assert!((nodes as f64 - expected).abs() < 3.0, "{cutoff:e}: {nodes} nodes, {expected:.1}");
        }
    }

    #[test]
    fn a_remainder_of_a_rounding_joins_the_last_step() {
        let (length, step) = (37.47, 37.47 / 50.0);
        // The f32 sum of 50 steps, a few ulp short of the length.
        let short_by = (0..50).fold(0.0f32, |d, _| d + step as f32) as f64 - length;
        assert!(short_by < 0.0 && short_by.abs() < SLIVER_OF_LENGTH * length, "{short_by:e}");
        let d = length - step + short_by;
        assert_eq!(march_step(length, d, step, f64::INFINITY), length - d);
        // A remainder above the sliver is a step of its own; the optical depth's step wins.
        let d = length - step - 2.0 * SLIVER_OF_LENGTH * length;
        assert_eq!(march_step(length, d, step, f64::INFINITY), step);
        assert_eq!(march_step(length, 0.0, step, 0.1), 0.1);
        assert_eq!(march_step(length, length, step, 0.1), 0.0);
        // Uniform steps end on the length in exactly n of them.
        let mut nodes = 0;
        march(&uniform_medium(1e-4), 6.4e6, 0.3, length, &MarchSettings::steps(50), |_| nodes += 1);
        assert_eq!(nodes, 51);
    }

    #[test]
    fn empty_ray_is_transparent() {
        let m = uniform_medium(1.0);
        assert_eq!(march(&m, m.radii.bottom_m, 0.0, 0.0, &MarchSettings::steps(50), |_| panic!("no nodes")), 1.0);
    }

    #[test]
    fn simpson_sums_integrate_a_steep_exponential_where_the_trapezoid_does_not() {
        // e^(-t / 1200) over 60 km in 50 steps of 1.2 km (aerosols looked at from the ground
        // at noon): the trapezoid 8% high, its (Δ / H)² / 12; Simpson's rule 0.6%, (Δ / H)⁴ / 180.
        let (h, n, length) = (1200.0f64, 50, 60_000.0f64);
        let exact = h * (1.0 - (-length / h).exp());
        let mut simpson = SimpsonSums::new(1);
        let mut trapezoid = 0.0;
        for i in 0..=n {
            let t = length * i as f64 / n as f64;
            simpson.add(i == 0, t, &[(-t / h).exp()]);
            trapezoid += if i == 0 || i == n { 0.5 } else { 1.0 } * (length / n as f64) * (-t / h).exp();
        }
        let simpson = simpson.finish()[0] / exact - 1.0;
        assert!(trapezoid / exact - 1.0 > 0.08, "{}", trapezoid / exact);
        assert!(simpson > 0.0 && simpson < 0.006, "{simpson}");
    }

    #[test]
    fn simpson_sums_are_exact_for_quadratics_on_unequal_steps_and_parts() {
        let f = |t: f64| 1.0 + t - 0.3 * t * t;
        let integral = |a: f64, b: f64| {
            let g = |t: f64| t + t * t / 2.0 - 0.1 * t * t * t;
            g(b) - g(a)
        };
        // Steps growing by 1.5x, an even count, then a second part after a gap.
        let mut nodes = vec![0.0];
        for k in 0..6 {
            nodes.push(nodes.last().unwrap() + 0.2 * 1.5f64.powi(k));
        }
        let mut sums = SimpsonSums::new(1);
        for (i, &t) in nodes.iter().enumerate() {
            sums.add(i == 0, t, &[f(t)]);
        }
        for (i, t) in [5.0, 5.5, 6.0].into_iter().enumerate() {
            sums.add(i == 0, t, &[f(t)]);
        }
        let expected = integral(0.0, *nodes.last().unwrap()) + integral(5.0, 6.0);
        let got = sums.finish()[0];
        assert!((got - expected).abs() < 1e-12 * expected.abs(), "{got} {expected}");
        // An odd interval at the end, and a step 3x the previous one: the trapezoid there,
        // exact for a line.
        let line = |t: f64| 2.0 - t;
        let mut sums = SimpsonSums::new(1);
        for (i, t) in [0.0, 0.1, 0.4, 0.5].into_iter().enumerate() {
            sums.add(i == 0, t, &[line(t)]);
        }
        assert!((sums.finish()[0] - (2.0 * 0.5 - 0.125)).abs() < 1e-14);
    }

    #[test]
    fn exponential_step_weights_are_the_integrals_they_stand_for() {
        // Against a 20 000-interval Simpson rule of each integral, either side of the series'
        // threshold and far past it, and their sum against its closed form.
        for x in [0.0, 1e-6, 0.009_999, 0.010_001, 0.1, 1.0, 7.0, 40.0] {
            let n = 20_000;
            let (mut a, mut b) = (0.0, 0.0);
            for i in 0..=n {
                let t = i as f64 / n as f64;
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                } / (3.0 * n as f64);
                a += w * (-x * t).exp() * (1.0 - t);
                b += w * (-x * t).exp() * t;
            }
            let (wa, wb) = exponential_step_weights(x);
            assert!(
                (wa - a).abs() < 1e-11 * a.max(1e-3) && (wb - b).abs() < 1e-11 * b.max(1e-3),
                "{x}: {wa} {a}, {wb} {b}"
            );
            let sum = if x > 0.0 { -(-x).exp_m1() / x } else { 1.0 };
            assert!((wa + wb - sum).abs() < 1e-12, "{x}"); // the series cut after x^4: x^5 / 720 at most
        }
    }

    #[test]
    fn the_exponential_rule_is_exact_for_a_linear_source_where_the_trapezoid_is_bright() {
        // ∫_0^D e^{-β t} (1 + c t) dt in 10 steps of 0.5 optically: the exponential rule to
        // rounding, the trapezoid 1.1% high (the transmittance's curvature, Δτ² / 12 = 2.1% of
        // a constant source, less the growing source's).
        let (beta, c, length, n) = (0.01f64, 0.003f64, 500.0f64, 10);
        let source = |t: f64| 1.0 + c * t;
        let e = (-beta * length).exp();
        let exact = (1.0 - e) / beta + c * (1.0 - e * (1.0 + beta * length)) / (beta * beta);
        let h = length / n as f64;
        let (mut exponential, mut trapezoid) = (0.0, 0.0);
        for i in 0..n {
            let (t0, t1) = (i as f64 * h, (i + 1) as f64 * h);
            let (a, b) = exponential_step_weights(beta * h);
            exponential += h * (-beta * t0).exp() * (a * source(t0) + b * source(t1));
            trapezoid += 0.5 * h * ((-beta * t0).exp() * source(t0) + (-beta * t1).exp() * source(t1));
        }
        assert!((exponential / exact - 1.0).abs() < 1e-12, "{}", exponential / exact);
        assert!(trapezoid / exact - 1.0 > 0.01, "{}", trapezoid / exact);
    }
}
