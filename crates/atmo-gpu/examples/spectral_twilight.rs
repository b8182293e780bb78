//! The spectral wavelength mode: twilight (the sun 3 deg below the western horizon, looking
//! 45 deg up in the east) precomputed at 3 wavelengths and at 15 summed into colour, side by
//! side in `twilight.png` (left: 3 wavelengths, violet; right: spectral, blue with the pink
//! belt above the Earth's shadow). The same exposure for both.
//!
//! `cargo run --release -p atmo-gpu --example spectral_twilight`

use atmo_core::colour::srgb_encode;
use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::spectrum::spectral_wavelengths;
use atmo_core::{Atmosphere, AtmosphereModel};
use atmo_gpu::sky::{RenderSettings, SkyCamera, render_sky};
use atmo_gpu::{GpuContext, PrecomputeSettings, Quality, WavelengthMode, precompute};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ctx = GpuContext::new()?;
    let camera = SkyCamera {
        altitude_m: 2.0,
        look_zenith_deg: 45.0,
        look_azimuth_deg: 90.0,
        fov_y_deg: 90.0,
        width: 480,
        height: 360,
        sun_direction: direction_from_zenith_azimuth(93.0, 270.0),
        ..SkyCamera::default()
    };
    let rgb = (Atmosphere::earth(), Quality::Default.settings());
    let spectral = (
        Atmosphere { wavelengths_nm: spectral_wavelengths(15), ..Atmosphere::earth() },
        PrecomputeSettings { wavelength_mode: WavelengthMode::Spectral, ..Quality::Default.settings() },
    );
    let mut halves = Vec::new();
    for (atmosphere, settings) in [rgb, spectral] {
        let tables = precompute(&ctx, &AtmosphereModel::new(&atmosphere)?, &settings, |_, _| {})?;
        let image = render_sky(&ctx, &tables, &camera, &RenderSettings::default())?;
        let colour = tables.colour();
        halves.push(image.radiance.iter().map(|p| colour.srgb_linear(p)).collect::<Vec<[f64; 3]>>());
        println!("{} wavelengths: precompute {:.1} s", tables.wavelengths_nm.len(), tables.precompute_seconds());
    }
    // One exposure: the spectral half's mean luminance to 0.5, then Reinhard on luminance.
    let luminance = |c: &[f64; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    let exposure = 0.5 * halves[1].len() as f64 / halves[1].iter().map(luminance).sum::<f64>();
    let (w, h) = (camera.width, camera.height);
    let mut png = image::RgbImage::new(2 * w, h);
    for (k, half) in halves.iter().enumerate() {
        for (i, c) in half.iter().enumerate() {
            let l = exposure * luminance(c).max(0.0);
            let pixel = c.map(|v| (srgb_encode(v * exposure / (1.0 + l)) * 255.0).round() as u8);
            png.put_pixel(k as u32 * w + i as u32 % w, i as u32 / w, image::Rgb(pixel));
        }
    }
    png.save("twilight.png")?;
    println!("twilight.png: left 3 wavelengths, right 15 summed into colour");
    Ok(())
}
