//! The orders-of-scattering solver against the independent Monte Carlo path tracer: they
//! must agree within max(3 standard errors, 1%) per direction and wavelength.

use atmo_core::pathtracer::{PathTracerSettings, radiance_at};
use atmo_core::reference::{ReferenceSettings, ReferenceSolution, solve};
use atmo_core::{Atmosphere, AtmosphereModel};
use std::sync::OnceLock;

fn earth() -> &'static ReferenceSolution {
    static SOLUTION: OnceLock<ReferenceSolution> = OnceLock::new();
    SOLUTION.get_or_init(|| {
        solve(&AtmosphereModel::new(&Atmosphere::earth()).unwrap(), &ReferenceSettings::fast(), |_, _| {})
    })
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
            eprintln!("{line}");
            if (reference[c] - e.mean).abs() > tolerance {
                failures.push(line);
            }
        }
    }
    assert!(failures.is_empty(), "disagreements:\n{}", failures.join("\n"));
}

// What holds today. The limb from 1000 km in the sun's azimuth (680 nm: -1.1%), the
// sun on the horizon (550 nm, 1 deg above the horizon away from the sun: +3.5%), twilight
// from 10 km (up to +50%, path tracer noise 13%) and the fog preset do not agree yet;
// `cargo run -p atmo-core --release --example reference_vs_pathtracer` prints the full
// comparison (README, "Accuracy of the CPU reference").

#[test]
fn ground_observer_sun_at_30_degrees() {
    let views = [angles(0.0, 30.0, 0.0), angles(90.0, 30.0, 90.0), angles(85.0, 30.0, 180.0), angles(30.0, 30.0, 3.0)];
    compare(earth(), 0.0, &views, 400_000);
}

#[test]
fn looking_down_at_the_ground_from_10_km() {
    let views = [angles(180.0, 30.0, 0.0), angles(150.0, 30.0, 0.0), angles(120.0, 30.0, 180.0)];
    compare(earth(), 10_000.0, &views, 400_000);
}

#[test]
fn nadir_and_limb_across_the_suns_azimuth_from_1000_km() {
    let s = earth();
    let r = s.radii().bottom_m + 1e6;
    let tangent = s.radii().bottom_m + 20_000.0;
    let zenith_limb = (-(1.0 - (tangent / r).powi(2)).sqrt()).acos().to_degrees();
    let views = [angles(180.0, 30.0, 0.0), angles(zenith_limb, 30.0, 90.0)];
    compare(s, 1e6, &views, 400_000);
}
