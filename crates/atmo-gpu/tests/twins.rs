//! Every WGSL physics function against its f64 twin in atmo-core, run in a compute shader
//! on the GPU (lavapipe in CI), over random valid inputs and the extremes matrix of the
//! reference issue. Inputs are rounded to f32 first and the twin is evaluated on the
//! rounded values, so the comparison measures the shader's own arithmetic.
//!
//! The criterion, per output: `|gpu - twin| <= 1e-5 |twin| + 4 κ`, where `κ` is how much the
//! exact result moves when any one input moves by one f32 step (the sum over the inputs of
//! `|f(x + ulp(x_i) e_i) - f(x)|`). Where a function is well conditioned `κ` is far below
//! `1e-5 |twin|` and this is the relative 1e-5 of the issue; near a tangent ray or the top
//! boundary, where one f32 step of the input changes the answer by more than 1e-5, no f32
//! evaluation can do better than `κ`, and the test demands that. Each test prints the
//! largest plain relative error and how many outputs meet 1e-5 plainly.
//!
//! Without an adapter the tests are skipped with a message, except with CI=true, where a
//! missing adapter is a failure.

use atmo_core::geometry::{
    Radii, distance_to_bottom_boundary, distance_to_top_boundary, horizon_mu, radius_along_ray, ray_intersects_ground,
    sphere_discriminant,
};
use atmo_core::parameterisation::{
    IrradianceTableSize, TransmittanceTableSize, irradiance_r_mu_s, transmittance_r_mu, transmittance_uv,
};
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::medium::Medium;
use atmo_core::reference::transmittance::optical_depth_march;
use atmo_core::{Atmosphere, AtmosphereModel, Preset};
use atmo_gpu::GpuContext;
use atmo_gpu::kernel::evaluate;
use atmo_gpu::uniforms::{AtmosphereUniform, axis_flags};
use rand_pcg::Pcg64;
use rand_pcg::rand_core::{Rng, SeedableRng};

mod common;
use common::ulp;

const TOLERANCE: f64 = 1e-5;

fn gpu() -> Option<GpuContext> {
    GpuContext::for_tests()
}

/// The radii as the shaders hold them (rounded to f32 in the uniform): the twins' inputs
/// must lie on the same sphere as the GPU's.
fn uniform_radii(u: &AtmosphereUniform) -> Radii {
    Radii { bottom_m: u.radii[0] as f64, top_m: u.radii[1] as f64 }
}

fn uniform(rng: &mut Pcg64) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// (r, mu) pairs in f32: random valid ones, then the extremes matrix (ground, 1 mm, 1 m,
/// top - 1 mm, top; mu = -1, horizon - 1e-7, horizon, horizon + 1e-7, 1).
fn r_mu_inputs(radii: &Radii, n: usize) -> Vec<[f32; 2]> {
    let mut rng = Pcg64::seed_from_u64(1);
    let mut v: Vec<[f32; 2]> = (0..n)
        .map(|_| {
            let r = radii.bottom_m + (radii.top_m - radii.bottom_m) * uniform(&mut rng).powi(2);
            [r as f32, (2.0 * uniform(&mut rng) - 1.0) as f32]
        })
        .collect();
    for h in [0.0, 1e-3, 1.0, radii.top_m - radii.bottom_m - 1e-3, radii.top_m - radii.bottom_m] {
        let r = radii.bottom_m + h;
        let mh = horizon_mu(radii, r);
        for mu in [-1.0, mh - 1e-7, mh, mh + 1e-7, 1.0] {
            v.push([r as f32, mu as f32]);
        }
    }
    v
}

/// Checks GPU outputs against `twin` on `inputs` (the first `arity` components are the
/// function's inputs) by the criterion of the module documentation; returns the largest
/// plain relative error and the fraction of outputs within a plain 1e-5.
fn check(name: &str, inputs: &[[f32; 4]], gpu: &[f64], arity: usize, twin: impl Fn([f64; 4]) -> f64) -> (f64, f64) {
    check_with_intermediates(name, inputs, gpu, arity, twin, |_, _| 0.0)
}

/// [`check`] where the result also depends on intermediate values the shader computes in
/// f32 and which are checked on their own: `intermediate_kappa(i, x)` adds how much the exact
/// result of input `i` moves when they take the shader's values.
fn check_with_intermediates(
    name: &str,
    inputs: &[[f32; 4]],
    gpu: &[f64],
    arity: usize,
    twin: impl Fn([f64; 4]) -> f64,
    intermediate_kappa: impl Fn(usize, [f64; 4]) -> f64,
) -> (f64, f64) {
    let mut worst: f64 = 0.0;
    let mut plain = 0;
    for (i, (x, &g)) in inputs.iter().zip(gpu).enumerate() {
        let x = x.map(|v| v as f64);
        let c = twin(x);
        let kappa: f64 = (0..arity)
            .map(|i| {
                let mut y = x;
                y[i] += ulp(x[i]);
                (twin(y) - c).abs()
            })
            .sum::<f64>()
            + intermediate_kappa(i, x);
        let err = (g - c).abs();
        assert!(err <= TOLERANCE * c.abs() + 4.0 * kappa, "{name}({x:?}): gpu {g}, twin {c}, κ {kappa:e}");
        let rel = if c != 0.0 { err / c.abs() } else { err };
        worst = worst.max(rel);
        if rel <= TOLERANCE {
            plain += 1;
        }
    }
    let fraction = plain as f64 / inputs.len().max(1) as f64;
    eprintln!("{name}: largest relative error {worst:.2e}, {:.3}% of {} within 1e-5", 100.0 * fraction, inputs.len());
    (worst, fraction)
}

fn models() -> Vec<(&'static str, AtmosphereModel)> {
    let mut out = vec![("earth", AtmosphereModel::new(&Atmosphere::earth()).unwrap())];
    for p in [Preset::Hazy, Preset::Fog] {
        out.push((p.name(), AtmosphereModel::new(&p.atmosphere()).unwrap()));
    }
    out
}

#[test]
fn ray_geometry_matches_its_twins() {
    let Some(ctx) = gpu() else { return };
    for (name, model) in models() {
        let u = AtmosphereUniform::from_model(&model, 0);
        // The shader's radii are f32: the twin uses the same rounded radii.
        let radii = uniform_radii(&u);
        let inputs: Vec<[f32; 4]> = r_mu_inputs(&radii, 20_000).iter().map(|&[r, mu]| [r, mu, 0.0, 0.0]).collect();
        let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
            return vec4<f32>(distance_to_top_boundary(x.x, x.y), distance_to_bottom_boundary(x.x, x.y),
                             select(0.0, 1.0, ray_intersects_ground(x.x, x.y)), 0.0);
        }";
        let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
        let mut ambiguous = 0;
        let (mut hit_inputs, mut hit_out) = (vec![], vec![]);
        for (x, o) in inputs.iter().zip(&out) {
            let (r, mu) = (x[0] as f64, x[1] as f64);
            let hits = ray_intersects_ground(&radii, r, mu);
            if (o[2] == 1.0) != hits {
                // The sign of the discriminant (R - r)(R + r) + (r mu)^2 is only defined in
                // f32 where it exceeds its rounding error: a ray within that of the horizon
                // may be classified either way.
                let disc = sphere_discriminant(r, mu, radii.bottom_m);
                let rounding = 4.0
                    * f32::EPSILON as f64
                    * ((radii.bottom_m - r) * (radii.bottom_m + r)).abs().max((r * mu).powi(2));
                assert!(
                    disc.abs() <= rounding,
                    "{name}: ray_intersects_ground({r}, {mu}): disc {disc} > rounding {rounding}"
                );
                ambiguous += 1;
            } else if hits {
                hit_inputs.push(*x);
                hit_out.push(o[1] as f64);
            }
        }
        assert!(ambiguous <= 5, "{name}: {ambiguous} rays on the horizon");
        let top: Vec<f64> = out.iter().map(|o| o[0] as f64).collect();
        check(&format!("{name} distance_to_top_boundary"), &inputs, &top, 2, |x| {
            distance_to_top_boundary(&radii, x[0], x[1])
        });
        check(&format!("{name} distance_to_bottom_boundary"), &hit_inputs, &hit_out, 2, |x| {
            distance_to_bottom_boundary(&radii, x[0], x[1])
        });
    }
}

