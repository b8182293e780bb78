//! The description of an atmosphere: its radii, constituents, spectrum and ground, with
//! validation, TOML (de)serialisation, and its per-wavelength evaluated form.
//!
//! Each constituent `i` has a scattering coefficient `β_i^s(λ)` and an extinction
//! coefficient `β_i^e(λ)` at its reference density, both per metre, and a relative density
//! profile `ρ_i(h)`, so that at altitude `h`
//!
//! `β^e(h, λ) = Σ_i β_i^e(λ) ρ_i(h)`.
//!
//! - Rayleigh (air molecules): `β_R^s(λ) = β_R^s(550 nm) (λ / 550 nm)^-4`, `β_R^e = β_R^s`.
//! - Mie (aerosol layers, haze and fog): the Angstrom law `β_M^e(λ) = β_M^e(550 nm) (λ / 550 nm)^-α`,
//!   `β_M^s = ϖ β_M^e` with the single-scattering albedo `ϖ`; one Cornette-Shanks phase with
//!   asymmetry `g` for all layers (so that the Mie tables keep one phase function).
//! - Ozone: absorption only, `β_O^e(λ) = σ(λ) n_peak`, with the 233 K cross-section `σ` and
//!   `n_peak = column × 2.687e20 m^-2/DU / ∫ρ_O dh`.

use crate::density::DensityProfile;
use crate::error::{AtmoError, InvalidField, check_above, check_range, parse_toml, read_text};
use crate::geometry::Radii;
use crate::parameterisation::ScatteringAxes;
use crate::spectrum::{
    MAX_WAVELENGTH_NM, MIN_WAVELENGTH_NM, ozone_cross_section_m2, rgb_wavelengths, solar_irradiance_band,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Molecules per square metre in one Dobson unit.
pub const MOLECULES_PER_M2_PER_DOBSON: f64 = 2.687e20;

/// Koschmieder's constant: `V = 3.912 / β^e` for a 2% contrast threshold.
pub const KOSCHMIEDER_CONSTANT: f64 = 3.912;

/// The wavelength at which visibility and the Angstrom and Rayleigh laws are referenced, nm.
pub const REFERENCE_WAVELENGTH_NM: f64 = 550.0;

/// Most aerosol layers a [`Mie`] constituent may have (the GPU keeps them in a fixed array).
pub const MAX_AEROSOL_LAYERS: usize = 4;

/// Largest planet radius accepted, m (10^10 m: 14 times Jupiter's).
pub const MAX_RADIUS_M: f64 = 1e10;

/// The spectrum of the sunlight arriving at the top of the atmosphere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SolarSpectrum {
    /// The ASTM G173-03 extraterrestrial spectrum, scaled by `1 / distance_au²`, averaged
    /// over a 10 nm band at each wavelength.
    AstmG173 {
        /// The planet's distance to its sun, in astronomical units (1 for Earth).
        distance_au: f64,
    },
    /// The same irradiance at every wavelength (for tests and analytic checks).
    Uniform {
        /// Spectral irradiance, W/(m^2 nm).
        irradiance_w_m2_nm: f64,
    },
}

impl SolarSpectrum {
    /// Spectral irradiance at `wavelength_nm`, W/(m^2 nm), on a surface facing the sun at
    /// the top of the atmosphere.
    pub fn irradiance_w_m2_nm(&self, wavelength_nm: f64) -> f64 {
        match *self {
            SolarSpectrum::AstmG173 { distance_au } => {
                solar_irradiance_band(wavelength_nm, 10.0) / (distance_au * distance_au)
            }
            SolarSpectrum::Uniform { irradiance_w_m2_nm } => irradiance_w_m2_nm,
        }
    }
}

/// Rayleigh scattering by air molecules.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rayleigh {
    /// Scattering coefficient at 550 nm and the reference density, per metre
    /// (Earth: 1.24062e-6 µm^4 × 0.55^-4 µm^-4 = 1.3558e-5).
    pub scattering_per_m_at_550nm: f64,
    /// Exponent of the wavelength law `λ^-exponent` (4 for pure Rayleigh scattering).
    pub wavelength_exponent: f64,
    /// Altitude profile (Earth: exponential, 8000 m scale height).
    pub density: DensityProfile,
}

