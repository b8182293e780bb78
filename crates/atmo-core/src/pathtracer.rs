//! An independent spectral Monte Carlo path tracer in the spherical atmosphere: the check of
//! the orders solver.
//!
//! It shares no integration code with the solver: free paths are sampled by delta tracking
//! (Woodcock) with a majorant bounded above the lowest altitude of the remaining segment,
//! transmittance to the sun is estimated by ratio tracking, scattering directions are drawn
//! from the phase functions by rejection, and the Lambertian ground reflects by cosine
//! sampling. Light from the sun (a point source) is collected by next-event estimation at
//! every scattering event and ground reflection; the unscattered sun is never counted.
//! Absorption (ozone, aerosols with albedo below 1) weights the path by the local
//! single-scattering albedo; long paths end by Russian roulette, unbiased.

use crate::phase::{cornette_shanks_phase, rayleigh_phase};
use crate::reference::medium::Medium;
use glam::DVec3;
use rand_pcg::Pcg64Mcg;
use rand_pcg::rand_core::{Rng, SeedableRng};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Settings of the path tracer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathTracerSettings {
    /// Paths per estimate. Default 20 000.
    pub samples: usize,
    /// Seed of the random sequence; the same seed gives the same estimate. Default 1.
    /// Estimates that are summed (a flux over many directions, an average over pixels)
    /// need a seed each: with one seed their paths share the random sequence, their errors
    /// are correlated and do not average out (a fog's net flux over 576 directions came out
    /// 1..2% off with one seed, within its σ of 0.3% with one a direction:
    /// `--example fog_energy_balance`).
    pub seed: u64,
    /// Most scattering events or reflections of a path. Default 100 000.
    pub max_bounces: usize,
}

impl Default for PathTracerSettings {
    fn default() -> Self {
        Self { samples: 20_000, seed: 1, max_bounces: 100_000 }
    }
}

/// A Monte Carlo estimate: the mean and its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Mean of the samples.
    pub mean: f64,
    /// Standard error of the mean, `sqrt(var / n)`.
    pub std_error: f64,
}

/// A ray's geometry against the planet: the distance to where it leaves the atmosphere and
/// whether it ends on the ground.
///
/// A ray going down from above the ground hits it at the sphere's near root, however close
/// (a view along the horizon from the ground scatters within millimetres of it, and a
/// threshold on the distance had sent those points' downward rays through the planet, in
/// the ground's density of air); from a point on the ground (or below it by rounding) a ray
/// going down hits at once and one going up or along the ground leaves it.
fn exit_distance(medium: &Medium, p: DVec3, w: DVec3) -> Option<(f64, bool)> {
    // |p + t w|² = R²: t² + 2 (p·w) t + |p|² - R² = 0.
    let b = p.dot(w);
    let c_len = p.length_squared();
    if b < 0.0 {
        let c = c_len - medium.radii.bottom_m * medium.radii.bottom_m;
        if c <= 0.0 {
            return Some((0.0, true));
        }
        let disc = b * b - c;
        if disc >= 0.0 {
            // The near root -b - sqrt(disc), as c / (-b + sqrt(disc)): no cancellation when
            // the point is just above the ground.
            return Some((c / (-b + disc.sqrt()), true));
        }
    }
    let c = c_len - medium.radii.top_m * medium.radii.top_m;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let t = -b + disc.sqrt();
    (t > 0.0).then_some((t, false))
}

/// The largest extinction on the segment `[t0, t1]` of the ray from `p` along `w`.
fn majorant(medium: &Medium, p: DVec3, w: DVec3, t0: f64, t1: f64) -> f64 {
    let closest = (-p.dot(w)).clamp(t0, t1);
    let r_min = (p + closest * w).length();
    medium.max_extinction_above(r_min - medium.radii.bottom_m)
}

struct Sampler(Pcg64Mcg);