#[test]
fn altitude_and_optical_depth_match_their_twins() {
    let Some(ctx) = gpu() else { return };
    for (name, model) in models() {
        let u = AtmosphereUniform::from_model(&model, 0);
        let radii = uniform_radii(&u);
        let mut media = Medium::from_model(&model);
        for m in &mut media {
            m.radii = radii;
        }
        let inputs: Vec<[f32; 4]> = r_mu_inputs(&radii, 3000)
            .iter()
            .map(|&[r, mu]| {
                let d = distance_to_top_boundary(&radii, r as f64, mu as f64).min(
                    if ray_intersects_ground(&radii, r as f64, mu as f64) {
                        distance_to_bottom_boundary(&radii, r as f64, mu as f64)
                    } else {
                        f64::INFINITY
                    },
                );
                [r, mu, d as f32, 0.0]
            })
            .collect();
        let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
            let h0 = x.x - bottom_radius();
            return vec4<f32>(altitude_along_ray(x.x, h0, x.y, 0.5 * x.z), optical_depth_march(x.x, h0, x.y, x.z, 64u, 0.05, 30.0).xyz);
        }";
        let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
        let alt: Vec<f64> = out.iter().map(|o| o[0] as f64).collect();
        // Altitudes below 1 km compared to 1 cm: f32 holds r ~ 6.4e6 m to 0.5 m and mu to
        // 6e-8, so the altitude of a point 1000 km along a grazing ray is defined to ~1 cm
        // only: the criterion's κ accounts for it.
        check(&format!("{name} altitude_along_ray"), &inputs, &alt, 3, |x| {
            radius_along_ray(x[0], x[1], 0.5 * x[2]) - radii.bottom_m
        });
        let settings = MarchSettings { min_steps: 64, max_step_optical_depth: 0.05 };
        let twin = |x: [f64; 4]| optical_depth_march(&media[..3], x[0], x[1], x[2], &settings, 30.0);
        for c in 0..3 {
            // A march that ended past tau_stop returns "more than 30" (T < 1e-13), at a point
            // that depends on where the last step fell: both must have stopped; the others
            // are compared as values.
            let (mut done, mut stopped) = ((vec![], vec![]), 0);
            for (x, o) in inputs.iter().zip(&out) {
                let t = twin(x.map(|v| v as f64))[c];
                if t > 30.0 {
                    assert!(o[1 + c] as f64 > 30.0 * (1.0 - TOLERANCE), "{name}: {x:?} stopped on the CPU only");
                    stopped += 1;
                } else {
                    done.0.push(*x);
                    done.1.push(o[1 + c] as f64);
                }
            }
            check(&format!("{name} optical_depth_march[{c}] ({stopped} stopped)"), &done.0, &done.1, 3, |x| twin(x)[c]);
        }
    }
}

#[test]
fn transmittance_mapping_matches_its_twins_both_ways() {
    let Some(ctx) = gpu() else { return };
    // Earth (Bruneton's altitude axis) and fog (the axis refined towards the ground).
    for preset in [Preset::Earth, Preset::Fog] {
        let model = AtmosphereModel::new(&preset.atmosphere()).unwrap();
        let u = AtmosphereUniform::from_model(&model, 0);
        let (radii, k) = (uniform_radii(&u), u.axes[0] as f64);
        assert_eq!(k > 0.0, preset == Preset::Fog);
        let size = TransmittanceTableSize::default();
        let inputs: Vec<[f32; 4]> = r_mu_inputs(&radii, 20_000)
            .into_iter()
            .filter(|&[r, mu]| !ray_intersects_ground(&radii, r as f64, mu as f64))
            .map(|[r, mu]| {
                let uv = transmittance_uv(&radii, size, k, r as f64, mu as f64);
                [r, mu, uv[0] as f32, uv[1] as f32]
            })
            .collect();
        let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
            let size = vec2<u32>(256u, 64u);
            return vec4<f32>(transmittance_uv(x.x, x.y, size), transmittance_r_mu(x.zw, size));
        }";
        let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
        let column = |c: usize| out.iter().map(|o| o[c] as f64).collect::<Vec<_>>();
        let name = preset.name();
        check(&format!("{name} transmittance_uv.u"), &inputs, &column(0), 2, |x| {
            transmittance_uv(&radii, size, k, x[0], x[1])[0]
        });
        check(&format!("{name} transmittance_uv.v"), &inputs, &column(1), 2, |x| {
            transmittance_uv(&radii, size, k, x[0], x[1])[1]
        });
        let uv_inputs: Vec<[f32; 4]> = inputs.iter().map(|x| [x[2], x[3], 0.0, 0.0]).collect();
        check(&format!("{name} transmittance_r_mu.r"), &uv_inputs, &column(2), 2, |x| {
            transmittance_r_mu(&radii, size, k, [x[0], x[1]]).0
        });
        check(&format!("{name} transmittance_r_mu.mu"), &uv_inputs, &column(3), 2, |x| {
            transmittance_r_mu(&radii, size, k, [x[0], x[1]]).1
        });
    }
}

#[test]
fn irradiance_mapping_matches_its_twin() {
    let Some(ctx) = gpu() else { return };
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let u = AtmosphereUniform::from_model(&model, 0);
    let radii = uniform_radii(&u);
    let size = IrradianceTableSize::default();
    let mut rng = Pcg64::seed_from_u64(5);
    let mut inputs: Vec<[f32; 4]> =
        (0..5000).map(|_| [uniform(&mut rng) as f32, uniform(&mut rng) as f32, 0.0, 0.0]).collect();
    for a in [0.0f32, 0.5 / 64.0, 0.5, 1.0 - 0.5 / 64.0, 1.0] {
        for b in [0.0f32, 0.5 / 16.0, 0.5, 1.0] {
            inputs.push([a, b, 0.0, 0.0]);
        }
    }
    let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        return vec4<f32>(irradiance_r_mu_s(x.xy, vec2<u32>(64u, 16u)), 0.0, 0.0);
    }";
    let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
    let column = |k: usize| out.iter().map(|o| o[k] as f64).collect::<Vec<_>>();
    check("irradiance_r_mu_s.r", &inputs, &column(0), 2, |x| irradiance_r_mu_s(&radii, size, [x[0], x[1]]).0);
    check("irradiance_r_mu_s.mu_s", &inputs, &column(1), 2, |x| irradiance_r_mu_s(&radii, size, [x[0], x[1]]).1);
}

