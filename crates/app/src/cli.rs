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

/// With no command: what atmo knows today, and how to ask it.
fn overview() -> Result<()> {
    let now = chrono::Utc::now().fixed_offset();
    let place = GeoPosition { latitude_deg: 48.8566, longitude_deg: 2.3522, altitude_m: 35.0 };
    let s = sun_position(&place, &now, &SunOptions::default())?;
    println!("atmo {}: the Earth's atmosphere from any viewpoint", env!("CARGO_PKG_VERSION"));
    println!();
    println!(
        "Sun over Paris now ({}): zenith {:.2} deg, azimuth {:.2} deg",
        now.format("%Y-%m-%d %H:%M UTC"),
        s.zenith_deg,
        s.azimuth_deg
    );
    println!();
    println!("Weather presets (sea-level visibility, Koschmieder at 550 nm):");
    for p in Preset::ALL {
        println!("  {:<9} {:>9.1} km", p.name(), p.atmosphere().visibility_m() / 1000.0);
    }
    println!();
    println!("Try:  atmo sun --lat 39.742476 --lon -105.1786 --time 2003-10-17T12:30:30-07:00");
    println!("      atmo atmosphere --preset hazy");
    println!("      atmo sky --sun-zenith 30 --sun-azimuth 180 --directions dirs.json --method reference");
    println!("      atmo --help");
    Ok(())
}
