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
    let dir = temp_dir("conditions");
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

/// A directory for one test's files under cargo's `target/tmp` (`CARGO_TARGET_TMPDIR`),
/// emptied each run and kept after it: the pictures the tests render stay there to look at
/// (`target/tmp/atmo-cli-render/noon.png`), and nothing piles up in the system's temp dir.
fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("atmo-cli-{name}"));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn no_arguments_renders_the_default_sky() {
    let dir = temp_dir("default");
    let out = Command::new(env!("CARGO_BIN_EXE_atmo")).current_dir(&dir).output().unwrap();
    let j = stdout_json(&out);
    // The default preset's orders: Earth's 3rd adds 7.3%, under its epsilon of 8e-2, and the
    // geometric tail stands for the rest.
    assert!(j["orders_used"].as_u64().unwrap() >= 3);
    assert!(j["precompute_s"].as_f64().unwrap() > 0.0 && j["render_s"].as_f64().unwrap() > 0.0);
    let img = image::open(dir.join("atmo-sky.png")).expect("a PNG").to_rgb8();
    assert_eq!(img.dimensions(), (1280, 720));
    let px = |x: u32, y: u32| img.get_pixel(x, y).0.map(|v| v as f64);
    // A sunset (sun 3 deg up, west), looking west 15 deg up with a 60 deg field: the horizon
    // is on row 360 + 360 tan 15 / tan 30 = 527.
    let above_sun = px(640, 515);
    let high = px(640, 20);
    let ground = px(640, 700);
    assert!(above_sun[0] > above_sun[2] + 60.0, "orange above the setting sun: {above_sun:?}");
    assert!(high[2] > high[0], "bluer high up: {high:?}");
    assert!(ground.iter().sum::<f64>() < above_sun.iter().sum::<f64>() / 2.0, "dark ground: {ground:?}");
}

