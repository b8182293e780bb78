//! Geographic places on a spherical planet, planet-centred f64 positions, and the local
//! east-north-up frame.
//!
//! Planet-centred frame: origin at the centre, `+x` towards latitude 0 / longitude 0,
//! `+z` towards the north pole, `+y` completing a right-handed frame (longitude 90 E).
//! The planet is the atmosphere's ground sphere (radius `bottom_radius_m`), not an
//! ellipsoid: the atmosphere model is spherical, and a place must sit on its ground.

use crate::error::{InvalidField, check_range};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A place: latitude and longitude in degrees, altitude above the ground sphere in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GeoPosition {
    /// Latitude, degrees north, in [-90, 90].
    pub latitude_deg: f64,
    /// Longitude, degrees east, in [-180, 180].
    pub longitude_deg: f64,
    /// Altitude above the ground sphere, m.
    pub altitude_m: f64,
}

impl GeoPosition {
    /// Checks the latitude, longitude and altitude (altitude in [-1e5, 1e10] m).
    pub fn validate(&self) -> Result<(), InvalidField> {
        check_range("latitude_deg", self.latitude_deg, -90.0, 90.0)?;
        check_range("longitude_deg", self.longitude_deg, -180.0, 180.0)?;
        check_range("altitude_m", self.altitude_m, -1e5, 1e10)
    }

    /// The position in the planet-centred frame, m:
    /// `(R + h) (cos φ cos λ, cos φ sin λ, sin φ)`.
    pub fn planet_centred_m(&self, planet_radius_m: f64) -> DVec3 {
        (planet_radius_m + self.altitude_m) * self.enu_frame().up
    }

    /// The place of a planet-centred position (the inverse of [`Self::planet_centred_m`]).
    pub fn from_planet_centred_m(position_m: DVec3, planet_radius_m: f64) -> Self {
        let r = position_m.length();
        let latitude_deg = if r > 0.0 { (position_m.z / r).clamp(-1.0, 1.0).asin().to_degrees() } else { 0.0 };
        GeoPosition {
            latitude_deg,
            longitude_deg: position_m.y.atan2(position_m.x).to_degrees(),
            altitude_m: r - planet_radius_m,
        }
    }

    /// The local east-north-up frame at this place.
    pub fn enu_frame(&self) -> EnuFrame {
        let (sp, cp) = self.latitude_deg.to_radians().sin_cos();
        let (sl, cl) = self.longitude_deg.to_radians().sin_cos();
        EnuFrame {
            east: DVec3::new(-sl, cl, 0.0),
            north: DVec3::new(-sp * cl, -sp * sl, cp),
            up: DVec3::new(cp * cl, cp * sl, sp),
        }
    }
}

/// A local tangent frame: three orthonormal planet-frame vectors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnuFrame {
    /// Towards the east.
    pub east: DVec3,
    /// Towards the north.
    pub north: DVec3,
    /// Away from the planet's centre.
    pub up: DVec3,
}

impl EnuFrame {
    /// A vector given in east-north-up components, in the planet frame.
    pub fn to_planet(&self, enu: DVec3) -> DVec3 {
        enu.x * self.east + enu.y * self.north + enu.z * self.up
    }

    /// A planet-frame vector in east-north-up components.
    pub fn from_planet(&self, v: DVec3) -> DVec3 {
        DVec3::new(v.dot(self.east), v.dot(self.north), v.dot(self.up))
    }
}

/// The east-north-up unit vector of a direction given by its zenith angle and its azimuth
/// (clockwise from north, degrees): `(sin z sin A, sin z cos A, cos z)`.
pub fn direction_from_zenith_azimuth(zenith_deg: f64, azimuth_deg: f64) -> DVec3 {
    let (sz, cz) = zenith_deg.to_radians().sin_cos();
    let (sa, ca) = azimuth_deg.to_radians().sin_cos();
    DVec3::new(sz * sa, sz * ca, cz)
}

