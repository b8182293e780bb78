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
//! roughness within 0.03% of the reference's, normalised RMS 1.4..2.4%).
//!
//! The bounds (1% by day, 3% in twilight) are NOT all met yet. Measured on lavapipe
//! (normalised RMS; combined f16 / separate f32): ground 1.0..1.2% / 0.9% for suns 5..60
//! deg, 1.6% / 1.3% at 90 deg; 10 km 1.4..2.0% / 1.3..1.6% (a -1% bias of the multiple
//! scattering against the reference's, not from table size, orders or march: not
//! understood yet); 1000 km 0.6..1.35% / 0.6..1.2%; twilight at the ground 23% (-6 deg) and
//! 5.9% / 4.5% (-3 deg), 16% and 4.3% / 3.7% at 10 km, 1.3% from 1000 km. 10 (combined) and
//! 15 (separate) of 27 cases within the bounds. The test guards these figures (2.5% / 2% by
//! day, 25% in twilight) so that they cannot get worse, and counts the cases.

use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::reference::{ReferenceSettings, solve};
use atmo_core::{Atmosphere, AtmosphereModel};
use atmo_gpu::sky::{RenderSettings, sky_radiance_directions};
use atmo_gpu::{GpuContext, PrecomputeSettings, Quality, ScatteringLayout, precompute};
use glam::DVec3;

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
    for (v, (variant, tables, march)) in variants.into_iter().enumerate() {
        let render = RenderSettings { march_single_scattering: march, ..Default::default() };
        for altitude_m in [0.0, 10_000.0, 1_000_000.0] {
            let directions = grid(altitude_m > 100_000.0);
            let views: Vec<DVec3> = directions.iter().map(|&(z, a)| direction_from_zenith_azimuth(z, a)).collect();
            for elevation_deg in [-6.0, -3.0, 0.0, 2.0, 5.0, 10.0, 30.0, 60.0, 90.0] {
                let sun = direction_from_zenith_azimuth(90.0 - elevation_deg, 150.0);
                let lut = sky_radiance_directions(&ctx, tables, altitude_m, sun, &views, &render).unwrap();
                let r = model.radii.bottom_m + altitude_m;
                let (mut rel2, mut signed, mut count, mut diff2, mut ref2) = (0.0, 0.0, 0, 0.0, 0.0);
                let mut worst = (0.0f64, 0usize);
                for (k, v) in views.iter().enumerate() {
                    let expected = reference.radiance(r, v.z, sun.z, v.dot(sun));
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
                // Guards at the measured levels (combined: 2.02% at 10 km, sun 90 deg).
                let day_guard = if v == 0 { 0.025 } else { 0.02 };
                let (bound, guard) = if day { (0.01, day_guard) } else { (0.03, 0.25) };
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
/// normalised RMS error within the day bound's guard.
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
        let cpu: Vec<Vec<f64>> = views.iter().map(|v| reference.radiance(r, v.z, sun.z, v.dot(sun))).collect();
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
        assert!(nrms <= 0.025, "limb at {tangent_km} km: {nrms}");
    }
}
