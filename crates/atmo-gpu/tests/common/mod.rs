//! Helpers shared by the GPU test binaries.

use atmo_core::AtmosphereModel;
use atmo_core::parameterisation::TransmittanceTableSize;
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::medium::Medium;
use atmo_core::reference::transmittance::TransmittanceTable;

/// One f32 step up from `x`: how far the nearest f32 above `x`'s rounding lies from it, the
/// unit of the twin tests' conditioning (what one rounding of an input moves a value by).
#[allow(dead_code)] // not every test binary measures a conditioning
pub fn ulp(x: f64) -> f64 {
    let f = x as f32;
    (f.next_up() as f64 - f as f64).abs()
}

/// The march of a converged reference: at least 2000 steps, none thicker than 0.01
/// optically.
#[allow(dead_code)] // not every test binary marches
pub const CONVERGED_MARCH: MarchSettings = MarchSettings { min_steps: 2000, max_step_optical_depth: 0.01 };

/// The CPU's transmittance table of `model` at the GPU's default size, marched to
/// convergence ([`CONVERGED_MARCH`]) and read as the model's shaders read theirs (in the
/// optical depth where the model says so).
#[allow(dead_code)] // not every test binary reads one
pub fn converged_transmittance_table(model: &AtmosphereModel) -> TransmittanceTable {
    TransmittanceTable::compute(
        &Medium::from_model(model),
        TransmittanceTableSize::default(),
        model.altitude_ground_refinement,
        &CONVERGED_MARCH,
    )
    .interpolated_in_optical_depth(model.transmittance_in_optical_depth)
}
