//! The CPU reference's tests, in one binary so that they share one solution of the Earth at
//! `ReferenceSettings::fast()` (the most expensive thing they need but the fog's: it was
//! solved once per test file).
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

/// The Earth at `ReferenceSettings::fast()` to `epsilon` 1e-2 (5 orders and the geometric
/// tail, where 1e-3 takes 8), solved once for every test that reads it. The tail stands for
/// orders 6 and up within 0.22% of 12 orders at 440, 550 and 680 nm on 13 views of
/// [`vs_path_tracer`] (all but the limb from 1000 km; twilight at 680 nm the largest, where 4
/// orders were 0.46% off and 6 0.09%), in about 0.6x the time.
pub fn earth() -> &'static ReferenceSolution {
    static SOLUTION: OnceLock<ReferenceSolution> = OnceLock::new();
    SOLUTION.get_or_init(|| {
        let settings = ReferenceSettings { epsilon: 1e-2, ..ReferenceSettings::fast() };
        let solution = solve(&AtmosphereModel::new(&Atmosphere::earth()).unwrap(), &settings, |_, _| {});
        assert!(solution.converged && solution.tail_weights.iter().all(|&w| w > 0.0), "{:?}", solution.tail_weights);
        solution
    })
}
