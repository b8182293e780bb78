//! The fog preset on the GPU (default preset, adapted to the fog by
//! `PrecomputeSettings::for_model`) against the CPU reference: orders used by
//! each, and the sky's error from inside the fog (0 m, 50 m) and above it (1000 m), for suns
//! at 5, 30 and 60 deg. A measurement (minutes on a software adapter), not a test.
//!
//! `cargo run --release -p atmo-gpu --example fog_vs_reference [-- NM ...]` (the preset's
//! wavelengths, or those given: `-- 550` takes a third of the time).
//!
//! Knobs (environment), to tell the GPU's orders and table sizes from its shaders:
//! `GPU_EPSILON=E` runs the GPU with that convergence epsilon (default the preset's, 3e-3 in fog);
//! `AGAINST_GPU_EPSILON=E` compares with a second GPU run at epsilon `E` instead of the CPU
//! reference (the truncation of the orders alone, minutes instead of twenty);
//! `REFERENCE_AT_GPU_SIZES=1` gives the CPU reference the GPU preset's table sizes,
//! directions, marches and epsilon (`GPU_EPSILON` too), and prints also the reference read
//! from its tables as a renderer does against the reference integrated along each view;
//! `REFERENCE_CACHE=FILE` reads the reference's radiance from `FILE` if it exists (written
//! by an earlier run with the same wavelengths and knobs), else writes it there, so that
//! GPU settings can be compared against one twenty-minute reference;
//! `GPU_ROWS=N` and `GPU_DIRECTIONS=A,B` give the GPU's scattering tables `N` altitude rows
//! and its scattering density `A x B` directions (the preset adapted to the fog and the
//! reference `fast()` have 32 and 32 x 64; `GPU_ROWS=16 GPU_DIRECTIONS=16,32 GPU_EPSILON=3e-2`
//! is the default preset before its adaptation).

use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::reference::{ReferenceSettings, solve};
use atmo_core::{AtmosphereModel, Preset};
use atmo_gpu::sky::{RenderSettings, sky_radiance_directions};
use atmo_gpu::{AtmosphereTables, GpuContext, PrecomputeSettings, Quality, precompute};
use glam::DVec3;

/// A float from the environment variable `name`, if set.
fn knob(name: &str) -> Option<f64> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

/// The GPU's settings for `model`: the default preset with `epsilon` (or the preset's) and
/// the `GPU_ROWS` / `GPU_DIRECTIONS` knobs.
fn gpu_settings(model: &AtmosphereModel, epsilon: Option<f64>) -> PrecomputeSettings {
    let preset = Quality::Default.settings_for(model);
    let mut settings = PrecomputeSettings { epsilon: epsilon.unwrap_or(preset.epsilon), ..preset };
    if let Some(rows) = knob("GPU_ROWS") {
        settings.scattering_size.r = rows as u32;
        settings.multiple_scattering_size.r = rows as u32;
    }
    let directions = std::env::var("GPU_DIRECTIONS").unwrap_or_default();
    if let Some((a, b)) = directions.split_once(',')
        && let (Ok(a), Ok(b)) = (a.parse(), b.parse())
    {
        settings.density_directions = [a, b];
    }
    settings
}

/// The GPU's tables of `model` at [`gpu_settings`].
fn gpu_tables(
    ctx: &GpuContext,
    model: &AtmosphereModel,
    epsilon: Option<f64>,
) -> Result<AtmosphereTables, Box<dyn std::error::Error>> {
    let settings = gpu_settings(model, epsilon);
    let start = std::time::Instant::now();
    let tables = precompute(ctx, model, &settings, |_, _| {})?;
    let fractions: Vec<String> = tables.order_fractions.iter().map(|f| format!("{:.2}", 100.0 * f)).collect();
    println!(
        "GPU epsilon {:e}, rows {}, density directions {:?}: {} orders (converged: {}), tail weights {:.2?}, {:.1} s; orders 2.. added (%) {}",
        settings.epsilon,
        settings.multiple_scattering_size.r,
        settings.density_directions,
        tables.orders_used,
        tables.converged,
        tables.tail_weights,
        start.elapsed().as_secs_f64(),
        fractions.join(" ")
    );
    // Seconds per kind of pass ("scattering density (order 3)" counts as "scattering density").
    let mut per_pass: Vec<(String, f64)> = Vec::new();
    for t in &tables.timings {
        let kind = t.pass.split(" (").next().unwrap_or(&t.pass).to_string();
        match per_pass.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, s)) => *s += t.seconds,
            None => per_pass.push((kind, t.seconds)),
        }
    }
    let per_pass: Vec<String> = per_pass.iter().map(|(k, s)| format!("{k} {s:.1} s")).collect();
    println!("  passes: {}", per_pass.join(", "));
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

/// The observers' altitudes (m) and the sun's elevations (deg) of the comparison.
const CASES: [(f64, f64); 9] = [
    (0.0, 5.0),
    (0.0, 30.0),
    (0.0, 60.0),
    (50.0, 5.0),
    (50.0, 30.0),
    (50.0, 60.0),
    (1000.0, 5.0),
    (1000.0, 30.0),
    (1000.0, 60.0),
];

/// The sun's direction at `elevation_deg` (azimuth 150 deg).
fn sun_at(elevation_deg: f64) -> DVec3 {
    direction_from_zenith_azimuth(90.0 - elevation_deg, 150.0)
}

