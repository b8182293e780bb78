//! Transmittance `T(x, y) = exp(-∫_x^y β^e(z) dz)`: evaluated directly by marching, or read
//! from the transmittance table (the GPU's layout), with the sun treated as a point.

use super::march::{MarchSettings, march, march_step};
use super::medium::Medium;
use super::table::{MIN_LOG_SAMPLE, Table2};
use crate::geometry::{
    Radii, distance_to_bottom_boundary, distance_to_top_boundary, mu_along_ray, radius_along_ray, ray_intersects_ground,
};
use crate::parameterisation::{TransmittanceTableSize, transmittance_r_mu, transmittance_uv};
use rayon::prelude::*;

/// Optical depths, one per medium, from radius `r` along `mu` over `length_m` by the GPU
/// transmittance pass's rule (its twin is `optical_depth_march` in
/// `atmo-gpu/src/shaders/common.wgsl`, checked against this function): the trapezoid rule
/// on nodes shared by the channels, each step `min(L / n_min, Δτ_max / max_c β_c)` (the
/// CPU march's rule, [`march_all`](super::march::march_all)), so a thick fog is crossed in
/// optically thin steps. Channels whose depth passed `tau_stop` no longer shorten the steps,
/// and the march ends when all have (their transmittance is then below `e^-tau_stop`).
/// A node rounded a hair past the top boundary reads the top's density through
/// [`Medium::densities`](crate::reference::medium::Medium::densities) itself.
pub fn optical_depth_march(
    media: &[Medium],
    r: f64,
    mu: f64,
    length_m: f64,
    settings: &MarchSettings,
    tau_stop: f64,
) -> Vec<f64> {
    let radii = media[0].radii;
    let extinction = |d: f64| -> Vec<f64> {
        let densities = media[0].densities(radius_along_ray(r, mu, d) - radii.bottom_m);
        media.iter().map(|m| m.coefficients(&densities).extinction).collect()
    };
    let mut tau = vec![0.0; media.len()];
    if length_m.is_nan() || length_m <= 0.0 {
        return tau;
    }
    let max_step = length_m / settings.min_steps.max(1) as f64;
    let mut e = extinction(0.0);
    let mut d = 0.0;
    while d < length_m && tau.iter().any(|&t| t <= tau_stop) {
        let max_e = e.iter().zip(&tau).filter(|(_, t)| **t <= tau_stop).fold(0.0f64, |m, (e, _)| m.max(*e));
        let remaining = length_m - d;
        let by_depth = if max_e > 0.0 { settings.max_step_optical_depth / max_e } else { f64::INFINITY };
        let step = march_step(length_m, d, max_step, by_depth);
        let d_next = if step == remaining { length_m } else { d + step };
        let e_next = extinction(d_next);
        for c in 0..tau.len() {
            tau[c] += 0.5 * (e[c] + e_next[c]) * (d_next - d);
        }
        d = d_next;
        e = e_next;
    }
    tau
}

/// Transmittance over `length_m` from radius `r` along `mu`, by direct integration.
pub fn transmittance_along(medium: &Medium, r: f64, mu: f64, length_m: f64, settings: &MarchSettings) -> f64 {
    march(medium, r, mu, length_m, settings, |_| {})
}

/// Transmittance from radius `r` along `mu` to the top boundary; 0 when the ray hits the
/// ground first.
pub fn transmittance_to_top(medium: &Medium, r: f64, mu: f64, settings: &MarchSettings) -> f64 {
    if ray_intersects_ground(&medium.radii, r, mu) {
        return 0.0;
    }
    transmittance_along(medium, r, mu, distance_to_top_boundary(&medium.radii, r, mu), settings)
}

/// Transmittance from radius `r` along `mu` to the ground; `None` when the ray misses it.
pub fn transmittance_to_ground(medium: &Medium, r: f64, mu: f64, settings: &MarchSettings) -> Option<f64> {
    ray_intersects_ground(&medium.radii, r, mu)
        .then(|| transmittance_along(medium, r, mu, distance_to_bottom_boundary(&medium.radii, r, mu), settings))
}

