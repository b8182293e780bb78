//! Weather: humidity, pollution and fog turned into an [`Atmosphere`].
//!
//! The physical model, layer by layer, all referenced at 550 nm:
//!
//! - **Pollution** is the dry aerosol optical depth `τ_dry` (the turbidity measure of
//!   sun photometers such as AERONET). In an exponential layer of scale height `H_a`, the
//!   dry extinction at the ground is `β_dry = τ_dry / H_a`.
//! - **Humidity** swells hygroscopic particles. Hanel (1976): the radius grows as
//!   `r(RH) = r_0 (1 - RH)^-ε`; extinction, proportional to the cross-section of particles
//!   large against the wavelength, grows as its square:
//!   `β(RH) = β_dry (1 - RH)^(-2ε)` (ε ≈ 0.25 for continental aerosol, so 0.5 for
//!   extinction, as in Kasten's formula; RH is capped at 0.99 where the law diverges).
//! - **Wavelength** dependence follows the Angstrom law `β(λ) = β(550) (λ / 550 nm)^-α`.
//! - **Fog**: droplets of 10 µm and more scatter neutrally (α = 0) and absorb nothing
//!   (ϖ = 1). Its ground extinction follows from the stated visibility inside the fog by
//!   Koschmieder's law, `V = 3.912 / β^e_total`, so `β_fog = 3.912 / V - β^e_others`.
//! - Air (Rayleigh), ozone, radii and the sun stay those of [`Atmosphere::earth`].
//!
//! With no pollution and no fog there is no Mie constituent at all (`mie = None`), so no Mie
//! term is computed downstream.

use crate::atmosphere::{AerosolLayer, Atmosphere, KOSCHMIEDER_CONSTANT, Mie, REFERENCE_WAVELENGTH_NM};
use crate::density::DensityProfile;
use crate::error::{AtmoError, InvalidField, check_above, check_range, parse_toml, read_text};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Largest relative humidity accepted: Hanel's growth law diverges at saturation.
pub const MAX_RELATIVE_HUMIDITY: f64 = 0.99;

/// The weather a scene is rendered in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Conditions {
    /// Relative humidity, in [0, 0.99]. Default 0.5.
    pub relative_humidity: f64,
    /// Pollution: the dry aerosol optical depth at 550 nm, in [0, 10] (0.05 very clean,
    /// 0.1..0.2 average continental, 0.5 and more heavy haze or smog). Default 0.1.
    pub pollution: f64,
    /// Scale height of the aerosol layer, m, in (0, 20 000]. Default 1200.
    pub aerosol_scale_height_m: f64,
    /// Angstrom exponent of the aerosols, in [-4, 4]. Default 1.3 (continental).
    pub angstrom_exponent: f64,
    /// Single-scattering albedo of the aerosols, in [0, 1]. Default 0.9; soot-rich urban
    /// smog is nearer 0.8.
    pub single_scattering_albedo: f64,
    /// Hanel's hygroscopic growth exponent ε, in [0, 1]. Default 0.25.
    pub hygroscopic_growth_exponent: f64,
    /// Cornette-Shanks asymmetry of aerosols and fog, in (-1, 1). Default 0.8.
    pub phase_g: f64,
    /// Horizontal visibility inside the fog, m, in [10, the fog-free visibility); `None`
    /// (the default) for no fog.
    pub fog_visibility_m: Option<f64>,
    /// Depth of the fog's uniform part, m, in [0, 5000]. Default 100.
    pub fog_depth_m: f64,
    /// Scale height of the fog's fall-off above it, m, in (0, 5000]. Default 50.
    pub fog_falloff_m: f64,
    /// Ozone column, Dobson units, in [0, 1000]. Default 300.
    pub ozone_dobson: f64,
    /// Ground albedo, in [0, 1]. Default 0.1.
    pub ground_albedo: f64,
}

