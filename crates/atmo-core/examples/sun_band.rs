//! The band of suns a solve for one observer needs (`observer_sun_band_deg`, the margin 3°,
//! as `atmo sky --method reference` takes it) against the solve for every sun, on the
//! scenarios of the reference issue (standard Earth, `ReferenceSettings::fast()`, 680 / 550 /
//! 440 nm): the largest relative difference of the radiance over the views and wavelengths,
//! and each solve's time.
//!
//! `cargo run -p atmo-core --release --example sun_band` (about 10 minutes here).
use atmo_core::pathtracer::view_cosines as angles;
use atmo_core::reference::solver::{OBSERVER_SUN_BAND_MARGIN_DEG, observer_sun_band_deg};
use atmo_core::reference::{ReferenceSettings, solve};
use atmo_core::{Atmosphere, AtmosphereModel};
use std::time::Instant;

/// An observer's altitude (m), the sun's zenith angle (deg) and views as (view zenith,
/// azimuth from the sun's), deg.
type Scenario = (f64, f64, Vec<(f64, f64)>);

fn main() {
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let radii = model.radii;
    let start = Instant::now();
    let full = solve(&model, &ReferenceSettings::fast(), |_, _| {});
    let full_time = start.elapsed();
    println!("every sun: {} orders, {full_time:.0?}", full.orders_used);
    let limb = {
        let r = radii.bottom_m + 1e6;
        let tangent = radii.bottom_m + 20_000.0;
        (-(1.0 - (tangent / r).powi(2)).sqrt()).acos().to_degrees()
    };
    // (observer altitude m, sun zenith deg, views as (view zenith, relative azimuth) deg)
    let scenarios: [Scenario; 5] = [
        (0.0, 30.0, vec![(0.0, 0.0), (90.0, 90.0), (85.0, 180.0), (30.0, 3.0)]),
        (0.0, 90.0, vec![(0.0, 0.0), (85.0, 10.0), (89.0, 180.0)]),
        (10_000.0, 96.0, vec![(0.0, 0.0), (80.0, 180.0), (88.0, 0.0)]),
        (10_000.0, 30.0, vec![(180.0, 0.0), (150.0, 0.0), (120.0, 180.0)]),
        (1e6, 30.0, vec![(180.0, 0.0), (limb, 90.0), (limb, 0.0)]),
    ];
    for (altitude, sun_zenith, views) in scenarios {
        let band = observer_sun_band_deg(&radii, altitude, sun_zenith, OBSERVER_SUN_BAND_MARGIN_DEG);
        let settings = ReferenceSettings { sun_zenith_band_deg: Some(band), ..ReferenceSettings::fast() };
        let start = Instant::now();
        let banded = solve(&model, &settings, |_, _| {});
        let time = start.elapsed();
        let r = radii.bottom_m + altitude;
        let mut largest: f64 = 0.0;
        for &(zenith, azimuth) in &views {
            let (mu, mu_s, nu) = angles(zenith, sun_zenith, azimuth);
            let (a, b) = (full.radiance(r, mu, mu_s, nu), banded.radiance(r, mu, mu_s, nu));
            for (x, y) in a.iter().zip(&b) {
                if *x > 0.0 {
                    largest = largest.max((y / x - 1.0).abs());
                }
            }
        }
        println!(
            "{altitude} m, sun {sun_zenith} deg: band {:.1}..{:.1} deg, {} orders, {time:.0?} ({:.2}x the time); largest difference {:.2e}",
            band[0],
            band[1],
            banded.orders_used,
            time.as_secs_f64() / full_time.as_secs_f64(),
            largest
        );
    }
}
