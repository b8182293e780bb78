//! `--method lut` against `--method reference`: the GPU tables at the default preset, read
//! as a renderer reads them, against the CPU orders-of-scattering solver (the settings of
//! `atmo sky --method reference`), over a 9 x 9 grid of directions for suns from 6 deg below
//! the horizon to the zenith, for observers at 0 m, 10 km (the sky hemisphere) and 1000 km
//! (the planet below).
//!
//! Printed per case: the normalised RMS error `||lut - ref|| / ||ref||` over directions and
//! wavelengths, the RMS of the relative errors, their mean and the worst direction, for the
//! default preset's combined f16 tables (what a renderer reads), the separate f32 tables,
//! and the separate tables with single scattering marched per ray. The default preset's
//! GPU memory is checked against the 10 MB, and the limb seen from 1000 km for
//! blocks (rings of directions at tangent altitudes 2..40 km against the reference: measured
//! roughness within 0.03% of the reference's, normalised RMS 0.41..0.63%).
//!
//! The bounds (1% by day, 3% in twilight) hold in all 27 cases for each variant.
//! Measured on lavapipe at the default preset (single scattering 16 x 128 x 64 x 8 in 50
//! steps summed by Simpson's rule, orders 2+ 16 x 64 x 64 x 4 with 16 x 32 density
//! directions graded towards the horizon, epsilon 8e-2 with the orders' geometric tail: 3
//! orders; normalised RMS, combined f16 / separate f32 / single scattering marched) against
//! `ReferenceSettings::fast` (which agrees with the path tracer in twilight): by day (5..90
//! deg) 0.36..0.49% / 0.14..0.40% / 0.14..0.40% at the ground, 0.18..0.42% / 0.17..0.27% /
//! 0.21..0.26% at 10 km, 0.13..0.65% / 0.13..0.54% / 0.14..0.47% from 1000 km; in twilight
//! (-6..2 deg) at most 2.52% / 2.37% / 0.99%. With epsilon 3e-2 (4 orders): by day
//! 0.25..0.40% / 0.20..0.39% / 0.21..0.39% at the ground, 0.18..0.35% / 0.17..0.38% /
//! 0.19..0.35% at 10 km, 0.08..0.55% / 0.07..0.45% / 0.06..0.37% from 1000 km; in twilight
//! at most 2.54% / 2.40% / 0.93%. With Bruneton's 32 x 128 x 32 x 8 single
//! scattering (trapezoid rule) and 16 x 64 x 32 x 8 orders 2+: -6 deg at the ground 11.8% /
//! 12.1% / 4.1%, the noon sky 1.21%, 24 / 24 / 25 of 27 cases. The test asserts the
//! issue's bounds.

// Channel loops index the GPU result and the reference alike.
#![allow(clippy::needless_range_loop)]

use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::reference::{ReferenceSettings, solve};
use atmo_core::{Atmosphere, AtmosphereModel};
use atmo_gpu::sky::{RenderSettings, sky_radiance_directions};
use atmo_gpu::{GpuContext, PrecomputeSettings, Quality, ScatteringLayout, precompute};
use glam::DVec3;
use rayon::prelude::*;

/// 9 x 9 directions: zenith angles 5..85 deg (sky) or 95..175 deg (ground), azimuths 0..320.
fn grid(down: bool) -> Vec<(f64, f64)> {
    let mut v = vec![];
    for i in 0..9 {
        let z = 5.0 + 10.0 * i as f64;
        for j in 0..9 {
            v.push((if down { 180.0 - z } else { z }, 40.0 * j as f64));
        }
    }
    v
}