#[test]
fn density_profiles_and_extinction_match_their_twins() {
    let Some(ctx) = gpu() else { return };
    for (name, model) in models() {
        let u = AtmosphereUniform::from_model(&model, 0);
        let media = Medium::from_model(&model);
        let top = model.radii.top_m - model.radii.bottom_m;
        let mut rng = Pcg64::seed_from_u64(8);
        let mut inputs: Vec<[f32; 4]> =
            (0..5000).map(|_| [(top * uniform(&mut rng).powi(3)) as f32, 0.0, 0.0, 0.0]).collect();
        // The extremes: below the ground, the ground, the fog's top, the ozone tent's
        // corners, just under and over the top boundary (within its rounding allowance and
        // past it).
        for h in [-1.0, 0.0, 1e-3, 100.0, 10_000.0, 25_000.0, 40_000.0, top - 1e-3, top, top + 1.0, top + 1e3] {
            inputs.push([h as f32, 0.0, 0.0, 0.0]);
        }
        // The marches' coefficients, each profile evaluated once for the three (the
        // extinction through `extinction_at_altitude`, which returns that field).
        for (call, field) in [
            ("extinction_at_altitude(x.x)", "extinction"),
            ("coefficients_at_altitude(x.x).rayleigh", "rayleigh"),
            ("coefficients_at_altitude(x.x).mie", "mie"),
        ] {
            let kernel = format!("fn kernel(x: vec4<f32>) -> vec4<f32> {{ return {call}; }}");
            let out = evaluate(&ctx, &u, &kernel, &inputs).unwrap();
            for (c, m) in media.iter().enumerate() {
                let v: Vec<f64> = out.iter().map(|o| o[c] as f64).collect();
                check(&format!("{name} {call}[{c}]"), &inputs, &v, 1, |x| {
                    let k = m.at_altitude(x[0]);
                    match field {
                        "extinction" => k.extinction,
                        "rayleigh" => k.rayleigh_scattering,
                        _ => k.mie_scattering,
                    }
                });
            }
        }
    }
}

#[test]
fn phase_functions_match_their_twins() {
    use atmo_core::phase::{cornette_shanks_phase, rayleigh_phase};
    let Some(ctx) = gpu() else { return };
    let u = AtmosphereUniform::from_model(&AtmosphereModel::new(&Atmosphere::earth()).unwrap(), 0);
    let mut rng = Pcg64::seed_from_u64(11);
    let mut inputs = vec![];
    for g in [-0.999f32, -0.5, 0.0, 0.5, 0.76, 0.9, 0.999] {
        for _ in 0..500 {
            inputs.push([g, (2.0 * uniform(&mut rng) - 1.0) as f32, 0.0, 0.0]);
        }
        for nu in [-1.0f32, -0.5, 0.0, 0.999, 1.0] {
            inputs.push([g, nu, 0.0, 0.0]);
        }
    }
    let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        return vec4<f32>(rayleigh_phase(x.y), cornette_shanks_phase(x.x, x.y), 0.0, 0.0);
    }";
    let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
    let column = |k: usize| out.iter().map(|o| o[k] as f64).collect::<Vec<_>>();
    check("rayleigh_phase", &inputs, &column(0), 2, |x| rayleigh_phase(x[1]));
    check("cornette_shanks_phase", &inputs, &column(1), 2, |x| cornette_shanks_phase(x[0], x[1]));
}

#[test]
fn the_sun_disc_and_its_limb_darkening_match_their_twins() {
    use atmo_core::sun_disc::{limb_darkening, sun_disc_radiance_above_atmosphere};
    let Some(ctx) = gpu() else { return };
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let u = AtmosphereUniform::from_model(&model, 0);
    let mut rng = Pcg64::seed_from_u64(12);
    let mut inputs = vec![];
    // The Earth's sun, a sun 10x its size and the largest radius an atmosphere accepts.
    for alpha in [model.atmosphere.sun_angular_radius_rad as f32, 0.04675, 0.5] {
        for _ in 0..1000 {
            inputs.push([uniform(&mut rng) as f32, alpha, 0.0, 0.0]);
        }
        // The centre, the limb and either side of it, outside the disc (held to [0, 1]).
        for x in [0.0f32, 1e-7, 0.5, 1.0 - 1e-7, 1.0, 1.0 + 1e-7, 1.5, -0.25] {
            inputs.push([x, alpha, 0.0, 0.0]);
        }
    }
    let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        return vec4<f32>(limb_darkening(x.x), sun_disc_limb(x.x, x.y).xyz);
    }";
    let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
    let column = |k: usize| out.iter().map(|o| o[k] as f64).collect::<Vec<_>>();
    check("limb_darkening", &inputs, &column(0), 1, |x| limb_darkening(x[0]));
    for (c, e_sun) in u.solar_irradiance.iter().take(3).enumerate() {
        check(&format!("sun_disc_limb[{c}]"), &inputs, &column(c + 1), 2, |x| {
            sun_disc_radiance_above_atmosphere(*e_sun as f64, x[0], x[1])
        });
    }
}

#[test]
fn interpolation_between_texels_matches_its_twin() {
    use atmo_core::reference::table::{SunAxisRead, between_suns, between_texels};
    let Some(ctx) = gpu() else { return };
    // Positive pairs over 30 e-folds, pairs with a zero, the ends f = 0 and 1; each linear
    // (x.w = 0) and in the log (x.w = 1).
    let mut rng = Pcg64::seed_from_u64(13);
    let mut inputs = vec![];
    for in_log in [0.0f32, 1.0] {
        for _ in 0..2000 {
            let a = (-30.0 * uniform(&mut rng)).exp() as f32;
            let b = (-30.0 * uniform(&mut rng)).exp() as f32;
            inputs.push([a, b, uniform(&mut rng) as f32, in_log]);
        }
        for (a, b) in [(0.0f32, 1.0f32), (1.0, 0.0), (0.0, 0.0), (2.0, 6.0), (1e-30, 1.0), (1.0, 1e3), (1e3, 1.0)] {
            for f in [0.0f32, 1.2e-7, 0.25, 0.5, 1.0] {
                inputs.push([a, b, f, in_log]);
            }
        }
    }
    // Along the altitude: in the log the thin layer's read.
    let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        return between_texels(vec4<f32>(x.x), vec4<f32>(x.y), x.z, x.w > 0.5);
    }";
    for (name, model) in models() {
        let u = AtmosphereUniform::from_model(&model, 0);
        let in_log = uniform_axes(&u).altitude_interpolation_in_log;
        assert_eq!(in_log, name == "fog", "{name}: the log along the altitude is the thin layer's");
        let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
        let gpu: Vec<f64> = out.iter().map(|o| o[0] as f64).collect();
        check(&format!("{name} between_texels"), &inputs, &gpu, 3, |x| between_texels(x[0], x[1], x[2], x[3] > 0.5));
    }
    // Along mu_s: x.w = 1 is the precompute's read (SteepInLog), linear within 100-fold,
    // geometric beyond 1e4-fold, blended between; the pairs span all three.
    let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        return between_suns(vec4<f32>(x.x), vec4<f32>(x.y), x.z, x.w > 0.5);
    }";
    let (name, model) = models().swap_remove(0);
    let u = AtmosphereUniform::from_model(&model, 0);
    let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
    let gpu: Vec<f64> = out.iter().map(|o| o[0] as f64).collect();
    check(&format!("{name} between_suns"), &inputs, &gpu, 3, |x| {
        between_suns(x[0], x[1], x[2], if x[3] > 0.5 { SunAxisRead::SteepInLog } else { SunAxisRead::Linear })
    });
}

