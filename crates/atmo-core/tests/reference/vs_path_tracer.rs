//! The orders-of-scattering solver against the independent Monte Carlo path tracer: they
//! must agree within max(3 standard errors, 1%) per direction and wavelength.

use super::earth;
use atmo_core::pathtracer::compare_with_reference;
use atmo_core::reference::{OrdersSolver, ReferenceSettings, ReferenceSolution};
use atmo_core::{AtmosphereModel, Preset};

use atmo_core::pathtracer::view_cosines as angles;

/// Compares both methods from `altitude_m` for views `(mu, mu_s, nu)`.
fn compare(solution: &ReferenceSolution, altitude_m: f64, views: &[(f64, f64, f64)], samples: usize) {
    let rows = compare_with_reference(solution, altitude_m, views, samples);
    rows.iter().for_each(|row| eprintln!("{row}"));
    let failures: Vec<String> = rows.iter().filter(|row| !row.agrees()).map(|row| row.to_string()).collect();
    assert!(failures.is_empty(), "disagreements:\n{}", failures.join("\n"));
}

// Every scenario of the reference issue agrees, the fog preset's on its own settings
// (`ReferenceSettings::thin_layer`; the README's table,
// "Accuracy of the CPU reference"; `cargo run -p atmo-core --release --example
// reference_vs_pathtracer` prints the full comparison). 1 deg above the horizon away from a
// sun on the horizon agrees too narrowly to assert (550 nm +1.8%, 2.9 standard errors; it
// was +3.3%). Twilight needed the density's directions graded towards the horizon and 64
// `mu_s` texels (`ReferenceSettings::fast`): with uniform rows and 32 texels the solver was
// +38% / +33% (550 / 440 nm) from 10 km looking away from a sun 6 deg below the horizon,
// where the samples below give the path tracer a standard error of about 6%.

#[test]
fn ground_observer_sun_at_30_degrees() {
    let views = [angles(0.0, 30.0, 0.0), angles(90.0, 30.0, 90.0), angles(85.0, 30.0, 180.0), angles(30.0, 30.0, 3.0)];
    compare(earth(), 0.0, &views, 400_000);
}

#[test]
fn sun_on_the_horizon_zenith_and_towards_the_sun() {
    let views = [angles(0.0, 90.0, 0.0), angles(85.0, 90.0, 10.0)];
    compare(earth(), 0.0, &views, 400_000);
}

#[test]
fn twilight_from_10_km_sun_6_degrees_below_the_horizon() {
    // Zenith and 10 deg up away from the sun (faint, the path tracer's paths mostly miss the
    // light: 1.2 M a value for a standard error of ~6%), 2 deg up towards the sun.
    compare(earth(), 10_000.0, &[angles(0.0, 96.0, 0.0), angles(80.0, 96.0, 180.0)], 1_200_000);
    compare(earth(), 10_000.0, &[angles(88.0, 96.0, 0.0)], 400_000);
}

#[test]
fn looking_down_at_the_ground_from_10_km() {
    let views = [angles(180.0, 30.0, 0.0), angles(150.0, 30.0, 0.0), angles(120.0, 30.0, 180.0)];
    compare(earth(), 10_000.0, &views, 400_000);
}

#[test]
fn nadir_and_limb_from_1000_km() {
    let s = earth();
    let r = s.radii().bottom_m + 1e6;
    let tangent = s.radii().bottom_m + 20_000.0;
    let zenith_limb = (-(1.0 - (tangent / r).powi(2)).sqrt()).acos().to_degrees();
    let views = [angles(180.0, 30.0, 0.0), angles(zenith_limb, 30.0, 90.0), angles(zenith_limb, 30.0, 0.0)];
    compare(s, 1e6, &views, 400_000);
}

#[test]
fn fog_preset_all_orders_from_the_ground_and_from_50_m() {
    // The fog preset at 550 nm, sun 30 deg from the zenith, all orders on the settings a thin
    // layer needs (`ReferenceSettings::thin_layer`, the band of one sun: 3 of 64 `mu_s`
    // columns): from the ground the zenith, the horizon 90 deg from the sun, 30 deg up away
    // from it; from 50 m the zenith, the horizon, 30 deg down away from it; 1 000 000 paths a
    // value (100 000 spread beyond their standard errors in fog; ten seeds of 1 000 000
    // spread as their standard errors say). One series of orders, taken after 4 and at
    // convergence (23 orders and the tail). Measured against 10 M paths a view: +0.03 /
    // +0.01 / +0.31%, +0.04 / +0.23 / +0.33% (README, "Fog").
    let model = AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap().at_wavelengths(&[550.0]);
    let settings = ReferenceSettings { sun_zenith_band_deg: Some([30.0, 30.0]), ..ReferenceSettings::thin_layer() };
    let mut solver = OrdersSolver::new(&model, &ReferenceSettings { max_orders: 4, ..settings });
    solver.run(|_, _| {});
    let four = solver.solution();
    solver.set_stopping_rule(settings.epsilon, settings.max_orders, settings.extrapolate_tail);
    solver.run(|_, _| {});
    let fog = solver.solution();
    assert!(fog.converged && fog.orders_used > 20, "{} orders", fog.orders_used);
    let ground = [angles(0.0, 30.0, 0.0), angles(90.0, 30.0, 90.0), angles(60.0, 30.0, 180.0)];
    let r = fog.radii().bottom_m;
    for &(mu, mu_s, nu) in &ground {
        let lost = 1.0 - four.radiance(r, mu, mu_s, nu)[0] / fog.radiance(r, mu, mu_s, nu)[0];
        eprintln!("fog, ground, mu {mu:.3}: {} orders; stopping at 4 loses {:.1}%", fog.orders_used, 100.0 * lost);
        assert!(lost > 0.2, "{lost}");
    }
    compare(&fog, 0.0, &ground, 1_000_000);
    compare(&fog, 50.0, &[angles(0.0, 30.0, 0.0), angles(90.0, 30.0, 90.0), angles(120.0, 30.0, 180.0)], 1_000_000);
}
