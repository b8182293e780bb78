//! Renders the sky with atmo-gpu's public API: precompute the tables of the standard Earth,
//! render a sunset looking west, and write `sky.png` (Reinhard tone mapping on luminance).
//!
//! `cargo run --release -p atmo-gpu --example render_sky`

use atmo_core::colour::srgb_encode;
use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::{Atmosphere, AtmosphereModel};
use atmo_gpu::sky::{RenderSettings, SkyCamera, render_sky};
use atmo_gpu::{GpuContext, Quality, precompute};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ctx = GpuContext::new()?;
    let atmosphere = Atmosphere::earth();
    let model = AtmosphereModel::new(&atmosphere)?;
    let tables = precompute(&ctx, &model, &Quality::Default.settings(), |order, added| {
        eprintln!("order {order}: +{:.2}%", 100.0 * added);
    })?;
    let camera = SkyCamera {
        altitude_m: 2.0,
        look_zenith_deg: 80.0,
        look_azimuth_deg: 270.0,
        sun_direction: direction_from_zenith_azimuth(88.0, 270.0),
        ..SkyCamera::default()
    };
    let image = render_sky(&ctx, &tables, &camera, &RenderSettings::default())?;
    // Radiance per wavelength (W/(m^2 sr nm)) to linear sRGB, Y in cd/m^2.
    let colour = tables.colour();
    let rgb: Vec<[f64; 3]> = image.radiance.iter().map(|p| colour.srgb_linear(p)).collect();
    let mut luminance: Vec<f64> = rgb.iter().map(|c| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]).collect();
    luminance.sort_by(f64::total_cmp);
    let exposure = 1.5 / luminance[luminance.len() * 95 / 100].max(1e-9);
    let mut png = image::RgbImage::new(image.width, image.height);
    for (pixel, c) in png.pixels_mut().zip(&rgb) {
        let l = exposure * (0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]).max(0.0);
        pixel.0 = c.map(|v| (srgb_encode(v * exposure / (1.0 + l)) * 255.0).round() as u8);
    }
    png.save("sky.png")?;
    println!(
        "sky.png: {} orders, precompute {:.2} s, frame {:.1} ms, {:.1} MB of tables",
        tables.orders_used,
        tables.precompute_seconds(),
        1e3 * image.render_seconds,
        tables.byte_size() as f64 / 1e6
    );
    Ok(())
}
