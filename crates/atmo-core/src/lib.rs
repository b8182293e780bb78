//! # atmo-core
//!
//! The physics layer of atmo: a validated description of an atmosphere, weather that turns
//! into one, spectra and colour, ray geometry in a spherical planet, the texture-coordinate
//! mappings of Bruneton's precomputed tables, and the place and the sun.
//!
//! All lengths are metres, in f64; coefficients are per metre; radiance is W/(m^2 sr nm);
//! luminance is cd/m^2.

pub mod colour;
pub mod error;
pub mod geometry;
pub mod parameterisation;
pub mod spectrum;

pub use error::{AtmoError, InvalidField};