/// One aerosol layer (haze, fog) of the Mie constituent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AerosolLayer {
    /// A name for messages and tools (`haze`, `fog`).
    pub name: String,
    /// Extinction coefficient at 550 nm and the reference density, per metre.
    pub extinction_per_m_at_550nm: f64,
    /// Angstrom exponent `α` of `β^e(λ) ∝ λ^-α` (0 for large droplets, ~1.3 for continental haze).
    pub angstrom_exponent: f64,
    /// Single-scattering albedo `ϖ = β^s / β^e`, in [0, 1].
    pub single_scattering_albedo: f64,
    /// Altitude profile.
    pub density: DensityProfile,
}

/// Mie scattering by aerosols: layers that share one phase function.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mie {
    /// Asymmetry parameter `g` of the Cornette-Shanks phase function, in (-1, 1).
    pub phase_g: f64,
    /// The aerosol layers (at least one).
    pub layers: Vec<AerosolLayer>,
}

/// Ozone absorption.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ozone {
    /// Total column, Dobson units (Earth: 300).
    pub column_dobson: f64,
    /// Altitude profile (Earth: a tent from 10 km up to a peak at 25 km and down to 40 km).
    pub density: DensityProfile,
}

/// A complete description of an atmosphere. Plain data: build it, then [`Atmosphere::validate`]
/// it or turn it into an [`AtmosphereModel`], which validates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Atmosphere {
    /// Radius of the ground, m (Earth: 6 360 000).
    pub bottom_radius_m: f64,
    /// Radius of the top of the atmosphere, m (Earth: 6 420 000).
    pub top_radius_m: f64,
    /// The wavelengths the model is evaluated at, nm, each in 360..830 (default 680, 550, 440).
    pub wavelengths_nm: Vec<f64>,
    /// The sunlight at the top of the atmosphere.
    pub solar_spectrum: SolarSpectrum,
    /// Angular radius of the sun's disc, rad (Earth: 0.004675).
    pub sun_angular_radius_rad: f64,
    /// Ground albedo (Lambertian), in [0, 1] (Earth: 0.1).
    pub ground_albedo: f64,
    /// The largest sun zenith angle the scattering tables cover, degrees, in (90, 180]
    /// (120: suns up to 30 deg below the horizon, deep twilight).
    pub max_sun_zenith_deg: f64,
    /// Air molecules; `None` for a vacuum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rayleigh: Option<Rayleigh>,
    /// Aerosols; `None` when there are none, and then no Mie work is done anywhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mie: Option<Mie>,
    /// Ozone; `None` when there is none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ozone: Option<Ozone>,
}

impl Atmosphere {
    /// The standard Earth of Bruneton 2017's demo, ozone included: radii 6360 / 6420 km,
    /// Rayleigh 1.24062e-6 λ_µm^-4 per metre with an 8 km scale height, Mie extinction
    /// 4.44e-6 per metre (Angstrom α = 0, β = 5.328e-3, 1.2 km scale height), single-scattering
    /// albedo 0.9, g = 0.8, 300 DU of ozone in a 10-25-40 km tent, ground albedo 0.1, sun
    /// angular radius 0.004675 rad, the ASTM G173 spectrum, 680 / 550 / 440 nm.
    pub fn earth() -> Self {
        Atmosphere {
            bottom_radius_m: 6_360_000.0,
            top_radius_m: 6_420_000.0,
            wavelengths_nm: rgb_wavelengths(),
            solar_spectrum: SolarSpectrum::AstmG173 { distance_au: 1.0 },
            sun_angular_radius_rad: 0.004675,
            ground_albedo: 0.1,
            max_sun_zenith_deg: 120.0,
            rayleigh: Some(Rayleigh {
                scattering_per_m_at_550nm: 1.24062e-6 / 0.55f64.powi(4),
                wavelength_exponent: 4.0,
                density: DensityProfile::Exponential { scale_height_m: 8000.0 },
            }),
            mie: Some(Mie {
                phase_g: 0.8,
                layers: vec![AerosolLayer {
                    name: "haze".into(),
                    extinction_per_m_at_550nm: 5.328e-3 / 1200.0,
                    angstrom_exponent: 0.0,
                    single_scattering_albedo: 0.9,
                    density: DensityProfile::Exponential { scale_height_m: 1200.0 },
                }],
            }),
            ozone: Some(Ozone { column_dobson: 300.0, density: earth_ozone_profile() }),
        }
    }