impl Sampler {
    /// A uniform number in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Delta tracking along `[0, t_max]`: the distance of the first real collision, or `None`.
fn free_flight(medium: &Medium, p: DVec3, w: DVec3, t_max: f64, rng: &mut Sampler) -> Option<f64> {
    let mut t = 0.0;
    loop {
        let bound = majorant(medium, p, w, t, t_max);
        if bound <= 0.0 {
            return None;
        }
        t -= (1.0 - rng.uniform()).ln() / bound;
        if t >= t_max {
            return None;
        }
        let extinction = medium.at_radius((p + t * w).length()).extinction;
        if rng.uniform() * bound < extinction {
            return Some(t);
        }
    }
}

/// Ratio tracking: an unbiased estimate of the transmittance from `p` along `w` to the top
/// boundary (0 when the ground is in the way).
fn transmittance_estimate(medium: &Medium, p: DVec3, w: DVec3, rng: &mut Sampler) -> f64 {
    let Some((t_max, ground)) = exit_distance(medium, p, w) else { return 1.0 };
    if ground {
        return 0.0;
    }
    let mut t = 0.0;
    let mut transmittance = 1.0;
    loop {
        let bound = majorant(medium, p, w, t, t_max);
        if bound <= 0.0 {
            return transmittance;
        }
        t -= (1.0 - rng.uniform()).ln() / bound;
        if t >= t_max {
            return transmittance;
        }
        transmittance *= 1.0 - medium.at_radius((p + t * w).length()).extinction / bound;
        if transmittance < 1e-3 {
            // Russian roulette on the estimate itself keeps long optically thick paths short.
            if rng.uniform() < 0.5 {
                return 0.0;
            }
            transmittance *= 2.0;
        }
    }
}

/// A unit vector at cosine `cos` from `w`, at a uniform azimuth.
fn rotate_about(w: DVec3, cos: f64, rng: &mut Sampler) -> DVec3 {
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let phi = 2.0 * PI * rng.uniform();
    let (a, b) = w.any_orthonormal_pair();
    (w * cos + (a * phi.cos() + b * phi.sin()) * sin).normalize()
}

/// A scattering cosine drawn from Rayleigh's phase function (rejection from uniform).
fn sample_rayleigh_cosine(rng: &mut Sampler) -> f64 {
    loop {
        let cos = 2.0 * rng.uniform() - 1.0;
        if 2.0 * rng.uniform() < 1.0 + cos * cos {
            return cos;
        }
    }
}

/// A scattering cosine drawn from the Cornette-Shanks phase function: Henyey-Greenstein by
/// inversion, accepted with probability `(1 + cos²) / 2`.
fn sample_cornette_shanks_cosine(g: f64, rng: &mut Sampler) -> f64 {
    loop {
        let u = rng.uniform();
        let cos = if g.abs() < 1e-6 {
            2.0 * u - 1.0
        } else {
            let k = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
            ((1.0 + g * g - k * k) / (2.0 * g)).clamp(-1.0, 1.0)
        };
        if 2.0 * rng.uniform() < 1.0 + cos * cos {
            return cos;
        }
    }
}

/// One path's contribution to the radiance seen from `origin` along `view`, the sun along `sun`.
fn trace_path(
    medium: &Medium,
    origin: DVec3,
    view: DVec3,
    sun: DVec3,
    settings: &PathTracerSettings,
    rng: &mut Sampler,
) -> f64 {
    let mut p = origin;
    let mut w = view;
    // From space, jump to the top boundary (vacuum in between).
    if p.length() > medium.radii.top_m {
        let b = p.dot(w);
        let disc = b * b - (p.length_squared() - medium.radii.top_m * medium.radii.top_m);
        if disc < 0.0 || -b - disc.sqrt() < 0.0 {
            return 0.0;
        }
        p += w * (-b - disc.sqrt()) * (1.0 + 1e-12);
    }
    let e_sun = medium.solar_irradiance;
    let mut throughput = 1.0;
    let mut radiance = 0.0;
    for bounce in 0..settings.max_bounces {
        let Some((t_max, ends_on_ground)) = exit_distance(medium, p, w) else { break };
        match free_flight(medium, p, w, t_max, rng) {
            Some(t) => {
                p += t * w;
                let k = medium.at_radius(p.length());
                let scattering = k.rayleigh_scattering + k.mie_scattering;
                throughput *= scattering / k.extinction;
                let rayleigh = rng.uniform() * scattering < k.rayleigh_scattering;
                let cos_sun = w.dot(sun);
                let phase =
                    if rayleigh { rayleigh_phase(cos_sun) } else { cornette_shanks_phase(medium.mie_g, cos_sun) };
                radiance += throughput * e_sun * phase * transmittance_estimate(medium, p, sun, rng);
                let cos = if rayleigh {
                    sample_rayleigh_cosine(rng)
                } else {
                    sample_cornette_shanks_cosine(medium.mie_g, rng)
                };
                w = rotate_about(w, cos, rng);
            }
            None if ends_on_ground => {
                p += t_max * w;
                let normal = p.normalize();
                p = normal * medium.radii.bottom_m;
                let cos_sun = normal.dot(sun);
                if cos_sun > 0.0 {
                    radiance += throughput * medium.ground_albedo / PI
                        * e_sun
                        * cos_sun
                        * transmittance_estimate(medium, p, sun, rng);
                }
                throughput *= medium.ground_albedo;
                // Cosine-weighted hemisphere: cos θ = sqrt(u).
                w = rotate_about(normal, rng.uniform().sqrt(), rng);
            }
            None => break,
        }
        if throughput <= 0.0 {
            break;
        }
        if bounce >= 3 && throughput < 0.5 {
            let survive = throughput / 0.5;
            if rng.uniform() >= survive {
                break;
            }
            throughput /= survive;
        }
    }
    radiance
}

/// The radiance (W/(m^2 sr nm), direct sun excluded) reaching `observer` (planet-centred, m)
/// along the unit vector `view`, the sun along the unit vector `sun`, with its standard error.
pub fn radiance(medium: &Medium, observer: DVec3, view: DVec3, sun: DVec3, settings: &PathTracerSettings) -> Estimate {
    const CHUNK: usize = 256;
    let chunks = settings.samples.div_ceil(CHUNK);
    let (sum, sum_sq, count) = (0..chunks)
        .into_par_iter()
        .map(|chunk| {
            let stream =
                settings.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (chunk as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
            let mut rng = Sampler(Pcg64Mcg::seed_from_u64(stream));
            let n = CHUNK.min(settings.samples - chunk * CHUNK);
            let (mut s, mut s2) = (0.0, 0.0);
            for _ in 0..n {
                let l = trace_path(medium, observer, view, sun, settings, &mut rng);
                s += l;
                s2 += l * l;
            }
            (s, s2, n)
        })
        .reduce(|| (0.0, 0.0, 0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2));
    let n = count.max(1) as f64;
    let mean = sum / n;
    let variance = (sum_sq / n - mean * mean).max(0.0) * n / (n - 1.0).max(1.0);
    Estimate { mean, std_error: (variance / n).sqrt() }
}

/// [`radiance`] for an observer at radius `r` on the z axis, with view and sun given by
/// `(mu, mu_s, nu)` as in the tables (the sun in the x-z plane).
pub fn radiance_at(medium: &Medium, r: f64, mu: f64, mu_s: f64, nu: f64, settings: &PathTracerSettings) -> Estimate {
    let sun = crate::geometry::sun_vector(mu_s);
    let view = crate::geometry::view_vector(mu, mu_s, nu).normalize();
    radiance(medium, DVec3::new(0.0, 0.0, r.max(medium.radii.bottom_m)), view, sun, settings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rng() -> Sampler {
        Sampler(Pcg64Mcg::seed_from_u64(7))
    }

    #[test]
    fn phase_sampling_matches_the_phase_functions() {
        // Histogram of sampled cosines against the density 2π P(cos).
        for g in [0.0, 0.8, -0.5] {
            let mut r = rng();
            let bins = 20;
            let n = 400_000;
            let mut hist = vec![0usize; bins];
            for _ in 0..n {
                let c =
                    if g == 0.0 { sample_rayleigh_cosine(&mut r) } else { sample_cornette_shanks_cosine(g, &mut r) };
                hist[(((c + 1.0) / 2.0 * bins as f64) as usize).min(bins - 1)] += 1;
            }
            for (i, &h) in hist.iter().enumerate() {
                // The bin's probability, 2π ∫ P dcos, by a fine midpoint rule.
                let lo = -1.0 + 2.0 * i as f64 / bins as f64;
                let width = 2.0 / bins as f64;
                let sub = 1000;
                let integral: f64 = (0..sub)
                    .map(|k| {
                        let c = lo + (k as f64 + 0.5) * width / sub as f64;
                        if g == 0.0 { rayleigh_phase(c) } else { cornette_shanks_phase(g, c) }
                    })
                    .sum::<f64>()
                    * width
                    / sub as f64;
                let expected = 2.0 * PI * integral * n as f64;
                let sigma = expected.sqrt();
                assert!(
                    (h as f64 - expected).abs() < 5.0 * sigma + 0.03 * expected,
                    "g {g} bin {i}: {h} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn rays_going_down_hit_the_ground_however_close_it_is() {
        let model = crate::AtmosphereModel::new(&crate::Atmosphere::earth()).unwrap();
        let medium = Medium::from_model(&model).swap_remove(0);
        let bottom = medium.radii.bottom_m;
        let down = DVec3::new(0.0, 0.866_025_403_784_438_6, -0.5);
        // 1 mm up, 30 deg down: the ground 2 mm away (a threshold of 6 mm once let it through
        // the planet).
        let (t, ground) = exit_distance(&medium, DVec3::new(0.0, 0.0, bottom + 1e-3), down).unwrap();
        assert!(ground && (t - 2e-3).abs() < 1e-9, "{t}");
        // On the ground: down hits at once, up and along leave the atmosphere.
        assert_eq!(exit_distance(&medium, DVec3::new(0.0, 0.0, bottom), down), Some((0.0, true)));
        for w in [DVec3::Z, DVec3::X] {
            let (t, ground) = exit_distance(&medium, DVec3::new(0.0, 0.0, bottom), w).unwrap();
            assert!(!ground && t > 0.0);
        }
        // 1 m up, just below the horizon: the ground at the tangent's near root (3.57 km).
        let r = bottom + 1.0;
        let mu = crate::geometry::horizon_mu(&medium.radii, r) - 1e-6;
        let w = DVec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
        let (t, ground) = exit_distance(&medium, DVec3::new(0.0, 0.0, r), w).unwrap();
        let expected = crate::geometry::distance_to_bottom_boundary(&medium.radii, r, mu);
        assert!(ground && (t - expected).abs() < 1e-6 * expected, "{t} {expected}");
    }

    #[test]
    fn rotation_keeps_the_cosine() {
        let mut r = rng();
        let w = DVec3::new(0.3, -0.5, 0.8).normalize();
        for cos in [-1.0, -0.3, 0.0, 0.7, 1.0] {
            let v = rotate_about(w, cos, &mut r);
            assert!((v.dot(w) - cos).abs() < 1e-12 && (v.length() - 1.0).abs() < 1e-12);
        }
    }
}

/// `(mu, mu_s, nu)` of a view at `view_zenith_deg` with the sun at `sun_zenith_deg` and
/// `relative_azimuth_deg` between their azimuths.
pub fn view_cosines(view_zenith_deg: f64, sun_zenith_deg: f64, relative_azimuth_deg: f64) -> (f64, f64, f64) {
    let (v, s, a) = (view_zenith_deg.to_radians(), sun_zenith_deg.to_radians(), relative_azimuth_deg.to_radians());
    (v.cos(), s.cos(), v.cos() * s.cos() + v.sin() * s.sin() * a.cos())
}

/// One value of the orders solver set against the path tracer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// Observer altitude, m.
    pub altitude_m: f64,
    /// View, sun and view-sun cosines.
    pub cosines: (f64, f64, f64),
    /// Wavelength, nm.
    pub wavelength_nm: f64,
    /// The solver's radiance, W/(m^2 sr nm).
    pub reference: f64,
    /// The path tracer's estimate.
    pub estimate: Estimate,
}

impl Comparison {
    /// Whether the two agree within `max(3 standard errors, 1%)`.
    pub fn agrees(&self) -> bool {
        (self.reference - self.estimate.mean).abs()
            <= (3.0 * self.estimate.std_error).max(0.01 * self.estimate.mean.abs())
    }
}

impl std::fmt::Display for Comparison {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (mu, mu_s, nu) = self.cosines;
        write!(
            f,
            "alt {} mu {mu:.5} mu_s {mu_s:.4} nu {nu:.4} {} nm: reference {:.5e}, path tracer {:.5e} ± {:.1e} ({:+.2}%)",
            self.altitude_m,
            self.wavelength_nm,
            self.reference,
            self.estimate.mean,
            self.estimate.std_error,
            100.0 * (self.reference / self.estimate.mean - 1.0)
        )
    }
}

/// Compares `solution` with the path tracer (`samples` paths a value) from `altitude_m`
/// for each `(mu, mu_s, nu)` of `views` and each wavelength.
pub fn compare_with_reference(
    solution: &crate::reference::ReferenceSolution,
    altitude_m: f64,
    views: &[(f64, f64, f64)],
    samples: usize,
) -> Vec<Comparison> {
    let r = solution.radii().bottom_m + altitude_m;
    let mut out = Vec::new();
    for &(mu, mu_s, nu) in views {
        let reference = solution.radiance(r, mu, mu_s, nu);
        for (c, medium) in solution.media.iter().enumerate() {
            let settings = PathTracerSettings { samples, seed: 7 + c as u64, ..Default::default() };
            let estimate = radiance_at(medium, r, mu, mu_s, nu, &settings);
            out.push(Comparison {
                altitude_m,
                cosines: (mu, mu_s, nu),
                wavelength_nm: medium.wavelength_nm,
                reference: reference[c],
                estimate,
            });
        }
    }
    out
}
