//! The CPU reference's tests, in one binary so that they share one solution of the Earth at
//! `ReferenceSettings::fast()` (the most expensive thing they need: it was solved once per
//! test file).
//!
//! - [`vs_path_tracer`]: the orders-of-scattering solver against the independent Monte Carlo
//!   path tracer.
//! - [`extremes`]: numerical stability at the extremes, the horizon, random inputs, fog's
//!   orders.

mod extremes;
mod vs_path_tracer;

use atmo_core::reference::{ReferenceSettings, ReferenceSolution, solve};
use atmo_core::{Atmosphere, AtmosphereModel};
use std::sync::OnceLock;

/// The Earth at `ReferenceSettings::fast()`, solved once for every test that reads it.
pub fn earth() -> &'static ReferenceSolution {
    static SOLUTION: OnceLock<ReferenceSolution> = OnceLock::new();
    SOLUTION.get_or_init(|| {
        solve(&AtmosphereModel::new(&Atmosphere::earth()).unwrap(), &ReferenceSettings::fast(), |_, _| {})
    })
}