    /// The two radii.
    pub fn radii(&self) -> Radii {
        Radii { bottom_m: self.bottom_radius_m, top_m: self.top_radius_m }
    }

    /// `mu_s_min = cos(max_sun_zenith_deg)`: the lowest sun cosine the tables cover.
    pub fn mu_s_min(&self) -> f64 {
        self.max_sun_zenith_deg.to_radians().cos()
    }

    /// `k` of the altitude axis of the scattering tables
    /// ([`crate::parameterisation::ScatteringAxes::ground_refinement`]) and of the
    /// transmittance table ([`crate::parameterisation::transmittance_uv`]): 0, Bruneton's
    /// axis, unless an aerosol layer is less than [`THIN_LAYER_M`] thick (a fog's depth plus
    /// its fall-off, or a scale height), then [`THIN_LAYER_GROUND_REFINEMENT`]. Bruneton's
    /// axis has its first texels at 0, 63 and 251 m (32 of them, Earth), where the light in a
    /// 100 m fog changes several times over; the refined one has 0, 4, 20, 52, 109 and 197 m.
    /// Measured on the fog preset (README, "Fog"): the scattering tables' axis took
    /// its second order from 92% to 82% too bright at the zenith (`fast()` tables); the
    /// transmittance table's took the scattering density at the ground from 31..38% too
    /// bright to 12..15%.
    pub fn altitude_ground_refinement(&self) -> f64 {
        if self.has_thin_layer() { THIN_LAYER_GROUND_REFINEMENT } else { 0.0 }
    }

    /// Whether the scattering tables' `mu_s` axis is uniform in the chord from the zenith to
    /// the sun, nearly uniform in angle
    /// ([`crate::parameterisation::ScatteringAxes::mu_s_uniform_in_chord`]): with an aerosol
    /// layer less than [`THIN_LAYER_M`] thick (a ground fog). Elsewhere Bruneton's axis,
    /// dense near the horizon, where twilight needs it.
    pub fn mu_s_axis_uniform_in_chord(&self) -> bool {
        self.has_thin_layer()
    }

    /// Whether the scattering tables' `nu` axis spans each `(mu, mu_s)`'s own range of `nu`
    /// ([`crate::parameterisation::ScatteringAxes::nu_axis_in_range`]): with an aerosol layer
    /// less than [`THIN_LAYER_M`] thick (a ground fog), whose orders 2+ keep a bright aureole
    /// that Bruneton's `[-1, 1]` axis reads up to 15% high at the edge of the range.
    /// Elsewhere Bruneton's axis, on which the clear presets were measured.
    pub fn nu_axis_in_range(&self) -> bool {
        self.has_thin_layer()
    }

    /// Whether the transmittance table is read in its optical depth `-ln T` rather than in
    /// `T` ([`crate::reference::transmittance::TransmittanceTable::in_optical_depth`], the
    /// shaders alike): with an aerosol layer less than [`THIN_LAYER_M`] thick (a ground fog),
    /// across whose altitude rows the sun's transmittance falls by more than an e-fold.
    /// Elsewhere in `T`, as Bruneton's (on which the clear presets were measured).
    pub fn transmittance_in_optical_depth(&self) -> bool {
        self.has_thin_layer()
    }