impl Default for Conditions {
    fn default() -> Self {
        Self {
            relative_humidity: 0.5,
            pollution: 0.1,
            aerosol_scale_height_m: 1200.0,
            angstrom_exponent: 1.3,
            single_scattering_albedo: 0.9,
            hygroscopic_growth_exponent: 0.25,
            phase_g: 0.8,
            fog_visibility_m: None,
            fog_depth_m: 100.0,
            fog_falloff_m: 50.0,
            ozone_dobson: 300.0,
            ground_albedo: 0.1,
        }
    }
}

impl Conditions {
    /// Checks every field; the error names the first invalid one and its allowed range.
    pub fn validate(&self) -> Result<(), InvalidField> {
        check_range("relative_humidity", self.relative_humidity, 0.0, MAX_RELATIVE_HUMIDITY)?;
        check_range("pollution", self.pollution, 0.0, 10.0)?;
        check_above("aerosol_scale_height_m", self.aerosol_scale_height_m, 0.0, 20_000.0)?;
        check_range("angstrom_exponent", self.angstrom_exponent, -4.0, 4.0)?;
        check_range("single_scattering_albedo", self.single_scattering_albedo, 0.0, 1.0)?;
        check_range("hygroscopic_growth_exponent", self.hygroscopic_growth_exponent, 0.0, 1.0)?;
        if !(self.phase_g.is_finite() && self.phase_g.abs() < 1.0) {
            return Err(InvalidField::new("phase_g", self.phase_g, "a finite number in (-1, 1)"));
        }
        check_range("fog_depth_m", self.fog_depth_m, 0.0, 5000.0)?;
        check_above("fog_falloff_m", self.fog_falloff_m, 0.0, 5000.0)?;
        check_range("ozone_dobson", self.ozone_dobson, 0.0, 1000.0)?;
        check_range("ground_albedo", self.ground_albedo, 0.0, 1.0)?;
        if let Some(v) = self.fog_visibility_m {
            let clear = self.fog_free_atmosphere().visibility_m();
            if !(v.is_finite() && v >= 10.0 && v < clear) {
                return Err(InvalidField::new(
                    "fog_visibility_m",
                    v,
                    format!("a finite number in [10, {clear:.0}) (the visibility without fog)"),
                ));
            }
        }
        Ok(())
    }

    /// Hanel's growth of extinction with humidity: `(1 - RH)^(-2ε)`.
    pub fn hygroscopic_growth(&self) -> f64 {
        (1.0 - self.relative_humidity).powf(-2.0 * self.hygroscopic_growth_exponent)
    }

    /// Ground extinction of the (humid) haze at 550 nm, per metre:
    /// `β = τ_dry / H_a × (1 - RH)^(-2ε)`.
    pub fn haze_extinction_per_m_at_550nm(&self) -> f64 {
        self.pollution / self.aerosol_scale_height_m * self.hygroscopic_growth()
    }

    /// The dry aerosol optical depth that gives a ground visibility of `visibility_m` with
    /// these conditions' humidity and no fog: the inverse of the haze model,
    /// `τ_dry = (3.912 / V - β_R(550)) H_a / growth`. An error when `V` exceeds the visibility
    /// of clean air.
    pub fn pollution_for_visibility(&self, visibility_m: f64) -> Result<f64, InvalidField> {
        let air = Conditions { pollution: 0.0, fog_visibility_m: None, ..self.clone() }.to_atmosphere_unchecked();
        let air_extinction = air.extinction_per_m(REFERENCE_WAVELENGTH_NM, 0.0);
        let haze = KOSCHMIEDER_CONSTANT / visibility_m - air_extinction;
        if !(visibility_m.is_finite() && visibility_m > 0.0 && haze >= 0.0) {
            return Err(InvalidField::new(
                "visibility_m",
                visibility_m,
                format!(
                    "a finite number in (0, {:.0}] (clean air's visibility)",
                    KOSCHMIEDER_CONSTANT / air_extinction
                ),
            ));
        }
        Ok(haze * self.aerosol_scale_height_m / self.hygroscopic_growth())
    }

    /// The atmosphere these conditions describe, validated.
    pub fn to_atmosphere(&self) -> Result<Atmosphere, InvalidField> {
        self.validate()?;
        let atmosphere = self.to_atmosphere_unchecked();
        atmosphere.validate()?;
        Ok(atmosphere)
    }

