//! `atmo sky`: spectral radiance of the sky for a list of view directions.

use crate::cli::{atmosphere_from, parse_time};
use anyhow::{Context, Result, bail};
use atmo_core::pathtracer::{PathTracerSettings, radiance};
use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::reference::{Medium, ReferenceSettings, solve};
use atmo_core::spectrum::rgb_wavelengths;
use atmo_core::{AtmosphereModel, GeoPosition, SunOptions, sun_position};
use clap::{Args, ValueEnum};
use glam::DVec3;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct SkyArgs {
    #[command(flatten)]
    pub atmosphere: AtmosphereChoice,
    /// Remove the ozone layer.
    #[arg(long)]
    pub no_ozone: bool,
    /// Ground albedo, in [0, 1].
    #[arg(long)]
    pub ground_albedo: Option<f64>,
    #[command(flatten)]
    pub sun: SunChoice,
    /// Observer altitude above the ground, m (negative values are clamped to the ground).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub altitude: f64,
    /// JSON file of view directions: [[zenith_deg, azimuth_deg], ...], azimuth clockwise from north.
    #[arg(long)]
    pub directions: PathBuf,
    /// Wavelengths in nm, comma separated (default: --rgb).
    #[arg(long, value_delimiter = ',', conflicts_with = "rgb")]
    pub wavelengths: Option<Vec<f64>>,
    /// The 3 wavelengths of the fast path, 680, 550 and 440 nm (the default).
    #[arg(long)]
    pub rgb: bool,
    /// How to compute the radiance.
    #[arg(long, value_enum)]
    pub method: Method,
    /// Paths per direction and wavelength for --method pathtrace (in a thick fog take
    /// 2000000 or more: its estimates are heavy-tailed, and at 100000 their standard error
    /// understates their spread).
    #[arg(long, default_value_t = 100_000)]
    pub samples: usize,
    /// Precompute preset for --method lut: fast, default or accurate.
    #[arg(long, default_value = "default")]
    pub quality: String,
    /// For --method lut: march single scattering along each ray instead of reading its tables.
    #[arg(long)]
    pub march_single_scattering: bool,
}

/// The sun, as `--sun-zenith --sun-azimuth` or as the place and time `--lat --lon --time`.
#[derive(Debug, Clone, Default, Args)]
pub struct SunChoice {
    /// Latitude, degrees north (with --lon and --time).
    #[arg(long, allow_hyphen_values = true, requires_all = ["lon", "time"])]
    pub lat: Option<f64>,
    /// Longitude, degrees east.
    #[arg(long, allow_hyphen_values = true)]
    pub lon: Option<f64>,
    /// Date and time, RFC 3339.
    #[arg(long)]
    pub time: Option<String>,
    /// Sun zenith angle, degrees in [0, 180] (instead of --lat/--lon/--time).
    #[arg(long, allow_hyphen_values = true, conflicts_with_all = ["lat", "lon", "time"], requires = "sun_azimuth")]
    pub sun_zenith: Option<f64>,
    /// Sun azimuth, degrees clockwise from north.
    #[arg(long, allow_hyphen_values = true)]
    pub sun_azimuth: Option<f64>,
}

impl SunChoice {
    /// The sun's `(zenith, azimuth)` in degrees, checked (SPA for a place and time seen from
    /// `altitude_m`).
    pub fn angles(&self, altitude_m: f64) -> Result<(f64, f64)> {
        sun_angles(self.sun_zenith, self.sun_azimuth, self.lat, self.lon, self.time.as_deref(), altitude_m)
    }
}

/// The atmosphere, as `--atmosphere FILE` or `--preset NAME` (default earth).
#[derive(Debug, Clone, Default, Args)]
pub struct AtmosphereChoice {
    /// An atmosphere TOML file (as printed by `atmo atmosphere`).
    #[arg(long, conflicts_with = "preset")]
    pub atmosphere: Option<PathBuf>,
    /// A named preset: earth, clear, hazy, polluted or fog (default earth).
    #[arg(long)]
    pub preset: Option<String>,
}

