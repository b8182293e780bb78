//! The fog preset's Mie single scattering looking up, read from the reference's table
//! (`ReferenceSettings::fast()`) against the ray integrated on the spot, at the altitude rows
//! near the ground (0, 4, 20 m) and between them: the error of a read between two rows,
//! apart from the rows' own (README, "Fog", "Not fixed"). Sun 30° from the zenith, 550 nm;
//! views 26, 60 and 78° from the zenith.
//!
//! `TROWS=n` / `TCOLS=n` give the transmittance table `n` rows / columns (`fast()`: 32 rows of
//! 128).
//!
//! `cargo run -p atmo-core --release --example fog_sky_rays` (about a minute here).
use atmo_core::geometry::{ray_intersects_ground, sun_vector};
use atmo_core::parameterisation::ScatteringParams;
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::solver::single_scattering;
use atmo_core::reference::table::SunAxisRead;
use atmo_core::reference::transmittance::DirectTransmittance;
use atmo_core::reference::{Medium, ReferenceSettings, solve};
use atmo_core::{AtmosphereModel, Preset};
use glam::DVec3;

/// The environment variable `name` parsed, if set and valid.
fn knob<T: std::str::FromStr>(name: &str) -> Option<T> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

fn main() {
    let model = AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap().at_wavelengths(&[550.0]);
    let media = Medium::from_model(&model);
    let m = &media[0];
    let mut settings =
        ReferenceSettings { max_orders: 1, epsilon: 0.0, extrapolate_tail: false, ..ReferenceSettings::fast() };
    if let Some(rows) = knob("TROWS") {
        settings.transmittance_size.height = rows;
    }
    if let Some(columns) = knob("TCOLS") {
        settings.transmittance_size.width = columns;
    }
    let solution = solve(&model, &settings, |_, _| {});
    let size = solution.settings.transmittance_size;
    println!("transmittance table: {} rows of {}", size.height, size.width);
    let on_the_spot = MarchSettings { min_steps: 400, max_step_optical_depth: 0.02 };
    let direct = DirectTransmittance { media: media.clone(), settings: on_the_spot };
    let bottom = m.radii.bottom_m;
    let mu_s = 30f64.to_radians().cos();
    let s = sun_vector(mu_s);
    let mie = solution.single_mie.as_ref().expect("the fog has aerosols");
    for mu in [0.9, 0.5, 0.2] {
        // Looking away from the sun (Mie single scattering without its phase function hardly
        // depends on the azimuth in a fog 100 m deep).
        let w = DVec3::new(-(1.0f64 - mu * mu).sqrt(), 0.0, mu);
        let nu = w.dot(s);
        let mut line = format!("{:.0} deg from the zenith:", mu.acos().to_degrees());
        for h in [0.0, 2.5e-3, 0.5, 1.0, 2.0, 3.0, 4.0, 10.0, 20.0] {
            let r = bottom + h;
            let p = ScatteringParams { r, mu, mu_s, nu, hits_ground: ray_intersects_ground(&m.radii, r, mu) };
            let mut read = [0.0];
            mie.lookup_all_with(&m.radii, solution.axes, &p, SunAxisRead::SteepInLog, &mut read);
            let (_, integrated) = single_scattering(m, &direct, 0, &p, &on_the_spot);
            line += &format!(" {h} m {:+.2}%", 100.0 * (read[0] / integrated - 1.0));
        }
        println!("{line}");
    }
}