/// Where transmittance comes from in a solver: integrated on the spot or read from a table.
pub trait Transmittance: Sync {
    /// Transmittance of channel `c` from radius `r` towards a point sun at cosine `mu_s`
    /// (0 when the planet is in the way).
    fn to_sun(&self, c: usize, r: f64, mu_s: f64) -> f64;
    /// Transmittance of channel `c` over the first `d` metres of the ray from `r` along `mu`
    /// (`hits_ground`: whether that ray hits the ground).
    fn between(&self, c: usize, r: f64, mu: f64, d: f64, hits_ground: bool) -> f64;
    /// [`Transmittance::to_sun`] for every channel into `out`.
    fn to_sun_all(&self, r: f64, mu_s: f64, out: &mut [f64]) {
        for (c, o) in out.iter_mut().enumerate() {
            *o = self.to_sun(c, r, mu_s);
        }
    }
    /// Transmittance towards the sun from a point known to see it (on the lit part of a
    /// ray, [`crate::geometry::planet_shadow_interval`]): no ground test, so a point on the
    /// shadow's edge gets the limit of its lit side, the grazing ray's transmittance.
    fn to_sun_unoccluded(&self, c: usize, r: f64, mu_s: f64) -> f64;
    /// [`Transmittance::to_sun_unoccluded`] for channels `first..first + out.len()`.
    fn to_sun_unoccluded_all(&self, first: usize, r: f64, mu_s: f64, out: &mut [f64]) {
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.to_sun_unoccluded(first + k, r, mu_s);
        }
    }
}

/// Transmittance integrated on the spot (the accurate, slow source).
#[derive(Debug, Clone)]
pub struct DirectTransmittance {
    /// One medium per channel.
    pub media: Vec<Medium>,
    /// How finely rays are integrated.
    pub settings: MarchSettings,
}

impl Transmittance for DirectTransmittance {
    fn to_sun(&self, c: usize, r: f64, mu_s: f64) -> f64 {
        transmittance_to_top(&self.media[c], r, mu_s, &self.settings)
    }
    fn between(&self, c: usize, r: f64, mu: f64, d: f64, _hits_ground: bool) -> f64 {
        transmittance_along(&self.media[c], r, mu, d, &self.settings)
    }
    fn to_sun_unoccluded(&self, c: usize, r: f64, mu_s: f64) -> f64 {
        let d = distance_to_top_boundary(&self.media[c].radii, r, mu_s);
        transmittance_along(&self.media[c], r, mu_s, d, &self.settings)
    }
}

/// The transmittance table: `T` to the top boundary for every `(r, mu)` of rays that do not
/// hit the ground, in the layout of [`transmittance_uv`].
#[derive(Debug, Clone, PartialEq)]
pub struct TransmittanceTable {
    /// The values, one channel per wavelength.
    pub table: Table2,
    /// Radii the table was built for.
    pub radii: Radii,
    /// The altitude axis's ground refinement `k` ([`transmittance_uv`]).
    pub ground_refinement: f64,
    /// Whether lookups interpolate the optical depth `-ln T` rather than `T`
    /// ([`crate::Atmosphere::transmittance_in_optical_depth`]): in a fog the sun's
    /// transmittance falls by more than an e-fold between the altitude rows 52 and 109 m up,
    /// and a linear interpolation of the exponential reads it high. Default false (set by
    /// [`TransmittanceTable::interpolated_in_optical_depth`]).
    pub in_optical_depth: bool,
}

impl TransmittanceTable {
    /// Computes the table for `media` (one per channel) with its altitude axis refined by
    /// `ground_refinement` ([`transmittance_uv`]), integrating each texel's ray directly.
    pub fn compute(
        media: &[Medium],
        size: TransmittanceTableSize,
        ground_refinement: f64,
        settings: &MarchSettings,
    ) -> Self {
        let radii = media[0].radii;
        let mut table = Table2::zeros(size.width, size.height, media.len());
        let row_len = size.width as usize * media.len();
        table.data.par_chunks_mut(row_len).enumerate().for_each(|(y, row)| {
            for x in 0..size.width as usize {
                let uv = [(x as f64 + 0.5) / size.width as f64, (y as f64 + 0.5) / size.height as f64];
                let (r, mu) = transmittance_r_mu(&radii, size, ground_refinement, uv);
                let d = distance_to_top_boundary(&radii, r, mu);
                for (c, m) in media.iter().enumerate() {
                    row[x * media.len() + c] = transmittance_along(m, r, mu, d, settings);
                }
            }
        });
        Self { table, radii, ground_refinement, in_optical_depth: false }
    }

    /// The same table read in its optical depth (`in_optical_depth`) or not.
    pub fn interpolated_in_optical_depth(self, in_optical_depth: bool) -> Self {
        Self { in_optical_depth, ..self }
    }

    /// Every channel at texture coordinates `uv` into `out`, interpolated in `T` or in `-ln T`.
    fn sample_all(&self, uv: [f64; 2], out: &mut [f64]) {
        if self.in_optical_depth { self.table.sample_all_log(uv, out) } else { self.table.sample_all(uv, out) }
    }

    /// The table's size.
    pub fn size(&self) -> TransmittanceTableSize {
        TransmittanceTableSize { width: self.table.width, height: self.table.height }
    }

