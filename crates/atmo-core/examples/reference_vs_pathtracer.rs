//! Prints the orders solver against the path tracer for every scenario of the CPU
//! reference issue, with the relative difference of each value.
//!
//! `cargo run -p atmo-core --release --example reference_vs_pathtracer`

use atmo_core::pathtracer::compare_with_reference;
use atmo_core::reference::{ReferenceSettings, ReferenceSolution, solve};
use atmo_core::{Atmosphere, AtmosphereModel, Preset};
use std::sync::OnceLock;

fn earth() -> &'static ReferenceSolution {
    static SOLUTION: OnceLock<ReferenceSolution> = OnceLock::new();
    SOLUTION.get_or_init(|| solve(&AtmosphereModel::new(&Atmosphere::earth()).unwrap(), &settings(), |_, _| {}))
}

use atmo_core::pathtracer::view_cosines as angles;

/// Prints both methods from `altitude_m` for views `(mu, mu_s, nu)`.
fn compare(solution: &ReferenceSolution, altitude_m: f64, views: &[(f64, f64, f64)], samples: usize) {
    let rows = compare_with_reference(solution, altitude_m, views, samples);
    rows.iter().for_each(|row| println!("{row}"));
    println!("{} of {} values outside max(3 sigma, 1%)", rows.iter().filter(|r| !r.agrees()).count(), rows.len());
}

/// The solver settings: `ReferenceSettings::fast()`, or with `ATMO_MU_S=N` that many
/// `mu_s` texels in every scattering table, with `ATMO_MS_STEPS=N` that many least steps
/// in the multiple-scattering march. `ATMO_SKIP_FOG` skips the (slow) fog preset.
fn settings() -> ReferenceSettings {
    let mut s = ReferenceSettings::fast();
    let knob = |name: &str| std::env::var(name).ok().and_then(|v| v.parse::<u32>().ok());
    if let Some(n) = knob("ATMO_MU_S") {
        s.scattering_size.mu_s = n;
        s.multiple_scattering_size.mu_s = n;
    }
    if let Some(n) = knob("ATMO_MS_STEPS") {
        s.multiple_scattering_march.min_steps = n as usize;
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
    if std::env::var("ATMO_SKIP_FOG").is_ok() {
        return;
    }
    println!("# fog preset, ground, sun at 30 deg");
    let fog = solve(
        &AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap(),
        &ReferenceSettings { max_orders: 200, ..settings() },
        |_, _| {},
    );
    println!("fog: {} orders to converge (converged: {})", fog.orders_used, fog.converged);
    compare(&fog, 0.0, &[angles(0.0, 30.0, 0.0), angles(90.0, 30.0, 90.0)], 100_000);
}