    /// The atmosphere without the fog layer (what `fog_visibility_m` is measured against).
    fn fog_free_atmosphere(&self) -> Atmosphere {
        Conditions { fog_visibility_m: None, ..self.clone() }.to_atmosphere_unchecked()
    }

    fn to_atmosphere_unchecked(&self) -> Atmosphere {
        let mut atmosphere = Atmosphere::earth();
        atmosphere.ground_albedo = self.ground_albedo;
        if let Some(ozone) = atmosphere.ozone.as_mut() {
            ozone.column_dobson = self.ozone_dobson;
        }
        let mut layers = Vec::new();
        if self.pollution > 0.0 {
            layers.push(AerosolLayer {
                name: "haze".into(),
                extinction_per_m_at_550nm: self.haze_extinction_per_m_at_550nm(),
                angstrom_exponent: self.angstrom_exponent,
                single_scattering_albedo: self.single_scattering_albedo,
                density: DensityProfile::Exponential { scale_height_m: self.aerosol_scale_height_m },
            });
        }
        atmosphere.mie = if layers.is_empty() { None } else { Some(Mie { phase_g: self.phase_g, layers }) };
        if let Some(v) = self.fog_visibility_m {
            let others = atmosphere.extinction_per_m(REFERENCE_WAVELENGTH_NM, 0.0);
            let fog = AerosolLayer {
                name: "fog".into(),
                extinction_per_m_at_550nm: (KOSCHMIEDER_CONSTANT / v - others).max(0.0),
                angstrom_exponent: 0.0,
                single_scattering_albedo: 1.0,
                density: DensityProfile::Fog { depth_m: self.fog_depth_m, falloff_m: self.fog_falloff_m },
            };
            match atmosphere.mie.as_mut() {
                Some(mie) => mie.layers.push(fog),
                None => atmosphere.mie = Some(Mie { phase_g: self.phase_g, layers: vec![fog] }),
            }
        }
        atmosphere
    }

    /// Parses and validates a TOML document of conditions (missing fields take their
    /// defaults); `origin` names its source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, AtmoError> {
        parse_toml(text, origin, Conditions::validate)
    }

    /// Reads, parses and validates a TOML file of conditions.
    pub fn from_toml_file(path: &Path) -> Result<Self, AtmoError> {
        Self::from_toml_str(&read_text(path)?, &path.display().to_string())
    }
}

/// The named weather presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Preset {
    /// [`Atmosphere::earth`] itself: Bruneton's very clear standard sky (visibility ~217 km).
    Earth,
    /// A clean, dry day: visibility 50 km, humidity 40%.
    Clear,
    /// Summer haze: visibility 12 km, humidity 75%.
    Hazy,
    /// Urban smog: visibility 5 km, absorbing soot (ϖ = 0.8), small particles (α = 1.5).
    Polluted,
    /// Ground fog: visibility 200 m inside a 100 m deep fog, over a hazy, humid (95%) day.
    Fog,
}

impl Preset {
    /// Every preset, in order of falling visibility.
    pub const ALL: [Preset; 5] = [Preset::Earth, Preset::Clear, Preset::Hazy, Preset::Polluted, Preset::Fog];