    /// `T` to the top boundary of a ray that does not hit the ground.
    pub fn to_top(&self, c: usize, r: f64, mu: f64) -> f64 {
        let uv = transmittance_uv(&self.radii, self.size(), self.ground_refinement, r, mu);
        if self.in_optical_depth { self.table.sample_log(uv, c) } else { self.table.sample(uv, c) }
    }
}

impl Transmittance for TransmittanceTable {
    fn to_sun(&self, c: usize, r: f64, mu_s: f64) -> f64 {
        if ray_intersects_ground(&self.radii, r, mu_s) { 0.0 } else { self.to_top(c, r, mu_s) }
    }

    fn to_sun_all(&self, r: f64, mu_s: f64, out: &mut [f64]) {
        if ray_intersects_ground(&self.radii, r, mu_s) {
            out.iter_mut().for_each(|o| *o = 0.0);
        } else {
            self.sample_all(transmittance_uv(&self.radii, self.size(), self.ground_refinement, r, mu_s), out);
        }
    }

    fn to_sun_unoccluded(&self, c: usize, r: f64, mu_s: f64) -> f64 {
        self.to_top(c, r, mu_s)
    }

    fn to_sun_unoccluded_all(&self, first: usize, r: f64, mu_s: f64, out: &mut [f64]) {
        if first == 0 && out.len() == self.table.channels {
            self.sample_all(transmittance_uv(&self.radii, self.size(), self.ground_refinement, r, mu_s), out);
        } else {
            for (k, o) in out.iter_mut().enumerate() {
                *o = self.to_top(first + k, r, mu_s);
            }
        }
    }