/// (altitude, mu) pairs: the extremes matrix and random ones, as f32.
fn altitude_mu_inputs(radii: &Radii, n: usize) -> Vec<[f32; 2]> {
    r_mu_inputs(radii, n).into_iter().map(|[r, mu]| [(r as f64 - radii.bottom_m).max(0.0) as f32, mu]).collect()
}

#[test]
fn altitude_geometry_matches_its_twins() {
    let Some(ctx) = gpu() else { return };
    for (name, model) in models() {
        let u = AtmosphereUniform::from_model(&model, 0);
        let radii = uniform_radii(&u);
        let mut rng = Pcg64::seed_from_u64(12);
        let inputs: Vec<[f32; 4]> = altitude_mu_inputs(&radii, 20_000)
            .into_iter()
            .map(|[h, mu]| [h, mu, (2.0 * uniform(&mut rng) - 1.0) as f32, (300_000.0 * uniform(&mut rng)) as f32])
            .collect();
        // x = (altitude, mu, mu_s, d); the radius is r_bottom + altitude in f32, as callers form it.
        let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
            let r = bottom_radius() + x.x;
            let hits = ray_intersects_ground_h(r, x.x, x.y);
            var d = -1.0;
            if hits { d = distance_to_bottom_boundary_h(r, x.x, x.y); }
            let nu = x.y * x.z;
            return vec4<f32>(select(0.0, 1.0, hits), d, mu_along_ray_b(r, r * x.y, x.w), mu_s_along_ray_b(r, r * x.y, x.z, nu, x.w));
        }";
        let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
        let (mut hit_inputs, mut hit_out, mut ambiguous) = (vec![], vec![], 0);
        for (x, o) in inputs.iter().zip(&out) {
            let r = radii.bottom_m + x[0] as f64;
            let mu = x[1] as f64;
            if (o[0] == 1.0) != ray_intersects_ground(&radii, r, mu) {
                // Within f32 rounding of the horizon either answer is right.
                let disc = sphere_discriminant(r, mu, radii.bottom_m);
                assert!(disc.abs() <= 1e-6 * (r * mu).powi(2).max(x[0] as f64 * r), "{name}: ({r}, {mu})");
                ambiguous += 1;
            } else if o[0] == 1.0 {
                hit_inputs.push(*x);
                hit_out.push(o[1] as f64);
            }
        }
        assert!(ambiguous <= 5, "{name}: {ambiguous} rays on the horizon");
        check(&format!("{name} distance_to_bottom_boundary_h"), &hit_inputs, &hit_out, 2, |x| {
            distance_to_bottom_boundary(&radii, radii.bottom_m + x[0], x[1])
        });
        let column = |k: usize| out.iter().map(|o| o[k] as f64).collect::<Vec<_>>();
        // mu and mu_s after moving d: the twin on the f32-formed radius.
        let r32 = |h: f64| (u.radii[0] + h as f32) as f64;
        check(&format!("{name} mu_along_ray_b"), &inputs, &column(2), 4, |x| {
            atmo_core::geometry::mu_along_ray(r32(x[0]), x[1], x[3])
        });
        check(&format!("{name} mu_s_along_ray_b"), &inputs, &column(3), 4, |x| {
            atmo_core::geometry::mu_s_along_ray(r32(x[0]), x[1], x[2], x[1] * x[2], x[3])
        });
    }
}

/// The scattering axes the shaders read from `u` (its f32 values).
fn uniform_axes(u: &AtmosphereUniform) -> atmo_core::parameterisation::ScatteringAxes {
    atmo_core::parameterisation::ScatteringAxes {
        mu_s_min: u.radii[2] as f64,
        ground_refinement: u.axes[0] as f64,
        mu_s_uniform_in_chord: u.axis_flags() & axis_flags::MU_S_IN_CHORD != 0,
        nu_axis_in_range: u.axis_flags() & axis_flags::NU_IN_RANGE != 0,
        altitude_interpolation_in_log: u.axis_flags() & axis_flags::ALTITUDE_IN_LOG != 0,
        nu_interpolation_cubic: false,
        mu_interpolation_cubic: false,
        nu_axis_uniform_in_azimuth: false,
        altitude_interpolation_cubic: false,
        ground_ray_exponent: u.axes[2] as f64,
        ground_half_direction_height_m: u.sky_axes[1] as f64,
        mu_half_exponent_height_m: u.axes[3] as f64,
        sky_ray_exponent: u.sky_axes[0] as f64,
    }
}

#[test]
fn scattering_mapping_matches_its_twin() {
    use atmo_core::parameterisation::{ScatteringParams, ScatteringTableSize, scattering_uvwz};
    let Some(ctx) = gpu() else { return };
    // Earth's axes and the fog's, whose altitude axis is refined towards the ground.
    for model in [Atmosphere::earth(), Preset::Fog.atmosphere()].map(|a| AtmosphereModel::new(&a).unwrap()) {
        let u = AtmosphereUniform::from_model(&model, 0);
        let radii = uniform_radii(&u);
        let mu_s_min = u.radii[2] as f64;
        let axes = uniform_axes(&u);
        let size = ScatteringTableSize::default();
        let mut rng = Pcg64::seed_from_u64(13);
        let mut inputs = vec![];
        for [h, mu] in altitude_mu_inputs(&radii, 20_000) {
            let r = radii.bottom_m + h as f64;
            // Away from the horizon by more than f32 can resolve, so both sides take the same half.
            if sphere_discriminant(r, mu as f64, radii.bottom_m).abs() < 1e-5 * (r * mu as f64).powi(2) {
                continue;
            }
            for mu_s in [mu_s_min as f32, -0.1, 0.0, 1.0, (2.0 * uniform(&mut rng) - 1.0) as f32] {
                let nu = (mu as f64 * mu_s as f64 + (uniform(&mut rng) - 0.5) * 0.1).clamp(-1.0, 1.0);
                inputs.push([h, mu, mu_s, nu as f32]);
            }
        }
        let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        let r = bottom_radius() + x.x;
        return scattering_uvwz(r, x.x, x.y, x.z, x.w, ray_intersects_ground_h(r, x.x, x.y), vec4<u32>(32u, 128u, 32u, 8u));
    }";
        let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
        for k in 0..4 {
            let column: Vec<f64> = out.iter().map(|o| o[k] as f64).collect();
            check(
                &format!("{} scattering_uvwz[{k}]", if axes.ground_refinement > 0.0 { "fog" } else { "earth" }),
                &inputs,
                &column,
                4,
                |x| {
                    let r = radii.bottom_m + x[0];
                    let p = ScatteringParams {
                        r,
                        mu: x[1],
                        mu_s: x[2],
                        nu: x[3],
                        hits_ground: ray_intersects_ground(&radii, r, x[1]),
                    };
                    scattering_uvwz(&radii, size, axes, &p)[k]
                },
            );
        }
        // Ground rays at an altitude rounded below the ground (the end node of a march, a point
        // on the ground) map as on the ground itself: the CPU at r = r_bottom.
        let below: Vec<[f32; 4]> = [-0.5f32, -5e-3, -1e-6, 0.0]
            .iter()
            .flat_map(|&h| [-1.0f32, -0.5, -0.1].map(|mu| [h, mu, 0.3, 0.3 * mu]))
            .collect();
        let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        return scattering_uvwz(bottom_radius(), x.x, x.y, x.z, x.w, true, vec4<u32>(32u, 128u, 32u, 8u));
    }";
        let out = evaluate(&ctx, &u, kernel, &below).unwrap();
        for (x, o) in below.iter().zip(&out) {
            let p =
                ScatteringParams { r: radii.bottom_m, mu: x[1] as f64, mu_s: 0.3, nu: x[3] as f64, hits_ground: true };
            let cpu = scattering_uvwz(&radii, size, axes, &p);
            for k in 0..4 {
                assert!(
                    (o[k] as f64 - cpu[k]).abs() < 1e-6,
                    "altitude {} mu {}: [{k}] {} against {}",
                    x[0],
                    x[1],
                    o[k],
                    cpu[k]
                );
            }
        }
    }
}

