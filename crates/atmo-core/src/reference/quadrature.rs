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
        // ∫ cos θ dω over the hemisphere = π.
        let e: f64 = h.iter().map(|d| d.direction.z * d.solid_angle_sr).sum();
        assert!((e / PI - 1.0).abs() < 2e-3, "{e}");
    }
}
