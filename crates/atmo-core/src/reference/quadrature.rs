//! Direction sets for integrals over the sphere and the upper hemisphere: midpoint rules in
//! the zenith angle `θ` and the azimuth `φ`, `dω = sin θ dθ dφ`.

use glam::DVec3;
use std::f64::consts::PI;

/// A direction and its solid-angle weight, sr.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightedDirection {
    /// Unit vector, z up.
    pub direction: DVec3,
    /// Solid angle it stands for, sr.
    pub solid_angle_sr: f64,
}

fn grid(theta_count: usize, phi_count: usize, theta_max: f64) -> Vec<WeightedDirection> {
    let mut out = Vec::with_capacity(theta_count * phi_count);
    band(&mut out, theta_count, phi_count, 0.0, theta_max);
    out
}

/// Appends a midpoint grid over the zenith-angle band `[theta_min, theta_max]`.
fn band(out: &mut Vec<WeightedDirection>, theta_count: usize, phi_count: usize, theta_min: f64, theta_max: f64) {
    let d_theta = (theta_max - theta_min) / theta_count as f64;
    let d_phi = 2.0 * PI / phi_count as f64;
    for j in 0..theta_count {
        let theta = theta_min + (j as f64 + 0.5) * d_theta;
        let (st, ct) = theta.sin_cos();
        for i in 0..phi_count {
            let phi = (i as f64 + 0.5) * d_phi;
            let (sp, cp) = phi.sin_cos();
            out.push(WeightedDirection {
                direction: DVec3::new(cp * st, sp * st, ct),
                solid_angle_sr: st * d_theta * d_phi,
            });
        }
    }
}

/// `theta_count x phi_count` directions over the sphere, split at the zenith angle
/// `horizon_theta` (the ground's horizon): the sky band and the ground band each get a
/// midpoint rule in proportion to their angular size (at least one row each), so that the
/// jump of the incident light at the horizon falls between rows, not inside one.
pub fn sphere_directions_split(theta_count: usize, phi_count: usize, horizon_theta: f64) -> Vec<WeightedDirection> {
    let h = horizon_theta.clamp(1e-6, PI - 1e-6);
    let sky = ((theta_count as f64 * h / PI).round() as usize).clamp(1, theta_count.max(2) - 1);
    let ground = theta_count.max(2) - sky;
    let mut out = Vec::with_capacity((sky + ground) * phi_count);
    band(&mut out, sky, phi_count, 0.0, h);
    band(&mut out, ground, phi_count, h, PI);
    out
}

/// Appends `rows x phi_count` directions over the zenith-angle band between `theta_h` (the
/// horizon) and `theta_end` (0 or π), graded towards the horizon:
/// `θ(y) = θ_h + (θ_end - θ_h) y²` at the midpoints `y = (j + 1/2) / rows`, so that
/// `dθ = 2 (θ_end - θ_h) y dy` and row `j` stands for `sin θ |dθ/dy| / rows` per unit of
/// `φ`. The weights are scaled so that the band sums to its exact solid angle
/// `2π |cos θ_h - cos θ_end|`.
fn graded_band(out: &mut Vec<WeightedDirection>, rows: usize, phi_count: usize, theta_h: f64, theta_end: f64) {
    let first = out.len();
    let span = theta_end - theta_h;
    let d_phi = 2.0 * PI / phi_count as f64;
    for j in 0..rows {
        let y = (j as f64 + 0.5) / rows as f64;
        let theta = theta_h + span * y * y;
        let (st, ct) = theta.sin_cos();
        let weight = st * (2.0 * span * y).abs() / rows as f64 * d_phi;
        for i in 0..phi_count {
            let (sp, cp) = ((i as f64 + 0.5) * d_phi).sin_cos();
            out.push(WeightedDirection { direction: DVec3::new(cp * st, sp * st, ct), solid_angle_sr: weight });
        }
    }
    let sum: f64 = out[first..].iter().map(|d| d.solid_angle_sr).sum();
    let exact = 2.0 * PI * (theta_h.cos() - theta_end.cos()).abs();
    if sum > 0.0 {
        out[first..].iter_mut().for_each(|d| d.solid_angle_sr *= exact / sum);
    }
}

