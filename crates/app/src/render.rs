//! Pictures: the tone mapping every PNG of atmo uses, and an all-sky fisheye rendered on the
//! CPU from the reference tables (what `atmo` draws when there is no GPU).

use anyhow::{Context, Result};
use atmo_core::colour::{SpectralToColour, srgb_encode};
use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::reference::ReferenceSolution;
use image::{Rgb, RgbImage};
use std::path::Path;

/// What the picture shows.
#[derive(Debug, Clone, Copy)]
pub struct FisheyeView {
    /// Observer altitude above the ground, m.
    pub altitude_m: f64,
    /// Sun zenith angle, degrees.
    pub sun_zenith_deg: f64,
    /// Sun azimuth, degrees clockwise from north.
    pub sun_azimuth_deg: f64,
    /// Width and height of the square picture, pixels.
    pub size: u32,
}

/// The linear sRGB radiance (cd/m^2 scale) of every pixel of an upward equidistant fisheye
/// (zenith at the centre, the horizon on the circle, north up, east to the left as seen
/// from below); `None` outside the circle.
pub fn fisheye_luminance(solution: &ReferenceSolution, view: &FisheyeView) -> Vec<Option<[f64; 3]>> {
    let wavelengths: Vec<f64> = solution.media.iter().map(|m| m.wavelength_nm).collect();
    let colour = SpectralToColour::for_sky(&wavelengths);
    let sun = direction_from_zenith_azimuth(view.sun_zenith_deg, view.sun_azimuth_deg);
    let r = solution.radii().bottom_m + view.altitude_m;
    let half = view.size as f64 / 2.0;
    (0..view.size * view.size)
        .map(|i| {
            let (x, y) = ((i % view.size) as f64 + 0.5 - half, (i / view.size) as f64 + 0.5 - half);
            let rho = (x * x + y * y).sqrt() / half;
            if rho > 1.0 {
                return None;
            }
            let zenith = 90.0 * rho;
            let azimuth = (-x).atan2(-y).to_degrees(); // north up, east left
            let v = direction_from_zenith_azimuth(zenith, azimuth);
            Some(colour.srgb_linear(&solution.radiance_from_tables(r, v.z, sun.z, v.dot(sun))))
        })
        .collect()
}

/// Writes `pixels` as an 8-bit sRGB PNG: exposure maps the 95th percentile of luminance to
/// 1.5 (0.6 after tone mapping), then Reinhard's `L / (1 + L)` applied to the luminance
/// (colours keep their saturation) and the sRGB transfer function. Returns the exposure,
/// per cd/m^2.
pub fn write_png(pixels: &[Option<[f64; 3]>], width: u32, height: u32, path: &Path) -> Result<f64> {
    let mut luminances: Vec<f64> =
        pixels.iter().flatten().map(|p| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]).collect();
    luminances.sort_by(f64::total_cmp);
    let p95 = luminances.get(luminances.len() * 95 / 100).copied().unwrap_or(1.0).max(1e-9);
    let exposure = 1.5 / p95;
    let mut img = RgbImage::new(width, height);
    for (i, p) in pixels.iter().enumerate() {
        let rgb = match p {
            None => [0, 0, 0],
            Some(c) => {
                let luminance = exposure * (0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]).max(0.0);
                c.map(|v| (srgb_encode(v * exposure / (1.0 + luminance)) * 255.0).round() as u8)
            }
        };
        img.put_pixel(i as u32 % width, i as u32 / width, Rgb(rgb));
    }
    img.save(path).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(exposure)
}
