//! The GPU commands: `atmo precompute`, `atmo render --sky-only`, and the tables behind
//! `atmo sky --method lut`.

use crate::sky::{AtmosphereChoice, SunChoice};
use anyhow::{Context, Result, bail};
use atmo_core::AtmosphereModel;
use atmo_core::place::direction_from_zenith_azimuth;
use atmo_gpu::sky::{SkyCamera, render_sky};
use atmo_gpu::{AtmosphereTables, GpuContext, Quality};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

/// The GPU (Vulkan by default), or an error saying how to install a driver.
pub fn context() -> Result<GpuContext> {
    Ok(GpuContext::new()?)
}

/// The preset named `quality`.
pub fn quality(name: &str) -> Result<Quality> {
    Quality::from_name(name).with_context(|| format!("--quality {name:?}: expected fast, default or accurate"))
}

/// Most wavelengths `--spectral` takes.
pub const MAX_SPECTRAL_WAVELENGTHS: usize = 96;

/// What one precompute takes: its settings and the model (the spectral mode's own
/// wavelengths), checked before a GPU is opened (opening one may print the driver's own
/// warnings, which must not come before a one-line error about the arguments).
pub struct PrecomputeRequest {
    /// The preset's settings, with the layout and wavelength mode the request needs.
    pub settings: atmo_gpu::PrecomputeSettings,
    /// The model the tables are for.
    pub model: AtmosphereModel,
}

/// The request for `model`'s tables at preset `quality_name`; for a render that marches
/// single scattering, in the separate layout it needs; with `spectral = Some(n)`, in the
/// spectral mode at `n` wavelengths over 360..830 nm (the model's own wavelengths replaced).
pub fn precompute_request(
    model: &AtmosphereModel,
    quality_name: &str,
    march_single_scattering: bool,
    spectral: Option<usize>,
) -> Result<PrecomputeRequest> {
    let mut settings = quality(quality_name)?.settings_for(model);
    if march_single_scattering {
        settings.layout = atmo_gpu::ScatteringLayout::Separate;
    }
    let model = match spectral {
        Some(n) => {
            if !(4..=MAX_SPECTRAL_WAVELENGTHS).contains(&n) {
                bail!("--spectral {n}: expected 4..={MAX_SPECTRAL_WAVELENGTHS} wavelengths (15 is Bruneton's)");
            }
            if march_single_scattering {
                bail!("--march-single-scattering marches 3 wavelengths: it cannot be used with --spectral");
            }
            settings.wavelength_mode = atmo_gpu::WavelengthMode::Spectral;
            model.at_wavelengths(&atmo_core::spectrum::spectral_wavelengths(n))
        }
        None => model.clone(),
    };
    if spectral.is_none() && model.channels.len() > 4 {
        bail!(
            "the GPU tables take at most 4 wavelengths, one a channel ({} given); `atmo render` and \
             `atmo precompute` take --spectral N to sum many into colour",
            model.channels.len()
        );
    }
    Ok(PrecomputeRequest { settings, model })
}

/// Precomputes the tables of `request` on `ctx` (one context serves several precomputes)
/// with a progress bar on stderr.
pub fn precompute_with_progress(ctx: &GpuContext, request: &PrecomputeRequest) -> Result<AtmosphereTables> {
    let settings = &request.settings;
    let style = ProgressStyle::with_template("{msg} [{bar:40}] order {pos} {elapsed}").expect("valid template");
    let bar = ProgressBar::new(settings.max_orders as u64).with_style(style).with_message("precompute (GPU)");
    let tables = atmo_gpu::precompute(ctx, &request.model, settings, |order, _| bar.set_position(order as u64))?;
    bar.finish_and_clear();
    Ok(tables)
}

#[derive(Debug, Args)]
pub struct PrecomputeArgs {
    #[command(flatten)]
    pub atmosphere: AtmosphereChoice,
    /// Precompute preset: fast, default or accurate.
    #[arg(long, default_value = "default")]
    pub quality: String,
    /// Spectral mode: precompute N wavelengths over 360..830 nm (replacing the atmosphere's)
    /// in groups of 4 and sum them into linear sRGB (15 is Bruneton's; about N / 4 times
    /// the precompute time). Without it, the atmosphere's first wavelengths, at most 4.
    #[arg(long, value_name = "N")]
    pub spectral: Option<usize>,
}

