//! The fog preset on the GPU (default preset) against the CPU reference: orders used by
//! each, and the sky's error from inside the fog (0 m, 50 m) and above it (1000 m), for suns
//! at 5, 30 and 60 deg. A measurement (minutes on a software adapter), not a test.
//!
//! `cargo run --release -p atmo-gpu --example fog_vs_reference [-- NM ...]` (the preset's
//! wavelengths, or those given: `-- 550` takes a third of the time).

use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::reference::{ReferenceSettings, solve};
use atmo_core::{AtmosphereModel, Preset};
use atmo_gpu::sky::{RenderSettings, sky_radiance_directions};
use atmo_gpu::{GpuContext, Quality, precompute};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ctx = GpuContext::new()?;
    let mut model = AtmosphereModel::new(&Preset::Fog.atmosphere())?;
    let wavelengths_nm: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    if !wavelengths_nm.is_empty() {
        model = AtmosphereModel::new(&atmo_core::Atmosphere { wavelengths_nm, ..model.atmosphere })?;
    }
    let start = std::time::Instant::now();
    let tables = precompute(&ctx, &model, &Quality::Default.settings_for(&model), |_, _| {})?;
    println!(
        "GPU: {} orders (converged: {}), {:.1} s",
        tables.orders_used,
        tables.converged,
        start.elapsed().as_secs_f64()
    );
    let start = std::time::Instant::now();
    let settings = ReferenceSettings { epsilon: 1e-3, ..ReferenceSettings::fast() };
    let reference =
        solve(&model, &settings, |order, added| eprintln!("reference order {order}: +{:.2}%", 100.0 * added));
    println!(
        "reference: {} orders (converged: {}), {:.1} s",
        reference.orders_used,
        reference.converged,
        start.elapsed().as_secs_f64()
    );
    let views: Vec<_> =
        (0..81).map(|k| direction_from_zenith_azimuth(5.0 + 20.0 * (k / 9) as f64, 40.0 * (k % 9) as f64)).collect();
    for altitude_m in [0.0, 50.0, 1000.0] {
        for elevation_deg in [5.0, 30.0, 60.0] {
            let sun = direction_from_zenith_azimuth(90.0 - elevation_deg, 150.0);
            let lut = sky_radiance_directions(&ctx, &tables, altitude_m, sun, &views, &RenderSettings::default())?;
            let r = model.radii.bottom_m + altitude_m;
            let (mut diff2, mut ref2, mut signed, mut count) = (0.0, 0.0, 0.0, 0);
            for (k, v) in views.iter().enumerate() {
                let expected = reference.radiance(r, v.z, sun.z, v.dot(sun));
                for (c, e) in expected.iter().enumerate() {
                    let d = lut[k][c] as f64 - e;
                    diff2 += d * d;
                    ref2 += e * e;
                    signed += d / e;
                    count += 1;
                }
            }
            println!(
                "{altitude_m} m, sun {elevation_deg} deg: normalised RMS {:.1}%, mean {:+.1}%",
                100.0 * (diff2 / ref2).sqrt(),
                100.0 * signed / count as f64
            );
        }
    }
    Ok(())
}