    /// Whether the scattering tables are interpolated in their logarithm between altitude
    /// texels ([`crate::parameterisation::ScatteringAxes::altitude_interpolation_in_log`]):
    /// with an aerosol layer less than [`THIN_LAYER_M`] thick (a ground fog), inside which
    /// the light grows about e-fold from one altitude texel to the next. Measured on the fog
    /// preset against the path tracer (`--example fog_all_orders`, `fast()` tables, 550 nm,
    /// sun 30° from the zenith, orders 1..3 against three events): from the ground zenith /
    /// horizon / 30° up away from the sun +2.4 / +5.3 / +10.3% linear, -0.6 / +3.7 / +5.7%
    /// in the log; from 50 m zenith / horizon +1.0 / +7.9% and -1.7 / +3.9%. All orders
    /// (2 M paths): from the ground +2.7 / +5.9 / +5.7% -> -0.6 / +0.8 / +0.6%, from 50 m
    /// (30° down) +1.6 / +6.2 / +10.3% -> -0.7 / +0.8 / +4.3%. Elsewhere linear, as
    /// Bruneton's.
    pub fn altitude_interpolation_in_log(&self) -> bool {
        self.has_thin_layer()
    }

    /// Whether an aerosol layer is less than [`THIN_LAYER_M`] thick: a fog's depth plus its
    /// fall-off, or a scale height.
    pub fn has_thin_layer(&self) -> bool {
        self.mie.as_ref().is_some_and(|m| {
            m.layers.iter().any(|l| match l.density {
                DensityProfile::Exponential { scale_height_m } => scale_height_m < THIN_LAYER_M,
                DensityProfile::Fog { depth_m, falloff_m } => depth_m + falloff_m < THIN_LAYER_M,
                DensityProfile::Tent { .. } => false,
            })
        })
    }

    /// `p_0` of the ground rays' half of the `mu` axis
    /// ([`crate::parameterisation::ScatteringAxes::ground_ray_exponent`]): with a thin layer
    /// [`THIN_LAYER_GROUND_RAY_EXPONENT`], otherwise 1, Bruneton's axis. Measured on the fog
    /// preset's single scattering (`fast()` tables, 550 nm) against the ray integrated on the
    /// spot, 3..30° below the horizon from 4..110 m: Bruneton's axis 20..62% dark.
    pub fn ground_ray_exponent(&self) -> f64 {
        if self.has_thin_layer() { THIN_LAYER_GROUND_RAY_EXPONENT } else { 1.0 }
    }

    /// `H_c` of the ground rays' half of the `mu` axis
    /// ([`crate::parameterisation::ScatteringAxes::ground_half_direction_height_m`]): with a
    /// thin layer [`THIN_LAYER_GROUND_HALF_DIRECTION_HEIGHT_M`] (uniform in the view's cosine
    /// at the ground, Bruneton's from a few hundred metres up), otherwise 0, Bruneton's.
    pub fn ground_half_direction_height_m(&self) -> f64 {
        if self.has_thin_layer() { THIN_LAYER_GROUND_HALF_DIRECTION_HEIGHT_M } else { 0.0 }
    }

    /// `q_0` of the sky rays' half of the `mu` axis
    /// ([`crate::parameterisation::ScatteringAxes::sky_ray_exponent`]): with a thin layer
    /// [`THIN_LAYER_SKY_RAY_EXPONENT`], otherwise 1, Bruneton's axis. Measured on the fog
    /// preset against the path tracer (`--example fog_all_orders`, `fast()` tables, 550 nm,
    /// sun 30° from the zenith, 2 M paths; zenith / horizon / 30° up away from the sun from
    /// the ground): orders 1 and 2 +1.2 / +4.6 / +11.9% with Bruneton's sky half, +0.3 /
    /// +1.1 / +7.6% with it; all orders -8.6 / -3.0 / +16.8% → +2.7 / +5.9 / +5.7%, from
    /// 50 m (30° down) -8.9 / -2.6 / +4.7% → +1.6 / +6.2 / +10.3%.
    pub fn sky_ray_exponent(&self) -> f64 {
        if self.has_thin_layer() { THIN_LAYER_SKY_RAY_EXPONENT } else { 1.0 }
    }