#[test]
fn lut_against_the_reference_over_the_sky_for_suns_from_twilight_to_noon() {
    let Some(ctx) = GpuContext::for_tests() else { return };
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let settings = Quality::Default.settings();
    let combined = precompute(&ctx, &model, &settings, |_, _| {}).unwrap();
    // The default preset's GPU memory: the 10 MB.
    assert!(combined.byte_size() <= 10_000_000, "{} bytes", combined.byte_size());
    let separate_settings = PrecomputeSettings { layout: ScatteringLayout::Separate, ..settings };
    let separate = precompute(&ctx, &model, &separate_settings, |_, _| {}).unwrap();
    let reference = solve(&model, &ReferenceSettings::fast(), |_, _| {});
    let n = model.channels.len();
    let mut failures = vec![];
    let (mut within, mut cases) = ([0usize; 3], [0usize; 3]);
    let variants =
        [("combined f16", &combined, false), ("separate f32", &separate, false), ("marched", &separate, true)];
    // The observers, the suns, and the reference's radiance of each case (the same for every
    // variant: evaluated once, the views in parallel).
    let altitudes_m = [0.0, 10_000.0, 1_000_000.0];
    let elevations_deg = [-6.0, -3.0, 0.0, 2.0, 5.0, 10.0, 30.0, 60.0, 90.0];
    let sun_at = |elevation_deg: f64| direction_from_zenith_azimuth(90.0 - elevation_deg, 150.0);
    let views_from = |altitude_m: f64| -> (Vec<(f64, f64)>, Vec<DVec3>) {
        let directions = grid(altitude_m > 100_000.0);
        let views = directions.iter().map(|&(z, a)| direction_from_zenith_azimuth(z, a)).collect();
        (directions, views)
    };
    let expected_sky: Vec<Vec<Vec<Vec<f64>>>> = altitudes_m
        .iter()
        .map(|&altitude_m| {
            let r = model.radii.bottom_m + altitude_m;
            let views = views_from(altitude_m).1;
            elevations_deg
                .iter()
                .map(|&elevation_deg| {
                    let sun = sun_at(elevation_deg);
                    views.par_iter().map(|v| reference.radiance(r, v.z, sun.z, v.dot(sun))).collect()
                })
                .collect()
        })
        .collect();
    for (v, (variant, tables, march)) in variants.into_iter().enumerate() {
        let render = RenderSettings { march_single_scattering: march, ..Default::default() };
        for (a, &altitude_m) in altitudes_m.iter().enumerate() {
            let (directions, views) = views_from(altitude_m);
            for (e, &elevation_deg) in elevations_deg.iter().enumerate() {
                let sun = sun_at(elevation_deg);
                let lut = sky_radiance_directions(&ctx, tables, altitude_m, sun, &views, &render).unwrap();
                let (mut rel2, mut signed, mut count, mut diff2, mut ref2) = (0.0, 0.0, 0, 0.0, 0.0);
                let mut worst = (0.0f64, 0usize);
                for k in 0..views.len() {
                    let expected = &expected_sky[a][e][k];
                    for c in 0..n {
                        let got = lut[k][c] as f64;
                        assert!(got.is_finite() && got >= 0.0, "radiance {got} at {:?}", directions[k]);
                        let d = got - expected[c];
                        diff2 += d * d;
                        ref2 += expected[c] * expected[c];
                        if expected[c] > 0.0 {
                            let e = d / expected[c];
                            signed += e;
                            rel2 += e * e;
                            count += 1;
                            if e.abs() > worst.0 {
                                worst = (e.abs(), k);
                            }
                        }
                    }
                }
                let nrms = (diff2 / ref2.max(f64::MIN_POSITIVE)).sqrt();
                let day = elevation_deg >= 5.0;
                // The bounds, asserted (measured at most 0.55% by day, 2.53% in twilight).
                let (bound, guard) = if day { (0.01, 0.01) } else { (0.03, 0.03) };
                let (z, a) = directions[worst.1];
                eprintln!(
                    "{variant:12} {altitude_m} m, sun {elevation_deg:+} deg: normalised RMS {:.2}% (issue {:.0}%), RMS of relative errors {:.2}% (mean {:+.2}%), worst {:.1}% at zenith {z} azimuth {a}",
                    100.0 * nrms,
                    100.0 * bound,
                    100.0 * (rel2 / count.max(1) as f64).sqrt(),
                    100.0 * signed / count.max(1) as f64,
                    100.0 * worst.0
                );
                cases[v] += 1;
                within[v] += usize::from(nrms <= bound);
                if nrms > guard {
                    failures.push(format!("{variant} {altitude_m} m, sun {elevation_deg} deg: {:.2}%", 100.0 * nrms));
                }
            }
        }
    }
    limb_rings_from_space_have_no_blocks(&ctx, &model, &combined, &reference);
    objects_crossing_the_horizon_show_no_seam(&ctx, &combined);
    let points = AerialCase::all(&model, &reference);
    aerial_perspective_against_the_reference(&ctx, &combined, &RenderSettings::default(), &points);
    let marched = RenderSettings { march_single_scattering: true, ..Default::default() };
    aerial_perspective_against_the_reference(&ctx, &separate, &marched, &points);
    for (v, (variant, _, _)) in variants.iter().enumerate() {
        eprintln!("{variant}: {} of {} cases within the issue's bounds", within[v], cases[v]);
    }
    assert!(failures.is_empty(), "normalised RMS above the guard: {failures:?}");
}

