//! The fog preset on the GPU (default preset) against the CPU reference: orders used by
//! each, and the sky's error from inside the fog (0 m, 50 m) and above it (1000 m), for suns
//! at 5, 30 and 60 deg. A measurement (minutes on a software adapter), not a test.
//!
//! `cargo run --release -p atmo-gpu --example fog_vs_reference [-- NM ...]` (the preset's
//! wavelengths, or those given: `-- 550` takes a third of the time).
//!
//! Knobs (environment), to tell the GPU's orders and table sizes from its shaders:
//! `GPU_EPSILON=E` runs the GPU with that convergence epsilon (default the preset's 3e-2);
//! `AGAINST_GPU_EPSILON=E` compares with a second GPU run at epsilon `E` instead of the CPU
//! reference (the truncation of the orders alone, minutes instead of twenty);
//! `REFERENCE_AT_GPU_SIZES=1` gives the CPU reference the GPU preset's table sizes,
//! directions, marches and epsilon (`GPU_EPSILON` too), and prints also the reference read
//! from its tables as a renderer does against the reference integrated along each view.

use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::reference::{ReferenceSettings, solve};
use atmo_core::{AtmosphereModel, Preset};
use atmo_gpu::sky::{RenderSettings, sky_radiance_directions};
use atmo_gpu::{AtmosphereTables, GpuContext, PrecomputeSettings, Quality, precompute};
use glam::DVec3;

/// The radiance a run is judged against at an altitude (m) and a sun direction: per view,
/// per channel.
type Expected<'a> = dyn Fn(f64, DVec3) -> Result<Vec<Vec<f64>>, Box<dyn std::error::Error>> + 'a;

/// A float from the environment variable `name`, if set.
fn knob(name: &str) -> Option<f64> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

/// The GPU's tables of `model` at the default preset with `epsilon` (or the preset's).
fn gpu_tables(
    ctx: &GpuContext,
    model: &AtmosphereModel,
    epsilon: Option<f64>,
) -> Result<AtmosphereTables, Box<dyn std::error::Error>> {
    let preset = Quality::Default.settings_for(model);
    let settings = PrecomputeSettings { epsilon: epsilon.unwrap_or(preset.epsilon), ..preset };
    let start = std::time::Instant::now();
    let tables = precompute(ctx, model, &settings, |_, _| {})?;
    let fractions: Vec<String> = tables.order_fractions.iter().map(|f| format!("{:.2}", 100.0 * f)).collect();
    println!(
        "GPU epsilon {:e}: {} orders (converged: {}), tail weights {:.2?}, {:.1} s; orders 2.. added (%) {}",
        settings.epsilon,
        tables.orders_used,
        tables.converged,
        tables.tail_weights,
        start.elapsed().as_secs_f64(),
        fractions.join(" ")
    );
    Ok(tables)
}

/// The normalised RMS difference of `values` from `expected` and their mean relative
/// difference, in percent (per view and channel; `values` may hold more channels).
fn compare(values: &[Vec<f64>], expected: &[Vec<f64>]) -> (f64, f64) {
    let (mut diff2, mut ref2, mut signed, mut count) = (0.0, 0.0, 0.0, 0);
    for (l, e) in values.iter().zip(expected) {
        for (&g, &e) in l.iter().zip(e) {
            let d = g - e;
            diff2 += d * d;
            ref2 += e * e;
            signed += d / e;
            count += 1;
        }
    }
    (100.0 * (diff2 / ref2).sqrt(), 100.0 * signed / count as f64)
}