#[test]
fn scattering_params_match_their_twin() {
    // The inverse mapping on texel centres and between them, with Earth's axes and the fog's.
    // The altitude and the view as b = r mu, the forms the passes use: mu itself loses up to
    // 2e-7 (absolute) near the horizon to f32's cancellation in (r_top² - r² - d²) / (2 r d).
    use atmo_core::parameterisation::{ScatteringTableSize, scattering_params, texcoord_from_unit};
    let Some(ctx) = gpu() else { return };
    let size = ScatteringTableSize::default();
    let mut rng = Pcg64::seed_from_u64(17);
    for model in [Atmosphere::earth(), Preset::Fog.atmosphere()].map(|a| AtmosphereModel::new(&a).unwrap()) {
        let u = AtmosphereUniform::from_model(&model, 0);
        let radii = uniform_radii(&u);
        let axes = uniform_axes(&u);
        // Coordinates within the texel centres' range of each axis, as the passes read them.
        let tc = |x: f64, n: u32| texcoord_from_unit(x, n) as f32;
        let inputs: Vec<[f32; 4]> = (0..4000)
            .map(|i| {
                let side = if i % 2 == 0 { -0.5 } else { 0.5 };
                let u_mu = 0.5 + side * tc(uniform(&mut rng), size.mu / 2);
                [uniform(&mut rng) as f32, tc(uniform(&mut rng), size.mu_s), u_mu, tc(uniform(&mut rng), size.r)]
            })
            .collect();
        let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
            let p = scattering_params(x, vec4<u32>(32u, 128u, 32u, 8u));
            return vec4<f32>(p.h, p.b, p.mu_s, p.nu);
        }";
        let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
        let name = if axes.ground_refinement > 0.0 { "fog" } else { "earth" };
        for k in 0..4 {
            let column: Vec<f64> = out.iter().map(|o| o[k] as f64).collect();
            // On the fog's nu axis (over each (mu, mu_s)'s range) nu is formed from the
            // shader's mu and mu_s (columns 1 and 2, checked on their own), as the module's
            // criterion applied to that step: what their errors move nu by, plus the step's
            // own conditioning (one f32 step of its mu and of its mu_s). nu_from_axis_unit
            // alone is checked in nu_axis_matches_its_twin_both_ways.
            let nu_from_shader_cosines = |i: usize, x: [f64; 4]| {
                if k != 3 || !axes.nu_axis_in_range {
                    return 0.0;
                }
                let p = scattering_params(&radii, size, axes, x);
                let o = out[i].map(|v| v as f64);
                let (mu, mu_s) = ((o[1] / (radii.bottom_m + o[0])).clamp(-1.0, 1.0), o[2]);
                let nu = |mu, mu_s| atmo_core::parameterisation::nu_from_axis_unit(axes, mu, mu_s, x[0]);
                let at_shader = nu(mu, mu_s);
                (at_shader - p.nu).abs()
                    + (nu(mu + ulp(mu), mu_s) - at_shader).abs()
                    + (nu(mu, mu_s + ulp(mu_s)) - at_shader).abs()
            };
            check_with_intermediates(
                &format!("{name} scattering_params[{k}]"),
                &inputs,
                &column,
                4,
                |x| {
                    let p = scattering_params(&radii, size, axes, x);
                    [p.r - radii.bottom_m, p.r * p.mu, p.mu_s, p.nu][k]
                },
                nu_from_shader_cosines,
            );
        }
    }
}

/// Each `mu` half's shortest ray is straight up (the sky half) or down (the ground half)
/// exactly, at every altitude row, degenerate rows included: `mu = ±1` and `nu = mu mu_s`,
/// a `nu` range of one point. From the formulas f32 left `mu` 1e-7 off ±1, a range 4.5e-4
/// wide, and twilight zenith texels of single scattering 1.5e-3 off their twin.
#[test]
fn the_zenith_and_nadir_rows_are_straight_up_and_down() {
    use atmo_core::parameterisation::ScatteringTableSize;
    let Some(ctx) = gpu() else { return };
    let size = ScatteringTableSize::default();
    for model in [Atmosphere::earth(), Preset::Fog.atmosphere()].map(|a| AtmosphereModel::new(&a).unwrap()) {
        let u = AtmosphereUniform::from_model(&model, 0);
        let half = size.mu / 2;
        // Texel centres: every nu slice and mu_s texel, the two rows, every altitude.
        let inputs: Vec<[f32; 4]> = (0..size.r)
            .flat_map(|z| [half - 1, half].map(|y| (z, y)))
            .flat_map(|(z, y)| {
                (0..size.nu * size.mu_s).map(move |x| [x as f32 + 0.5, y as f32 + 0.5, z as f32 + 0.5, 0.0])
            })
            .collect();
        let kernel = format!(
            "fn kernel(x: vec4<f32>) -> vec4<f32> {{
                let p = scattering_texel_params(x.xyz, vec4<u32>({}u, {}u, {}u, {}u));
                return vec4<f32>(p.mu, p.nu - p.mu * p.mu_s, p.b - p.mu * p.r, 0.0);
            }}",
            size.r, size.mu, size.mu_s, size.nu
        );
        let out = evaluate(&ctx, &u, &kernel, &inputs).unwrap();
        for (x, o) in inputs.iter().zip(&out) {
            let expected = if x[1] as u32 == half { 1.0 } else { -1.0 };
            assert_eq!(o[0], expected, "texel {x:?}: mu {}", o[0]);
            assert_eq!(o[1], 0.0, "texel {x:?}: nu - mu mu_s {}", o[1]);
            assert_eq!(o[2], 0.0, "texel {x:?}: b - mu r {}", o[2]);
        }
    }
}