impl AtmosphereChoice {
    /// The atmosphere chosen.
    pub fn load(&self) -> Result<atmo_core::Atmosphere> {
        match &self.atmosphere {
            Some(path) => Ok(atmo_core::Atmosphere::from_toml_file(path)?),
            None => atmosphere_from(self.preset.as_deref(), None),
        }
    }
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Method {
    /// The orders-of-scattering solver (CPU, f64).
    Reference,
    /// The Monte Carlo path tracer (CPU), with standard errors.
    Pathtrace,
    /// The GPU tables read as a renderer reads them (`--quality` preset).
    Lut,
}

/// The sun's `(zenith, azimuth)` in degrees from `--sun-zenith/--sun-azimuth` or from
/// `--lat/--lon/--time` (NREL SPA), checked.
pub fn sun_angles(
    sun_zenith: Option<f64>,
    sun_azimuth: Option<f64>,
    lat: Option<f64>,
    lon: Option<f64>,
    time: Option<&str>,
    altitude_m: f64,
) -> Result<(f64, f64)> {
    match (sun_zenith, sun_azimuth, lat, lon, time) {
        (Some(z), Some(a), ..) => {
            if !(0.0..=180.0).contains(&z) || !a.is_finite() {
                bail!("--sun-zenith {z} outside [0, 180] degrees or --sun-azimuth {a} not finite");
            }
            Ok((z, a))
        }
        (None, _, Some(lat), Some(lon), Some(time)) => {
            let place = GeoPosition { latitude_deg: lat, longitude_deg: lon, altitude_m: altitude_m.max(0.0) };
            let s = sun_position(&place, &parse_time(time)?, &SunOptions::default())?;
            Ok((s.zenith_deg, s.azimuth_deg))
        }
        _ => bail!("give the sun as --sun-zenith and --sun-azimuth, or the place and time as --lat, --lon and --time"),
    }
}

/// Reads `[[zenith_deg, azimuth_deg], ...]`, checking each value.
fn read_directions(path: &PathBuf) -> Result<Vec<(f64, f64)>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let list: Vec<Vec<f64>> = serde_json::from_str(&text)
        .with_context(|| format!("{}: expected JSON [[zenith_deg, azimuth_deg], ...]", path.display()))?;
    if list.is_empty() {
        bail!("{}: no directions", path.display());
    }
    list.iter()
        .enumerate()
        .map(|(i, d)| match d.as_slice() {
            [z, a] if (0.0..=180.0).contains(z) && a.is_finite() => Ok((*z, *a)),
            [z, _] if !(0.0..=180.0).contains(z) => {
                bail!("{}: direction {i}: zenith {z} outside [0, 180] degrees", path.display())
            }
            _ => bail!("{}: direction {i}: expected [zenith_deg, azimuth_deg] with finite numbers", path.display()),
        })
        .collect()
}

/// `ReferenceSettings::fast()` (`thin_layer()` for an atmosphere with a layer under 1 km
/// thick, a ground fog: `fast()` is off by up to 2.3% there, README "Fog") for one observer
/// at `altitude_m` with the sun `sun_zenith_deg` from the zenith: only the band of suns its
/// views need ([`atmo_core::reference::solver::observer_sun_band_deg`] with its measured
/// margin).
pub fn settings_for_observer(model: &AtmosphereModel, altitude_m: f64, sun_zenith_deg: f64) -> ReferenceSettings {
    let base =
        if model.atmosphere.has_thin_layer() { ReferenceSettings::thin_layer() } else { ReferenceSettings::fast() };
    let band = atmo_core::reference::solver::observer_sun_band_deg(
        &model.radii,
        altitude_m,
        sun_zenith_deg,
        atmo_core::reference::solver::OBSERVER_SUN_BAND_MARGIN_DEG,
    );
    ReferenceSettings { sun_zenith_band_deg: Some(band), ..base }
}

/// Runs the reference solver with a progress bar on stderr (drawn only on a terminal).
pub fn solve_with_progress(
    model: &AtmosphereModel,
    settings: &ReferenceSettings,
) -> atmo_core::reference::ReferenceSolution {
    let style = ProgressStyle::with_template("{msg} [{bar:40}] order {pos} {elapsed}").expect("valid template");
    let bar = ProgressBar::new(settings.max_orders as u64).with_style(style).with_message("orders of scattering");
    let solution = solve(model, settings, |order, _| bar.set_position(order as u64));
    bar.finish_and_clear();
    solution
}

