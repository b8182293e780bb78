//! Cross-crate checks of the atmosphere schema: what one tool writes, another reads back.

use atmo_core::{Atmosphere, AtmosphereModel, Preset};

#[test]
fn every_preset_survives_toml_and_evaluates_identically() {
    for p in Preset::ALL {
        let a = p.atmosphere();
        let back = Atmosphere::from_toml_str(&a.to_toml(), p.name()).unwrap();
        assert_eq!(AtmosphereModel::new(&back).unwrap(), AtmosphereModel::new(&a).unwrap(), "{}", p.name());
    }
}

#[test]
fn hand_written_toml_with_a_vacuum_parses() {
    let text = r#"
bottom_radius_m = 1737400.0
top_radius_m = 1747400.0
wavelengths_nm = [550.0]
sun_angular_radius_rad = 0.004675
ground_albedo = 0.12
max_sun_zenith_deg = 120.0
[solar_spectrum]
kind = "astm_g173"
distance_au = 1.0
"#;
    let a = Atmosphere::from_toml_str(text, "moon.toml").unwrap();
    assert!(a.rayleigh.is_none() && a.mie.is_none() && a.ozone.is_none());
    assert_eq!(a.extinction_per_m(550.0, 0.0), 0.0);
}
