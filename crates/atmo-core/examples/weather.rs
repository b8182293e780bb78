//! Weather to atmosphere: humidity, pollution and fog, and the presets.
//!
//! `cargo run -p atmo-core --example weather`

use atmo_core::{Conditions, Preset};

fn main() -> Result<(), atmo_core::InvalidField> {
    for preset in Preset::ALL {
        println!("{:<9} visibility {:>9.0} m", preset.name(), preset.atmosphere().visibility_m());
    }
    let muggy = Conditions { relative_humidity: 0.9, pollution: 0.2, ..Default::default() };
    let atmosphere = muggy.to_atmosphere()?;
    println!("90% humidity, AOD 0.2: visibility {:.0} m", atmosphere.visibility_m());
    print!("{}", atmosphere.to_toml());
    Ok(())
}
