use super::*;

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

#[test]
fn earth_matches_bruneton_2017_coefficients() {
    let e = Atmosphere::earth();
    e.validate().unwrap();
    let red = ConstituentCoefficients::at(&e, 680.0);
    let green = ConstituentCoefficients::at(&e, 550.0);
    let blue = ConstituentCoefficients::at(&e, 440.0);
    // Rayleigh: 5.802e-6, 13.558e-6, 33.1e-6 per metre at sea level.
    assert!(rel(red.rayleigh_scattering_per_m(0.0), 5.802e-6) < 1e-3);
    assert!(rel(green.rayleigh_scattering_per_m(0.0), 13.558e-6) < 1e-4);
    assert!(rel(blue.rayleigh_scattering_per_m(0.0), 33.1e-6) < 1e-3);
    // Mie: extinction 4.44e-6, scattering 3.996e-6 at every wavelength (alpha = 0).
    for c in [&red, &green, &blue] {
        assert!(rel(c.mie_extinction_per_m(0.0), 4.44e-6) < 1e-12);
        assert!(rel(c.mie_scattering_per_m(0.0), 3.996e-6) < 1e-12);
    }
    // Ozone at the 25 km peak: ~0.650e-6, 1.881e-6, 0.085e-6 per metre.
    assert!(rel(red.ozone_absorption_per_m(25_000.0), 0.650e-6) < 0.02, "{}", red.ozone_absorption_per_m(25_000.0));
    assert!(rel(green.ozone_absorption_per_m(25_000.0), 1.881e-6) < 0.02, "{}", green.ozone_absorption_per_m(25_000.0));
    assert!(rel(blue.ozone_absorption_per_m(25_000.0), 0.085e-6) < 0.02, "{}", blue.ozone_absorption_per_m(25_000.0));
    assert_eq!(red.ozone_absorption_per_m(0.0), 0.0);
    assert_eq!(e.radii(), Radii { bottom_m: 6_360_000.0, top_m: 6_420_000.0 });
    assert!((e.mu_s_min() + 0.5).abs() < 1e-12);
    assert_eq!(Atmosphere::default(), e);
}

#[test]
fn extinction_sums_the_constituents() {
    let e = Atmosphere::earth();
    let c = ConstituentCoefficients::at(&e, 550.0);
    let h = 20_000.0;
    let want = c.rayleigh_scattering_per_m(h) + c.mie_extinction_per_m(h) + c.ozone_absorption_per_m(h);
    assert_eq!(c.extinction_per_m(h), want);
    assert_eq!(e.extinction_per_m(550.0, h), want);
    // Earth's visibility: 3.912 / (13.558e-6 + 4.44e-6) = 217 km.
    assert!((e.visibility_m() - 217_360.0).abs() < 200.0, "{}", e.visibility_m());
}

#[test]
fn earth_ozone_profile_is_the_reference_tent() {
    assert_eq!(earth_ozone_profile(), DensityProfile::Tent { bottom_m: 10_000.0, peak_m: 25_000.0, top_m: 40_000.0 });
}

#[test]
fn solar_spectrum_scales_with_distance() {
    let one = SolarSpectrum::AstmG173 { distance_au: 1.0 }.irradiance_w_m2_nm(550.0);
    let two = SolarSpectrum::AstmG173 { distance_au: 2.0 }.irradiance_w_m2_nm(550.0);
    assert!(rel(one, 4.0 * two) < 1e-12);
    assert_eq!(SolarSpectrum::Uniform { irradiance_w_m2_nm: 1.5 }.irradiance_w_m2_nm(400.0), 1.5);
}