    /// Checks every field; the error names the first invalid one and its allowed range.
    pub fn validate(&self) -> Result<(), InvalidField> {
        check_above("bottom_radius_m", self.bottom_radius_m, 0.0, MAX_RADIUS_M)?;
        if !(self.top_radius_m.is_finite()
            && self.top_radius_m > self.bottom_radius_m
            && self.top_radius_m <= MAX_RADIUS_M)
        {
            return Err(InvalidField::new(
                "top_radius_m",
                self.top_radius_m,
                format!("a finite number in (bottom_radius_m = {}, {MAX_RADIUS_M}]", self.bottom_radius_m),
            ));
        }
        if self.wavelengths_nm.is_empty() {
            return Err(InvalidField::new("wavelengths_nm", "[]", "at least one wavelength"));
        }
        for (i, &w) in self.wavelengths_nm.iter().enumerate() {
            check_range(&format!("wavelengths_nm[{i}]"), w, MIN_WAVELENGTH_NM, MAX_WAVELENGTH_NM)?;
            if self.wavelengths_nm[..i].contains(&w) {
                return Err(InvalidField::new(format!("wavelengths_nm[{i}]"), w, "a wavelength not already listed"));
            }
        }
        match self.solar_spectrum {
            SolarSpectrum::AstmG173 { distance_au } => {
                check_above("solar_spectrum.distance_au", distance_au, 0.0, 1e4)?
            }
            SolarSpectrum::Uniform { irradiance_w_m2_nm } => {
                check_range("solar_spectrum.irradiance_w_m2_nm", irradiance_w_m2_nm, 0.0, 1e6)?
            }
        }
        check_above("sun_angular_radius_rad", self.sun_angular_radius_rad, 0.0, 0.5)?;
        check_range("ground_albedo", self.ground_albedo, 0.0, 1.0)?;
        check_above("max_sun_zenith_deg", self.max_sun_zenith_deg, 90.0, 180.0)?;
        if let Some(r) = &self.rayleigh {
            check_range("rayleigh.scattering_per_m_at_550nm", r.scattering_per_m_at_550nm, 0.0, 1.0)?;
            check_range("rayleigh.wavelength_exponent", r.wavelength_exponent, 0.0, 10.0)?;
            r.density.validate("rayleigh.density")?;
        }
        if let Some(m) = &self.mie {
            if !(m.phase_g.is_finite() && m.phase_g.abs() < 1.0) {
                return Err(InvalidField::new("mie.phase_g", m.phase_g, "a finite number in (-1, 1)"));
            }
            if m.layers.is_empty() || m.layers.len() > MAX_AEROSOL_LAYERS {
                return Err(InvalidField::new(
                    "mie.layers",
                    format!("{} layers", m.layers.len()),
                    format!("1 to {MAX_AEROSOL_LAYERS} layers (omit [mie] for no aerosols)"),
                ));
            }
            for (i, l) in m.layers.iter().enumerate() {
                let f = |name: &str| format!("mie.layers[{i}].{name}");
                check_range(&f("extinction_per_m_at_550nm"), l.extinction_per_m_at_550nm, 0.0, 10.0)?;
                check_range(&f("angstrom_exponent"), l.angstrom_exponent, -4.0, 4.0)?;
                check_range(&f("single_scattering_albedo"), l.single_scattering_albedo, 0.0, 1.0)?;
                l.density.validate(&f("density"))?;
            }
        }
        if let Some(o) = &self.ozone {
            check_range("ozone.column_dobson", o.column_dobson, 0.0, 1e5)?;
            o.density.validate("ozone.density")?;
        }
        Ok(())
    }

    /// Total extinction coefficient at `altitude_m` and `wavelength_nm` (any wavelength in
    /// 360..830, not only the evaluated ones), per metre.
    pub fn extinction_per_m(&self, wavelength_nm: f64, altitude_m: f64) -> f64 {
        let c = ConstituentCoefficients::at(self, wavelength_nm);
        c.extinction_per_m(altitude_m)
    }

    /// Koschmieder's horizontal visibility at the ground, `V = 3.912 / β^e(0, 550 nm)`, m.
    pub fn visibility_m(&self) -> f64 {
        KOSCHMIEDER_CONSTANT / self.extinction_per_m(REFERENCE_WAVELENGTH_NM, 0.0)
    }