    /// The preset's name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Earth => "earth",
            Preset::Clear => "clear",
            Preset::Hazy => "hazy",
            Preset::Polluted => "polluted",
            Preset::Fog => "fog",
        }
    }

    /// The preset called `name`; the error lists the known names.
    pub fn from_name(name: &str) -> Result<Self, InvalidField> {
        Self::ALL.into_iter().find(|p| p.name() == name).ok_or_else(|| {
            let names: Vec<&str> = Self::ALL.iter().map(|p| p.name()).collect();
            InvalidField::new("preset", name, format!("one of {}", names.join(", ")))
        })
    }

    /// The horizontal ground visibility the preset states, m (Koschmieder, 550 nm).
    pub fn stated_visibility_m(self) -> f64 {
        match self {
            Preset::Earth => 217_400.0,
            Preset::Clear => 50_000.0,
            Preset::Hazy => 12_000.0,
            Preset::Polluted => 5_000.0,
            Preset::Fog => 200.0,
        }
    }

    /// The preset's weather; `None` for `earth`, which is an atmosphere, not weather.
    pub fn conditions(self) -> Option<Conditions> {
        let hazy_day = |relative_humidity: f64, visibility_m: f64, base: Conditions| {
            let c = Conditions { relative_humidity, ..base };
            let pollution =
                c.pollution_for_visibility(visibility_m).expect("preset visibilities are below clean air's");
            Conditions { pollution, ..c }
        };
        match self {
            Preset::Earth => None,
            Preset::Clear => {
                Some(hazy_day(0.4, 50_000.0, Conditions { single_scattering_albedo: 0.95, ..Default::default() }))
            }
            Preset::Hazy => Some(hazy_day(0.75, 12_000.0, Conditions::default())),
            Preset::Polluted => Some(hazy_day(
                0.6,
                5_000.0,
                Conditions {
                    single_scattering_albedo: 0.8,
                    angstrom_exponent: 1.5,
                    phase_g: 0.75,
                    ..Default::default()
                },
            )),
            Preset::Fog => {
                let day = hazy_day(0.95, 2_000.0, Conditions::default());
                Some(Conditions { fog_visibility_m: Some(200.0), ..day })
            }
        }
    }

    /// The preset's atmosphere.
    pub fn atmosphere(self) -> Atmosphere {
        match self.conditions() {
            None => Atmosphere::earth(),
            Some(c) => c.to_atmosphere().expect("presets are valid"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_preset_has_its_stated_visibility() {
        for p in Preset::ALL {
            let atmosphere = p.atmosphere();
            // Koschmieder from the model's own 550 nm extinction at the ground.
            let v = KOSCHMIEDER_CONSTANT / atmosphere.extinction_per_m(550.0, 0.0);
            let stated = p.stated_visibility_m();
            assert!((v / stated - 1.0).abs() < 0.01, "{}: {v} m, stated {stated} m", p.name());
            assert_eq!(atmosphere.visibility_m(), v);
        }
    }

    #[test]
    fn preset_names_round_trip_and_unknown_names_are_listed() {
        for p in Preset::ALL {
            assert_eq!(Preset::from_name(p.name()).unwrap(), p);
        }
        let err = Preset::from_name("smog").unwrap_err();
        assert_eq!(err.field, "preset");
        assert!(err.to_string().contains("earth, clear, hazy, polluted, fog"));
        assert_eq!(Preset::Earth.atmosphere(), Atmosphere::earth());
        assert!(Preset::Earth.conditions().is_none());
    }

    #[test]
    fn no_aerosols_means_no_mie_term() {
        let c = Conditions { pollution: 0.0, ..Default::default() };
        assert!(c.to_atmosphere().unwrap().mie.is_none());
        let fog_only = Conditions { pollution: 0.0, fog_visibility_m: Some(500.0), ..Default::default() };
        let a = fog_only.to_atmosphere().unwrap();
        let mie = a.mie.unwrap();
        assert_eq!(mie.layers.len(), 1);
        assert_eq!(mie.layers[0].name, "fog");
    }

    #[test]
    fn hanel_growth_law() {
        let c = Conditions { relative_humidity: 0.75, hygroscopic_growth_exponent: 0.25, ..Default::default() };
        assert!((c.hygroscopic_growth() - 2.0).abs() < 1e-12); // (1/4)^-0.5
        let dry = Conditions { relative_humidity: 0.0, ..Default::default() };
        assert_eq!(dry.hygroscopic_growth(), 1.0);
        assert!((dry.haze_extinction_per_m_at_550nm() - 0.1 / 1200.0).abs() < 1e-18);
        // Humidity lowers visibility at fixed pollution.
        let humid = Conditions { relative_humidity: 0.9, ..Default::default() };
        assert!(humid.to_atmosphere().unwrap().visibility_m() < dry.to_atmosphere().unwrap().visibility_m());
    }

    #[test]
    fn angstrom_law_and_optical_depth() {
        let c = Conditions { pollution: 0.2, relative_humidity: 0.0, angstrom_exponent: 1.3, ..Default::default() };
        let a = c.to_atmosphere().unwrap();
        let haze = &a.mie.as_ref().unwrap().layers[0];
        let at = |l: f64| haze.extinction_per_m_at_550nm * (l / 550.0f64).powf(-haze.angstrom_exponent);
        assert!((at(440.0) / at(550.0) - (440.0f64 / 550.0).powf(-1.3)).abs() < 1e-12);
        // The layer's optical depth is the pollution (dry).
        assert!((haze.extinction_per_m_at_550nm * haze.density.column_m() - 0.2).abs() < 1e-12);
    }

    #[test]
    fn pollution_for_visibility_inverts_the_model() {
        let c = Conditions::default();
        let p = c.pollution_for_visibility(20_000.0).unwrap();
        let v = Conditions { pollution: p, ..c.clone() }.to_atmosphere().unwrap().visibility_m();
        assert!((v - 20_000.0).abs() < 1e-6);
        assert_eq!(c.pollution_for_visibility(1e9).unwrap_err().field, "visibility_m");
    }

    #[test]
    fn conditions_toml_round_trip_and_defaults() {
        let c = Preset::Fog.conditions().unwrap();
        let text = toml::to_string(&c).unwrap();
        assert_eq!(Conditions::from_toml_str(&text, "<t>").unwrap(), c);
        assert_eq!(Conditions::from_toml_str("", "<t>").unwrap(), Conditions::default());
        let err = Conditions::from_toml_str("relative_humidity = 2.0", "weather.toml").unwrap_err().to_string();
        assert!(err.contains("weather.toml") && err.contains("relative_humidity"), "{err}");
        let err = Conditions::from_toml_file(Path::new("/nonexistent/w.toml")).unwrap_err().to_string();
        assert!(err.contains("/nonexistent/w.toml"));
    }

    macro_rules! rejects {
        ($name:ident, $field:expr, $mutate:expr) => {
            #[test]
            fn $name() {
                let mut c = Conditions::default();
                let mutate: fn(&mut Conditions) = $mutate;
                mutate(&mut c);
                let err = c.to_atmosphere().expect_err("must be rejected");
                assert_eq!(err.field, $field, "{err}");
                assert!(err.to_string().contains("allowed"));
            }
        };
    }

    rejects!(rejects_humidity_saturated, "relative_humidity", |c| c.relative_humidity = 1.0);
    rejects!(rejects_humidity_negative, "relative_humidity", |c| c.relative_humidity = -0.1);
    rejects!(rejects_pollution_negative, "pollution", |c| c.pollution = -0.1);
    rejects!(rejects_pollution_nan, "pollution", |c| c.pollution = f64::NAN);
    rejects!(rejects_scale_height, "aerosol_scale_height_m", |c| c.aerosol_scale_height_m = 0.0);
    rejects!(rejects_angstrom, "angstrom_exponent", |c| c.angstrom_exponent = 5.0);
    rejects!(rejects_albedo_of_aerosols, "single_scattering_albedo", |c| c.single_scattering_albedo = 1.2);
    rejects!(rejects_growth_exponent, "hygroscopic_growth_exponent", |c| c.hygroscopic_growth_exponent = -1.0);
    rejects!(rejects_g, "phase_g", |c| c.phase_g = -1.0);
    rejects!(rejects_fog_visibility_too_low, "fog_visibility_m", |c| c.fog_visibility_m = Some(1.0));
    rejects!(rejects_fog_visibility_above_clear, "fog_visibility_m", |c| c.fog_visibility_m = Some(1e7));
    rejects!(rejects_fog_depth, "fog_depth_m", |c| c.fog_depth_m = -5.0);
    rejects!(rejects_fog_falloff, "fog_falloff_m", |c| c.fog_falloff_m = 0.0);
    rejects!(rejects_ozone, "ozone_dobson", |c| c.ozone_dobson = f64::INFINITY);
    rejects!(rejects_ground_albedo, "ground_albedo", |c| c.ground_albedo = -0.5);
}
