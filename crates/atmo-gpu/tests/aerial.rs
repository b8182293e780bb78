//! The render module's aerial perspective (`radiance_to_point`, light shafts) and surface
//! irradiance (`surface_irradiance_at_point`) against their CPU twins in
//! `atmo_core::reference::aerial`, reading the same tables (the GPU's, read back), in both
//! layouts and with single scattering marched.

// Channel loops index the GPU result and the CPU twin alike.
#![allow(clippy::needless_range_loop)]

use atmo_core::geometry::{atmosphere_segment, horizon_mu, move_to_atmosphere_entry};
use atmo_core::parameterisation::{IrradianceTableSize, ScatteringTableSize};
use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::reference::aerial::{PointRadiance, ShadowInterval};
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::solver::{ReferenceSettings, ReferenceSolution, solve};
use atmo_core::reference::table::Table4;
use atmo_core::{Atmosphere, AtmosphereModel};
use atmo_gpu::precompute::GpuTable;
use atmo_gpu::sky::{PointQuery, RenderSettings, aerial_perspective_points};
use atmo_gpu::{AtmosphereTables, GpuContext, Precision, PrecomputeSettings, ScatteringLayout, precompute};
use glam::DVec3;

mod common;
use common::ulp;

const SIZE: ScatteringTableSize = ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 };
const IRRADIANCE: IrradianceTableSize = IrradianceTableSize { width: 32, height: 8 };

/// Small tables on the GPU in `layout`, and a CPU solution of the same sizes with the GPU's
/// tables in it (and, for the combined layout, the GPU's combined and Mie colour tables).
fn tables(
    ctx: &GpuContext,
    model: &AtmosphereModel,
    layout: ScatteringLayout,
) -> (AtmosphereTables, ReferenceSolution, Option<(Table4, Table4)>) {
    let n = model.channels.len();
    let mut twin = solve(
        model,
        &ReferenceSettings {
            scattering_size: SIZE,
            multiple_scattering_size: SIZE,
            irradiance_size: IRRADIANCE,
            density_directions: [8, 16],
            irradiance_directions: [8, 16],
            max_orders: 2,
            ..ReferenceSettings::default()
        },
        |_, _| {},
    );
    let settings = PrecomputeSettings {
        scattering_size: SIZE,
        multiple_scattering_size: SIZE,
        mie_colour_size: ScatteringTableSize { r: 4, mu: 16, mu_s: 8, nu: 2 },
        irradiance_size: IRRADIANCE,
        density_directions: [8, 16],
        irradiance_directions: [8, 16],
        combined_precision: Precision::F16,
        layout,
        ..PrecomputeSettings::default()
    };
    let gpu = precompute(ctx, model, &settings, |_, _| {}).unwrap();
    twin.transmittance.table = gpu.transmittance.to_table2(ctx, n).unwrap();
    twin.direct_irradiance = gpu.direct_irradiance.to_table2(ctx, n).unwrap();
    twin.indirect_irradiance = gpu.indirect_irradiance.to_table2(ctx, n).unwrap();
    let read = |t: &GpuTable, s: ScatteringTableSize, channels: usize, scale: f64| {
        let mut cpu = t.to_table4(ctx, s, channels).unwrap();
        cpu.data.iter_mut().for_each(|v| *v /= scale);
        cpu
    };
    let combined = match layout {
        ScatteringLayout::Combined => {
            let scale = gpu.combined_scale as f64;
            Some((
                read(gpu.combined_scattering.as_ref().unwrap(), SIZE, 4, scale),
                read(gpu.mie_colour.as_ref().unwrap(), settings.mie_colour_size, n, scale),
            ))
        }
        ScatteringLayout::Separate => {
            twin.single_rayleigh = read(gpu.single_rayleigh.as_ref().unwrap(), SIZE, n, 1.0);
            twin.single_mie = Some(read(gpu.single_mie.as_ref().unwrap(), SIZE, n, 1.0));
            twin.multiple_scattering = read(gpu.multiple_scattering.as_ref().unwrap(), SIZE, n, 1.0);
            None
        }
    };
    (gpu, twin, combined)
}

