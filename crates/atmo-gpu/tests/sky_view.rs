//! The sky pass drawn from a per-frame sky-view table against the same pass evaluated per
//! pixel (the default `RenderSettings::sky_view` against `None`): what the table's
//! resolution costs, per pixel, for a noon sky, a sunset, a view from 10 km and the limb
//! from 1000 km.
//!
//! Measured on lavapipe (fast preset, 192 x 128 table, 320 x 180 pixels, the sun's disc
//! left out): normalised RMS difference 0.07% / 0.11% / 0.15% / 0.27%; 99% of the pixels
//! within 0.34% / 0.26% / 0.35% / 2.7% (the limb from space, a band under a degree wide);
//! the worst pixels, next to the sun or on the limb, 0.9% / 2.5% / 13% / 106%. Guarded
//! here: normalised RMS <= 0.5%, the 99th percentile <= 0.5% (ground, 10 km) and <= 3%
//! (space).

use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::reference::medium::Medium;
use atmo_core::reference::transmittance::transmittance_to_top;
use atmo_core::sun_disc::sun_disc_radiance_above_atmosphere;
use atmo_core::{Atmosphere, AtmosphereModel};
use atmo_gpu::sky::{RenderSettings, SkyCamera, render_sky};
use atmo_gpu::{GpuContext, Quality, precompute};

mod common;
use common::{CONVERGED_MARCH, converged_transmittance_table};

#[test]
fn the_sky_view_table_frame_matches_the_per_pixel_frame() {
    let Some(ctx) = GpuContext::for_tests() else { return };
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let tables = precompute(&ctx, &model, &Quality::Fast.settings(), |_, _| {}).unwrap();
    let cases = [
        ("noon", 2.0, 30.0, 60.0, 0.005),
        ("sunset", 2.0, 89.0, 80.0, 0.005),
        ("10 km", 10_000.0, 60.0, 85.0, 0.005),
        ("1000 km", 1e6, 60.0, 110.0, 0.03),
    ];
    for (name, altitude_m, sun_zenith, look_zenith, p99_bound) in cases {
        let camera = SkyCamera {
            altitude_m,
            look_zenith_deg: look_zenith,
            width: 320,
            height: 180,
            sun_direction: direction_from_zenith_azimuth(sun_zenith, 180.0),
            // No disc: both passes draw it the same way, and its radiance would swamp the sky's.
            sun_angular_radius_rad: 0.0,
            ..Default::default()
        };
        let table = render_sky(&ctx, &tables, &camera, &RenderSettings::default()).unwrap();
        let per_pixel =
            render_sky(&ctx, &tables, &camera, &RenderSettings { sky_view: None, ..Default::default() }).unwrap();
        let n = model.channels.len();
        let (mut d2, mut r2, mut errors) = (0.0, 0.0, vec![]);
        for (a, b) in table.radiance.iter().zip(&per_pixel.radiance) {
            let mut e: f64 = 0.0;
            for c in 0..n {
                let (a, b) = (a[c] as f64, b[c] as f64);
                assert!(a.is_finite() && a >= 0.0, "{name}: radiance {a}");
                d2 += (a - b).powi(2);
                r2 += b * b;
                if b > 0.0 {
                    e = e.max((a - b).abs() / b);
                }
            }
            errors.push(e);
        }
        errors.sort_by(f64::total_cmp);
        let nrms = (d2 / r2).sqrt();
        let p99 = errors[errors.len() * 99 / 100];
        eprintln!(
            "{name}: normalised RMS {:.3}%, 99% of pixels within {:.2}%, worst {:.1}%",
            100.0 * nrms,
            100.0 * p99,
            100.0 * errors.last().unwrap()
        );
        assert!(nrms <= 0.005, "{name}: normalised RMS {nrms}");
        assert!(p99 <= p99_bound, "{name}: 99th percentile {p99}");
    }
}