#[test]
fn model_evaluates_each_wavelength_in_order() {
    let mut e = Atmosphere::earth();
    e.wavelengths_nm = vec![440.0, 680.0];
    let m = AtmosphereModel::new(&e).unwrap();
    assert_eq!(m.channels.len(), 2);
    assert_eq!(m.channels[0].coefficients.wavelength_nm, 440.0);
    assert!(m.channels[0].solar_irradiance_w_m2_nm > 1.5);
    assert!(m.has_mie());
    assert_eq!(m.mie_phase_g, 0.8);
    e.mie = None;
    let m = AtmosphereModel::new(&e).unwrap();
    assert!(!m.has_mie());
    assert!(m.channels.iter().all(|c| c.coefficients.mie.is_empty()));
}

#[test]
fn toml_round_trip_gives_the_same_model() {
    let e = Atmosphere::earth();
    let text = e.to_toml();
    let back = Atmosphere::from_toml_str(&text, "<test>").unwrap();
    assert_eq!(back, e);
    let mut vacuum = Atmosphere::earth();
    vacuum.rayleigh = None;
    vacuum.mie = None;
    vacuum.ozone = None;
    assert_eq!(Atmosphere::from_toml_str(&vacuum.to_toml(), "<test>").unwrap(), vacuum);
}

#[test]
fn toml_errors_name_the_origin_and_the_problem() {
    let err = Atmosphere::from_toml_str("bottom_radius_m = \"big\"", "sky.toml").unwrap_err().to_string();
    assert!(err.starts_with("sky.toml: "), "{err}");
    let mut text = Atmosphere::earth().to_toml();
    text = text.replace("phase_g = 0.8", "phase_g = 1.0");
    let err = Atmosphere::from_toml_str(&text, "sky.toml").unwrap_err().to_string();
    assert!(err.contains("sky.toml") && err.contains("mie.phase_g") && err.contains("(-1, 1)"), "{err}");
    let unknown = Atmosphere::earth().to_toml() + "\nhumidity = 3\n";
    let err = Atmosphere::from_toml_str(&unknown, "sky.toml").unwrap_err().to_string();
    assert!(err.contains("humidity"), "{err}");
}