#[test]
fn nu_axis_matches_its_twin_both_ways() {
    use atmo_core::parameterisation::{nu_axis_unit, nu_from_axis_unit, nu_range};
    let Some(ctx) = gpu() else { return };
    // Bruneton's axis (Earth) and the fog's, over each (mu, mu_s)'s range; random cosines,
    // then the ends: zenith and nadir views and suns, the horizon.
    let mut rng = Pcg64::seed_from_u64(19);
    let mut cosines: Vec<(f64, f64)> =
        (0..5000).map(|_| (2.0 * uniform(&mut rng) - 1.0, 2.0 * uniform(&mut rng) - 1.0)).collect();
    for mu in [-1.0, -0.999, 0.0, 1e-7, 0.999, 1.0] {
        for mu_s in [-1.0, -0.2, 0.0, 0.5, 0.9999, 1.0] {
            cosines.push((mu, mu_s));
        }
    }
    let inputs: Vec<[f32; 4]> = cosines
        .iter()
        .map(|&(mu, mu_s)| {
            let (mu, mu_s) = (mu as f32 as f64, mu_s as f32 as f64);
            let (lo, hi) = nu_range(mu, mu_s);
            let x = uniform(&mut rng);
            [mu as f32, mu_s as f32, (lo + (hi - lo) * x) as f32, x as f32]
        })
        .collect();
    let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        return vec4<f32>(nu_axis_unit(x.x, x.y, x.z), nu_from_axis_unit(x.x, x.y, x.w), 0.0, 0.0);
    }";
    for model in [Atmosphere::earth(), Preset::Fog.atmosphere()].map(|a| AtmosphereModel::new(&a).unwrap()) {
        let u = AtmosphereUniform::from_model(&model, 0);
        let axes = uniform_axes(&u);
        let name = if axes.nu_axis_in_range { "fog" } else { "earth" };
        let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
        let column = |k: usize| out.iter().map(|o| o[k] as f64).collect::<Vec<_>>();
        check(&format!("{name} nu_axis_unit"), &inputs, &column(0), 3, |x| nu_axis_unit(axes, x[0], x[1], x[2]));
        // The inverse's inputs are mu, mu_s and x (the fourth component).
        let swapped: Vec<[f32; 4]> = inputs.iter().map(|x| [x[0], x[1], x[3], x[2]]).collect();
        check(&format!("{name} nu_from_axis_unit"), &swapped, &column(1), 3, |x| {
            nu_from_axis_unit(axes, x[0], x[1], x[2])
        });
    }
}

#[test]
fn frame_vectors_and_irradiance_uv_match_their_twins() {
    use atmo_core::geometry::{sun_vector, view_vector};
    use atmo_core::parameterisation::irradiance_uv;
    let Some(ctx) = gpu() else { return };
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let u = AtmosphereUniform::from_model(&model, 0);
    let radii = uniform_radii(&u);
    let mut rng = Pcg64::seed_from_u64(14);
    let mut inputs = vec![];
    for _ in 0..5000 {
        let (mu, mu_s) = (2.0 * uniform(&mut rng) - 1.0, 2.0 * uniform(&mut rng) - 1.0);
        let (lo, hi) = atmo_core::parameterisation::nu_range(mu, mu_s);
        inputs.push([mu as f32, mu_s as f32, (lo + (hi - lo) * uniform(&mut rng)) as f32, 0.0]);
    }
    let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        return vec4<f32>(view_vector(x.x, x.y, x.z), sun_vector(x.y).x);
    }";
    let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
    let column = |k: usize| out.iter().map(|o| o[k] as f64).collect::<Vec<_>>();
    for k in 0..3 {
        check(&format!("view_vector[{k}]"), &inputs, &column(k), 3, |x| view_vector(x[0], x[1], x[2])[k]);
    }
    check("sun_vector.x", &inputs, &column(3), 2, |x| sun_vector(x[1]).x);
    let size = IrradianceTableSize::default();
    let inputs: Vec<[f32; 4]> = (0..5000)
        .map(|_| {
            let r = radii.bottom_m + (radii.top_m - radii.bottom_m) * uniform(&mut rng);
            [r as f32, (2.0 * uniform(&mut rng) - 1.0) as f32, 0.0, 0.0]
        })
        .collect();
    let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        return vec4<f32>(irradiance_uv(x.x, x.y, vec2<u32>(64u, 16u)), 0.0, 0.0);
    }";
    let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
    let column = |k: usize| out.iter().map(|o| o[k] as f64).collect::<Vec<_>>();
    check("irradiance_uv.u", &inputs, &column(0), 2, |x| irradiance_uv(&radii, size, x[0], x[1])[0]);
    check("irradiance_uv.v", &inputs, &column(1), 2, |x| irradiance_uv(&radii, size, x[0], x[1])[1]);
}

/// The sky-view table's mapping both ways, and where its texels are evaluated, for cameras
/// on the ground, at 10 km and from space (where the table spans the limb alone).
#[test]
fn sky_view_mapping_matches_its_twins_both_ways() {
    use atmo_core::parameterisation::{
        SkyViewTableSize, sky_view_angles, sky_view_texel_uv, sky_view_uv, sky_view_zenith_range,
    };
    let Some(ctx) = gpu() else { return };
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let u = AtmosphereUniform::from_model(&model, 0);
    let radii = uniform_radii(&u);
    let size = SkyViewTableSize::default();
    let mut rng = Pcg64::seed_from_u64(21);
    for alt in [0.0, 10_000.0, 1e6] {
        let (t0, th) = sky_view_zenith_range(&radii, radii.bottom_m + alt);
        let range = [t0 as f32, th as f32];
        let range64 = (range[0] as f64, range[1] as f64);
        // (theta, phi): random, then the ends and both sides of the horizon.
        let mut inputs: Vec<[f32; 4]> = (0..4000)
            .map(|_| {
                [
                    (t0 + (std::f64::consts::PI - t0) * uniform(&mut rng)) as f32,
                    (std::f64::consts::PI * uniform(&mut rng)) as f32,
                    0.0,
                    0.0,
                ]
            })
            .collect();
        for theta in [t0, th - 1e-3, th - 1e-6, th + 1e-6, th + 1e-3, std::f64::consts::PI] {
            for phi in [0.0, 1e-4, 1.0, std::f64::consts::PI] {
                inputs.push([theta as f32, phi as f32, 0.0, 0.0]);
            }
        }
        let kernel = format!(
            "fn kernel(x: vec4<f32>) -> vec4<f32> {{
                let uv = sky_view_uv(vec2<u32>({}u, {}u), vec2<f32>({:e}, {:e}), x.x, x.y);
                return vec4<f32>(uv, sky_view_angles(vec2<u32>({}u, {}u), vec2<f32>({:e}, {:e}), x.xy));
            }}",
            size.width, size.height, range[0], range[1], size.width, size.height, range[0], range[1]
        );
        let out = evaluate(&ctx, &u, &kernel, &inputs).unwrap();
        let column = |k: usize| out.iter().map(|o| o[k] as f64).collect::<Vec<_>>();
        check(&format!("sky_view_uv.u ({alt} m)"), &inputs, &column(0), 2, |x| {
            sky_view_uv(size, range64, x[0], x[1])[0]
        });
        check(&format!("sky_view_uv.v ({alt} m)"), &inputs, &column(1), 2, |x| {
            sky_view_uv(size, range64, x[0], x[1])[1]
        });
        // The inverse at uv = the inputs read as coordinates in [0, 1].
        let uv_inputs: Vec<[f32; 4]> =
            inputs.iter().map(|x| [x[0] / std::f32::consts::PI, x[1] / std::f32::consts::PI, 0.0, 0.0]).collect();
        let out = evaluate(
            &ctx,
            &u,
            &kernel
                .replace("return vec4<f32>(uv, sky_view_angles(", "_ = uv; return vec4<f32>(0.0, 0.0, sky_view_angles(")
                .replace("x.xy));", "vec2<f32>(x.x, x.y)));"),
            &uv_inputs,
        )
        .unwrap();
        let column = |k: usize| out.iter().map(|o| o[k] as f64).collect::<Vec<_>>();
        check(&format!("sky_view_angles.theta ({alt} m)"), &uv_inputs, &column(2), 2, |x| {
            sky_view_angles(size, range64, [x[0], x[1]]).0
        });
        check(&format!("sky_view_angles.phi ({alt} m)"), &uv_inputs, &column(3), 2, |x| {
            sky_view_angles(size, range64, [x[0], x[1]]).1
        });
    }
    // Texel coordinates: exact for every texel of the default size.
    let inputs: Vec<[f32; 4]> = (0..size.height)
        .flat_map(|y| (0..size.width).step_by(17).map(move |x| [x as f32, y as f32, 0.0, 0.0]))
        .collect();
    let kernel = format!(
        "fn kernel(x: vec4<f32>) -> vec4<f32> {{ return vec4<f32>(sky_view_texel_uv(vec2<u32>({}u, {}u), vec2<u32>(x.xy)), 0.0, 0.0); }}",
        size.width, size.height
    );
    let out = evaluate(&ctx, &u, &kernel, &inputs).unwrap();
    for (x, o) in inputs.iter().zip(&out) {
        let cpu = sky_view_texel_uv(size, x[0] as u32, x[1] as u32);
        for k in 0..2 {
            assert!((o[k] as f64 - cpu[k]).abs() <= 1e-7, "texel {x:?}: {o:?} vs {cpu:?}");
        }
    }
}

