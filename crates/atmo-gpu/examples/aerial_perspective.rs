//! Aerial perspective and light shafts with atmo-gpu's public API: grey towers 1 to 40 km
//! away on the curved ground, seen from 300 m with a low sun behind them, each pixel's
//! point (a tower, the ground or the sky's end) handed to `aerial_perspective_points`,
//! which gives what the air adds and takes and the surface's sun and sky irradiance.
//! The towers' shadows on the air (found here on the CPU by sampling each view ray) make
//! the light shafts. Writes `aerial.png`.
//!
//! `cargo run --release -p atmo-gpu --example aerial_perspective`

use atmo_core::colour::{SpectralShape, SpectralToColour, srgb_encode};
use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::{Atmosphere, AtmosphereModel};
use atmo_gpu::sky::{PointQuery, RenderSettings, ShadowInterval, SkyCamera, aerial_perspective_points};
use atmo_gpu::{GpuContext, Quality, precompute};
use glam::DVec3;

/// A box `[min, max]` in the camera's frame, m: where a ray `o + t v` enters it (and the
/// entered face's normal).
fn hit_box(o: DVec3, v: DVec3, min: DVec3, max: DVec3) -> Option<(f64, DVec3)> {
    let (t1, t2) = ((min - o) / v, (max - o) / v);
    let (near, far) = (t1.min(t2), t1.max(t2));
    let t = near.max_element();
    (t > 0.0 && t < far.min_element()).then(|| {
        let axis = if t == near.x {
            DVec3::X
        } else if t == near.y {
            DVec3::Y
        } else {
            DVec3::Z
        };
        (t, -axis * v.dot(axis).signum())
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ctx = GpuContext::new()?;
    let atmosphere = Atmosphere::earth();
    let model = AtmosphereModel::new(&atmosphere)?;
    let tables = precompute(&ctx, &model, &Quality::Default.settings(), |_, _| {})?;
    let (altitude_m, radius_m) = (300.0, model.radii.bottom_m);
    let sun = direction_from_zenith_azimuth(84.0, 0.0);
    let camera = SkyCamera {
        altitude_m,
        look_zenith_deg: 87.0,
        look_azimuth_deg: 10.0,
        fov_y_deg: 30.0,
        width: 960,
        height: 400,
        sun_direction: sun,
        ..SkyCamera::default()
    };
    // Towers (north of the camera), standing on the curved ground: (east, north, half width, height), m.
    let towers: Vec<(DVec3, DVec3)> = [
        (-300.0, 1e3, 60.0, 250.0),
        (900.0, 3e3, 150.0, 500.0),
        (-2500.0, 8e3, 400.0, 900.0),
        (3e3, 15e3, 700.0, 1500.0),
        (-4e3, 40e3, 2e3, 3000.0),
    ]
    .iter()
    .map(|&(x, y, w, h)| {
        let base = -altitude_m - (x * x + y * y) / (2.0 * radius_m);
        (DVec3::new(x - w, y - w, base), DVec3::new(x + w, y + w, base + h))
    })
    .collect();
    let nearest =
        |o: DVec3, v: DVec3| towers.iter().filter_map(|b| hit_box(o, v, b.0, b.1)).min_by(|a, b| a.0.total_cmp(&b.0));
    let centre = DVec3::new(0.0, 0.0, radius_m + altitude_m);
    let mut queries = vec![];
    for y in 0..camera.height {
        for x in 0..camera.width {
            let v = camera.ray(x as f64 + 0.5, y as f64 + 0.5);
            // The ground (the planet's sphere) or a tower, else the sky (the atmosphere's end).
            let b = centre.dot(v);
            let disc = b * b - centre.length_squared() + radius_m * radius_m;
            let ground =
                (disc > 0.0 && b < 0.0).then(|| (-b - disc.sqrt(), (centre + v * (-b - disc.sqrt())).normalize()));
            let (distance_m, normal) = match (nearest(DVec3::ZERO, v), ground) {
                (Some(t), g) if g.is_none_or(|g| t.0 < g.0) => t,
                (_, Some(g)) => g,
                _ => (1e9, DVec3::Z),
            };
            // The part of the view ray in a tower's shadow, sampled every 1% of the way (to 60 km).
            let steps: Vec<f64> = (1..100).map(|k| k as f64 * 0.01 * distance_m.min(60e3)).collect();
            let dark: Vec<f64> = steps.into_iter().filter(|&t| nearest(v * t, sun).is_some()).collect();
            let shadow = match (dark.first(), dark.last()) {
                (Some(&a), Some(&b)) => ShadowInterval { start_m: a, end_m: b },
                _ => ShadowInterval::default(),
            };
            queries.push(PointQuery { view: v, distance_m, shadow, normal });
        }
    }
    let points = aerial_perspective_points(&ctx, &tables, altitude_m, sun, &queries, &RenderSettings::default())?;
    let colour = SpectralToColour::new(&atmosphere.wavelengths_nm, SpectralShape::SolarPowerLaw { exponent: -4.0 });
    let rgb: Vec<[f64; 3]> = points
        .iter()
        .zip(&queries)
        .map(|(p, q)| {
            // A tower's face in its own shadow, or facing away, sees the sky only.
            let lit = q.distance_m < 1e9 && nearest(q.view * q.distance_m + q.normal * 0.01, sun).is_none();
            let albedo = if q.normal == DVec3::Z || q.normal.z > 0.99 { 0.1 } else { 0.3 };
            let l: Vec<f64> = (0..3)
                .map(|c| {
                    let e = if lit { p.sun_irradiance[c] } else { 0.0 } + p.sky_irradiance[c];
                    let object = if q.distance_m < 1e9 { albedo / std::f64::consts::PI * e as f64 } else { 0.0 };
                    p.radiance[c] as f64 + p.transmittance[c] as f64 * object
                })
                .collect();
            colour.srgb_linear(&l)
        })
        .collect();
    let mut luminance: Vec<f64> = rgb.iter().map(|c| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]).collect();
    luminance.sort_by(f64::total_cmp);
    let exposure = 1.0 / luminance[luminance.len() * 95 / 100].max(1e-9);
    let mut png = image::RgbImage::new(camera.width, camera.height);
    for (pixel, c) in png.pixels_mut().zip(&rgb) {
        let l = exposure * (0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]).max(0.0);
        pixel.0 = c.map(|v| (srgb_encode(v * exposure / (1.0 + l)) * 255.0).round() as u8);
    }
    png.save("aerial.png")?;
    println!("aerial.png: {} points, precompute {:.1} s", queries.len(), tables.precompute_seconds());
    Ok(())
}