/// The limb seen from 1000 km: rings of directions at tangent altitudes 2..40 km all around
/// the view (every 5 deg of azimuth), the sun 60 deg up. Blocks (Bruneton's low `nu` /
/// `mu_s` resolution seen from space) would show as steps along a ring that the reference
/// does not have: the ring's roughness (largest relative second difference between
/// neighbouring directions) must stay within the reference's plus 1%, and the ring's
/// normalised RMS error within the day bound, 1% (measured 0.41..0.63%).
fn limb_rings_from_space_have_no_blocks(
    ctx: &GpuContext,
    model: &AtmosphereModel,
    tables: &atmo_gpu::AtmosphereTables,
    reference: &atmo_core::reference::ReferenceSolution,
) {
    let altitude_m = 1_000_000.0;
    let r = model.radii.bottom_m + altitude_m;
    let sun = direction_from_zenith_azimuth(30.0, 150.0);
    let n = model.channels.len();
    for tangent_km in [2.0, 5.0, 10.0, 20.0, 30.0, 40.0] {
        let zenith = 180.0 - ((model.radii.bottom_m + tangent_km * 1000.0) / r).asin().to_degrees();
        let views: Vec<DVec3> = (0..72).map(|k| direction_from_zenith_azimuth(zenith, 5.0 * k as f64)).collect();
        let lut = sky_radiance_directions(ctx, tables, altitude_m, sun, &views, &RenderSettings::default()).unwrap();
        let cpu: Vec<Vec<f64>> = views.par_iter().map(|v| reference.radiance(r, v.z, sun.z, v.dot(sun))).collect();
        let roughness = |value: &dyn Fn(usize) -> f64| {
            (0..72)
                .map(|k| {
                    let (a, b, c) = (value((k + 71) % 72), value(k), value((k + 1) % 72));
                    if b > 0.0 { (a - 2.0 * b + c).abs() / b } else { 0.0 }
                })
                .fold(0.0f64, f64::max)
        };
        let (mut diff2, mut ref2, mut worst_extra) = (0.0, 0.0, 0.0f64);
        for c in 0..n {
            let gpu_rough = roughness(&|k| lut[k][c] as f64);
            let cpu_rough = roughness(&|k| cpu[k][c]);
            worst_extra = worst_extra.max(gpu_rough - cpu_rough);
            for k in 0..72 {
                diff2 += (lut[k][c] as f64 - cpu[k][c]).powi(2);
                ref2 += cpu[k][c].powi(2);
            }
        }
        let nrms = (diff2 / ref2).sqrt();
        eprintln!(
            "limb from 1000 km, tangent altitude {tangent_km} km: normalised RMS {:.2}%, roughness beyond the reference's {:.2}%",
            100.0 * nrms,
            100.0 * worst_extra
        );
        assert!(worst_extra <= 0.01, "blocks along the limb at {tangent_km} km: {worst_extra}");
        assert!(nrms <= 0.01, "limb at {tangent_km} km: {nrms}");
    }
}

