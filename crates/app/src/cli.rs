//! Argument parsing and the commands.

use anyhow::{Context, Result, bail};
use atmo_core::{Atmosphere, Conditions, GeoPosition, Preset, Refraction, SunOptions, sun_position};
use chrono::{DateTime, FixedOffset};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Renders and measures the Earth's atmosphere.
#[derive(Debug, Parser)]
#[command(name = "atmo", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The sun's zenith angle, azimuth and direction for a place and time (NREL SPA).
    Sun(SunArgs),
    /// Print an atmosphere as TOML: a preset, or the one a conditions file describes.
    Atmosphere(AtmosphereArgs),
    /// Spectral sky radiance for a list of view directions (CPU reference or path tracer).
    Sky(crate::sky::SkyArgs),
    /// A heightmap to an adaptive mesh on the planet; optionally a sun-space shadow map and
    /// a picture of the shadowed terrain.
    Terrain(crate::terrain_cmd::TerrainArgs),
    /// Precompute the atmosphere's tables on the GPU: pass times, table sizes, orders used.
    Precompute(crate::gpu_cmd::PrecomputeArgs),
    /// Render a picture on the GPU (the sky alone so far: --sky-only) to PNG or EXR.
    Render(crate::gpu_cmd::RenderArgs),
}

#[derive(Debug, Args)]
pub struct SunArgs {
    /// Latitude, degrees north, in [-90, 90].
    #[arg(long, allow_hyphen_values = true)]
    pub lat: f64,
    /// Longitude, degrees east, in [-180, 180].
    #[arg(long, allow_hyphen_values = true)]
    pub lon: f64,
    /// Date and time, RFC 3339 (e.g. 2026-06-21T12:00:00Z or 2003-10-17T12:30:30-07:00).
    #[arg(long)]
    pub time: String,
    /// Altitude above the ground, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub altitude: f64,
    /// ΔT = TT - UT1, seconds (estimated from the date when omitted).
    #[arg(long, allow_hyphen_values = true)]
    pub delta_t: Option<f64>,
    /// Atmospheric refraction of the sun's elevation.
    #[arg(long, value_enum, default_value_t = RefractionArg::None)]
    pub refraction: RefractionArg,
    /// Ground pressure for standard refraction, hPa.
    #[arg(long, default_value_t = 1013.25)]
    pub pressure_hpa: f64,
    /// Ground temperature for standard refraction, °C.
    #[arg(long, default_value_t = 15.0, allow_hyphen_values = true)]
    pub temperature_c: f64,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum RefractionArg {
    /// The geometric position.
    None,
    /// SPA's refraction for --pressure-hpa and --temperature-c.
    Standard,
}

#[derive(Debug, Args)]
pub struct AtmosphereArgs {
    /// A named preset: earth, clear, hazy, polluted or fog.
    #[arg(long, conflicts_with = "conditions")]
    pub preset: Option<String>,
    /// A TOML file of weather conditions (relative_humidity, pollution, fog_visibility_m, ...).
    #[arg(long)]
    pub conditions: Option<PathBuf>,
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Sun(args)) => sun(args),
        Some(Command::Atmosphere(args)) => atmosphere(args),
        Some(Command::Sky(args)) => crate::sky::run(args),
        Some(Command::Terrain(args)) => crate::terrain_cmd::run(args),
        Some(Command::Precompute(args)) => crate::gpu_cmd::precompute(args),
        Some(Command::Render(args)) => crate::gpu_cmd::render(args),
        None => overview(),
    }
}

pub fn parse_time(text: &str) -> Result<DateTime<FixedOffset>> {
    DateTime::parse_from_rfc3339(text)
        .with_context(|| format!("--time {text:?} is not an RFC 3339 date-time (e.g. 2026-06-21T12:00:00Z)"))
}

fn sun(args: SunArgs) -> Result<()> {
    let time = parse_time(&args.time)?;
    let place = GeoPosition { latitude_deg: args.lat, longitude_deg: args.lon, altitude_m: args.altitude };
    let refraction = match args.refraction {
        RefractionArg::None => Refraction::None,
        RefractionArg::Standard => {
            Refraction::Standard { pressure_hpa: args.pressure_hpa, temperature_c: args.temperature_c }
        }
    };
    let s = sun_position(&place, &time, &SunOptions { delta_t_s: args.delta_t, refraction })?;
    let json = serde_json::json!({
        "zenith_deg": s.zenith_deg,
        "azimuth_deg": s.azimuth_deg,
        "direction_enu": [s.direction_enu.x, s.direction_enu.y, s.direction_enu.z],
        "delta_t_s": s.delta_t_s,
    });
    println!("{}", serde_json::to_string_pretty(&json)?);
    Ok(())
}

