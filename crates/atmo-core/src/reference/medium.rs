//! One wavelength of an atmosphere, flattened for the inner loops of the solvers.

use crate::atmosphere::{AtmosphereModel, MAX_AEROSOL_LAYERS};
use crate::density::DensityProfile;
use crate::geometry::Radii;

/// The optical properties of an atmosphere at one wavelength: plain `Copy` data, so that
/// solver loops hold no references and allocate nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Medium {
    /// Ground and top radii, m.
    pub radii: Radii,
    /// The wavelength, nm.
    pub wavelength_nm: f64,
    /// Solar irradiance at the top of the atmosphere, W/(m^2 nm).
    pub solar_irradiance: f64,
    /// Lambertian ground albedo.
    pub ground_albedo: f64,
    /// Cornette-Shanks asymmetry of the aerosols.
    pub mie_g: f64,
    /// Rayleigh scattering coefficient at the reference density (per metre) and its profile.
    pub rayleigh: Option<(f64, DensityProfile)>,
    /// Aerosol layers: scattering and extinction per metre, profile; `mie_layers` are used.
    pub mie: [(f64, f64, DensityProfile); MAX_AEROSOL_LAYERS],
    /// How many entries of `mie` are aerosol layers.
    pub mie_layers: usize,
    /// Ozone absorption at the profile's peak (per metre) and its profile.
    pub ozone: Option<(f64, DensityProfile)>,
}

/// Relative densities of the constituents at one point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Densities {
    /// Air.
    pub rayleigh: f64,
    /// Each aerosol layer.
    pub mie: [f64; MAX_AEROSOL_LAYERS],
    /// Ozone.
    pub ozone: f64,
}

/// The coefficients at one point, per metre.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LocalCoefficients {
    /// Rayleigh scattering `β_R^s`.
    pub rayleigh_scattering: f64,
    /// Mie scattering `β_M^s` (all layers).
    pub mie_scattering: f64,
    /// Total extinction `β^e`.
    pub extinction: f64,
}

impl Medium {
    /// One medium per wavelength of `model`, in its order.
    pub fn from_model(model: &AtmosphereModel) -> Vec<Medium> {
        model
            .channels
            .iter()
            .map(|ch| {
                let c = &ch.coefficients;
                let mut mie = [(0.0, 0.0, DensityProfile::Exponential { scale_height_m: 1.0 }); MAX_AEROSOL_LAYERS];
                for (slot, layer) in mie.iter_mut().zip(&c.mie) {
                    *slot = *layer;
                }
                Medium {
                    radii: model.radii,
                    wavelength_nm: c.wavelength_nm,
                    solar_irradiance: ch.solar_irradiance_w_m2_nm,
                    ground_albedo: model.atmosphere.ground_albedo,
                    mie_g: model.mie_phase_g,
                    rayleigh: c.rayleigh,
                    mie,
                    mie_layers: c.mie.len().min(MAX_AEROSOL_LAYERS),
                    ozone: c.ozone,
                }
            })
            .collect()
    }

    /// Whether this medium has any aerosol (else no Mie work is done).
    pub fn has_mie(&self) -> bool {
        self.mie_layers > 0
    }

    /// Coefficients at altitude `altitude_m` above the ground; zero above the top boundary,
    /// where the atmosphere ends.
    pub fn at_altitude(&self, altitude_m: f64) -> LocalCoefficients {
        self.coefficients(&self.densities(altitude_m))
    }

    /// The relative densities of every constituent at `altitude_m`: all zero above the top
    /// ([`Radii::empty_above_altitude_m`]: a point rounded a hair past the top boundary
    /// reads the top's). Media of one atmosphere share their profiles, so one evaluation
    /// serves every channel.
    pub fn densities(&self, altitude_m: f64) -> Densities {
        if altitude_m > self.radii.empty_above_altitude_m() {
            return Densities::default();
        }
        let altitude_m = altitude_m.min(self.radii.top_m - self.radii.bottom_m);
        let mut mie = [0.0; MAX_AEROSOL_LAYERS];
        for (d, &(_, _, p)) in mie.iter_mut().zip(&self.mie[..self.mie_layers]) {
            *d = p.density(altitude_m);
        }
        Densities {
            rayleigh: self.rayleigh.map_or(0.0, |(_, p)| p.density(altitude_m)),
            mie,
            ozone: self.ozone.map_or(0.0, |(_, p)| p.density(altitude_m)),
        }
    }

    /// This medium's coefficients for given relative densities.
    pub fn coefficients(&self, d: &Densities) -> LocalCoefficients {
        let rayleigh_scattering = self.rayleigh.map_or(0.0, |(b, _)| b * d.rayleigh);
        let mut mie_scattering = 0.0;
        let mut mie_extinction = 0.0;
        for (&(s, e, _), rho) in self.mie[..self.mie_layers].iter().zip(d.mie) {
            mie_scattering += s * rho;
            mie_extinction += e * rho;
        }
        let ozone = self.ozone.map_or(0.0, |(a, _)| a * d.ozone);
        LocalCoefficients {
            rayleigh_scattering,
            mie_scattering,
            extinction: rayleigh_scattering + mie_extinction + ozone,
        }
    }

    /// Coefficients at distance `r` from the planet's centre.
    pub fn at_radius(&self, r: f64) -> LocalCoefficients {
        self.at_altitude(r - self.radii.bottom_m)
    }

    /// An upper bound of the extinction anywhere at or above `altitude_m`, per metre.
    pub fn max_extinction_above(&self, altitude_m: f64) -> f64 {
        let rayleigh = self.rayleigh.map_or(0.0, |(b, p)| b * p.max_density_above(altitude_m));
        let mie: f64 = self.mie[..self.mie_layers].iter().map(|&(_, e, p)| e * p.max_density_above(altitude_m)).sum();
        let ozone = self.ozone.map_or(0.0, |(a, p)| a * p.max_density_above(altitude_m));
        rayleigh + mie + ozone
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atmosphere::Atmosphere;

    #[test]
    fn medium_matches_the_model_coefficients() {
        let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
        let media = Medium::from_model(&model);
        assert_eq!(media.len(), 3);
        for (m, ch) in media.iter().zip(&model.channels) {
            for h in [0.0, 1000.0, 25_000.0] {
                let c = m.at_altitude(h);
                assert!((c.extinction - ch.coefficients.extinction_per_m(h)).abs() < 1e-18);
                assert!((c.rayleigh_scattering - ch.coefficients.rayleigh_scattering_per_m(h)).abs() < 1e-18);
                assert!((c.mie_scattering - ch.coefficients.mie_scattering_per_m(h)).abs() < 1e-18);
                assert_eq!(m.at_radius(m.radii.bottom_m + h), c);
                assert!(m.max_extinction_above(h) >= c.extinction);
            }
            assert!(m.has_mie());
            // A hair past the top (within the rounding allowance, 6.4 m on Earth) reads the
            // top's density; past the allowance nothing.
            assert_eq!(m.at_radius(m.radii.top_m + 1.0), m.at_radius(m.radii.top_m));
            assert!(m.at_radius(m.radii.top_m).extinction > 0.0);
            assert_eq!(m.at_radius(m.radii.top_m + 10.0), LocalCoefficients::default());
        }
        let mut clean = Atmosphere::earth();
        clean.mie = None;
        let m = Medium::from_model(&AtmosphereModel::new(&clean).unwrap())[0];
        assert!(!m.has_mie());
        assert_eq!(m.at_altitude(0.0).mie_scattering, 0.0);
    }
}
