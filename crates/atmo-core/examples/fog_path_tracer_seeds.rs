//! The path tracer's estimate of one fog view under ten seeds: each seed's mean and standard
//! error, the mean of all ten and their spread, to tell whether the standard error of one
//! seed holds (it does: 10 seeds of 1 M paths spread by 0.20..0.38% where each gave
//! 0.22..0.6%) and to give the reference a truth ten times the paths of one (README, "Fog").
//!
//! The fog preset at 550 nm, sun 30° from the zenith:
//! `cargo run -p atmo-core --release --example fog_path_tracer_seeds -- PATHS ALTITUDE_M
//! VIEW_ZENITH_DEG VIEW_AZIMUTH_DEG` (azimuth from the sun's; defaults 500 000 0 90 90, the
//! ground's horizon 90° from the sun: about 20 s here).
use atmo_core::pathtracer::{PathTracerSettings, radiance_at, view_cosines as angles};
use atmo_core::reference::Medium;
use atmo_core::{AtmosphereModel, Preset};

/// Positional argument `i` parsed, or `default`.
fn arg<T: std::str::FromStr>(i: usize, default: T) -> T {
    std::env::args().nth(i).and_then(|a| a.parse().ok()).unwrap_or(default)
}

fn main() {
    let samples: usize = arg(1, 500_000);
    let (altitude_m, zenith_deg, azimuth_deg): (f64, f64, f64) = (arg(2, 0.0), arg(3, 90.0), arg(4, 90.0));
    let model = AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap().at_wavelengths(&[550.0]);
    let medium = Medium::from_model(&model).swap_remove(0);
    let (mu, mu_s, nu) = angles(zenith_deg, 30.0, azimuth_deg);
    let r = model.radii.bottom_m + altitude_m;
    let means: Vec<f64> = (1..=10u64)
        .map(|seed| {
            let t = radiance_at(&medium, r, mu, mu_s, nu, &PathTracerSettings { samples, seed, max_bounces: 10_000 });
            println!("seed {seed}: {:.5e} +- {:.1e} ({:.2}%)", t.mean, t.std_error, 100.0 * t.std_error / t.mean);
            t.mean
        })
        .collect();
    let mean = means.iter().sum::<f64>() / means.len() as f64;
    let spread = (means.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (means.len() - 1) as f64).sqrt();
    println!(
        "{altitude_m} m, view {zenith_deg} deg from the zenith, {azimuth_deg} deg from the sun's azimuth: mean {mean:.5e} \
         (standard error of the mean {:.2}%), spread between seeds {:.2}%",
        100.0 * spread / mean / (means.len() as f64).sqrt(),
        100.0 * spread / mean
    );
}