pub fn run(args: SkyArgs) -> Result<()> {
    let mut atmosphere = args.atmosphere.load()?;
    if args.no_ozone {
        atmosphere.ozone = None;
    }
    if let Some(a) = args.ground_albedo {
        atmosphere.ground_albedo = a;
    }
    atmosphere.wavelengths_nm = match &args.wavelengths {
        Some(w) => w.clone(),
        None => rgb_wavelengths(),
    };
    let model = AtmosphereModel::new(&atmosphere)?;
    let (sun_zenith, sun_azimuth) = args.sun.angles(args.altitude)?;
    let directions = read_directions(&args.directions)?;
    let sun = direction_from_zenith_azimuth(sun_zenith, sun_azimuth);
    let r = model.radii.bottom_m + args.altitude.max(0.0);
    let media = Medium::from_model(&model);
    let n = media.len();

    let mut results: Vec<(Vec<f64>, Option<Vec<f64>>)> = Vec::with_capacity(directions.len());
    let orders_used = match args.method {
        Method::Reference => {
            let solution = solve_with_progress(&model, &settings_for_observer(&model, args.altitude, sun_zenith));
            for &(z, a) in &directions {
                let v = direction_from_zenith_azimuth(z, a);
                results.push((solution.radiance(r, v.z, sun.z, v.dot(sun)), None));
            }
            Some(solution.orders_used)
        }
        Method::Lut => {
            // A table holds 4 channels: more wavelengths are precomputed in groups of 4, each
            // group's radiance read for every direction (about n / 4 times the precompute).
            let views: Vec<DVec3> = directions.iter().map(|&(z, a)| direction_from_zenith_azimuth(z, a)).collect();
            results = vec![(Vec::with_capacity(n), None); directions.len()];
            let mut orders_used = 0;
            // Every group's request checked before the GPU is opened.
            let requests = atmosphere
                .wavelengths_nm
                .chunks(4)
                .map(|group| {
                    let group_model = model.at_wavelengths(group);
                    crate::gpu_cmd::precompute_request(&group_model, &args.quality, args.march_single_scattering, None)
                        .map(|request| (group.len(), request))
                })
                .collect::<Result<Vec<_>>>()?;
            let ctx = crate::gpu_cmd::context()?;
            for (group_len, request) in &requests {
                let tables = crate::gpu_cmd::precompute_with_progress(&ctx, request)?;
                let radiance = atmo_gpu::sky::sky_radiance_directions(
                    &ctx,
                    &tables,
                    args.altitude.max(0.0),
                    sun,
                    &views,
                    &atmo_gpu::sky::RenderSettings {
                        march_single_scattering: args.march_single_scattering,
                        ..Default::default()
                    },
                )?;
                for ((l, _), value) in results.iter_mut().zip(radiance) {
                    l.extend(value[..*group_len].iter().map(|&v| v as f64));
                }
                orders_used = orders_used.max(tables.orders_used);
            }
            Some(orders_used)
        }
        Method::Pathtrace => {
            let style = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} {elapsed}").expect("valid template");
            let bar = ProgressBar::new((directions.len() * n) as u64).with_style(style).with_message("path tracing");
            let settings = PathTracerSettings { samples: args.samples.max(2), ..Default::default() };
            for &(z, a) in &directions {
                let v = direction_from_zenith_azimuth(z, a);
                let observer = DVec3::new(0.0, 0.0, r);
                let (mut l, mut e) = (Vec::with_capacity(n), Vec::with_capacity(n));
                for m in &media {
                    let estimate = radiance(m, observer, v, sun, &settings);
                    l.push(estimate.mean);
                    e.push(estimate.std_error);
                    bar.inc(1);
                }
                results.push((l, Some(e)));
            }
            bar.finish_and_clear();
            None
        }
    };

    let colour = atmo_core::colour::SpectralToColour::for_sky(&atmosphere.wavelengths_nm);
    let out_dirs: Vec<serde_json::Value> = directions
        .iter()
        .zip(&results)
        .map(|(&(z, a), (l, e))| {
            let mut d = serde_json::json!({
                "zenith_deg": z,
                "azimuth_deg": a,
                "radiance": l,
                "luminance_cd_m2": colour.luminance_cd_m2(l),
                "srgb_linear": colour.srgb_linear(l),
            });
            if let Some(e) = e {
                d["std_error"] = serde_json::json!(e);
            }
            d
        })
        .collect();
    let json = serde_json::json!({
        "wavelengths_nm": atmosphere.wavelengths_nm,
        "solar_irradiance": media.iter().map(|m| m.solar_irradiance).collect::<Vec<_>>(),
        "sun": {"zenith_deg": sun_zenith, "azimuth_deg": sun_azimuth},
        "directions": out_dirs,
        "orders_used": orders_used,
    });
    println!("{}", serde_json::to_string_pretty(&json)?);
    Ok(())
}
