//! The sun's direction for a place and a time (NREL SPA).
//!
//! `cargo run -p atmo-core --example sun_position`

use atmo_core::{GeoPosition, SunOptions, sun_position};

fn main() -> Result<(), atmo_core::AtmoError> {
    let paris = GeoPosition { latitude_deg: 48.8566, longitude_deg: 2.3522, altitude_m: 35.0 };
    let time = chrono::DateTime::parse_from_rfc3339("2026-06-21T18:00:00Z").expect("valid RFC 3339");
    let sun = sun_position(&paris, &time, &SunOptions::default())?;
    println!(
        "zenith {:.3} deg, azimuth {:.3} deg, east-north-up {:?}",
        sun.zenith_deg, sun.azimuth_deg, sun.direction_enu
    );
    // The same direction in planet-centred coordinates, for a renderer's world frame.
    println!("planet frame {:?}", paris.enu_frame().to_planet(sun.direction_enu));
    Ok(())
}
