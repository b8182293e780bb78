//! # atmo-core
//!
//! The physics layer of atmo: a validated description of an atmosphere ([`Atmosphere`]),
//! weather that turns into one ([`Conditions`], [`Preset`]), spectra and colour
//! ([`spectrum`], [`colour`]), ray geometry in a spherical planet ([`geometry`]), the
//! texture-coordinate mappings of Bruneton's precomputed tables ([`parameterisation`]),
//! the place and the sun ([`place`], [`sun`]), and the sun's disc ([`sun_disc`]).
//!
//! Units: lengths in metres (f64), coefficients per metre, irradiance W/(m^2 nm),
//! radiance W/(m^2 sr nm), luminance cd/m^2, angles in degrees where named `_deg` and
//! radians where named `_rad`.
//!
//! ```
//! use atmo_core::{Atmosphere, AtmosphereModel, Preset};
//! let hazy = Preset::Hazy.atmosphere();
//! assert!((hazy.visibility_m() - 12_000.0).abs() < 120.0);
//! let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
//! assert_eq!(model.channels.len(), 3); // 680, 550, 440 nm
//! ```

// Solver loops run over several per-channel arrays at once; an index reads clearer there.
#![allow(clippy::needless_range_loop)]

pub mod atmosphere;
pub mod colour;
pub mod conditions;
pub mod density;
pub mod error;
pub mod geometry;
pub mod parameterisation;
pub mod pathtracer;
pub mod phase;
pub mod place;
pub mod reference;
pub mod spectrum;
pub mod sun;
pub mod sun_disc;

pub use atmosphere::{AerosolLayer, Atmosphere, AtmosphereModel, Mie, Ozone, Rayleigh, SolarSpectrum};
pub use conditions::{Conditions, Preset};
pub use density::DensityProfile;
pub use error::{AtmoError, InvalidField};
pub use geometry::Radii;
pub use place::{EnuFrame, GeoPosition};
pub use sun::{Refraction, SunOptions, SunPosition, sun_position};
