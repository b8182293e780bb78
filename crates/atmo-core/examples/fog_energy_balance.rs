//! Energy conservation in a fog that absorbs nothing, a check that needs no second method.
//!
//! The fog preset with its aerosols' single-scattering albedo set to 1 and no ozone (550 nm,
//! sun 30° from the zenith, ground albedo `A` = 0.1): nothing is absorbed in the air, so the
//! net downward flux
//!
//! `F(h) = mu_s E_sun T_sun(h) + ∫ L(h, w) w_z dω`  (w the view direction, z up)
//!
//! is the same at every altitude `h` of a plane-parallel layer, and at the ground it is
//! `(1 - A) E_ground`, what the ground absorbs (a fog 100 m deep on a 6360 km planet is
//! plane-parallel to about 1e-4). Each flux is integrated over 24 x 24 directions stratified in
//! `w_z²` (cosine-weighted) and azimuth, jittered, each an independent path-tracer estimate
//! (its own seed: with one seed for all the directions their errors do not average out and the
//! balance came out 1..2% off). `--reference` adds the orders solver (`ReferenceSettings::fast()`
//! to convergence; 42 orders, about 25..33 minutes here; with `BAND=27,33` 5 minutes, the
//! same fluxes to 4..5 digits) on the same directions.
//!
//! `cargo run -p atmo-core --release --example fog_energy_balance [-- PATHS [--reference]]`
//! (PATHS a direction, 2048 by default: about 25 s an altitude here); `HEIGHTS=0,20,500` sets the
//! altitudes (m; 0 first: the balance is against the ground's); for the reference `BAND=a,b`
//! the suns it solves for (`ReferenceSettings::sun_zenith_band_deg`, zenith angles in
//! degrees), `ROWS=n` / `TROWS=n` its scattering tables' / transmittance table's altitude rows, `NU=n`
//! their `nu` texels, `REFINE=k` their ground refinement, `CUBIC=1` their reads cubic between
//! `nu` slices (`ReferenceSettings::cubic_nu_reads`), `MARCH=steps,tau` the multiple-scattering
//! march's least steps and largest optical depth a step (`fast()`: 30, 0.1), `THIN_LAYER=1`
//! `ReferenceSettings::thin_layer()` instead of `fast()` (`CUBIC=0` then reads `nu` linearly),
//! `STEPS=exponential` the march's steps with their transmittance exact
//! (`ReferenceSettings::multiple_scattering_step_rule`).
use atmo_core::pathtracer::{PathTracerSettings, radiance_at};
use atmo_core::reference::transmittance::transmittance_to_top;
use atmo_core::reference::{MarchSettings, Medium, ReferenceSettings, solve};
use atmo_core::{AtmosphereModel, Preset};
use std::f64::consts::PI;

/// The sun's zenith angle, degrees.
const SUN_ZENITH_DEG: f64 = 30.0;
/// Strata per axis of each flux's directions.
const STRATA: usize = 24;

/// Downward and upward flux (W/(m² nm)) at radius `r` of the radiance `radiance(r, mu, nu, seed)`,
/// integrated over the directions of each hemisphere, with their standard errors.
fn hemisphere_flux(r: f64, mu_s: f64, up: bool, radiance: &dyn Fn(f64, f64, f64, u64) -> (f64, f64)) -> (f64, f64) {
    // xorshift64: the jitter inside each stratum (any fixed sequence does).
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut jitter = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut sum, mut variance) = (0.0, 0.0);
    for i in 0..STRATA {
        for j in 0..STRATA {
            let u = (i as f64 + jitter()) / STRATA as f64;
            let phi = 2.0 * PI * (j as f64 + jitter()) / STRATA as f64;
            let mu = if up { u.sqrt() } else { -u.sqrt() };
            let nu = mu * mu_s + ((1.0 - mu * mu) * (1.0 - mu_s * mu_s)).sqrt() * phi.cos();
            let seed = (i * STRATA + j) as u64 + if up { 1 << 20 } else { 0 } + (r.to_bits() % 1_000_003) * 7919;
            let (l, e) = radiance(r, mu, nu, seed);
            sum += l;
            variance += e * e;
        }
    }
    let n = (STRATA * STRATA) as f64;
    (PI * sum / n, PI * variance.sqrt() / n)
}

