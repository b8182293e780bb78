//! The fog preset's orders 1..K (`ReferenceSettings::fast()`, no tail) against the path
//! tracer stopped after K events, or every order to convergence (the tail added) against
//! the full path tracer with `K` >= 100: from the ground (the zenith, the horizon 90 deg
//! from the sun, 30 deg up away from it) and from 50 m (the zenith, the horizon, 30 deg
//! down away from the sun), sun 30 deg from the zenith, 550 nm, 2 000 000 paths a value
//! (100 000 were too few in fog: the estimates of the view 30 deg up away from the sun
//! spread over -15..+8% between seeds, beyond their standard errors).
//!
//! With `K` < 100 the view that meets the ground (30 deg down from 50 m) is not comparable:
//! the solution lights the ground with the sky light of orders 1..K (its last order's too,
//! as a converged solution should), one event more than the path tracer's `K`.
//!
//! `ROWS=n` / `TROWS=n` set the scattering tables' / transmittance table's altitude rows,
//! `MSTEPS=n` / `MDTAU=x` the multiple-scattering march's least steps / largest optical
//! depth a step (`fast()`: 30 / 0.1),
//! `NU=n` / `MU=n` their `nu` / `mu` texels, `REFINE=k` the altitude axis's ground
//! refinement, `SKYP=q` the sky rays' axis exponent, `DIRS=a,b` the density's directions,
//! `ALBEDO=a` the ground's albedo, `IRR=n` the irradiance table's `mu_s` texels, `EPS=x` the
//! convergence test's epsilon (with `K` >= 100), `COARSE_FROM=k` with `COARSE_MU=n` /
//! `COARSE_NU=n` / `COARSE_ROWS=n` the orders from `k` on solved on smaller tables
//! (`ReferenceSettings::coarse_orders`), `PATHS=n` / `SEED=s` the path tracer's paths a
//! value (2 000 000) and seed (8), `EXTRA_VIEWS="alt,zenith,azimuth;..."` views (altitude m,
//! view zenith and azimuth from the sun's, deg) evaluated after the others, `BAND=a,b` the suns solved for (zenith angles, degrees:
//! `ReferenceSettings::sun_zenith_band_deg`), `CUBIC=1` the tables read cubically between `nu`
//! slices (`ReferenceSettings::cubic_nu_reads`), `CUBIC_MU=1` between `mu` rows
//! (`ReferenceSettings::cubic_mu_reads`), `STEPS=exponential` the multiple-scattering
//! marches' steps weighed with their transmittance exact
//! (`ReferenceSettings::multiple_scattering_step_rule`), `AZIMUTH=1` the `nu` axis uniform
//! in the azimuth (`ReferenceSettings::nu_axis_uniform_in_azimuth`), `CUBIC_R=1` the tables
//! read cubically between altitude planes (`ReferenceSettings::cubic_altitude_reads`). `GROUND_VIEWS=1` replaces the views by views down to the
//! ground (from 1 mm, where the ground's radiance is its irradiance times albedo / pi, then
//! from 10 m and 50 m) and prints the ground's irradiance (sun and sky), to tell an error
//! of the ground's irradiance from one of the light scattered on the way (README, "Fog");
//! `GROUND_VIEWS=both` evaluates those after the others, from one solution.
//! Each view's radiance read from the tables alone is printed above it.
//!
//! The solver runs at 550 nm alone (the convergence test then looks at it alone). With
//! `--bruneton-nu` the scattering tables keep Bruneton's `nu` axis over `[-1, 1]` instead of
//! the fog's, over each `(mu, mu_s)`'s own range; with `--linear-altitude` the tables are
//! read linearly between altitude texels instead of in their logarithm.
//!
//! `cargo run -p atmo-core --release --example fog_all_orders -- K [--bruneton-nu]
//! [--linear-altitude]` (K = 5: 2 minutes here; all orders: about 17 linear, 29 in the log
//! beside other work; with `BAND=27,33` 5 minutes, every view the same to 0.1 points).
use atmo_core::pathtracer::{PathTracerSettings, radiance_at, view_cosines as angles};
use atmo_core::reference::{Medium, ReferenceSettings, solve};
use atmo_core::{AtmosphereModel, Preset};

/// The sun's zenith angle of every view, degrees.
const SUN_ZENITH_DEG: f64 = 30.0;