/// A grey object (albedo 0.2, lit by the render module's sun and sky irradiance) seen through
/// the render module's aerial perspective as the view sweeps across the horizon line in steps
/// of 0.01 deg (a fifth of a pixel of a 60 deg, 1280 px view), from 2 m, 300 m and 10 km, for
/// objects 2, 20 and 200 km away, the sun 40 and 3 deg up, in the directions where the
/// ground does not hide it: no change above the 2% between neighbours (measured up
/// to 0.93% at the default preset; without the horizon band of `aerial_perspective.wgsl`
/// 6.8%, and 21% on the CPU twin's small tables).
fn objects_crossing_the_horizon_show_no_seam(ctx: &GpuContext, tables: &atmo_gpu::AtmosphereTables) {
    use atmo_core::geometry::{Radii, distance_to_bottom_boundary, horizon_mu, ray_intersects_ground};
    use atmo_gpu::sky::{PointQuery, ShadowInterval, aerial_perspective_points};
    let radii = Radii { bottom_m: tables.atmosphere.radii[0] as f64, top_m: tables.atmosphere.radii[1] as f64 };
    let n = tables.atmosphere.counts[3] as usize;
    let mut worst = 0.0f64;
    for altitude_m in [2.0, 300.0, 10_000.0] {
        let r = radii.bottom_m + altitude_m;
        let horizon_deg = 90.0 + horizon_mu(&radii, r).asin().abs().to_degrees();
        for sun_elevation in [40.0, 3.0] {
            let sun = direction_from_zenith_azimuth(90.0 - sun_elevation, 180.0);
            for distance_m in [2e3, 2e4, 2e5] {
                // The sweep, where the ground does not hide the object, and leaving out rays
                // that pass the ground within a metre before the object (which of them
                // meet it depends on f32 rounding).
                let views: Vec<DVec3> = (-100..=100)
                    .map(|k| direction_from_zenith_azimuth(horizon_deg + 0.01 * k as f64, 90.0))
                    .filter(|v| {
                        let tangent_altitude = r * (1.0 - v.z * v.z).sqrt() - radii.bottom_m;
                        let tangent_distance = -r * v.z;
                        let grazing = tangent_distance > 0.0 && tangent_distance < distance_m && tangent_altitude < 1.0;
                        !grazing
                            && (!ray_intersects_ground(&radii, r, v.z)
                                || distance_to_bottom_boundary(&radii, r, v.z) >= distance_m)
                    })
                    .collect();
                let queries: Vec<PointQuery> = views
                    .iter()
                    .map(|&view| PointQuery { view, distance_m, shadow: ShadowInterval::default(), normal: DVec3::Z })
                    .collect();
                let points =
                    aerial_perspective_points(ctx, tables, altitude_m, sun, &queries, &RenderSettings::default())
                        .unwrap();
                let seen: Vec<Vec<f64>> = points
                    .iter()
                    .map(|p| {
                        (0..n)
                            .map(|c| {
                                let object =
                                    0.2 / std::f64::consts::PI * (p.sun_irradiance[c] + p.sky_irradiance[c]) as f64;
                                p.radiance[c] as f64 + p.transmittance[c] as f64 * object
                            })
                            .collect()
                    })
                    .collect();
                let mut largest = 0.0f64;
                for k in 1..seen.len() {
                    for c in 0..n {
                        largest = largest.max((seen[k][c] / seen[k - 1][c] - 1.0).abs());
                    }
                }
                eprintln!(
                    "object {distance_m} m away from {altitude_m} m, sun {sun_elevation} deg: {} directions, largest change between neighbours {:.2}%",
                    seen.len(),
                    100.0 * largest
                );
                worst = worst.max(largest);
            }
        }
    }
    assert!(worst <= 0.02, "an object crossing the horizon jumps by {:.2}%", 100.0 * worst);
}