/// The sun's disc of the sky-view pass (the transmittance from a quadratic fit of ln T in
/// elevation across the disc, made once a frame; drawn over the pixels of
/// `sun_disc_pixels` only) against the per-pixel disc (transmittance read per pixel), for
/// suns 30 deg, 2 deg and 0.5 deg up filling a 2 deg view (where the transmittance changes
/// most across the disc), and in a 20 deg view at its centre, near a corner, and cut by
/// the image's top and right edges. Measured: within 1.2e-4 / 1.7e-3 / 2.4e-3 per pixel
/// (1.2e-4 in the wide view); guarded at 5e-3.
///
/// And the per-pixel disc against its CPU twin (`atmo_core::sun_disc`, times the
/// transmittance read from the CPU's table of the same layout): measured 4.3e-5 / 3.1e-4 /
/// 3.4e-3 (the sun 30 / 2 / 0.5 deg up; the wide view within 3.6e-5), guarded at 1e-3 and,
/// half a degree up, 5e-3. The transmittance marched on the spot instead: 3.0e-4 / 5.8e-3 /
/// 2.5e-2, what the default 256 x 64 table's read in `T` costs near the horizon (printed).
#[test]
fn the_sky_view_sun_disc_matches_the_per_pixel_disc() {
    let Some(ctx) = GpuContext::for_tests() else { return };
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let tables = precompute(&ctx, &model, &Quality::Fast.settings(), |_, _| {}).unwrap();
    let media = Medium::from_model(&model);
    // The CPU's transmittance table of the GPU's layout (the tables tests hold the two
    // within 1e-3 texel by texel), read by the CPU's twin of the shader's read.
    let cpu_table = converged_transmittance_table(&model);
    let r = model.radii.bottom_m + 2.0;
    // Sun zenith; the view's zenith, azimuth and height (deg); pixels; the least disc pixels.
    let cases = [
        (60.0, 60.0, 180.0, 2.0, (200, 200), 1000),
        (88.0, 88.0, 180.0, 2.0, (200, 200), 1000),
        (89.5, 89.5, 180.0, 2.0, (200, 200), 1000),
        (60.0, 60.0, 180.0, 20.0, (640, 360), 50),
        (60.0, 51.5, 164.0, 20.0, (640, 360), 50),
        (60.0, 70.0, 180.0, 20.0, (640, 360), 20),
        (60.0, 50.0, 160.0, 20.0, (640, 360), 20),
    ];
    for (sun_zenith, look_zenith_deg, look_azimuth_deg, fov_y_deg, (width, height), least) in cases {
        let camera = SkyCamera {
            altitude_m: 2.0,
            look_zenith_deg,
            look_azimuth_deg,
            fov_y_deg,
            width,
            height,
            sun_direction: direction_from_zenith_azimuth(sun_zenith, 180.0),
            ..Default::default()
        };
        let table = render_sky(&ctx, &tables, &camera, &RenderSettings::default()).unwrap();
        let per_pixel =
            render_sky(&ctx, &tables, &camera, &RenderSettings { sky_view: None, ..Default::default() }).unwrap();
        let (mut worst, mut disc, mut sum_a, mut sum_b) = (0.0f64, 0, 0.0, 0.0);
        let (mut worst_twin, mut worst_marched) = (0.0f64, 0.0f64);
        let sun = camera.sun_direction;
        let alpha = camera.sun_angular_radius_rad;
        for (k, (a, b)) in table.radiance.iter().zip(&per_pixel.radiance).enumerate() {
            // Disc pixels, a 2% margin from its edge.
            let (x, y) = ((k as u32 % camera.width) as f64 + 0.5, (k as u32 / camera.width) as f64 + 0.5);
            let ray = camera.ray(x, y);
            if ray.cross(sun).length() > 0.98 * alpha.sin() || ray.dot(sun) <= 0.0 {
                continue;
            }
            disc += 1;
            // The CPU twin of the per-pixel disc: above the atmosphere, darkened towards
            // the limb, times the transmittance read from the CPU's table (the sky behind
            // it is about 1e-5 of the disc); and the same with the transmittance marched
            // on the spot, which the table's read departs from near the horizon.
            let x_disc = ray.cross(sun).length().asin() / alpha;
            for (c, m) in media.iter().enumerate() {
                worst = worst.max(((a[c] - b[c]) / b[c]).abs() as f64);
                sum_a += a[c] as f64;
                sum_b += b[c] as f64;
                let disc = sun_disc_radiance_above_atmosphere(m.solar_irradiance, x_disc, alpha);
                let twin = disc * cpu_table.to_top(c, r, ray.z);
                worst_twin = worst_twin.max((b[c] as f64 / twin - 1.0).abs());
                let marched = disc * transmittance_to_top(m, r, ray.z, &CONVERGED_MARCH);
                worst_marched = worst_marched.max((b[c] as f64 / marched - 1.0).abs());
            }
        }
        eprintln!(
            "sun at {sun_zenith} deg: {disc} disc pixels, largest relative difference {worst:.2e}, total {:.2e}; \
             the per-pixel disc against its CPU twin {worst_twin:.2e} (the transmittance marched: {worst_marched:.2e})",
            sum_a / sum_b - 1.0
        );
        assert!(disc >= least, "the disc in the view: {disc} pixels");
        assert!(worst <= 5e-3, "sun at {sun_zenith}: {worst:.2e}");
        // Half a degree up the transmittance is 1e-4..1e-2 (440..680 nm) and its read
        // between texels is ill-conditioned: the tables' 1e-3 per texel grows there.
        let twin_bound = if sun_zenith < 89.0 { 1e-3 } else { 5e-3 };
        assert!(worst_twin <= twin_bound, "sun at {sun_zenith}, against the CPU twin: {worst_twin:.2e}");
    }
}