/// `transmittance_uv_h` (the altitude carried beside f32's `r`) near the ground, where `r`
/// alone rounds the altitude to 0.5 m and the table's lowest rows are ~15 m apart: against
/// the f64 mapping at `r_bottom + alt`.
#[test]
fn transmittance_mapping_with_the_altitude_matches_its_twin_near_the_ground() {
    let Some(ctx) = gpu() else { return };
    for preset in [Preset::Earth, Preset::Fog] {
        transmittance_mapping_near_the_ground(&ctx, preset);
    }
}

fn transmittance_mapping_near_the_ground(ctx: &GpuContext, preset: Preset) {
    let model = AtmosphereModel::new(&preset.atmosphere()).unwrap();
    let u = AtmosphereUniform::from_model(&model, 0);
    let (radii, k) = (uniform_radii(&u), u.axes[0] as f64);
    let size = TransmittanceTableSize::default();
    let mut inputs = vec![];
    for alt in [0.0f64, 1e-3, 0.12, 0.5, 1.0, 3.0, 15.0, 100.0] {
        for mu in [0.0f64, 1e-4, 3e-3, 0.02, 0.1, 0.5, 1.0] {
            inputs.push([(radii.bottom_m + alt) as f32, mu as f32, alt as f32, 0.0]);
        }
    }
    let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        return vec4<f32>(transmittance_uv_h(x.x, x.z, x.y, vec2<u32>(256u, 64u)), 0.0, 0.0);
    }";
    let out = evaluate(ctx, &u, kernel, &inputs).unwrap();
    let twin = |x: &[f32; 4]| transmittance_uv(&radii, size, k, radii.bottom_m + x[2] as f64, x[1] as f64);
    let mut worst: f64 = 0.0;
    for (x, o) in inputs.iter().zip(&out) {
        let want = twin(x);
        for k in 0..2 {
            // In texels: what the read depends on.
            let e = (o[k] as f64 - want[k]).abs() * [256.0, 64.0][k];
            worst = worst.max(e);
        }
    }
    eprintln!("{}: transmittance_uv_h near the ground: largest error {worst:.2e} texel", preset.name());
    assert!(worst <= 1e-3, "{worst:.2e} texel");
    // Without the altitude (from r alone), the row coordinate near the ground is off by more.
    let kernel_r = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        return vec4<f32>(transmittance_uv(x.x, x.y, vec2<u32>(256u, 64u)), 0.0, 0.0);
    }";
    let out_r = evaluate(ctx, &u, kernel_r, &inputs).unwrap();
    let worst_r = inputs.iter().zip(&out_r).map(|(x, o)| (o[1] as f64 - twin(x)[1]).abs() * 64.0).fold(0.0, f64::max);
    eprintln!(
        "{}: transmittance_uv from r alone near the ground: largest row error {worst_r:.2e} texel",
        preset.name()
    );
    assert!(worst_r > 10.0 * worst.max(1e-6));
}

#[test]
fn scattering_mapping_along_a_texel_ray_matches_its_twin() {
    // The multiple-scattering pass's reads: every texel of a table, at nodes from the ray's
    // origin to its end (the shader's radius and altitude along the ray, as its march has
    // them), Earth's axes, the hazy preset's and the fog's.
    use atmo_core::parameterisation::{ScatteringTableSize, scattering_texel_ray, scattering_uvwz_along_ray};
    let Some(ctx) = gpu() else { return };
    let size = ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 };
    let [w, h, d] = size.extent_3d();
    for (name, model) in models() {
        let u = AtmosphereUniform::from_model(&model, 0);
        let radii = uniform_radii(&u);
        let axes = uniform_axes(&u);
        let fractions = [0.0f32, 1e-4, 0.01, 0.3, 0.7, 0.99, 0.9999, 1.0];
        let mut inputs = vec![];
        for z in 0..d {
            for y in 0..h {
                for x in 0..w {
                    for f in fractions {
                        inputs.push([x as f32 + 0.5, y as f32 + 0.5, z as f32 + 0.5, f]);
                    }
                }
            }
        }
        let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
            let size = vec4<u32>(8u, 32u, 8u, 4u);
            let ray = scattering_texel_ray(x.xyz, size);
            let d = x.w * ray.p.d_end;
            let r_d = radius_along_ray_b(ray.p.r, ray.p.b, d);
            let h_d = altitude_along_ray_b(ray.p.r, ray.p.h, ray.p.b, d);
            return scattering_uvwz_along_ray(ray, d, r_d, h_d, size);
        }";
        let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
        let extent = [size.nu - 1, size.mu_s, size.mu, size.r].map(|n| n as f64);
        // Per coordinate, in texels (nu in slices). Over the last 1% of a ground ray the
        // ground half is steep in the distance left (a ~ sqrt(D - d), and the fog's
        // x = a^0.25), and near the end of the rays that graze the ground a node's altitude
        // falls as the square of the distance left to the tangent point, which the shader's
        // f32 b = r mu (to 0.016 m at 250 km) moves: looser there.
        let mut worst = [[(0.0f64, [0.0f32; 4]); 4]; 2];
        for (x, o) in inputs.iter().zip(&out) {
            let ray = scattering_texel_ray(&radii, size, axes, [x[0], x[1], x[2]].map(|v| v as f64));
            let cpu = scattering_uvwz_along_ray(&radii, size, axes, &ray, x[3] as f64 * ray.length_m);
            let near_end = x[1] < (h / 2) as f32 && x[3] > 0.99;
            for k in 0..4 {
                let e = (o[k] as f64 - cpu[k]).abs() * extent[k];
                let w = &mut worst[near_end as usize][k];
                if e > w.0 {
                    *w = (e, *x);
                }
            }
        }
        eprintln!(
            "{name} scattering_uvwz_along_ray, largest error in texels [nu, mu_s, mu, r], then near the ground rays' ends: {worst:?}"
        );
        // Measured: at most 1.2e-5 texel (fog, mu); over the ground rays' last 1% up to 1.2e-3
        // (fog, mu, the ray tangent to the ground).
        for (k, (away, near)) in worst[0].iter().zip(&worst[1]).enumerate() {
            assert!(away.0 <= 5e-5, "{name} [{k}]: {away:?}");
            assert!(near.0 <= 5e-3, "{name} [{k}] near the ground rays' ends: {near:?}");
        }
    }
}