/// Renders with `atmo render --sky-only` at the fast preset; returns the picture and the JSON.
fn render(dir: &std::path::Path, name: &str, args: &[&str]) -> (image::RgbImage, serde_json::Value) {
    let path = dir.join(name);
    let mut all = vec!["render", "--sky-only", "--quality", "fast", "--width", "320", "--height", "180"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", path.to_str().unwrap()]);
    let j = stdout_json(&atmo(&all));
    (image::open(&path).expect("a PNG").to_rgb8(), j)
}

fn saturation(p: [f64; 3]) -> f64 {
    let (max, min) = (p[0].max(p[1]).max(p[2]), p[0].min(p[1]).min(p[2]));
    (max - min) / max.max(1.0)
}

#[test]
fn render_sky_only_shows_a_blue_noon_a_red_sunset_and_a_blue_limb() {
    let dir = temp_dir("render");
    // Noon, looking north away from the sun, zenith angles 30..90 deg on the picture.
    let (noon, j) = render(
        &dir,
        "noon.png",
        &["--sun-zenith", "30", "--sun-azimuth", "180", "--look-zenith", "60", "--look-azimuth", "0"],
    );
    assert!(j["precompute_s"].as_f64().unwrap() > 0.0 && j["gpu_bytes"].as_u64().unwrap() > 0);
    let px = |img: &image::RgbImage, x: u32, y: u32| img.get_pixel(x, y).0.map(|v| v as f64);
    let top = px(&noon, 160, 2);
    let horizon = px(&noon, 160, 177);
    assert!(top[2] > top[1] && top[1] > top[0] && top[2] > top[0] + 40.0, "blue high sky: {top:?}");
    assert!(saturation(horizon) < saturation(top) - 0.15, "white horizon haze: {horizon:?} vs {top:?}");
    assert!(horizon.iter().sum::<f64>() > top.iter().sum::<f64>(), "brighter at the horizon");

    // The sun half a degree below the horizon, looking at it.
    let (sunset, _) = render(
        &dir,
        "sunset.png",
        &[
            "--sun-zenith",
            "90.5",
            "--sun-azimuth",
            "270",
            "--look-zenith",
            "80",
            "--look-azimuth",
            "270",
            "--fov",
            "30",
        ],
    );
    // The horizon is 10 deg below the centre: row 90 + 90 tan 10 / tan 15 = 149.
    let glow = px(&sunset, 160, 145);
    assert!(glow[0] > glow[1] && glow[1] > glow[2] && glow[0] > glow[2] + 80.0, "red sunset glow: {glow:?}");

    // From 1000 km, looking 25 deg below the horizontal (the limb is at 30 deg), sun 30 deg up.
    let (space, _) = render(
        &dir,
        "space.png",
        &[
            "--altitude",
            "1000000",
            "--sun-zenith",
            "60",
            "--sun-azimuth",
            "90",
            "--look-zenith",
            "115",
            "--look-azimuth",
            "90",
            "--fov",
            "40",
        ],
    );
    let black = px(&space, 160, 2);
    assert!(black.iter().sum::<f64>() < 6.0, "black space above the limb: {black:?}");
    // The limb: the first row down the centre column that is lit.
    let limb_row = (0..180).find(|&y| px(&space, 160, y).iter().sum::<f64>() > 60.0).expect("a limb");
    let limb = px(&space, 160, limb_row + 1);
    assert!(limb[2] > limb[0] + 20.0, "the planet's blue limb at row {limb_row}: {limb:?}");
}

#[test]
fn render_refuses_bad_input_with_one_line() {
    assert_fails_with(&atmo(&["render", "--sun-zenith", "30", "--sun-azimuth", "0"]), "--sky-only");
    assert_fails_with(&atmo(&["render", "--sky-only", "--sun-zenith", "200", "--sun-azimuth", "0"]), "[0, 180]");
    assert_fails_with(
        &atmo(&["render", "--sky-only", "--sun-zenith", "30", "--sun-azimuth", "0", "--fov", "180"]),
        "--fov",
    );
    assert_fails_with(
        &atmo(&["render", "--sky-only", "--sun-zenith", "30", "--sun-azimuth", "0", "--out", "sky.jpg"]),
        ".png or .exr",
    );
    assert_fails_with(
        &atmo(&["render", "--sky-only", "--sun-zenith", "30", "--sun-azimuth", "0", "--quality", "ultra"]),
        "fast, default or accurate",
    );
    assert_fails_with(
        &atmo(&["render", "--sky-only", "--sun-zenith", "30", "--sun-azimuth", "0", "--spectral", "2"]),
        "--spectral 2: expected 4..=96",
    );
    assert_fails_with(
        &atmo(&[
            "render",
            "--sky-only",
            "--sun-zenith",
            "30",
            "--sun-azimuth",
            "0",
            "--spectral",
            "8",
            "--march-single-scattering",
        ]),
        "cannot be used with --spectral",
    );
}

/// Twilight, the sun 3 deg below the western horizon, looking 45 deg up in the east: the
/// spectral mode's sky is blue (ozone's Chappuis band takes the orange and red), the
/// 3-wavelength mode's violet (its red above its green: the reconstruction's defect).
#[test]
fn render_spectral_gives_twilight_its_blue() {
    let dir = temp_dir("spectral");
    let view = ["--sun-zenith", "93", "--sun-azimuth", "270", "--look-zenith", "45", "--look-azimuth", "90"];
    let spectral_args: Vec<&str> = view.iter().copied().chain(["--spectral", "8"]).collect();
    let (spectral, j) = render(&dir, "spectral.png", &spectral_args);
    assert_eq!(j["wavelength_mode"], "spectral");
    assert_eq!(j["wavelengths_nm"].as_array().unwrap().len(), 8);
    let (rgb, j) = render(&dir, "rgb.png", &view);
    assert_eq!(j["wavelength_mode"], "rgb");
    let px = |img: &image::RgbImage| img.get_pixel(160, 20).0.map(|v| v as f64);
    let (s, r) = (px(&spectral), px(&rgb));
    assert!(s[2] > s[1] && s[1] > s[0], "spectral: a blue twilight sky: {s:?}");
    assert!(r[0] > r[1], "3 wavelengths: violet (red over green): {r:?}");
}

#[test]
fn render_writes_exr_radiance_and_precompute_reports_sizes() {
    let dir = temp_dir("exr");
    let path = dir.join("sky.exr");
    let j = stdout_json(&atmo(&[
        "render",
        "--sky-only",
        "--quality",
        "fast",
        "--width",
        "64",
        "--height",
        "32",
        "--sun-zenith",
        "40",
        "--sun-azimuth",
        "180",
        "--out",
        path.to_str().unwrap(),
    ]));
    assert!(j["exposure_per_cd_m2"].is_null());
    let img = image::open(&path).expect("an EXR").to_rgb32f();
    assert_eq!(img.dimensions(), (64, 32));
    let p = img.get_pixel(32, 4).0;
    // Linear sRGB with Y in cd/m^2: a clear day sky is thousands of cd/m^2.
    let y = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
    assert!((500.0..30_000.0).contains(&y), "sky luminance {y} cd/m^2");
    let j = stdout_json(&atmo(&["precompute", "--quality", "fast"]));
    let tables = j["tables"].as_array().unwrap();
    let total: u64 = tables.iter().map(|t| t["bytes"].as_u64().unwrap()).sum();
    assert_eq!(total, j["gpu_bytes"].as_u64().unwrap());
    assert!(j["passes"].as_array().unwrap().iter().any(|p| p["pass"] == "single scattering"));
    assert!(j["orders_used"].as_u64().unwrap() >= 2);
}

/// `text` written to `name` in a directory the `sky` tests share (not emptied: they run at
/// once, each with its own file names).
fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("atmo-cli-sky");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The sun of the `atmo sky` tests: 30 deg from the zenith, in the south.
const SKY_SUN: [&str; 4] = ["--sun-zenith", "30", "--sun-azimuth", "180"];

/// `atmo sky --method reference` for the zenith, 60 deg from it in the east and 85 deg in the
/// south (the sun's side), run once for the tests that compare other methods with it (each
/// run solves the orders of scattering, the longest thing these tests do).
fn reference_sky() -> &'static serde_json::Value {
    static REFERENCE: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dirs = temp_file("dirs-reference.json", "[[0, 0], [60, 90], [85, 180]]");
        let args = [&["sky"][..], &SKY_SUN, &["--directions", dirs.to_str().unwrap(), "--method", "reference"]];
        stdout_json(&atmo(&args.concat()))
    })
}

