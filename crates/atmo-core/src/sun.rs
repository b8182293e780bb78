//! The sun's direction for a place and a time, by the NREL Solar Position Algorithm
//! (Reda & Andreas 2004, stated accuracy ±0.0003° for years -2000..6000), through the
//! `solar-positioning` crate, with ΔT and atmospheric refraction as explicit options.
//!
//! Zenith and azimuth are topocentric; azimuth is measured clockwise from north.
//! Refraction is off by default: the atmosphere model does not bend rays, so the direction
//! that lights it is the geometric one. Turn it on to compare with observed positions.

use crate::error::AtmoError;
use crate::place::{GeoPosition, direction_from_zenith_azimuth};
use chrono::{DateTime, TimeZone};
use glam::DVec3;
use solar_positioning::{Location, RefractionCorrection, SolarPositions, delta_t};

/// Atmospheric refraction applied to the sun's elevation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Refraction {
    /// The geometric position (the default).
    #[default]
    None,
    /// SPA's refraction model for a given ground pressure and temperature.
    Standard {
        /// Annual mean local pressure, hPa (1013.25 at sea level).
        pressure_hpa: f64,
        /// Annual mean local temperature, °C (15).
        temperature_c: f64,
    },
}

impl Refraction {
    /// Standard refraction at sea-level pressure (1013.25 hPa) and 15 °C.
    pub fn standard() -> Self {
        Refraction::Standard { pressure_hpa: 1013.25, temperature_c: 15.0 }
    }
}

/// Options of the sun-position computation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SunOptions {
    /// ΔT = TT - UT1, seconds; `None` (the default) estimates it from the date
    /// (Espenak & Meeus polynomials; 69 s in 2025).
    pub delta_t_s: Option<f64>,
    /// Refraction; default none.
    pub refraction: Refraction,
}

/// Where the sun is in the sky of a place.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunPosition {
    /// Topocentric zenith angle, degrees (above 90 when the sun is below the horizon).
    pub zenith_deg: f64,
    /// Azimuth clockwise from north, degrees, in [0, 360).
    pub azimuth_deg: f64,
    /// Unit vector towards the sun in the place's east-north-up frame.
    pub direction_enu: DVec3,
    /// The ΔT used, seconds.
    pub delta_t_s: f64,
}

/// The sun's position seen from `place` at `time` (any time zone; UTC approximates UT1).
pub fn sun_position<Tz: TimeZone>(
    place: &GeoPosition,
    time: &DateTime<Tz>,
    options: &SunOptions,
) -> Result<SunPosition, AtmoError> {
    place.validate()?;
    let delta_t_s = match options.delta_t_s {
        Some(dt) if dt.is_finite() && dt.abs() <= 1e6 => dt,
        Some(dt) => {
            return Err(crate::InvalidField::new("delta_t_s", dt, "a finite number of seconds in [-1e6, 1e6]").into());
        }
        None => delta_t::estimate_from_date_like(time).map_err(|e| AtmoError::Sun(e.to_string()))?,
    };
    let refraction = match options.refraction {
        Refraction::None => None,
        Refraction::Standard { pressure_hpa, temperature_c } => {
            Some(RefractionCorrection::new(pressure_hpa, temperature_c).map_err(|e| AtmoError::Sun(e.to_string()))?)
        }
    };
    let location = Location { latitude: place.latitude_deg, longitude: place.longitude_deg };
    let position = SolarPositions::new()
        .at(time, location, place.altitude_m, delta_t_s, refraction)
        .map_err(|e| AtmoError::Sun(e.to_string()))?;
    let (zenith_deg, azimuth_deg) = (position.zenith_angle(), position.azimuth());
    Ok(SunPosition {
        zenith_deg,
        azimuth_deg,
        direction_enu: direction_from_zenith_azimuth(zenith_deg, azimuth_deg),
        delta_t_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use chrono::{DateTime, FixedOffset};

    /// The worked example of Reda & Andreas 2004 (NREL/TP-560-34302, table A5.1).
    fn spa_example() -> (GeoPosition, DateTime<FixedOffset>, SunOptions) {
        (
            GeoPosition { latitude_deg: 39.742476, longitude_deg: -105.1786, altitude_m: 1830.14 },
            DateTime::parse_from_rfc3339("2003-10-17T12:30:30-07:00").unwrap(),
            SunOptions {
                delta_t_s: Some(67.0),
                refraction: Refraction::Standard { pressure_hpa: 820.0, temperature_c: 11.0 },
            },
        )
    }

    #[test]
    fn matches_the_spa_papers_worked_example() {
        let (place, time, options) = spa_example();
        let s = sun_position(&place, &time, &options).unwrap();
        assert!((s.zenith_deg - 50.11162).abs() < 1e-4, "{}", s.zenith_deg);
        assert!((s.azimuth_deg - 194.34024).abs() < 1e-4, "{}", s.azimuth_deg);
        assert!((s.direction_enu.length() - 1.0).abs() < 1e-12);
        assert!(s.direction_enu.y < 0.0, "an October noon sun in Colorado is in the south");
        assert_eq!(s.delta_t_s, 67.0);
    }

    #[test]
    fn refraction_raises_the_sun() {
        let (place, time, options) = spa_example();
        let geometric = sun_position(&place, &time, &SunOptions { refraction: Refraction::None, ..options }).unwrap();
        let refracted = sun_position(&place, &time, &options).unwrap();
        let lift = geometric.zenith_deg - refracted.zenith_deg;
        assert!(lift > 0.0 && lift < 0.05, "{lift}");
        assert_eq!(Refraction::default(), Refraction::None);
        assert_eq!(Refraction::standard(), Refraction::Standard { pressure_hpa: 1013.25, temperature_c: 15.0 });
    }

    #[test]
    fn delta_t_is_estimated_when_not_given() {
        let (place, time, _) = spa_example();
        let s = sun_position(&place, &time, &SunOptions::default()).unwrap();
        assert!(s.delta_t_s > 60.0 && s.delta_t_s < 70.0, "{}", s.delta_t_s);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let (place, time, options) = spa_example();
        let bad = GeoPosition { latitude_deg: 100.0, ..place };
        assert!(sun_position(&bad, &time, &options).unwrap_err().to_string().contains("latitude_deg"));
        let o = SunOptions { delta_t_s: Some(f64::NAN), ..options };
        assert!(sun_position(&place, &time, &o).unwrap_err().to_string().contains("delta_t_s"));
        let o = SunOptions { refraction: Refraction::Standard { pressure_hpa: -1.0, temperature_c: 10.0 }, ..options };
        assert!(sun_position(&place, &time, &o).is_err());
    }
}