#[test]
fn a_texel_moved_to_another_table_matches_its_twin() {
    // The combine and resample passes' reads: every texel of a table in a coarser one.
    use atmo_core::parameterisation::{ScatteringTableSize, scattering_texel_uvwz, scattering_uvw_in_table};
    let Some(ctx) = gpu() else { return };
    let from = ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 };
    let to = ScatteringTableSize { r: 4, mu: 16, mu_s: 4, nu: 2 };
    let [w, h, d] = from.extent_3d();
    let mut inputs = vec![];
    for z in 0..d {
        for y in 0..h {
            for x in 0..w {
                inputs.push([x as f32 + 0.5, y as f32 + 0.5, z as f32 + 0.5, 0.0]);
            }
        }
    }
    let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
        let from_size = vec4<u32>(8u, 32u, 8u, 4u);
        let to_size = vec4<u32>(4u, 16u, 4u, 2u);
        return vec4<f32>(scattering_uvw_in_table(scattering_texel_uvwz(x.xyz, from_size), from_size, to_size), 0.0);
    }";
    let (_, model) = models().remove(0);
    let u = AtmosphereUniform::from_model(&model, 0);
    let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
    let extent = [to.mu_s, to.mu, to.r].map(|n| n as f64);
    let mut worst = 0.0f64;
    for (x, o) in inputs.iter().zip(&out) {
        let cpu = scattering_uvw_in_table(from, to, scattering_texel_uvwz(from, [x[0], x[1], x[2]].map(|v| v as f64)));
        for k in 0..3 {
            worst = worst.max((o[k] as f64 - cpu[k]).abs() * extent[k]);
        }
    }
    eprintln!("scattering_uvw_in_table: largest error {worst:.2e} texel");
    // Measured: 7.6e-7 texel (a few f32 roundings of coordinates near 1).
    assert!(worst <= 2e-6, "{worst:e} texel");
}

#[test]
fn planet_shadow_interval_matches_its_twin() {
    // The part of a ray in the planet's shadow (where single scattering's march splits):
    // random valid (altitude, mu, mu_s, nu), then altitudes and suns of the extremes matrix
    // with views along the nu range's ends, where the ray runs along the shadow's edge.
    use atmo_core::geometry::planet_shadow_interval;
    let Some(ctx) = gpu() else { return };
    let d_end = 1.0e7;
    for (name, model) in models() {
        let u = AtmosphereUniform::from_model(&model, 0);
        let radii = uniform_radii(&u);
        let mut rng = Pcg64::seed_from_u64(7);
        let mut inputs = vec![];
        let mut push = |alt: f64, mu: f64, mu_s: f64, x: f64| {
            let s = ((1.0 - mu * mu) * (1.0 - mu_s * mu_s)).max(0.0).sqrt();
            inputs.push([
                alt as f32,
                mu as f32,
                mu_s as f32,
                (mu * mu_s + s * (2.0 * x - 1.0)).clamp(-1.0, 1.0) as f32,
            ]);
        };
        for _ in 0..4000 {
            let alt = (radii.top_m - radii.bottom_m) * uniform(&mut rng).powi(2);
            let (mu, mu_s, x) = (2.0 * uniform(&mut rng) - 1.0, 2.0 * uniform(&mut rng) - 1.0, uniform(&mut rng));
            push(alt, mu, mu_s, x);
        }
        for alt in [0.0, 1e-3, 1.0, 27_000.0, radii.top_m - radii.bottom_m] {
            let mh = horizon_mu(&radii, radii.bottom_m + alt);
            for mu in [-1.0, mh - 1e-7, mh, mh + 1e-7, -0.1, 0.1, 1.0] {
                for mu_s in [-1.0, -0.2, mh, -0.0872, 0.0, 0.1, 1.0] {
                    for x in [0.0, 0.5, 1.0] {
                        push(alt, mu, mu_s, x);
                    }
                }
            }
        }
        let kernel = "fn kernel(x: vec4<f32>) -> vec4<f32> {
            let t = planet_shadow_interval(bottom_radius() + x.x, x.x, x.y, x.z, x.w, 1.0e7);
            return vec4<f32>(t, 0.0, 0.0);
        }";
        let out = evaluate(&ctx, &u, kernel, &inputs).unwrap();
        let twin = |k: usize| {
            move |x: [f64; 4]| {
                let r = radii.bottom_m + x[0];
                planet_shadow_interval(r, x[1], x[2], x[3], radii.bottom_m, d_end).map_or(0.0, |(a, b)| [a, b][k])
            }
        };
        // The module's criterion with the inputs moved one ulp either way: a ray along the
        // shadow's edge (the view and the sun both on the horizon) has its interval or none
        // on the two sides of a rounding.
        for k in 0..2 {
            let f = twin(k);
            let (mut worst, mut plain) = (0.0f64, 0);
            for (x, o) in inputs.iter().zip(&out) {
                let x = x.map(|v| v as f64);
                let c = f(x);
                let kappa: f64 = (0..4)
                    .map(|i| {
                        [1.0, -1.0]
                            .map(|sign| {
                                let mut y = x;
                                y[i] += sign * ulp(x[i]);
                                (f(y) - c).abs()
                            })
                            .into_iter()
                            .fold(0.0, f64::max)
                    })
                    .sum();
                let err = (o[k] as f64 - c).abs();
                assert!(
                    err <= TOLERANCE * c.abs() + 4.0 * kappa,
                    "{name} [{k}] {x:?}: gpu {}, twin {c}, κ {kappa:e}",
                    o[k]
                );
                let rel = if c != 0.0 { err / c.abs() } else { err };
                worst = worst.max(rel);
                plain += usize::from(rel <= TOLERANCE);
            }
            eprintln!(
                "{name} planet_shadow_interval [{k}]: largest relative error {worst:.2e}, {:.3}% of {} within 1e-5",
                100.0 * plain as f64 / inputs.len() as f64,
                inputs.len()
            );
        }
    }
}