/// The render module's aerial perspective at the default preset against the reference's
/// (`ReferenceSolution::radiance_to_point`: single scattering marched on the segment, orders
/// 2+ from the incident light, transmittance marched): what the camera sees of a point as
/// bright as the sky behind it (`L + T L_sky`), per wavelength, for points 1..100 km away
/// from 2 m and 10 km, in and out of an obstacle's shadow ([`AerialCase::all`]). The
/// tables' difference `S(x) - T S(p)` is as good as the tables: it carries their error, a
/// larger part of a short segment's light; transmittance within 7.6e-4 (the render march's
/// 50 steps against the reference's 400). Guarded at 4.5% and 1.5e-3 (the figures measured
/// are at the assertion).
fn aerial_perspective_against_the_reference(
    ctx: &GpuContext,
    tables: &atmo_gpu::AtmosphereTables,
    render: &RenderSettings,
    cases: &[AerialCase],
) {
    use atmo_gpu::sky::aerial_perspective_points;
    for AerialCase { altitude_m, sun_elevation, sun, queries, expected } in cases {
        let (altitude_m, sun_elevation, sun) = (*altitude_m, *sun_elevation, *sun);
        let gpu = aerial_perspective_points(ctx, tables, altitude_m, sun, queries, render).unwrap();
        let (mut worst, mut worst_t, mut sum2, mut count, mut worst_shadow) = (0.0f64, 0.0f64, 0.0, 0, 0.0f64);
        for ((q, g), (expected, sky)) in queries.iter().zip(&gpu).zip(expected) {
            for c in 0..sky.len() {
                let seen_ref = expected.radiance[c] + expected.transmittance[c] * sky[c];
                let seen_gpu = g.radiance[c] as f64 + g.transmittance[c] as f64 * sky[c];
                let e = (seen_gpu - seen_ref) / seen_ref;
                worst = worst.max(e.abs());
                sum2 += e * e;
                count += 1;
                worst_t = worst_t.max((g.transmittance[c] as f64 - expected.transmittance[c]).abs());
                if q.shadow.end_m > q.shadow.start_m {
                    // The shadowed segment keeps the sky's light: compare what is left.
                    let left = (g.radiance[c] as f64 - expected.radiance[c]).abs() / seen_ref;
                    worst_shadow = worst_shadow.max(left);
                }
            }
        }
        let rms = (sum2 / count as f64).sqrt();
        eprintln!(
            "aerial perspective{} from {altitude_m} m, sun {sun_elevation} deg: seen radiance RMS {:.2}%, worst {:.2}% (shadowed {:.2}%), transmittance worst {:.1e}",
            if render.march_single_scattering { " (single scattering marched)" } else { "" },
            100.0 * rms,
            100.0 * worst,
            100.0 * worst_shadow,
            worst_t
        );
        // Guarded at 4.5%: at worst 3.85% from 2 m and 4.26% from 10 km (shadowed points, sun
        // 5 deg; 4.04% with single scattering marched) with the default preset's layouts
        // (16 x 128 x 64 x 8 single scattering, 16 x 64 x 64 x 4 orders 2+), 2.6% (2.2%) with
        // the former 32 x 128 x 32 x 8 and 16 x 64 x 32 x 8: the same memory and time, their
        // texels moved to the sun's, which took twilight from 11.8% to 2.5% at -6 deg.
        assert!(worst <= 0.045 && worst_t <= 1.5e-3, "aerial perspective: worst {worst}, transmittance {worst_t}");
    }
}

/// The points of [`aerial_perspective_against_the_reference`] seen from one observer under
/// one sun, with the reference's answer for each: the radiance and transmittance between the
/// camera and the point, and the sky's radiance behind it.
struct AerialCase {
    altitude_m: f64,
    sun_elevation: f64,
    sun: DVec3,
    queries: Vec<atmo_gpu::sky::PointQuery>,
    expected: Vec<(atmo_core::reference::aerial::PointRadiance, Vec<f64>)>,
}

impl AerialCase {
    /// Points 1..100 km away from 2 m and 10 km, in and out of an obstacle's shadow, suns
    /// 40 and 5 deg up; the reference evaluated once for every variant (in parallel).
    fn all(model: &AtmosphereModel, reference: &atmo_core::reference::ReferenceSolution) -> Vec<AerialCase> {
        use atmo_gpu::sky::{PointQuery, ShadowInterval};
        let mut cases = vec![];
        for altitude_m in [2.0, 10_000.0] {
            let r = model.radii.bottom_m + altitude_m;
            for sun_elevation in [40.0, 5.0] {
                let sun = direction_from_zenith_azimuth(90.0 - sun_elevation, 150.0);
                let mut queries = vec![];
                for zenith in [45.0, 80.0, 89.5, 95.0, 120.0] {
                    for azimuth in [0.0, 90.0, 150.0, 270.0] {
                        for distance_m in [1e3, 1e4, 1e5] {
                            for shadow in
                                [ShadowInterval::default(), ShadowInterval::before_point(distance_m, 0.5 * distance_m)]
                            {
                                let view = direction_from_zenith_azimuth(zenith, azimuth);
                                queries.push(PointQuery { view, distance_m, shadow, normal: DVec3::Z });
                            }
                        }
                    }
                }
                let expected = queries
                    .par_iter()
                    .map(|q| {
                        let (mu, mu_s, nu) = (q.view.z, sun.z, q.view.dot(sun));
                        (
                            reference.radiance_to_point(r, mu, mu_s, nu, q.distance_m, q.shadow),
                            reference.radiance(r, mu.abs(), mu_s, nu),
                        )
                    })
                    .collect();
                cases.push(AerialCase { altitude_m, sun_elevation, sun, queries, expected });
            }
        }
        cases
    }
}