/// The zenith angle and azimuth (clockwise from north, in [0, 360)), degrees, of an
/// east-north-up direction (any length).
pub fn zenith_azimuth_from_direction(enu: DVec3) -> (f64, f64) {
    let d = enu.normalize_or_zero();
    let zenith = d.z.clamp(-1.0, 1.0).acos().to_degrees();
    let azimuth = d.x.atan2(d.y).to_degrees().rem_euclid(360.0);
    (zenith, azimuth)
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 6_360_000.0;

    #[test]
    fn positions_and_inverse() {
        let p = GeoPosition { latitude_deg: 0.0, longitude_deg: 0.0, altitude_m: 0.0 };
        assert!((p.planet_centred_m(R) - DVec3::new(R, 0.0, 0.0)).length() < 1e-9);
        let pole = GeoPosition { latitude_deg: 90.0, longitude_deg: 0.0, altitude_m: 1000.0 };
        assert!((pole.planet_centred_m(R) - DVec3::new(0.0, 0.0, R + 1000.0)).length() < 1e-6);
        let q = GeoPosition { latitude_deg: 39.742476, longitude_deg: -105.1786, altitude_m: 1830.14 };
        let back = GeoPosition::from_planet_centred_m(q.planet_centred_m(R), R);
        assert!((back.latitude_deg - q.latitude_deg).abs() < 1e-12);
        assert!((back.longitude_deg - q.longitude_deg).abs() < 1e-12);
        assert!((back.altitude_m - q.altitude_m).abs() < 1e-6);
        // f64 keeps millimetres at planet scale.
        let a = GeoPosition { altitude_m: 0.001, ..q }.planet_centred_m(R);
        assert!(((a - q.planet_centred_m(R)).length() - (0.001 - 1830.14f64).abs()).abs() < 1e-6);
    }

    #[test]
    fn enu_frame_is_orthonormal_and_right_handed() {
        for (lat, lon) in [(0.0, 0.0), (45.0, 10.0), (-89.0, -170.0), (39.7, -105.2)] {
            let f = GeoPosition { latitude_deg: lat, longitude_deg: lon, altitude_m: 0.0 }.enu_frame();
            assert!((f.east.length() - 1.0).abs() < 1e-15 && (f.north.length() - 1.0).abs() < 1e-15);
            assert!(f.east.dot(f.north).abs() < 1e-15 && f.north.dot(f.up).abs() < 1e-15);
            assert!((f.east.cross(f.north) - f.up).length() < 1e-15);
            let v = DVec3::new(0.3, -0.2, 0.9);
            assert!((f.from_planet(f.to_planet(v)) - v).length() < 1e-15);
        }
        // At the equator and Greenwich, north is +z and east is +y.
        let f = GeoPosition { latitude_deg: 0.0, longitude_deg: 0.0, altitude_m: 0.0 }.enu_frame();
        assert!((f.north - DVec3::Z).length() < 1e-15 && (f.east - DVec3::Y).length() < 1e-15);
    }

    #[test]
    fn zenith_azimuth_conventions() {
        assert!((direction_from_zenith_azimuth(0.0, 123.0) - DVec3::Z).length() < 1e-15);
        assert!((direction_from_zenith_azimuth(90.0, 0.0) - DVec3::Y).length() < 1e-15); // north
        assert!((direction_from_zenith_azimuth(90.0, 90.0) - DVec3::X).length() < 1e-15); // east
        for (z, a) in [(10.0, 0.0), (50.11162, 194.34024), (179.0, 359.0), (90.0, 270.0)] {
            let (z2, a2) = zenith_azimuth_from_direction(direction_from_zenith_azimuth(z, a));
            assert!((z2 - z).abs() < 1e-9 && (a2 - a).abs() < 1e-9, "{z} {a} -> {z2} {a2}");
        }
    }

    #[test]
    fn validation_names_fields() {
        let ok = GeoPosition { latitude_deg: 10.0, longitude_deg: 20.0, altitude_m: 0.0 };
        assert!(ok.validate().is_ok());
        assert_eq!(GeoPosition { latitude_deg: 91.0, ..ok }.validate().unwrap_err().field, "latitude_deg");
        assert_eq!(GeoPosition { longitude_deg: f64::NAN, ..ok }.validate().unwrap_err().field, "longitude_deg");
        assert_eq!(GeoPosition { altitude_m: 1e11, ..ok }.validate().unwrap_err().field, "altitude_m");
    }
}