/// The environment variable `name` parsed, if set and valid.
fn knob<T: std::str::FromStr>(name: &str) -> Option<T> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

fn main() {
    let k: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(5);
    let mut atmosphere = Preset::Fog.atmosphere();
    if let Some(a) = knob("ALBEDO") {
        atmosphere.ground_albedo = a;
    }
    let mut model = AtmosphereModel::new(&atmosphere).unwrap().at_wavelengths(&[550.0]);
    model.nu_axis_in_range &= !std::env::args().any(|a| a == "--bruneton-nu");
    model.altitude_interpolation_in_log &= !std::env::args().any(|a| a == "--linear-altitude");
    let start = std::time::Instant::now();
    let settings = if k >= 100 {
        ReferenceSettings { max_orders: 200, ..ReferenceSettings::fast() }
    } else {
        ReferenceSettings { max_orders: k, epsilon: 0.0, extrapolate_tail: false, ..ReferenceSettings::fast() }
    };
    let mut settings = settings;
    if let Some(rows) = knob("ROWS") {
        settings.scattering_size.r = rows;
        settings.multiple_scattering_size.r = rows;
    }
    if let Some(nu) = knob("NU") {
        settings.scattering_size.nu = nu;
        settings.multiple_scattering_size.nu = nu;
    }
    if let Some(mu) = knob("MU") {
        settings.scattering_size.mu = mu;
        settings.multiple_scattering_size.mu = mu;
    }
    if let Some(steps) = knob("MSTEPS") {
        settings.multiple_scattering_march.min_steps = steps;
    }
    if let Some(dtau) = knob("MDTAU") {
        settings.multiple_scattering_march.max_step_optical_depth = dtau;
    }
    if let Some(width) = knob("IRR") {
        settings.irradiance_size.width = width;
    }
    if let Some(epsilon) = knob("EPS") {
        settings.epsilon = epsilon;
    }
    if let Some(rows) = knob("TROWS") {
        settings.transmittance_size.height = rows;
    }
    if let Some(q) = knob("SKYP") {
        model.sky_ray_exponent = q;
    }
    if let Some(dirs) = knob::<String>("DIRS") {
        let counts: Vec<usize> = dirs.split(',').filter_map(|v| v.parse().ok()).collect();
        if let [a, b] = counts[..] {
            settings.density_directions = [a, b];
        }
    }
    if let Some(band) = knob::<String>("BAND") {
        let zeniths: Vec<f64> = band.split(',').filter_map(|v| v.parse().ok()).collect();
        if let [a, b] = zeniths[..] {
            settings.sun_zenith_band_deg = Some([a, b]);
        }
    }
    settings.cubic_nu_reads = knob::<u32>("CUBIC") == Some(1);
    settings.cubic_mu_reads = knob::<u32>("CUBIC_MU") == Some(1);
    settings.nu_axis_uniform_in_azimuth = knob::<u32>("AZIMUTH") == Some(1);
    settings.cubic_altitude_reads = knob::<u32>("CUBIC_R") == Some(1);
    if knob::<String>("STEPS").as_deref() == Some("exponential") {
        settings.multiple_scattering_step_rule = atmo_core::reference::StepRule::Exponential;
    }
    if let Some(from_order) = knob("COARSE_FROM") {
        let fine = settings.multiple_scattering_size;
        let size = atmo_core::parameterisation::ScatteringTableSize {
            r: knob("COARSE_ROWS").unwrap_or(fine.r),
            mu: knob("COARSE_MU").unwrap_or(fine.mu),
            mu_s: fine.mu_s,
            nu: knob("COARSE_NU").unwrap_or(fine.nu),
        };
        settings.coarse_orders = Some(atmo_core::reference::CoarseOrders { from_order, size });
    }
    settings.ground_plane_on_the_ground = knob::<u32>("ON_GROUND") == Some(1);
    if let Some(k) = knob("REFINE") {
        model.altitude_ground_refinement = k;
    }
    let fog = solve(&model, &settings, |o, a| eprintln!("order {o}: {a:.3e} ({:.0?})", start.elapsed()));
    println!("fog: {} orders (converged: {}) {:.0?}", fog.orders_used, fog.converged, start.elapsed());
    let channel = 0;
    let medium = Medium::from_model(&model).swap_remove(channel);
    let pt = PathTracerSettings {
        samples: knob("PATHS").unwrap_or(2_000_000),
        seed: knob("SEED").unwrap_or(8),
        max_bounces: if k >= 100 { 10_000 } else { k },
    };
    let view_set = std::env::var("GROUND_VIEWS").ok();
    let ground_views = view_set.is_some();
    let sky_cases = vec![
        (
            0.0,
            vec![
                angles(0.0, SUN_ZENITH_DEG, 0.0),
                angles(90.0, SUN_ZENITH_DEG, 90.0),
                angles(60.0, SUN_ZENITH_DEG, 180.0),
            ],
        ),
        (
            50.0,
            vec![
                angles(0.0, SUN_ZENITH_DEG, 0.0),
                angles(90.0, SUN_ZENITH_DEG, 90.0),
                angles(120.0, SUN_ZENITH_DEG, 180.0),
            ],
        ),
    ];
    // EXTRA_VIEWS="alt,zenith,azimuth;...": views (altitude m, view zenith and azimuth from
    // the sun, deg) evaluated after the others.
    let extra: Vec<_> = std::env::var("EXTRA_VIEWS")
        .ok()
        .map(|v| {
            v.split(';')
                .filter_map(|view| {
                    let x: Vec<f64> = view.split(',').filter_map(|a| a.trim().parse().ok()).collect();
                    (x.len() == 3).then(|| (x[0], vec![angles(x[1], SUN_ZENITH_DEG, x[2])]))
                })
                .collect()
        })
        .unwrap_or_default();
    let cases = if ground_views {
        // The ground alone (1 mm: its radiance is albedo / pi times its irradiance, in any
        // direction down), then ever longer paths to it; GROUND_VIEWS=both: after the others.
        let both = view_set.as_deref() == Some("both");
        let ground = vec![
            (1e-3, vec![angles(150.0, SUN_ZENITH_DEG, 180.0), angles(120.0, SUN_ZENITH_DEG, 90.0)]),
            (10.0, vec![angles(120.0, SUN_ZENITH_DEG, 180.0)]),
            (
                50.0,
                vec![
                    angles(120.0, SUN_ZENITH_DEG, 180.0),
                    angles(100.0, SUN_ZENITH_DEG, 180.0),
                    angles(150.0, SUN_ZENITH_DEG, 180.0),
                    angles(120.0, SUN_ZENITH_DEG, 0.0),
                ],
            ),
        ];
        if both { sky_cases.into_iter().chain(ground).collect() } else { ground }
    } else {
        sky_cases
    };
    let cases: Vec<_> = cases.into_iter().chain(extra).collect();
    if ground_views {
        let uv = atmo_core::parameterisation::irradiance_uv(
            &model.radii,
            fog.settings.irradiance_size,
            model.radii.bottom_m,
            SUN_ZENITH_DEG.to_radians().cos(),
        );
        let (sun, sky) = (fog.direct_irradiance.sample(uv, channel), fog.indirect_irradiance.sample(uv, channel));
        println!(
            "ground irradiance, W/(m^2 nm): sun {sun:.5e}, sky {sky:.5e} (the sky {:.1}%)",
            100.0 * sky / (sun + sky)
        );
    }
    for (alt, views) in cases {
        let r = model.radii.bottom_m + alt;
        for (mu, mu_s, nu) in views {
            let traced = std::time::Instant::now();
            let t = radiance_at(&medium, r, mu, mu_s, nu, &pt);
            let traced = traced.elapsed();
            let reference = fog.radiance(r, mu, mu_s, nu)[channel];
            let from_tables = fog.radiance_from_tables(r, mu, mu_s, nu)[channel];
            println!("  (read from the tables {from_tables:.5e}: {:+.1}%)", 100.0 * (from_tables / reference - 1.0));
            let comparable = k >= 100 || !atmo_core::geometry::ray_intersects_ground(&model.radii, r, mu);
            println!(
                "{alt} m mu {mu:.3} nu {nu:.3}: reference {reference:.5e}, path tracer {:.5e} +- {:.1e} ({traced:.0?}): {:+.1}%{}",
                t.mean,
                t.std_error,
                100.0 * (reference / t.mean - 1.0),
                if comparable { "" } else { " (not comparable: orders 1..K of sky light on the ground)" }
            );
        }
    }
}