/// The atmosphere named by `--preset` or described by `--conditions` (default: earth).
pub fn atmosphere_from(preset: Option<&str>, conditions: Option<&PathBuf>) -> Result<Atmosphere> {
    match (preset, conditions) {
        (Some(_), Some(_)) => bail!("give --preset or --conditions, not both"),
        (_, Some(path)) => {
            let c = Conditions::from_toml_file(path)?;
            Ok(c.to_atmosphere().with_context(|| path.display().to_string())?)
        }
        (name, None) => Ok(Preset::from_name(name.unwrap_or("earth"))?.atmosphere()),
    }
}

fn atmosphere(args: AtmosphereArgs) -> Result<()> {
    let a = atmosphere_from(args.preset.as_deref(), args.conditions.as_ref())?;
    print!("{}", a.to_toml());
    Ok(())
}

/// With no command: the default scene, a sunset over the standard Earth seen from 2 m,
/// looking west, precomputed and rendered on the GPU to `atmo-sky.png` (1280 x 720), with a
/// summary on stdout. Without a GPU, an all-sky fisheye of the same sky is rendered on the
/// CPU from the reference tables instead, saying why.
fn overview() -> Result<()> {
    let args = crate::gpu_cmd::RenderArgs {
        sky_only: true,
        atmosphere: crate::sky::AtmosphereChoice { atmosphere: None, preset: Some("earth".into()) },
        sun: crate::sky::SunChoice { sun_zenith: Some(87.0), sun_azimuth: Some(265.0), ..Default::default() },
        altitude: 2.0,
        look_zenith: 75.0,
        look_azimuth: 265.0,
        fov: 60.0,
        width: 1280,
        height: 720,
        out: PathBuf::from("atmo-sky.png"),
        quality: "default".into(),
        march_single_scattering: false,
        spectral: None,
    };
    match crate::gpu_cmd::render_sky_picture(&args) {
        Ok(r) => {
            let mut json = r.json;
            json["scene"] = serde_json::json!("default: sunset over the standard Earth from 2 m, looking west");
            json["next"] =
                serde_json::json!(["atmo render --help", "atmo sky --help", "atmo precompute", "atmo terrain --help"]);
            println!("{}", serde_json::to_string_pretty(&json)?);
            Ok(())
        }
        Err(e)
            if e.downcast_ref::<atmo_gpu::GpuError>()
                .is_some_and(|g| matches!(g, atmo_gpu::GpuError::NoAdapter { .. })) =>
        {
            eprintln!("no GPU ({e:#}); rendering on the CPU instead");
            overview_cpu()
        }
        Err(e) => Err(e),
    }
}

/// The default sky on the CPU: an all-sky fisheye from the reference tables.
fn overview_cpu() -> Result<()> {
    let view = crate::render::FisheyeView { altitude_m: 0.0, sun_zenith_deg: 87.0, sun_azimuth_deg: 265.0, size: 256 };
    let atmosphere = Preset::Earth.atmosphere();
    let model = atmo_core::AtmosphereModel::new(&atmosphere)?;
    let start = std::time::Instant::now();
    let settings = crate::sky::settings_for_observer(&model, view.altitude_m, view.sun_zenith_deg);
    let solution = crate::sky::solve_with_progress(&model, &settings);
    let precompute_s = start.elapsed().as_secs_f64();
    let start = std::time::Instant::now();
    let pixels = crate::render::fisheye_luminance(&solution, &view);
    let render_s = start.elapsed().as_secs_f64();
    let path = std::path::PathBuf::from("atmo-sky.png");
    let exposure = crate::render::write_png(&pixels, view.size, view.size, &path)?;
    let json = serde_json::json!({
        "image": path,
        "scene": {"preset": "earth", "altitude_m": view.altitude_m, "sun_zenith_deg": view.sun_zenith_deg,
                  "sun_azimuth_deg": view.sun_azimuth_deg, "projection": "upward equidistant fisheye, north up",
                  "renderer": "CPU reference tables (no GPU)"},
        "orders_used": solution.orders_used,
        "precompute_s": precompute_s,
        "render_s": render_s,
        "exposure": exposure,
        "next": ["atmo sun --help", "atmo atmosphere --preset hazy", "atmo sky --help"],
    });
    println!("{}", serde_json::to_string_pretty(&json)?);
    Ok(())
}