    /// The model as TOML text, in the schema [`Atmosphere::from_toml_str`] reads.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("an Atmosphere always serialises")
    }

    /// Parses and validates a TOML document; `origin` names its source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, AtmoError> {
        parse_toml(text, origin, Atmosphere::validate)
    }

    /// Reads, parses and validates a TOML file.
    pub fn from_toml_file(path: &Path) -> Result<Self, AtmoError> {
        Self::from_toml_str(&read_text(path)?, &path.display().to_string())
    }
}

impl Default for Atmosphere {
    /// [`Atmosphere::earth`].
    fn default() -> Self {
        Self::earth()
    }
}

/// Earth's ozone layer: a tent from 10 km up to 25 km and down to 40 km.
pub fn earth_ozone_profile() -> DensityProfile {
    DensityProfile::Tent { bottom_m: 10_000.0, peak_m: 25_000.0, top_m: 40_000.0 }
}

/// The coefficients of every constituent at one wavelength, at their reference densities.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstituentCoefficients {
    /// The wavelength, nm.
    pub wavelength_nm: f64,
    /// Rayleigh scattering (= extinction) per metre and its profile.
    pub rayleigh: Option<(f64, DensityProfile)>,
    /// Per aerosol layer: scattering and extinction per metre, and the profile.
    pub mie: Vec<(f64, f64, DensityProfile)>,
    /// Ozone absorption per metre at the profile's peak, and the profile.
    pub ozone: Option<(f64, DensityProfile)>,
}

impl ConstituentCoefficients {
    /// Evaluates the spectral laws of `atmosphere` at `wavelength_nm`.
    pub fn at(atmosphere: &Atmosphere, wavelength_nm: f64) -> Self {
        let ratio = wavelength_nm / REFERENCE_WAVELENGTH_NM;
        let rayleigh = atmosphere
            .rayleigh
            .as_ref()
            .map(|r| (r.scattering_per_m_at_550nm * ratio.powf(-r.wavelength_exponent), r.density));
        let mie = atmosphere
            .mie
            .iter()
            .flat_map(|m| m.layers.iter())
            .map(|l| {
                let ext = l.extinction_per_m_at_550nm * ratio.powf(-l.angstrom_exponent);
                (l.single_scattering_albedo * ext, ext, l.density)
            })
            .collect();
        let ozone = atmosphere.ozone.as_ref().map(|o| {
            let peak_density_per_m3 = o.column_dobson * MOLECULES_PER_M2_PER_DOBSON / o.density.column_m();
            (ozone_cross_section_m2().sample(wavelength_nm) * peak_density_per_m3, o.density)
        });
        Self { wavelength_nm, rayleigh, mie, ozone }
    }

    /// Rayleigh scattering coefficient at `altitude_m`, per metre.
    pub fn rayleigh_scattering_per_m(&self, altitude_m: f64) -> f64 {
        self.rayleigh.map_or(0.0, |(b, p)| b * p.density(altitude_m))
    }

    /// Mie scattering coefficient at `altitude_m` (all layers), per metre.
    pub fn mie_scattering_per_m(&self, altitude_m: f64) -> f64 {
        self.mie.iter().map(|(s, _, p)| s * p.density(altitude_m)).sum()
    }

    /// Mie extinction coefficient at `altitude_m` (all layers), per metre.
    pub fn mie_extinction_per_m(&self, altitude_m: f64) -> f64 {
        self.mie.iter().map(|(_, e, p)| e * p.density(altitude_m)).sum()
    }

    /// Ozone absorption coefficient at `altitude_m`, per metre.
    pub fn ozone_absorption_per_m(&self, altitude_m: f64) -> f64 {
        self.ozone.map_or(0.0, |(a, p)| a * p.density(altitude_m))
    }

    /// Total extinction `β_R^s + β_M^e + β_O^e` at `altitude_m`, per metre.
    pub fn extinction_per_m(&self, altitude_m: f64) -> f64 {
        self.rayleigh_scattering_per_m(altitude_m)
            + self.mie_extinction_per_m(altitude_m)
            + self.ozone_absorption_per_m(altitude_m)
    }
}