/// The GPU's radiance for `views` from `altitude_m`, per view and channel (the tables' RGB-mode
/// wavelengths, at most four).
fn gpu_sky(
    ctx: &GpuContext,
    tables: &AtmosphereTables,
    altitude_m: f64,
    sun: DVec3,
    views: &[DVec3],
) -> Result<Vec<Vec<f64>>, Box<dyn std::error::Error>> {
    let channels = tables.wavelengths_nm.len().min(4);
    let lut = sky_radiance_directions(ctx, tables, altitude_m, sun, views, &RenderSettings::default())?;
    Ok(lut.iter().map(|l| l[..channels].iter().map(|&x| x as f64).collect()).collect())
}

/// The CPU reference's radiance for `views` in every case of [`CASES`].
fn reference_sky(model: &AtmosphereModel, views: &[DVec3]) -> Vec<Vec<Vec<f64>>> {
    let start = std::time::Instant::now();
    let settings = if knob("REFERENCE_AT_GPU_SIZES").is_some() {
        reference_at_gpu_sizes(&gpu_settings(model, None), knob("GPU_EPSILON"))
    } else {
        ReferenceSettings { epsilon: 1e-3, ..ReferenceSettings::fast() }
    };
    let reference =
        solve(model, &settings, |order, added| eprintln!("reference order {order}: +{:.2}%", 100.0 * added));
    println!(
        "reference: {} orders (converged: {}), {:.1} s",
        reference.orders_used,
        reference.converged,
        start.elapsed().as_secs_f64()
    );
    CASES
        .iter()
        .map(|&(altitude_m, elevation_deg)| {
            let (r, sun) = (model.radii.bottom_m + altitude_m, sun_at(elevation_deg));
            let direct: Vec<Vec<f64>> = views.iter().map(|v| reference.radiance(r, v.z, sun.z, v.dot(sun))).collect();
            let tables: Vec<Vec<f64>> =
                views.iter().map(|v| reference.radiance_from_tables(r, v.z, sun.z, v.dot(sun))).collect();
            let (rms, mean) = compare(&tables, &direct);
            println!(
                "  {altitude_m} m, sun {elevation_deg} deg: the reference read from its tables against the reference: \
                 normalised RMS {rms:.1}%, mean {mean:+.1}%"
            );
            direct
        })
        .collect()
}

/// [`reference_sky`], read from the file `REFERENCE_CACHE` names where it exists (one line a
/// view: its channels), else computed and written there.
fn cached_reference_sky(
    model: &AtmosphereModel,
    views: &[DVec3],
) -> Result<Vec<Vec<Vec<f64>>>, Box<dyn std::error::Error>> {
    let Ok(path) = std::env::var("REFERENCE_CACHE") else { return Ok(reference_sky(model, views)) };
    if let Ok(text) = std::fs::read_to_string(&path) {
        let rows: Vec<Vec<f64>> = text
            .lines()
            .map(|line| line.split_whitespace().map(str::parse).collect::<Result<_, _>>())
            .collect::<Result<_, _>>()?;
        if rows.len() != CASES.len() * views.len() {
            return Err(format!("{path}: {} lines, expected {}", rows.len(), CASES.len() * views.len()).into());
        }
        println!("reference read from {path}");
        return Ok(rows.chunks(views.len()).map(<[Vec<f64>]>::to_vec).collect());
    }
    let sky = reference_sky(model, views);
    let lines: Vec<String> =
        sky.iter().flatten().map(|v| v.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(" ")).collect();
    std::fs::write(&path, lines.join("\n") + "\n")?;
    println!("reference written to {path}");
    Ok(sky)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ctx = GpuContext::new()?;
    let mut model = AtmosphereModel::new(&Preset::Fog.atmosphere())?;
    let wavelengths_nm: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    if !wavelengths_nm.is_empty() {
        model = AtmosphereModel::new(&atmo_core::Atmosphere { wavelengths_nm, ..model.atmosphere })?;
    }
    let views: Vec<DVec3> =
        (0..81).map(|k| direction_from_zenith_azimuth(5.0 + 20.0 * (k / 9) as f64, 40.0 * (k % 9) as f64)).collect();
    // The radiance the GPU is judged against, per case of `CASES`: views x channels.
    let expected = match knob("AGAINST_GPU_EPSILON") {
        Some(epsilon) => {
            let against = gpu_tables(&ctx, &model, Some(epsilon))?;
            CASES
                .iter()
                .map(|&(altitude_m, elevation_deg)| gpu_sky(&ctx, &against, altitude_m, sun_at(elevation_deg), &views))
                .collect::<Result<Vec<_>, _>>()?
        }
        None => cached_reference_sky(&model, &views)?,
    };
    let tables = gpu_tables(&ctx, &model, knob("GPU_EPSILON"))?;
    for (&(altitude_m, elevation_deg), expected) in CASES.iter().zip(&expected) {
        let lut = gpu_sky(&ctx, &tables, altitude_m, sun_at(elevation_deg), &views)?;
        let (rms, mean) = compare(&lut, expected);
        println!("{altitude_m} m, sun {elevation_deg} deg: normalised RMS {rms:.1}%, mean {mean:+.1}%");
    }
    Ok(())
}
