//! Sky radiance from the CPU reference: precompute the tables, then ask for any view.
//!
//! `cargo run -p atmo-core --release --example sky_radiance`

use atmo_core::colour::{SpectralShape, SpectralToColour};
use atmo_core::pathtracer::view_cosines;
use atmo_core::reference::{ReferenceSettings, solve};
use atmo_core::{Atmosphere, AtmosphereModel};

fn main() -> Result<(), atmo_core::InvalidField> {
    let atmosphere = Atmosphere::earth();
    let model = AtmosphereModel::new(&atmosphere)?;
    let solution =
        solve(&model, &ReferenceSettings::fast(), |order, added| eprintln!("order {order}: +{:.2}%", 100.0 * added));
    let colour = SpectralToColour::new(&atmosphere.wavelengths_nm, SpectralShape::SolarPowerLaw { exponent: -4.0 });
    let r = solution.radii().bottom_m;
    for view_zenith in [0.0, 45.0, 80.0, 90.0] {
        let (mu, mu_s, nu) = view_cosines(view_zenith, 60.0, 90.0);
        let radiance = solution.radiance(r, mu, mu_s, nu);
        println!(
            "view {view_zenith:>4} deg: {radiance:.4?} W/(m^2 sr nm), {:.0} cd/m^2",
            colour.luminance_cd_m2(&radiance)
        );
    }
    Ok(())
}