#[test]
fn toml_file_errors_name_the_file() {
    let err = Atmosphere::from_toml_file(Path::new("/nonexistent/sky.toml")).unwrap_err().to_string();
    assert!(err.contains("/nonexistent/sky.toml"), "{err}");
    let dir = std::env::temp_dir().join(format!("atmo-core-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("earth.toml");
    std::fs::write(&path, Atmosphere::earth().to_toml()).unwrap();
    assert_eq!(Atmosphere::from_toml_file(&path).unwrap(), Atmosphere::earth());
    std::fs::remove_dir_all(&dir).ok();
}

/// One test per field: the mutation makes the field invalid; the error must name it.
macro_rules! rejects {
    ($name:ident, $field:expr, |$a:ident| $mutate:expr) => {
        #[test]
        fn $name() {
            let mut $a = Atmosphere::earth();
            $mutate;
            let err = $a.validate().expect_err("must be rejected");
            assert_eq!(err.field, $field, "{err}");
            assert!(err.to_string().contains("allowed"), "{err}");
            assert!(AtmosphereModel::new(&$a).is_err());
        }
    };
}

fn mie(a: &mut Atmosphere) -> &mut Mie {
    a.mie.as_mut().unwrap()
}

rejects!(rejects_bottom_radius_zero, "bottom_radius_m", |a| a.bottom_radius_m = 0.0);
rejects!(rejects_bottom_radius_nan, "bottom_radius_m", |a| a.bottom_radius_m = f64::NAN);
rejects!(rejects_top_below_bottom, "top_radius_m", |a| a.top_radius_m = a.bottom_radius_m);
rejects!(rejects_top_infinite, "top_radius_m", |a| a.top_radius_m = f64::INFINITY);
rejects!(rejects_no_wavelengths, "wavelengths_nm", |a| a.wavelengths_nm.clear());
rejects!(rejects_wavelength_out_of_range, "wavelengths_nm[1]", |a| { a.wavelengths_nm[1] = 1000.0 });
rejects!(rejects_duplicate_wavelength, "wavelengths_nm[2]", |a| a.wavelengths_nm[2] = 680.0);
rejects!(rejects_solar_distance, "solar_spectrum.distance_au", |a| {
    a.solar_spectrum = SolarSpectrum::AstmG173 { distance_au: -1.0 }
});
rejects!(rejects_uniform_solar_irradiance, "solar_spectrum.irradiance_w_m2_nm", |a| a.solar_spectrum =
    SolarSpectrum::Uniform { irradiance_w_m2_nm: f64::NAN });
rejects!(rejects_sun_radius, "sun_angular_radius_rad", |a| a.sun_angular_radius_rad = 0.0);
rejects!(rejects_ground_albedo, "ground_albedo", |a| a.ground_albedo = 1.5);
rejects!(rejects_max_sun_zenith, "max_sun_zenith_deg", |a| a.max_sun_zenith_deg = 80.0);
rejects!(rejects_negative_rayleigh, "rayleigh.scattering_per_m_at_550nm", |a| a
    .rayleigh
    .as_mut()
    .unwrap()
    .scattering_per_m_at_550nm = -1e-6);
rejects!(rejects_rayleigh_exponent, "rayleigh.wavelength_exponent", |a| a
    .rayleigh
    .as_mut()
    .unwrap()
    .wavelength_exponent = f64::NAN);
rejects!(rejects_rayleigh_density, "rayleigh.density.scale_height_m", |a| a.rayleigh.as_mut().unwrap().density =
    DensityProfile::Exponential { scale_height_m: -8000.0 });
rejects!(rejects_g_one, "mie.phase_g", |a| mie(&mut a).phase_g = 1.0);
rejects!(rejects_g_minus_one, "mie.phase_g", |a| mie(&mut a).phase_g = -1.0);
rejects!(rejects_g_nan, "mie.phase_g", |a| mie(&mut a).phase_g = f64::NAN);
rejects!(rejects_no_mie_layers, "mie.layers", |a| mie(&mut a).layers.clear());
rejects!(rejects_negative_mie_extinction, "mie.layers[0].extinction_per_m_at_550nm", |a| mie(&mut a).layers[0]
    .extinction_per_m_at_550nm =
    -4e-6);
rejects!(rejects_angstrom, "mie.layers[0].angstrom_exponent", |a| { mie(&mut a).layers[0].angstrom_exponent = 9.0 });
rejects!(rejects_single_scattering_albedo, "mie.layers[0].single_scattering_albedo", |a| mie(&mut a).layers[0]
    .single_scattering_albedo =
    1.1);
rejects!(rejects_mie_density, "mie.layers[0].density.scale_height_m", |a| mie(&mut a).layers[0].density =
    DensityProfile::Exponential { scale_height_m: 0.0 });
rejects!(rejects_negative_ozone, "ozone.column_dobson", |a| a.ozone.as_mut().unwrap().column_dobson = -300.0);
rejects!(rejects_ozone_density, "ozone.density.top_m", |a| a.ozone.as_mut().unwrap().density =
    DensityProfile::Tent { bottom_m: 10_000.0, peak_m: 25_000.0, top_m: 20_000.0 });
rejects!(rejects_too_many_mie_layers, "mie.layers", |a| {
    let layer = mie(&mut a).layers[0].clone();
    mie(&mut a).layers = vec![layer; MAX_AEROSOL_LAYERS + 1];
});

#[test]
fn a_model_at_other_wavelengths_is_the_model_of_those_wavelengths() {
    let earth = Atmosphere::earth();
    let model = AtmosphereModel::new(&earth).unwrap();
    let w = [400.0, 500.0, 600.0, 700.0, 800.0];
    let direct = AtmosphereModel::new(&Atmosphere { wavelengths_nm: w.to_vec(), ..earth }).unwrap();
    assert_eq!(model.at_wavelengths(&w), direct);
}