/// Aerosol layers thinner than this (m) draw the tables' altitude texels towards the ground
/// ([`Atmosphere::altitude_ground_refinement`]).
pub const THIN_LAYER_M: f64 = 1000.0;

/// The altitude axis's ground refinement `k` for atmospheres with a thin layer
/// ([`Atmosphere::altitude_ground_refinement`]).
pub const THIN_LAYER_GROUND_REFINEMENT: f64 = 0.77;

/// The ground rays' axis exponent `p_0` for atmospheres with a thin layer
/// ([`Atmosphere::ground_ray_exponent`]): from 4 m up, 13 of 32 texels on the rays that meet
/// the ground within 200 m (a fog's light changes over 50 m), none on Bruneton's axis. With
/// the half bent towards the view's cosine near the ground
/// ([`THIN_LAYER_GROUND_HALF_DIRECTION_HEIGHT_M`]) it comes in above the fog, where the bend
/// goes out (1 at the ground, 0.71 at 50 m, 0.36 at 300 m, 0.46 at 1 km).
pub const THIN_LAYER_GROUND_RAY_EXPONENT: f64 = 0.25;

/// `H_c`, m, for atmospheres with a thin layer
/// ([`Atmosphere::ground_half_direction_height_m`]): a fog's depth, so that the rows inside
/// it hold the same directions (at 4 m `λ = 1700`, at 50 m 300: uniform in the cosine), and
/// from 1 km up (`λ = 0.005`) the half is Bruneton's with its exponent.
pub const THIN_LAYER_GROUND_HALF_DIRECTION_HEIGHT_M: f64 = 100.0;

/// The sky rays' axis exponent `q_0` for atmospheres with a thin layer
/// ([`Atmosphere::sky_ray_exponent`]).
pub const THIN_LAYER_SKY_RAY_EXPONENT: f64 = 0.5;

/// The altitude `H_p` over which the ground rays' axis returns to Bruneton's, m
/// ([`crate::parameterisation::ScatteringAxes::mu_half_exponent_height_m`]): a haze's
/// scale height, so that from 1 km above a fog the rays' first 2 km through the haze keep
/// texels of their own (exponent 0.46 there, 0.97 at 10 km).
pub const MU_HALF_EXPONENT_HEIGHT_M: f64 = 3000.0;

/// A validated atmosphere evaluated at its wavelengths: what the solvers read.
#[derive(Debug, Clone, PartialEq)]
pub struct AtmosphereModel {
    /// The description it was built from.
    pub atmosphere: Atmosphere,
    /// Ground and top radii.
    pub radii: Radii,
    /// `cos(max_sun_zenith_deg)`.
    pub mu_s_min: f64,
    /// The ground refinement of the scattering and transmittance tables' altitude axes
    /// ([`Atmosphere::altitude_ground_refinement`]).
    pub altitude_ground_refinement: f64,
    /// Whether the `mu_s` axis is uniform in the chord ([`Atmosphere::mu_s_axis_uniform_in_chord`]).
    pub mu_s_uniform_in_chord: bool,
    /// The ground rays' axis exponent at the ground ([`Atmosphere::ground_ray_exponent`]).
    pub ground_ray_exponent: f64,
    /// The height over which the ground rays' half goes from uniform in the view's cosine to
    /// Bruneton's, m, or 0 ([`Atmosphere::ground_half_direction_height_m`]).
    pub ground_half_direction_height_m: f64,
    /// The sky rays' axis exponent at the ground ([`Atmosphere::sky_ray_exponent`]).
    pub sky_ray_exponent: f64,
    /// Whether the `nu` axis spans each `(mu, mu_s)`'s range ([`Atmosphere::nu_axis_in_range`]).
    pub nu_axis_in_range: bool,
    /// Whether the scattering tables are interpolated in their logarithm between altitude
    /// texels ([`Atmosphere::altitude_interpolation_in_log`]).
    pub altitude_interpolation_in_log: bool,
    /// Whether the transmittance table is read in its optical depth
    /// ([`Atmosphere::transmittance_in_optical_depth`]).
    pub transmittance_in_optical_depth: bool,
    /// One entry per wavelength of `atmosphere.wavelengths_nm`, in that order.
    pub channels: Vec<Channel>,
    /// Mie phase asymmetry `g`; unused when there are no aerosols.
    pub mie_phase_g: f64,
}