    /// `T(r, mu, d)` from two table reads (Bruneton 2017): `T_top(r, mu) / T_top(r_d, mu_d)`
    /// for rays to the sky, `T_top(r_d, -mu_d) / T_top(r, -mu)` for rays to the ground,
    /// capped at 1; 0 where the divisor is 0, or (read in the optical depth) at the floor
    /// [`MIN_LOG_SAMPLE`], where the quotient of two floored reads would say 1.
    fn between(&self, c: usize, r: f64, mu: f64, d: f64, hits_ground: bool) -> f64 {
        let r_d = radius_along_ray(r, mu, d).clamp(self.radii.bottom_m, self.radii.top_m);
        let mu_d = mu_along_ray(r, mu, d);
        let (num, den) = if hits_ground {
            (self.to_top(c, r_d, -mu_d), self.to_top(c, r, -mu))
        } else {
            (self.to_top(c, r, mu), self.to_top(c, r_d, mu_d))
        };
        if self.in_optical_depth && den <= MIN_LOG_SAMPLE * (1.0 + 1e-9) {
            return 0.0;
        }
        let t = num / den;
        if t.is_finite() { t.min(1.0) } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atmosphere::{Atmosphere, AtmosphereModel};

    fn earth() -> Vec<Medium> {
        Medium::from_model(&AtmosphereModel::new(&Atmosphere::earth()).unwrap())
    }

    #[test]
    fn shared_node_march_agrees_with_the_single_channel_march() {
        let media = earth();
        let r = media[0].radii.bottom_m + 500.0;
        for mu in [1.0, 0.3, 0.02, -0.01] {
            let d = distance_to_top_boundary(&media[0].radii, r, mu);
            let settings = MarchSettings::steps(500);
            let tau = optical_depth_march(&media, r, mu, d, &settings, 1e3);
            for (c, m) in media.iter().enumerate() {
                let marched = transmittance_along(m, r, mu, d, &MarchSettings::steps(4000));
                assert!(((-tau[c]).exp() / marched - 1.0).abs() < 2e-4, "mu {mu} channel {c}");
            }
        }
        // Past tau_stop the march ends early: the depth is at least tau_stop, short of the
        // whole ray's.
        let mu = -0.01;
        let d = distance_to_top_boundary(&media[0].radii, r, mu);
        let full = optical_depth_march(&media, r, mu, d, &MarchSettings::steps(500), 1e3);
        let stopped = optical_depth_march(&media, r, mu, d, &MarchSettings::steps(500), 1.0);
        for c in 0..media.len() {
            assert!(stopped[c] >= 1.0 || (stopped[c] - full[c]).abs() < 1e-9);
            assert!(stopped[c] <= full[c] + 1e-9);
        }
    }

    #[test]
    fn vertical_transmittance_matches_the_analytic_optical_depth() {
        // Straight up from the ground, each exponential layer's optical depth is
        // β H (1 - exp(-60 km / H)), ozone's is its column times the cross-section.
        let m = earth()[1];
        let (br, _) = m.rayleigh.unwrap();
        let (_, be, _) = m.mie[0];
        let (bo, _) = m.ozone.unwrap();
        let tau = br * 8000.0 * (1.0 - (-60_000.0f64 / 8000.0).exp())
            + be * 1200.0 * (1.0 - (-50.0f64).exp())
            + bo * 15_000.0;
        let t = transmittance_to_top(&m, m.radii.bottom_m, 1.0, &MarchSettings::steps(2000));
        assert!((t / (-tau).exp() - 1.0).abs() < 1e-6, "{t} vs {}", (-tau).exp());
    }

    #[test]
    fn ground_and_top_are_exclusive() {
        let m = earth()[0];
        let r = m.radii.bottom_m + 1000.0;
        assert_eq!(transmittance_to_top(&m, r, -1.0, &MarchSettings::steps(100)), 0.0);
        let t = transmittance_to_ground(&m, r, -1.0, &MarchSettings::steps(100)).unwrap();
        assert!(t > 0.98 && t < 1.0);
        assert!(transmittance_to_ground(&m, r, 1.0, &MarchSettings::steps(100)).is_none());
    }

    #[test]
    fn a_fog_read_in_its_optical_depth_is_closer_and_floored_reads_divide_to_zero() {
        let model = AtmosphereModel::new(&crate::Preset::Fog.atmosphere()).unwrap();
        assert!(model.transmittance_in_optical_depth);
        let media = Medium::from_model(&model);
        let settings = MarchSettings { min_steps: 500, max_step_optical_depth: 0.01 };
        let in_t = TransmittanceTable::compute(
            &media,
            TransmittanceTableSize { width: 128, height: 32 },
            model.altitude_ground_refinement,
            &settings,
        );
        let in_depth = in_t.clone().interpolated_in_optical_depth(true);
        let direct = DirectTransmittance { media: media.clone(), settings };
        // The sun 30 deg from the zenith from between the fog's altitude rows.
        let bottom = model.radii.bottom_m;
        let (mut worst_t, mut worst_depth) = (0.0f64, 0.0f64);
        for h in [2.0, 10.0, 30.0, 75.0, 150.0] {
            let exact = direct.to_sun(1, bottom + h, 0.866);
            worst_t = worst_t.max((in_t.to_sun(1, bottom + h, 0.866) / exact - 1.0).abs());
            worst_depth = worst_depth.max((in_depth.to_sun(1, bottom + h, 0.866) / exact - 1.0).abs());
        }
        eprintln!(
            "fog, sun's transmittance 2..150 m up: read in the optical depth {worst_depth:.2e}, in T {worst_t:.2e}"
        );
        assert!(worst_depth < 0.5 * worst_t, "in the optical depth {worst_depth:e}, in T {worst_t:e}");
        // A grazing ray 1 m up through kilometres of fog: both reads floored, 0 between them
        // (as the quotient 0 / 0 of the reads in T), not the floors' quotient 1.
        let (r, mu) = (bottom + 1.0, 1e-3);
        assert!(in_depth.to_top(1, r, mu) <= MIN_LOG_SAMPLE * 1.000_001);
        assert_eq!(in_depth.between(1, r, mu, 10.0, false), 0.0);
        assert_eq!(in_t.between(1, r, mu, 10.0, false), 0.0);
    }

    #[test]
    fn table_matches_direct_integration() {
        let media = earth();
        let settings = MarchSettings::steps(500);
        let table = TransmittanceTable::compute(&media, TransmittanceTableSize::default(), 0.0, &settings);
        let direct = DirectTransmittance { media: media.clone(), settings };
        let radii = media[0].radii;
        let mut worst: f64 = 0.0;
        for r in [radii.bottom_m, radii.bottom_m + 1500.0, radii.bottom_m + 25_000.0, radii.top_m - 10.0] {
            for mu in [1.0, 0.5, 0.2, 0.05] {
                for c in 0..3 {
                    let a = table.to_sun(c, r, mu);
                    let b = direct.to_sun(c, r, mu);
                    worst = worst.max((a - b).abs());
                }
            }
        }
        assert!(worst < 2e-3, "{worst}");
        // Ratios along a ray to the ground and to the sky.
        let r = radii.bottom_m + 2000.0;
        for (mu, ground) in [(-0.5, true), (0.3, false)] {
            let d = 3000.0; // short of the ground, 4 km away along mu = -0.5
            let a = table.between(0, r, mu, d, ground);
            let b = direct.between(0, r, mu, d, ground);
            assert!((a - b).abs() < 2e-3, "{a} {b}");
        }
        assert_eq!(table.to_sun(0, r, -0.9), 0.0);
        let mut all = [0.0; 3];
        table.to_sun_all(r, 0.4, &mut all);
        assert_eq!(all, [table.to_sun(0, r, 0.4), table.to_sun(1, r, 0.4), table.to_sun(2, r, 0.4)]);
        assert_eq!(table.size(), TransmittanceTableSize::default());
    }
}