/// The JSON summary of a precompute: passes with their times, tables with their sizes.
fn summary(ctx: &GpuContext, tables: &AtmosphereTables) -> serde_json::Value {
    serde_json::json!({
        "adapter": ctx.adapter_info.name,
        "timing_method": if ctx.times_compute_passes() {
            "GPU time per pass from timestamp queries, and wall clock per pass (the GPU waited for after each)"
        } else if ctx.has_timestamps() {
            "wall clock per pass (the GPU waited for after each); a CPU adapter's compute-pass timestamps are wrong, not used"
        } else {
            "wall clock per pass (the GPU waited for after each); the adapter has no timestamp queries"
        },
        "precompute_s": tables.wall_seconds,
        "passes_s": tables.precompute_seconds(),
        "passes_gpu_s": tables.gpu_seconds(),
        "orders_used": tables.orders_used,
        "converged": tables.converged,
        "order_fractions": tables.order_fractions,
        "tail_weights": tables.tail_weights,
        "wavelength_mode": match tables.settings.wavelength_mode {
            atmo_gpu::WavelengthMode::Rgb => "rgb",
            atmo_gpu::WavelengthMode::Spectral => "spectral",
        },
        "wavelengths_nm": tables.wavelengths_nm,
        "passes": tables.timings.iter().map(|t| serde_json::json!({"pass": t.pass, "seconds": t.seconds, "gpu_seconds": t.gpu_seconds})).collect::<Vec<_>>(),
        "tables": tables.tables().iter().map(|(name, t)| serde_json::json!({
            "table": name, "extent": t.extent, "format": if t.bytes_per_texel() == 8 { "rgba16float" } else { "rgba32float" }, "bytes": t.byte_size()})).collect::<Vec<_>>(),
        "gpu_bytes": tables.byte_size(),
    })
}

pub fn precompute(args: PrecomputeArgs) -> Result<()> {
    let atmosphere = args.atmosphere.load()?;
    let model = AtmosphereModel::new(&atmosphere)?;
    let request = precompute_request(&model, &args.quality, false, args.spectral)?;
    let ctx = context()?;
    let tables = precompute_with_progress(&ctx, &request)?;
    println!("{}", serde_json::to_string_pretty(&summary(&ctx, &tables))?);
    Ok(())
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Render the sky alone (scenes with terrain and obstacles come later; required for now).
    #[arg(long)]
    pub sky_only: bool,
    #[command(flatten)]
    pub atmosphere: AtmosphereChoice,
    #[command(flatten)]
    pub sun: SunChoice,
    /// Camera altitude above the ground, m.
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    pub altitude: f64,
    /// Zenith angle of the view's centre, degrees in [0, 180].
    #[arg(long, default_value_t = 80.0)]
    pub look_zenith: f64,
    /// Azimuth of the view's centre, degrees clockwise from north.
    #[arg(long, default_value_t = 180.0, allow_hyphen_values = true)]
    pub look_azimuth: f64,
    /// Vertical field of view, degrees in (0, 180).
    #[arg(long, default_value_t = 60.0)]
    pub fov: f64,
    /// Image width, pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Image height, pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Output: .png (tone-mapped sRGB) or .exr (linear sRGB radiance, Y in cd/m^2).
    #[arg(long, default_value = "atmo-sky.png")]
    pub out: PathBuf,
    /// Precompute preset: fast, default or accurate.
    #[arg(long, default_value = "default")]
    pub quality: String,
    /// March single scattering along each pixel's ray instead of reading its tables (exact
    /// in twilight and near the sun; about 5x the frame time).
    #[arg(long)]
    pub march_single_scattering: bool,
    /// Spectral mode: precompute N wavelengths over 360..830 nm (replacing the atmosphere's)
    /// and sum them into linear sRGB: the colour of twilight and ozone (15 is Bruneton's;
    /// about N / 4 times the precompute time).
    #[arg(long, value_name = "N")]
    pub spectral: Option<usize>,
}