/// `theta_count x phi_count` directions over the sphere split at the horizon as
/// [`sphere_directions_split`], each band's rows graded towards the horizon
/// (`θ = θ_h ∓ span y²`): the light arriving at a point in the air peaks in a few degrees
/// around its horizon (the long grazing paths above it, the haze and bright ground below),
/// which uniform rows of `180 / theta_count` degrees smear. Measured on the reference's
/// density at 10 km: 16 x 32 graded within 0.13% (earth) of 64 x 128, uniform 1.9%.
pub fn sphere_directions_horizon_graded(
    theta_count: usize,
    phi_count: usize,
    horizon_theta: f64,
) -> Vec<WeightedDirection> {
    let h = horizon_theta.clamp(1e-6, PI - 1e-6);
    let sky = ((theta_count as f64 * h / PI).round() as usize).clamp(1, theta_count.max(2) - 1);
    let ground = theta_count.max(2) - sky;
    let mut out = Vec::with_capacity((sky + ground) * phi_count);
    graded_band(&mut out, sky, phi_count, h, 0.0);
    graded_band(&mut out, ground, phi_count, h, PI);
    out
}

/// `theta_count x phi_count` directions over the whole sphere.
pub fn sphere_directions(theta_count: usize, phi_count: usize) -> Vec<WeightedDirection> {
    grid(theta_count, phi_count, PI)
}

/// `theta_count x phi_count` directions over the upper hemisphere (`z > 0`).
pub fn hemisphere_directions(theta_count: usize, phi_count: usize) -> Vec<WeightedDirection> {
    grid(theta_count, phi_count, 0.5 * PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solid_angles_sum_to_the_domain() {
        let s: f64 = sphere_directions(16, 32).iter().map(|d| d.solid_angle_sr).sum();
        assert!((s / (4.0 * PI) - 1.0).abs() < 2e-3, "{s}");
        let h = hemisphere_directions(16, 64);
        assert!(h.iter().all(|d| d.direction.z > 0.0 && (d.direction.length() - 1.0).abs() < 1e-12));
        let split = sphere_directions_split(16, 32, 1.7);
        assert_eq!(split.len(), 16 * 32);
        let s: f64 = split.iter().map(|d| d.solid_angle_sr).sum();
        assert!((s / (4.0 * PI) - 1.0).abs() < 2e-3, "{s}");
        let below: f64 = split.iter().filter(|d| d.direction.z < 1.7f64.cos()).map(|d| d.solid_angle_sr).sum();
        let exact = 2.0 * PI * (1.0 + 1.7f64.cos());
        assert!((below / exact - 1.0).abs() < 1e-2, "{below} vs {exact}");
        // The graded set: each band sums to its exact solid angle, rows crowd at the horizon,
        // and smooth integrands come out right (∫ cos² θ dω = 4π/3).
        let theta_h = 1.7f64;
        let graded = sphere_directions_horizon_graded(16, 32, theta_h);
        assert_eq!(graded.len(), 16 * 32);
        let sky: f64 = graded.iter().filter(|d| d.direction.z > theta_h.cos()).map(|d| d.solid_angle_sr).sum();
        assert!((sky / (2.0 * PI * (1.0 - theta_h.cos())) - 1.0).abs() < 1e-12, "{sky}");
        let all: f64 = graded.iter().map(|d| d.solid_angle_sr).sum();
        assert!((all / (4.0 * PI) - 1.0).abs() < 1e-12, "{all}");
        let nearest = graded.iter().map(|d| (d.direction.z.acos() - theta_h).abs()).fold(f64::INFINITY, f64::min);
        let uniform_nearest =
            split.iter().map(|d| (d.direction.z.acos() - theta_h).abs()).fold(f64::INFINITY, f64::min);
        assert!(nearest < 0.1 * uniform_nearest, "{nearest} vs {uniform_nearest}");
        let c2: f64 = graded.iter().map(|d| d.direction.z * d.direction.z * d.solid_angle_sr).sum();
        assert!((c2 / (4.0 * PI / 3.0) - 1.0).abs() < 2e-2, "{c2}");
        // ∫ cos θ dω over the hemisphere = π.
        let e: f64 = h.iter().map(|d| d.direction.z * d.solid_angle_sr).sum();
        assert!((e / PI - 1.0).abs() < 2e-3, "{e}");
    }
}