/// The environment variable `name` as a comma-separated list of numbers, if set.
fn list_knob(name: &str) -> Option<Vec<f64>> {
    std::env::var(name).ok().map(|v| v.split(',').filter_map(|x| x.parse().ok()).collect())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let paths: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(2048);
    let with_reference = args.iter().any(|a| a == "--reference");
    let heights: Vec<f64> = list_knob("HEIGHTS").unwrap_or(vec![0.0, 20.0, 100.0, 500.0]);
    let mut atmosphere = Preset::Fog.atmosphere();
    atmosphere.ozone = None;
    if let Some(mie) = atmosphere.mie.as_mut() {
        for layer in &mut mie.layers {
            layer.single_scattering_albedo = 1.0;
        }
    }
    let albedo = atmosphere.ground_albedo;
    let model = AtmosphereModel::new(&atmosphere).unwrap().at_wavelengths(&[550.0]);
    let medium = Medium::from_model(&model).swap_remove(0);
    let mu_s = SUN_ZENITH_DEG.to_radians().cos();
    let bottom = model.radii.bottom_m;
    // The sun's direct flux at h, its transmittance marched finely (0.001 optically a step).
    let fine = MarchSettings { min_steps: 10_000, max_step_optical_depth: 1e-3 };
    let direct_flux = |h: f64| mu_s * medium.solar_irradiance * transmittance_to_top(&medium, bottom + h, mu_s, &fine);
    let direct: Vec<f64> = heights.iter().map(|&h| direct_flux(h)).collect();
    // Per altitude: (sky light down, light up, net down) and the net's standard error.
    let balance = |name: &str, radiance: &dyn Fn(f64, f64, f64, u64) -> (f64, f64)| -> Vec<[f64; 3]> {
        let fluxes: Vec<[f64; 4]> = heights
            .iter()
            .zip(&direct)
            .map(|(&h, &sun)| {
                let (down, down_e) = hemisphere_flux(bottom + h, mu_s, true, radiance);
                // On the ground the light up is the ground's, A E_ground, in every direction.
                if h <= 0.0 {
                    let up = albedo * (sun + down);
                    return [down, up, sun + down - up, (1.0 - albedo) * down_e];
                }
                let (up, up_e) = hemisphere_flux(bottom + h, mu_s, false, radiance);
                [down, up, sun + down - up, (down_e * down_e + up_e * up_e).sqrt()]
            })
            .collect();
        for (h, f) in heights.iter().zip(&fluxes) {
            println!(
                "{name} {h} m: sky down {:.5e}, up {:.5e}, net {:.5e} +- {:.1e}: {:+.2}% of the ground's",
                f[0],
                f[1],
                f[2],
                f[3],
                100.0 * (f[2] / fluxes[0][2] - 1.0)
            );
        }
        fluxes.iter().map(|f| [f[0], f[1], f[2]]).collect()
    };
    println!("ground albedo {albedo}, the sun's flux at the top {:.5e} W/(m^2 nm)", mu_s * medium.solar_irradiance);
    let start = std::time::Instant::now();
    let settings = PathTracerSettings { samples: paths, seed: 0, max_bounces: 100_000 };
    let traced = balance("path tracer", &|r, mu, nu, seed| {
        let e = radiance_at(&medium, r, mu, mu_s, nu, &PathTracerSettings { seed, ..settings });
        (e.mean, e.std_error)
    });
    println!("path tracer: {:.0?}", start.elapsed());
    if with_reference {
        let start = std::time::Instant::now();
        let base =
            if list_knob("THIN_LAYER").is_some() { ReferenceSettings::thin_layer() } else { ReferenceSettings::fast() };
        let mut settings = ReferenceSettings { max_orders: 200, ..base };
        let mut model = model.clone();
        if let Some([a, b]) = list_knob("BAND").as_deref() {
            settings.sun_zenith_band_deg = Some([*a, *b]);
        }
        if let Some(rows) = list_knob("ROWS").and_then(|v| v.first().copied()) {
            settings.scattering_size.r = rows as u32;
            settings.multiple_scattering_size.r = rows as u32;
        }
        if let Some(nu) = list_knob("NU").and_then(|v| v.first().copied()) {
            settings.scattering_size.nu = nu as u32;
            settings.multiple_scattering_size.nu = nu as u32;
        }
        if let Some(rows) = list_knob("TROWS").and_then(|v| v.first().copied()) {
            settings.transmittance_size.height = rows as u32;
        }
        if let Some(k) = list_knob("REFINE").and_then(|v| v.first().copied()) {
            model.altitude_ground_refinement = k;
        }
        if let Some(cubic) = list_knob("CUBIC") {
            settings.cubic_nu_reads = cubic.first() == Some(&1.0);
        }
        if std::env::var("STEPS").as_deref() == Ok("exponential") {
            settings.multiple_scattering_step_rule = atmo_core::reference::StepRule::Exponential;
        }
        if let Some([steps, dtau]) = list_knob("MARCH").as_deref() {
            settings.multiple_scattering_march =
                MarchSettings { min_steps: *steps as usize, max_step_optical_depth: *dtau };
        }
        let solution = solve(&model, &settings, |order, added| eprintln!("order {order}: {added:.3e}"));
        println!("reference: {} orders, {:.0?}", solution.orders_used, start.elapsed());
        let reference = balance("reference", &|r, mu, nu, _| (solution.radiance(r, mu, mu_s, nu)[0], 0.0));
        for (h, (a, b)) in heights.iter().zip(reference.iter().zip(&traced)) {
            println!(
                "reference against the path tracer at {h} m: sky down {:+.2}%, up {:+.2}%",
                100.0 * (a[0] / b[0] - 1.0),
                100.0 * (a[1] / b[1] - 1.0)
            );
        }
    }
}