/// The camera's query rounded to f32 as the GPU gets it.
fn rounded(v: DVec3) -> DVec3 {
    DVec3::new(v.x as f32 as f64, v.y as f32 as f64, v.z as f32 as f64).normalize()
}

/// The scalar arguments of the twins for a query: the segment's `[r, mu, mu_s, nu, d]` and
/// the surface's `[r_p, mu_s_p, n.up_p, n.s]`.
fn twin_arguments(twin: &ReferenceSolution, altitude_m: f64, sun: DVec3, q: &PointQuery) -> [f64; 9] {
    let r = twin.radii().bottom_m + altitude_m;
    let v = q.view;
    let d = q.distance_m as f32 as f64;
    let point = DVec3::new(0.0, 0.0, r) + v * d;
    let up = point.normalize();
    [r, v.z, sun.z, v.dot(sun), d, point.length(), up.dot(sun), q.normal.dot(up), q.normal.dot(sun)]
}

/// The twins at `x` (from [`twin_arguments`]), flat: radiance, transmittance, sun and sky
/// irradiance (`n` values each).
fn twin_outputs(
    twin: &ReferenceSolution,
    combined: &Option<(Table4, Table4)>,
    x: [f64; 9],
    shadow: ShadowInterval,
    march: &MarchSettings,
    marched: bool,
) -> Vec<f64> {
    let [r, mu, mu_s, nu, d, r_p, mu_s_p, n_up, n_s] = x;
    let shadow = ShadowInterval { start_m: shadow.start_m as f32 as f64, end_m: shadow.end_m as f32 as f64 };
    let seen: PointRadiance = match combined {
        Some((c, m)) => twin.radiance_to_point_from_combined_table(c, m, r, mu, mu_s, nu, d, shadow, march),
        None if marched => twin.radiance_to_point_marched(r, mu, mu_s, nu, d, shadow, march),
        None => twin.radiance_to_point_from_tables(r, mu, mu_s, nu, d, shadow, march),
    };
    let e = twin.surface_irradiance_from_tables(r_p, mu_s_p, n_up, n_s);
    [&seen.radiance, &seen.transmittance, &e.sun, &e.sky].into_iter().flatten().copied().collect()
}

/// Queries around the sky (and the horizon's band) at 200 m .. 300 km, with and without
/// shadows, for a camera at `altitude_m`.
fn queries(twin: &ReferenceSolution, altitude_m: f64) -> Vec<PointQuery> {
    let radii = twin.radii();
    let horizon_deg = 90.0 + horizon_mu(&radii, radii.bottom_m + altitude_m).asin().abs().to_degrees();
    let mut out = vec![];
    let zeniths = [30.0, 80.0, horizon_deg - 0.1, horizon_deg + 0.05, horizon_deg + 0.3, 100.0, 150.0, 178.0];
    // From space, rays that meet the atmosphere: the limb's and below.
    for (i, &zenith) in zeniths.iter().enumerate() {
        // From space a point given in f32 millions of metres away is placed to a metre: the
        // segments there start at 5 km.
        let lengths: &[f64] = if altitude_m > 100e3 { &[5e3, 5e4, 3e5] } else { &[200.0, 5e3, 5e4, 3e5] };
        for (j, &length_m) in lengths.iter().enumerate() {
            let view = rounded(direction_from_zenith_azimuth(zenith, 47.0 * (i + j) as f64));
            // From space, the point that far into the atmosphere.
            let enter = atmosphere_segment(&radii, radii.bottom_m + altitude_m, view.z).map_or(0.0, |s| s.0);
            let distance_m = enter + length_m;
            let normal = rounded(direction_from_zenith_azimuth(25.0 * j as f64, 90.0 * i as f64));
            for shadow in [
                ShadowInterval::default(),
                ShadowInterval::before_point(distance_m, 0.5 * distance_m),
                ShadowInterval { start_m: 0.0, end_m: distance_m },
            ] {
                out.push(PointQuery { view, distance_m, shadow, normal });
            }
        }
    }
    out
}