/// The CPU reference's settings closest to the GPU's `gpu` (its table sizes, directions,
/// marches and epsilon): the GPU's twin, to tell table sizes from shaders.
fn reference_at_gpu_sizes(gpu: &PrecomputeSettings, epsilon: Option<f64>) -> ReferenceSettings {
    use atmo_core::reference::MarchSettings;
    let d = ReferenceSettings::default();
    ReferenceSettings {
        transmittance_size: gpu.transmittance_size,
        irradiance_size: gpu.irradiance_size,
        scattering_size: gpu.scattering_size,
        multiple_scattering_size: gpu.multiple_scattering_size,
        single_scattering_march: MarchSettings {
            min_steps: gpu.single_scattering_steps as usize,
            max_step_optical_depth: gpu.single_scattering_max_step_optical_depth as f64,
        },
        multiple_scattering_march: MarchSettings {
            min_steps: gpu.multiple_scattering_steps as usize,
            max_step_optical_depth: gpu.max_step_optical_depth as f64,
        },
        density_directions: gpu.density_directions.map(|n| n as usize),
        irradiance_directions: gpu.irradiance_directions.map(|n| n as usize),
        epsilon: epsilon.unwrap_or(gpu.epsilon),
        max_orders: gpu.max_orders,
        extrapolate_tail: gpu.extrapolate_tail,
        ..d
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ctx = GpuContext::new()?;
    let mut model = AtmosphereModel::new(&Preset::Fog.atmosphere())?;
    let wavelengths_nm: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    if !wavelengths_nm.is_empty() {
        model = AtmosphereModel::new(&atmo_core::Atmosphere { wavelengths_nm, ..model.atmosphere })?;
    }
    let tables = gpu_tables(&ctx, &model, knob("GPU_EPSILON"))?;
    let views: Vec<DVec3> =
        (0..81).map(|k| direction_from_zenith_azimuth(5.0 + 20.0 * (k / 9) as f64, 40.0 * (k % 9) as f64)).collect();
    // The radiance the GPU is judged against, per (altitude, sun): views x channels.
    let expected: Box<Expected> = match knob("AGAINST_GPU_EPSILON") {
        Some(epsilon) => {
            let against = gpu_tables(&ctx, &model, Some(epsilon))?;
            let (ctx, views, channels) = (&ctx, &views, model.atmosphere.wavelengths_nm.len().min(4));
            Box::new(move |altitude_m, sun| {
                let lut = sky_radiance_directions(ctx, &against, altitude_m, sun, views, &RenderSettings::default())?;
                Ok(lut.iter().map(|l| l[..channels].iter().map(|&x| x as f64).collect()).collect())
            })
        }
        None => {
            let start = std::time::Instant::now();
            let settings = if knob("REFERENCE_AT_GPU_SIZES").is_some() {
                reference_at_gpu_sizes(&Quality::Default.settings_for(&model), knob("GPU_EPSILON"))
            } else {
                ReferenceSettings { epsilon: 1e-3, ..ReferenceSettings::fast() }
            };
            let reference =
                solve(&model, &settings, |order, added| eprintln!("reference order {order}: +{:.2}%", 100.0 * added));
            println!(
                "reference: {} orders (converged: {}), {:.1} s",
                reference.orders_used,
                reference.converged,
                start.elapsed().as_secs_f64()
            );
            let (radii, views) = (model.radii, &views);
            Box::new(move |altitude_m, sun| {
                let r = radii.bottom_m + altitude_m;
                let direct: Vec<Vec<f64>> =
                    views.iter().map(|v| reference.radiance(r, v.z, sun.z, v.dot(sun))).collect();
                let tables: Vec<Vec<f64>> =
                    views.iter().map(|v| reference.radiance_from_tables(r, v.z, sun.z, v.dot(sun))).collect();
                let (rms, mean) = compare(&tables, &direct);
                println!(
                    "  reference read from its tables against the reference: normalised RMS {rms:.1}%, mean {mean:+.1}%"
                );
                Ok(direct)
            })
        }
    };
    for altitude_m in [0.0, 50.0, 1000.0] {
        for elevation_deg in [5.0, 30.0, 60.0] {
            let sun = direction_from_zenith_azimuth(90.0 - elevation_deg, 150.0);
            let lut = sky_radiance_directions(&ctx, &tables, altitude_m, sun, &views, &RenderSettings::default())?;
            let lut: Vec<Vec<f64>> = lut.iter().map(|l| l.iter().map(|&x| x as f64).collect()).collect();
            let (rms, mean) = compare(&lut, &expected(altitude_m, sun)?);
            println!("{altitude_m} m, sun {elevation_deg} deg: normalised RMS {rms:.1}%, mean {mean:+.1}%");
        }
    }
    Ok(())
}
