//! Where the reference goes wrong in fog: the second order alone (orders 1 and 2, no tail)
//! against the path tracer limited to two scattering events, with
//! `ReferenceSettings::fast()` (on the fog's own axes: altitude drawn towards the ground,
//! `mu_s` uniform in the chord) and with more texels (a transmittance table of 256 altitude
//! rows, 256 `mu_s` texels, 64 x 128 density directions). Standard Earth at the same
//! settings agrees within 0.4% (`--earth`).
//!
//! `cargo run -p atmo-core --release --example fog_order_two [-- --earth]` (about 8 minutes
//! here, most of it the refined solve).

use atmo_core::pathtracer::{PathTracerSettings, radiance_at, view_cosines as angles};
use atmo_core::reference::{Medium, ReferenceSettings, solve};
use atmo_core::{AtmosphereModel, Preset};
use std::time::Instant;

fn main() {
    let preset = if std::env::args().any(|a| a == "--earth") { Preset::Earth } else { Preset::Fog };
    let model = AtmosphereModel::new(&preset.atmosphere()).unwrap();
    let two_orders =
        ReferenceSettings { max_orders: 2, epsilon: 0.0, extrapolate_tail: false, ..ReferenceSettings::fast() };
    let mut refined = two_orders;
    refined.transmittance_size.height = 256;
    refined.scattering_size.mu_s = 256;
    refined.multiple_scattering_size.mu_s = 256;
    refined.density_directions = [64, 128];
    // Ground, sun 30 deg from the zenith: the zenith, the horizon 90 deg from the sun, 30 deg
    // up away from the sun.
    let views = [angles(0.0, 30.0, 0.0), angles(90.0, 30.0, 90.0), angles(60.0, 30.0, 180.0)];
    let channel = 1; // 550 nm
    let r = model.radii.bottom_m;
    let medium = Medium::from_model(&model).swap_remove(channel);
    // Two events: single scattering and the second order (a scattering or the ground).
    let settings = PathTracerSettings { samples: 200_000, seed: 8, max_bounces: 2 };
    let traced: Vec<_> = views.iter().map(|&(mu, mu_s, nu)| radiance_at(&medium, r, mu, mu_s, nu, &settings)).collect();
    for (name, settings) in [("fast()", two_orders), ("refined", refined)] {
        let start = Instant::now();
        let solution = solve(&model, &settings, |_, _| {});
        println!("{} {name}: solved in {:.0?}", preset.name(), start.elapsed());
        for (&(mu, mu_s, nu), pt) in views.iter().zip(&traced) {
            let reference = solution.radiance(r, mu, mu_s, nu)[channel];
            println!(
                "  mu {mu:.3} nu {nu:.3}: orders 1+2 {reference:.5e}, path tracer {:.5e} +- {:.1e}: {:+.1}%",
                pt.mean,
                pt.std_error,
                100.0 * (reference / pt.mean - 1.0)
            );
        }
    }
}