#[test]
fn aerial_perspective_and_surface_irradiance_match_their_cpu_twins() {
    let Some(ctx) = GpuContext::for_tests() else { return };
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let n = model.channels.len();
    // A fine march (400 steps): at the default 50 the march's nodes sit where a rounding
    // can move one, and the f32 and f64 transmittance of a 500 km ray part by up to 5e-5
    // (the march's own error, 4.5e-4 there, placed differently); at 400 by 1e-7. The code
    // path is the same at any count.
    let base = RenderSettings { single_scattering_steps: 400, ..RenderSettings::default() };
    let march = MarchSettings {
        min_steps: base.single_scattering_steps as usize,
        max_step_optical_depth: base.max_step_optical_depth as f64,
    };
    // Per camera inside the atmosphere / in space: outputs, outputs over the bound, the
    // largest error relative to the output's scale.
    let (mut total, mut failed, mut largest) = ([0usize; 2], [0usize; 2], [0.0f64; 2]);
    let variants =
        [(ScatteringLayout::Combined, false), (ScatteringLayout::Separate, false), (ScatteringLayout::Separate, true)];
    for (layout, marched) in variants {
        let render = RenderSettings { march_single_scattering: marched, ..base };
        let (gpu_tables, twin, combined) = tables(&ctx, &model, layout);
        for altitude_m in [0.0, 300.0, 10_000.0, 1_000_000.0] {
            let qs = queries(&twin, altitude_m);
            for sun_elevation in [-4.0f64, 3.0, 40.0] {
                let sun = rounded(direction_from_zenith_azimuth(90.0 - sun_elevation, 130.0));
                let gpu = aerial_perspective_points(&ctx, &gpu_tables, altitude_m, sun, &qs, &render).unwrap();
                let r = twin.radii().bottom_m + altitude_m;
                let mut worst = [0.0f64; 4];
                let mut plain = 0;
                for (q, g) in qs.iter().zip(&gpu) {
                    let f = |x: [f64; 9], shadow: ShadowInterval| {
                        twin_outputs(&twin, &combined, x, shadow, &march, marched)
                    };
                    let x = twin_arguments(&twin, altitude_m, sun, q);
                    let c = f(x, q.shadow);
                    // κ: the twins' response to one f32 step of each of their arguments, and
                    // of each component of the query (what the shader gets, and the cosines
                    // and distances it has to hold in f32 on the way).
                    let mut kappa = vec![0.0; c.len()];
                    let mut add = |y: Vec<f64>| {
                        kappa.iter_mut().zip(y.iter().zip(&c)).for_each(|(k, (y, c))| *k += (y - c).abs())
                    };
                    for i in 0..9 {
                        let mut y = x;
                        y[i] += ulp(y[i]);
                        add(f(y, q.shadow));
                    }
                    for i in 0..3 {
                        let mut v = q.view;
                        v[i] += ulp(v[i]);
                        add(f(twin_arguments(&twin, altitude_m, sun, &PointQuery { view: v, ..*q }), q.shadow));
                        let mut s = sun;
                        s[i] += ulp(s[i]);
                        add(f(twin_arguments(&twin, altitude_m, s, q), q.shadow));
                    }
                    let unshadowed = f(x, ShadowInterval::default());
                    // Radiance relative to the radiance of a point as bright as the sky behind
                    // it seen through the segment (the terms it is the difference of).
                    let sky = twin.radiance_from_tables(r, q.view.z.abs(), sun.z, q.view.dot(sun));
                    // S(x), the first term itself: the tables' light along the view ray from
                    // where it enters the air. From space the sky along |mu| is black while
                    // S(x) is the bright limb, and S(x) - T S(p) of a point near the entry
                    // is a small difference of two such terms.
                    let nu = q.view.dot(sun);
                    let along = move_to_atmosphere_entry(&twin.radii(), r, q.view.z, sun.z, nu)
                        .map_or(vec![0.0; n], |(r, mu, mu_s, _)| twin.radiance_from_tables(r, mu, mu_s, nu));
                    let g: Vec<f64> = [g.radiance, g.transmittance, g.sun_irradiance, g.sky_irradiance]
                        .iter()
                        .flat_map(|v| v[..n].iter().map(|&x| x as f64))
                        .collect();
                    let place = usize::from(altitude_m > 100e3);
                    total[place] += c.len();
                    for k in 0..c.len() {
                        let (part, ch) = (k / n, k % n);
                        // The radiance is a difference, S(x) - T S(p) - S_shadow: relative to
                        // its terms (S(x) itself, T S(p) ~ T times the sky seen along |mu|, the
                        // shadow's single scattering ~ what the shadow took away).
                        let scale = if part == 0 {
                            unshadowed[ch] + c[n + ch] * sky[ch] + (unshadowed[ch] - c[ch]).abs() + along[ch]
                        } else {
                            c[k].abs()
                        };
                        let err = (g[k] - c[k]).abs();
                        let bound = 1e-5 * scale + 4.0 * kappa[k];
                        failed[place] += usize::from(err > bound);
                        largest[place] = largest[place].max(err / scale.max(f64::MIN_POSITIVE));
                        if err > 10.0 * bound {
                            eprintln!(
                                "FAIL {layout:?} {altitude_m} m, sun {sun_elevation}: output {k} zenith {:.3} d {} shadow {:?}: gpu {:.6e}, twin {:.6e}, err/scale {:.2e}, κ/scale {:.1e} unshadowed twin {:.6e}",
                                q.view.z.acos().to_degrees(),
                                q.distance_m,
                                q.shadow,
                                g[k],
                                c[k],
                                err / scale,
                                kappa[k] / scale,
                                unshadowed[k]
                            );
                        }
                        let rel = if scale > 0.0 { err / scale } else { err };
                        worst[part] = worst[part].max(rel);
                        plain += usize::from(rel <= 1e-5);
                    }
                }
                eprintln!(
                    "{layout:?}{}, {altitude_m} m, sun {sun_elevation:+} deg: largest plain relative error: radiance {:.2e} (of the seen scale), transmittance {:.2e}, irradiance {:.2e} / {:.2e}; {:.2}% of {} outputs within 1e-5",
                    if marched { " marched" } else { "" },
                    worst[0],
                    worst[1],
                    worst[2],
                    worst[3],
                    100.0 * plain as f64 / (4 * n * qs.len()) as f64,
                    4 * n * qs.len()
                );
            }
        }
    }
    eprintln!(
        "inside the atmosphere: {} of {} outputs over 1e-5 of their scale + 4 κ, the largest error {:.2e} of the scale; \
         from space: {} of {}, {:.2e}",
        failed[0], total[0], largest[0], failed[1], total[1], largest[1]
    );
    // Measured: inside, none of 31 104 outputs over the bound, all within 2.0e-5 of their
    // scale (single scattering marched: the radiance within a plain 4.7e-6); from space none
    // of 7 776, the radiance within 3.0e-6 of its scale, the largest error 2.2e-4 the sky
    // irradiance of points past the limb (underground, read at the ground) whose response to
    // one f32 step of the inputs is 1.1e-3. Before a segment clipped at the ground read its
    // end at the bottom radius itself (`ends_on_ground`), its altitude recomputed in f32 was
    // centimetres off, which the tables' ground rows (a square root of the altitude) turned
    // into 1.3e-4 of the radiance of points beyond the ground seen from space (81 outputs
    // over the bound). Before the scale held S(x) itself, from space the sky along |mu|
    // (black) stood for it while S(x) was the bright limb, and a limb point near the ray's
    // entry was judged against a scale a hundred times too small (1.1e-2 .. 1.4e-1).
    assert!(failed[0] == 0 && largest[0] <= 5e-5, "inside: {failed:?} of {total:?}, {largest:?}");
    assert!(failed[1] == 0 && largest[1] <= 5e-4, "space: {failed:?} of {total:?}, {largest:?}");
}