#[test]
fn sky_reference_and_pathtrace_agree_and_follow_the_schema() {
    // The first two of the reference's directions.
    let dirs = temp_file("dirs.json", "[[0, 0], [60, 90]]");
    let reference = reference_sky();
    let directions = ["--directions", dirs.to_str().unwrap(), "--method", "pathtrace", "--samples", "100000"];
    let traced = stdout_json(&atmo(&[&["sky"][..], &SKY_SUN, &directions].concat()));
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
fn sky_lut_follows_the_schema_and_agrees_with_the_reference() {
    // The reference's directions.
    let dirs = temp_file("dirs-lut.json", "[[0, 0], [60, 90], [85, 180]]");
    let common = [&["sky"][..], &SKY_SUN, &["--directions", dirs.to_str().unwrap()]].concat();
    let reference = reference_sky();
    let lut = stdout_json(&atmo(&[&common[..], &["--method", "lut"]].concat()));
    assert_eq!(lut["wavelengths_nm"], reference["wavelengths_nm"]);
    assert!(lut["orders_used"].as_u64().unwrap() >= 3);
    for k in 0..3 {
        let (a, b) = (&reference["directions"][k], &lut["directions"][k]);
        assert!(b.get("std_error").is_none());
        for c in 0..3 {
            let (la, lb) = (a["radiance"][c].as_f64().unwrap(), b["radiance"][c].as_f64().unwrap());
            assert!((la - lb).abs() <= 0.03 * la, "direction {k} channel {c}: reference {la}, lut {lb}");
        }
    }
    // More than a table's 4 wavelengths: precomputed in groups of 4 (here 4 + 3). The
    // channels are independent, so the default 3 wavelengths read the same radiance as in the
    // 3-wavelength run but for the orders each group's convergence took (measured: 0.3%).
    let wavelengths = [400.0, 440.0, 500.0, 550.0, 600.0, 680.0, 720.0];
    let spectral = stdout_json(&atmo(
        &[&common[..], &["--method", "lut", "--wavelengths", "400,440,500,550,600,680,720"]].concat(),
    ));
    assert_eq!(spectral["wavelengths_nm"], serde_json::json!(wavelengths));
    for k in 0..3 {
        let (spectrum, rgb) = (&spectral["directions"][k]["radiance"], &lut["directions"][k]["radiance"]);
        assert_eq!(spectrum.as_array().unwrap().len(), wavelengths.len());
        for (c, w) in [680.0, 550.0, 440.0].into_iter().enumerate() {
            let i = wavelengths.iter().position(|&x| x == w).unwrap();
            let (a, b) = (rgb[c].as_f64().unwrap(), spectrum[i].as_f64().unwrap());
            assert!((a - b).abs() <= 0.01 * a, "direction {k}, {w} nm: 3 wavelengths {a}, 7 wavelengths {b}");
        }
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
    let dir = temp_dir("terrain");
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
    let dir = temp_dir("terrain-bad");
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