/// What `render` produced.
pub struct Rendered {
    /// The JSON summary printed.
    pub json: serde_json::Value,
}

/// Renders the sky of `args` and writes the picture; returns the summary.
pub fn render_sky_picture(args: &RenderArgs) -> Result<Rendered> {
    if !args.sky_only {
        bail!("only the sky is rendered so far: pass --sky-only");
    }
    if !(0.0..=180.0).contains(&args.look_zenith) || !args.look_azimuth.is_finite() {
        bail!("--look-zenith {} outside [0, 180] degrees or --look-azimuth not finite", args.look_zenith);
    }
    if !(args.fov > 0.0 && args.fov < 180.0) {
        bail!("--fov {} outside (0, 180) degrees", args.fov);
    }
    if !(1..=16384).contains(&args.width) || !(1..=16384).contains(&args.height) {
        bail!("--width {} / --height {} outside 1..=16384 pixels", args.width, args.height);
    }
    if !args.altitude.is_finite() || args.altitude > 1e9 {
        bail!("--altitude {} is not a finite number of metres up to 1e9", args.altitude);
    }
    let ext = args.out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("png") | Some("exr")) {
        bail!("--out {}: expected a .png or .exr file", args.out.display());
    }
    let (sun_zenith, sun_azimuth) = args.sun.angles(args.altitude)?;
    let atmosphere = args.atmosphere.load()?;
    let model = AtmosphereModel::new(&atmosphere)?;
    let request = precompute_request(&model, &args.quality, args.march_single_scattering, args.spectral)?;
    let ctx = context()?;
    let tables = precompute_with_progress(&ctx, &request)?;
    let camera = SkyCamera {
        altitude_m: args.altitude,
        look_zenith_deg: args.look_zenith,
        look_azimuth_deg: args.look_azimuth,
        fov_y_deg: args.fov,
        width: args.width,
        height: args.height,
        sun_direction: direction_from_zenith_azimuth(sun_zenith, sun_azimuth),
        ..SkyCamera::default()
    };
    let render =
        atmo_gpu::sky::RenderSettings { march_single_scattering: args.march_single_scattering, ..Default::default() };
    let image = render_sky(&ctx, &tables, &camera, &render)?;
    let colour = tables.colour();
    let pixels: Vec<Option<[f64; 3]>> = image.radiance.iter().map(|p| Some(colour.srgb_linear(p))).collect();
    let exposure = if ext.as_deref() == Some("exr") {
        write_exr(&pixels, args.width, args.height, &args.out)?;
        None
    } else {
        Some(crate::render::write_png(&pixels, args.width, args.height, &args.out)?)
    };
    let mut json = summary(&ctx, &tables);
    json["image"] = serde_json::json!(args.out);
    json["render_s"] = serde_json::json!(image.render_seconds);
    json["render_gpu_s"] = serde_json::json!(image.render_gpu_seconds);
    json["single_scattering"] = serde_json::json!(if args.march_single_scattering { "marched" } else { "tables" });
    json["exposure_per_cd_m2"] = serde_json::json!(exposure);
    json["sun"] = serde_json::json!({"zenith_deg": sun_zenith, "azimuth_deg": sun_azimuth});
    json["camera"] = serde_json::json!({"altitude_m": args.altitude, "look_zenith_deg": args.look_zenith,
        "look_azimuth_deg": args.look_azimuth, "fov_deg": args.fov, "width": args.width, "height": args.height});
    Ok(Rendered { json })
}

pub fn render(args: RenderArgs) -> Result<()> {
    let r = render_sky_picture(&args)?;
    println!("{}", serde_json::to_string_pretty(&r.json)?);
    Ok(())
}

/// Writes linear sRGB (Y in cd/m^2) as a 32-bit float OpenEXR file.
fn write_exr(pixels: &[Option<[f64; 3]>], width: u32, height: u32, path: &Path) -> Result<()> {
    let data: Vec<f32> = pixels.iter().flat_map(|p| p.unwrap_or_default().map(|v| v as f32)).collect();
    let img = image::Rgb32FImage::from_raw(width, height, data).context("image buffer size")?;
    img.save(path).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}
