//! Prints the orders solver against the path tracer for every scenario of the CPU
//! reference issue, with the relative difference of each value.
//!
//! `cargo run -p atmo-core --release --example reference_vs_pathtracer`

use atmo_core::pathtracer::{PathTracerSettings, radiance_at};
use atmo_core::reference::{ReferenceSettings, ReferenceSolution, solve};
use atmo_core::{Atmosphere, AtmosphereModel, Preset};
use std::sync::OnceLock;

fn earth() -> &'static ReferenceSolution {
    static SOLUTION: OnceLock<ReferenceSolution> = OnceLock::new();
    SOLUTION.get_or_init(|| solve(&AtmosphereModel::new(&Atmosphere::earth()).unwrap(), &settings(), |_, _| {}))
}

/// `(mu, mu_s, nu)` of a view at `view_zenith_deg`, the sun at `sun_zenith_deg`, and the
/// azimuth between them.
fn angles(view_zenith_deg: f64, sun_zenith_deg: f64, relative_azimuth_deg: f64) -> (f64, f64, f64) {
    let (v, s, a) = (view_zenith_deg.to_radians(), sun_zenith_deg.to_radians(), relative_azimuth_deg.to_radians());
    (v.cos(), s.cos(), v.cos() * s.cos() + v.sin() * s.sin() * a.cos())
}

/// Compares both methods from `altitude_m` for views `(mu, mu_s, nu)`.
fn compare(solution: &ReferenceSolution, altitude_m: f64, views: &[(f64, f64, f64)], samples: usize) {
    let r = solution.radii().bottom_m + altitude_m;
    let mut failures = Vec::new();
    for &(mu, mu_s, nu) in views {
        let reference = solution.radiance(r, mu, mu_s, nu);
        for (c, medium) in solution.media.iter().enumerate() {
            let e = radiance_at(
                medium,
                r,
                mu,
                mu_s,
                nu,
                &PathTracerSettings { samples, seed: 7 + c as u64, ..Default::default() },
            );
            let tolerance = (3.0 * e.std_error).max(0.01 * e.mean.abs());
            let line = format!(
                "alt {altitude_m} mu {mu:.5} mu_s {mu_s:.4} nu {nu:.4} {} nm: reference {:.5e}, path tracer {:.5e} ± {:.1e} ({:+.2}%)",
                medium.wavelength_nm,
                reference[c],
                e.mean,
                e.std_error,
                100.0 * (reference[c] / e.mean - 1.0)
            );
            println!("{line}");
            if (reference[c] - e.mean).abs() > tolerance {
                failures.push(line);
            }
        }
    }
    println!("{} of {} values outside max(3 sigma, 1%)", failures.len(), views.len() * solution.media.len());
}

/// The solver settings: `ReferenceSettings::fast()`, or with `ATMO_MU_S=N` that many
/// `mu_s` texels in every scattering table.
fn settings() -> ReferenceSettings {
    let mut s = ReferenceSettings::fast();
    if let Some(n) = std::env::var("ATMO_MU_S").ok().and_then(|v| v.parse().ok()) {
        s.scattering_size.mu_s = n;
        s.multiple_scattering_size.mu_s = n;
    }
    s
}

fn main() {
    let s = earth();
    println!("# ground, sun at 30 deg");
    compare(
        s,
        0.0,
        &[angles(0.0, 30.0, 0.0), angles(90.0, 30.0, 90.0), angles(85.0, 30.0, 180.0), angles(30.0, 30.0, 3.0)],
        400_000,
    );
    println!("# ground, sun on the horizon");
    compare(s, 0.0, &[angles(0.0, 90.0, 0.0), angles(85.0, 90.0, 10.0), angles(89.0, 90.0, 180.0)], 400_000);
    println!("# 10 km, sun 6 deg below the horizon");
    compare(s, 10_000.0, &[angles(0.0, 96.0, 0.0), angles(88.0, 96.0, 0.0), angles(80.0, 96.0, 180.0)], 400_000);
    println!("# 10 km looking down");
    compare(s, 10_000.0, &[angles(180.0, 30.0, 0.0), angles(150.0, 30.0, 0.0)], 400_000);
    let r = s.radii().bottom_m + 1e6;
    let tangent = s.radii().bottom_m + 20_000.0;
    let limb = (-(1.0 - (tangent / r).powi(2)).sqrt()).acos().to_degrees();
    println!("# 1000 km: nadir and limb");
    compare(s, 1e6, &[angles(180.0, 30.0, 0.0), angles(limb, 30.0, 90.0), angles(limb, 30.0, 0.0)], 400_000);
    println!("# fog preset, ground, sun at 30 deg");
    let fog = solve(
        &AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap(),
        &ReferenceSettings { max_orders: 200, ..settings() },
        |_, _| {},
    );
    println!("fog: {} orders to converge (converged: {})", fog.orders_used, fog.converged);
    compare(&fog, 0.0, &[angles(0.0, 30.0, 0.0), angles(90.0, 30.0, 90.0)], 100_000);
}
