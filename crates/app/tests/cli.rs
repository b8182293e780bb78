//! The `atmo` binary as a user runs it.

use atmo_core::{Atmosphere, Conditions, Preset};
use std::process::{Command, Output};

fn atmo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_atmo")).args(args).output().expect("atmo runs")
}

fn stdout_json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

/// A failure: non-zero status, nothing on stdout, one line on stderr that contains `needle`.
fn assert_fails_with(out: &Output, needle: &str) {
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "{needle:?} not in {err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn sun_matches_the_spa_worked_example() {
    // Reda & Andreas 2004: zenith 50.11162 deg, azimuth 194.34024 deg.
    let out = atmo(&[
        "sun",
        "--lat",
        "39.742476",
        "--lon",
        "-105.1786",
        "--time",
        "2003-10-17T12:30:30-07:00",
        "--altitude",
        "1830.14",
        "--delta-t",
        "67",
        "--refraction",
        "standard",
        "--pressure-hpa",
        "820",
        "--temperature-c",
        "11",
    ]);
    let j = stdout_json(&out);
    assert!((j["zenith_deg"].as_f64().unwrap() - 50.11162).abs() < 1e-4);
    assert!((j["azimuth_deg"].as_f64().unwrap() - 194.34024).abs() < 1e-4);
    let d: Vec<f64> = j["direction_enu"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(d.len(), 3);
    assert!((d.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12);
    assert!((d[2] - 50.11162f64.to_radians().cos()).abs() < 1e-5);
}

#[test]
fn sun_rejects_bad_input_with_one_line() {
    assert_fails_with(&atmo(&["sun", "--lat", "95", "--lon", "0", "--time", "2026-06-21T12:00:00Z"]), "latitude_deg");
    assert_fails_with(&atmo(&["sun", "--lat", "45", "--lon", "0", "--time", "yesterday"]), "RFC 3339");
    // A usage error (missing --time) is clap's, with status 2.
    let out = atmo(&["sun", "--lat", "45", "--lon", "0"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn atmosphere_round_trips_for_every_preset() {
    for p in Preset::ALL {
        let out = atmo(&["atmosphere", "--preset", p.name()]);
        assert!(out.status.success());
        let text = String::from_utf8(out.stdout).unwrap();
        let back = Atmosphere::from_toml_str(&text, "stdout").unwrap();
        assert_eq!(back, p.atmosphere(), "{}", p.name());
    }
    // The default is earth.
    let out = atmo(&["atmosphere"]);
    assert_eq!(
        Atmosphere::from_toml_str(&String::from_utf8(out.stdout).unwrap(), "stdout").unwrap(),
        Atmosphere::earth()
    );
}

#[test]
fn atmosphere_from_a_conditions_file() {
    let dir = std::env::temp_dir().join(format!("atmo-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("weather.toml");
    std::fs::write(&path, "relative_humidity = 0.8\npollution = 0.3\nfog_visibility_m = 400.0\n").unwrap();
    let out = atmo(&["atmosphere", "--conditions", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let got = Atmosphere::from_toml_str(&String::from_utf8(out.stdout).unwrap(), "stdout").unwrap();
    let want =
        Conditions { relative_humidity: 0.8, pollution: 0.3, fog_visibility_m: Some(400.0), ..Default::default() };
    assert_eq!(got, want.to_atmosphere().unwrap());
    assert!((got.visibility_m() - 400.0).abs() < 1e-6);

    std::fs::write(&path, "relative_humidity = 1.5\n").unwrap();
    let out = atmo(&["atmosphere", "--conditions", path.to_str().unwrap()]);
    assert_fails_with(&out, "relative_humidity");
    assert!(String::from_utf8_lossy(&out.stderr).contains("weather.toml"));
    std::fs::write(&path, "relative_humidity = [1,\n").unwrap();
    assert_fails_with(&atmo(&["atmosphere", "--conditions", path.to_str().unwrap()]), "weather.toml");
    assert_fails_with(&atmo(&["atmosphere", "--conditions", "/nonexistent.toml"]), "/nonexistent.toml");
}

#[test]
fn atmosphere_rejects_an_unknown_preset() {
    assert_fails_with(&atmo(&["atmosphere", "--preset", "smog"]), "earth, clear, hazy, polluted, fog");
}

#[test]
fn no_arguments_renders_the_default_sky() {
    let dir = std::env::temp_dir().join(format!("atmo-cli-default-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_atmo")).current_dir(&dir).output().unwrap();
    let j = stdout_json(&out);
    assert!(j["orders_used"].as_u64().unwrap() >= 4);
    let img = image::open(dir.join("atmo-sky.png")).expect("a PNG").to_rgb8();
    let (w, h) = img.dimensions();
    let px = |x: u32, y: u32| img.get_pixel(x, y).0.map(|v| v as f64);
    let zenith = px(w / 2, h / 2);
    assert!(zenith[2] > zenith[0] + 40.0, "a blue zenith: {zenith:?}");
    // The sun is 15 deg above the horizon at azimuth 240 (lower right): the sky around it is
    // brighter and warmer than the zenith.
    let (sz, sa) = (75.0f64, 240.0f64.to_radians());
    let rho = sz / 90.0 * (w as f64 / 2.0);
    let near_sun = px((w as f64 / 2.0 - rho * sa.sin()) as u32, (h as f64 / 2.0 - rho * sa.cos()) as u32);
    assert!(near_sun.iter().sum::<f64>() > zenith.iter().sum::<f64>(), "{near_sun:?} vs {zenith:?}");
    assert!(near_sun[0] / near_sun[2] > zenith[0] / zenith[2], "warmer near the sun");
    assert_eq!(px(0, 0), [0.0; 3], "outside the fisheye");
}

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("atmo-cli-sky-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn sky_reference_and_pathtrace_agree_and_follow_the_schema() {
    let dirs = temp_file("dirs.json", "[[0, 0], [60, 90]]");
    let common = ["sky", "--sun-zenith", "30", "--sun-azimuth", "180", "--directions", dirs.to_str().unwrap()];
    let reference = stdout_json(&atmo(&[&common[..], &["--method", "reference"]].concat()));
    let traced = stdout_json(&atmo(&[&common[..], &["--method", "pathtrace", "--samples", "100000"]].concat()));
    assert_eq!(reference["wavelengths_nm"], serde_json::json!([680.0, 550.0, 440.0]));
    assert!(reference["orders_used"].as_u64().unwrap() >= 4);
    assert!(traced["orders_used"].is_null());
    let solar = reference["solar_irradiance"].as_array().unwrap();
    assert!(solar.iter().all(|s| s.as_f64().unwrap() > 1.0 && s.as_f64().unwrap() < 2.5));
    for k in 0..2 {
        let a = &reference["directions"][k];
        let b = &traced["directions"][k];
        assert!(a.get("std_error").is_none());
        for c in 0..3 {
            let la = a["radiance"][c].as_f64().unwrap();
            let lb = b["radiance"][c].as_f64().unwrap();
            let se = b["std_error"][c].as_f64().unwrap();
            assert!((la - lb).abs() <= (3.0 * se).max(0.02 * lb), "direction {k} channel {c}: {la} vs {lb} ± {se}");
        }
        assert!(a["luminance_cd_m2"].as_f64().unwrap() > 100.0);
        let rgb = a["srgb_linear"].as_array().unwrap();
        assert!(rgb[2].as_f64().unwrap() > rgb[0].as_f64().unwrap(), "the sky is blue");
    }
}

#[test]
fn sky_rejects_bad_input_with_one_line() {
    let dirs = temp_file("ok.json", "[[0, 0]]");
    let d = dirs.to_str().unwrap();
    let base = ["sky", "--sun-zenith", "30", "--sun-azimuth", "0", "--method", "reference"];
    assert_fails_with(&atmo(&[&base[..], &["--preset", "smog", "--directions", d]].concat()), "smog");
    let bad = temp_file("bad.json", "[[0, 0], [1]");
    assert_fails_with(&atmo(&[&base[..], &["--directions", bad.to_str().unwrap()]].concat()), "bad.json");
    let out_of_range = temp_file("range.json", "[[0, 0], [190, 0]]");
    assert_fails_with(
        &atmo(&[&base[..], &["--directions", out_of_range.to_str().unwrap()]].concat()),
        "outside [0, 180]",
    );
    assert_fails_with(
        &atmo(&[&base[..], &["--directions", "/nonexistent/dirs.json"]].concat()),
        "/nonexistent/dirs.json",
    );
    assert_fails_with(
        &atmo(&["sky", "--sun-zenith", "200", "--sun-azimuth", "0", "--method", "reference", "--directions", d]),
        "--sun-zenith",
    );
    assert_fails_with(&atmo(&[&base[..], &["--wavelengths", "300", "--directions", d]].concat()), "wavelengths_nm[0]");
    assert_fails_with(&atmo(&[&base[..], &["--ground-albedo", "2", "--directions", d]].concat()), "ground_albedo");
}

/// A ridge 100 m high running north-south, written as a 16-bit PNG (1 cm per level).
fn write_ridge_png(path: &std::path::Path) {
    let ridge = terrain::generate::ridge(801, 201, 5.0, 600, 100.0, 200.0);
    let img = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(801, 201, |x, y| {
        image::Luma([(ridge.height_m(x as usize, y as usize) / 0.01).round() as u16])
    });
    img.save(path).unwrap();
}

#[test]
fn terrain_shadow_of_a_ridge_under_a_low_sun_has_its_geometric_length() {
    let dir = std::env::temp_dir().join(format!("atmo-cli-terrain-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (png, picture, obj) = (dir.join("ridge.png"), dir.join("ridge-shadow.png"), dir.join("ridge.obj"));
    write_ridge_png(&png);
    let p = |x: &std::path::Path| x.display().to_string();
    let out = atmo(&[
        "terrain",
        "--heightmap",
        &p(&png),
        "--scale",
        "0.01",
        "--spacing",
        "5",
        "--lat",
        "45",
        "--lon",
        "6",
        "--max-error",
        "0.25",
        "--out",
        &p(&obj),
        "--sun-zenith",
        "85",
        "--sun-azimuth",
        "90",
        "--shadow-map",
        &p(&picture),
        "--resolution",
        "1024",
    ]);
    let json = stdout_json(&out);
    assert!(json["mesh"]["max_error_m"].as_f64().unwrap() <= 0.25);
    let triangles = json["mesh"]["triangles"].as_u64().unwrap();
    assert!(triangles > 2 && triangles < json["mesh"]["regular_grid_triangles"].as_u64().unwrap() / 10);
    for key in ["triangulation", "bvh_build", "shadow_map"] {
        assert!(json["timings_s"][key].as_f64().unwrap() >= 0.0, "{key}");
    }
    assert_eq!(json["shadow_map"]["bytes"].as_u64(), Some(1024 * 1024 * 4));
    assert!(std::fs::read_to_string(&obj).unwrap().lines().filter(|l| l.starts_with("f ")).count() as u64 == triangles);
    // The picture: one pixel per 5 m sample. Along the middle row, the shadow runs west from
    // the crest (column 600) to where the sun's grazing ray over the crest meets the
    // ground: 100 m / tan 5 deg = 1143 m (the planet's curvature changes it by < 0.1%).
    let img = image::open(&picture).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (801, 201));
    let brightness = |x: u32| img.get_pixel(x, 100).0.iter().map(|&c| c as f64).sum::<f64>();
    let (lit, dark) = (brightness(50), brightness(500));
    assert!(lit > 1.5 * dark, "lit ground {lit} vs shadow {dark}");
    let threshold = 0.5 * (lit + dark);
    let mut x = 600;
    while x > 0 && brightness(x - 1) < threshold {
        x -= 1;
    }
    let length_m = (600.0 - (x as f64 - 0.5)) * 5.0;
    let expected_m = 100.0 / 5f64.to_radians().tan();
    eprintln!("ridge shadow {length_m} m, geometry {expected_m} m");
    assert!((length_m / expected_m - 1.0).abs() < 0.02, "shadow {length_m} m, geometry {expected_m} m");
    // East of the crest the sunlit slope is the brightest part of the picture.
    assert!(brightness(620) > lit);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn terrain_refuses_bad_input_with_one_line() {
    let dir = std::env::temp_dir().join(format!("atmo-cli-terrain-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("N10E010.hgt");
    std::fs::write(&bad, [0u8; 100]).unwrap();
    let p = bad.display().to_string();
    assert_fails_with(&atmo(&["terrain", "--heightmap", &p, "--max-error", "1"]), "not an SRTM .hgt size");
    let png = dir.join("ok.png");
    image::GrayImage::from_fn(8, 8, |x, _| image::Luma([x as u8])).save(&png).unwrap();
    let q = png.display().to_string();
    assert_fails_with(&atmo(&["terrain", "--heightmap", &q, "--max-error", "1", "--spacing", "0"]), "spacing_m");
    assert_fails_with(&atmo(&["terrain", "--heightmap", &q, "--max-error", "-1"]), "max_error_m");
    assert_fails_with(
        &atmo(&["terrain", "--heightmap", &q, "--max-error", "1", "--sun-zenith", "190", "--sun-azimuth", "0"]),
        "--sun-zenith",
    );
    std::fs::remove_dir_all(&dir).ok();
}