/// One wavelength of an [`AtmosphereModel`].
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Solar irradiance at the top of the atmosphere, W/(m^2 nm).
    pub solar_irradiance_w_m2_nm: f64,
    /// The constituents' coefficients.
    pub coefficients: ConstituentCoefficients,
}

impl AtmosphereModel {
    /// Validates `atmosphere` and evaluates it at its wavelengths.
    pub fn new(atmosphere: &Atmosphere) -> Result<Self, InvalidField> {
        atmosphere.validate()?;
        Ok(Self::evaluated(atmosphere))
    }

    /// The same atmosphere evaluated at other wavelengths (nm, within the solar spectrum's
    /// 360..830; the atmosphere was validated already): e.g. the 3 the spectral GPU mode
    /// keeps for its transmittance.
    pub fn at_wavelengths(&self, wavelengths_nm: &[f64]) -> Self {
        Self::evaluated(&Atmosphere { wavelengths_nm: wavelengths_nm.to_vec(), ..self.atmosphere.clone() })
    }

    /// `atmosphere` evaluated at its wavelengths, without validation.
    fn evaluated(atmosphere: &Atmosphere) -> Self {
        let channels = atmosphere
            .wavelengths_nm
            .iter()
            .map(|&w| Channel {
                solar_irradiance_w_m2_nm: atmosphere.solar_spectrum.irradiance_w_m2_nm(w),
                coefficients: ConstituentCoefficients::at(atmosphere, w),
            })
            .collect();
        Self {
            atmosphere: atmosphere.clone(),
            radii: atmosphere.radii(),
            mu_s_min: atmosphere.mu_s_min(),
            altitude_ground_refinement: atmosphere.altitude_ground_refinement(),
            mu_s_uniform_in_chord: atmosphere.mu_s_axis_uniform_in_chord(),
            ground_ray_exponent: atmosphere.ground_ray_exponent(),
            ground_half_direction_height_m: atmosphere.ground_half_direction_height_m(),
            sky_ray_exponent: atmosphere.sky_ray_exponent(),
            nu_axis_in_range: atmosphere.nu_axis_in_range(),
            altitude_interpolation_in_log: atmosphere.altitude_interpolation_in_log(),
            transmittance_in_optical_depth: atmosphere.transmittance_in_optical_depth(),
            channels,
            mie_phase_g: atmosphere.mie.as_ref().map_or(0.0, |m| m.phase_g),
        }
    }

    /// The atmosphere's parameters of the scattering tables' axes.
    pub fn scattering_axes(&self) -> ScatteringAxes {
        ScatteringAxes {
            mu_s_min: self.mu_s_min,
            ground_refinement: self.altitude_ground_refinement,
            mu_s_uniform_in_chord: self.mu_s_uniform_in_chord,
            ground_ray_exponent: self.ground_ray_exponent,
            ground_half_direction_height_m: self.ground_half_direction_height_m,
            mu_half_exponent_height_m: MU_HALF_EXPONENT_HEIGHT_M,
            sky_ray_exponent: self.sky_ray_exponent,
            nu_axis_in_range: self.nu_axis_in_range,
            altitude_interpolation_in_log: self.altitude_interpolation_in_log,
            nu_interpolation_cubic: false,
            mu_interpolation_cubic: false,
            nu_axis_uniform_in_azimuth: false,
            altitude_interpolation_cubic: false,
        }
    }

    /// Whether any aerosol is modelled (no Mie term is computed otherwise).
    pub fn has_mie(&self) -> bool {
        self.channels.first().is_some_and(|c| !c.coefficients.mie.is_empty())
    }
}

#[cfg(test)]
mod tests;
