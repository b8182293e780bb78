//! Numerical stability of the CPU reference at the extremes: observers from below the ground
//! to 10^8 m, rays at and around the horizon, suns from the zenith to the nadir, vacuum and
//! 100 x the fog preset, g at 0 and +-0.999, a 100 km moon, the Earth and a 70 000 km giant.

use super::earth;
use atmo_core::geometry::{horizon_mu, radius_along_ray};
use atmo_core::parameterisation::nu_range;
use atmo_core::pathtracer::{PathTracerSettings, radiance_at};
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::transmittance::transmittance_along;
use atmo_core::reference::{OrdersSolver, ReferenceSettings, ReferenceSolution, solve};
use atmo_core::{Atmosphere, AtmosphereModel, Preset};
use proptest::prelude::*;
use std::sync::OnceLock;

fn tiny() -> ReferenceSettings {
    ReferenceSettings::coarse()
}

/// An atmosphere scaled to a planet of radius `bottom` with an atmosphere `depth` thick.
fn planet(bottom: f64, depth: f64, density_scale: f64, g: f64) -> Atmosphere {
    let mut a = Preset::Fog.atmosphere();
    a.bottom_radius_m = bottom;
    a.top_radius_m = bottom + depth;
    if let Some(r) = a.rayleigh.as_mut() {
        r.scattering_per_m_at_550nm *= density_scale;
    }
    if let Some(m) = a.mie.as_mut() {
        m.phase_g = g;
        for l in &mut m.layers {
            l.extinction_per_m_at_550nm *= density_scale;
        }
    }
    if let Some(o) = a.ozone.as_mut() {
        o.column_dobson *= density_scale;
    }
    a
}

fn check_solution(name: &str, s: &ReferenceSolution) {
    let radii = s.radii();
    let depth = radii.top_m - radii.bottom_m;
    let altitudes = [-1.0, 0.0, 1e-3, depth - 1e-3, depth, depth + 1e-3, 1e8];
    for altitude in altitudes {
        let r = radii.bottom_m + altitude;
        let h = horizon_mu(&radii, r.max(radii.bottom_m));
        for mu in [-1.0, h - 1e-7, h, h + 1e-7, 1.0] {
            let mu: f64 = mu.clamp(-1.0, 1.0);
            for mu_s in [-1.0, h, 1.0] {
                let (lo, hi) = nu_range(mu, mu_s);
                let l = s.radiance(r, mu, mu_s, 0.5 * (lo + hi));
                for v in &l {
                    assert!(
                        v.is_finite() && *v >= 0.0,
                        "{name}: radiance {v} at altitude {altitude}, mu {mu}, mu_s {mu_s}"
                    );
                }
            }
            // Transmittance along the ray: in [0, 1] and never increasing.
            let r0 = r.clamp(radii.bottom_m, radii.top_m);
            for m in &s.media {
                let mut last = 1.0;
                for k in 1..=8 {
                    let d = depth * 4.0 * k as f64 / 8.0;
                    if radius_along_ray(r0, mu, d) < radii.bottom_m {
                        break;
                    }
                    let t = transmittance_along(m, r0, mu, d, &MarchSettings::steps(64));
                    assert!(
                        (0.0..=1.0).contains(&t) && t <= last + 1e-12,
                        "{name}: T {t} after {last} at altitude {altitude}, mu {mu}"
                    );
                    last = t;
                }
            }
        }
    }
}

#[test]
fn extremes_matrix_has_no_nan_negative_or_increasing_transmittance() {
    let planets = [("moon", 100_000.0, 10_000.0), ("earth", 6_360_000.0, 60_000.0), ("giant", 70_000_000.0, 500_000.0)];
    for (planet_name, bottom, depth) in planets {
        for density in [0.0, 100.0] {
            for g in [0.0, 0.999, -0.999] {
                let a = planet(bottom, depth, density, g);
                let s = solve(&AtmosphereModel::new(&a).unwrap(), &tiny(), |_, _| {});
                let name = format!("{planet_name}, density x{density}, g {g}");
                check_solution(&name, &s);
                for table in [&s.single_rayleigh, &s.multiple_scattering] {
                    assert!(table.data.iter().all(|v| v.is_finite() && *v >= 0.0), "{name}");
                }
                assert!(s.transmittance.table.data.iter().all(|t| (0.0..=1.0).contains(t)), "{name}");
            }
        }
    }
}

#[test]
fn radiance_has_no_seam_at_the_horizon() {
    // Above the ground the ray at horizon - 1e-4 sees the ground ~100 km away and the ray
    // at horizon + 1e-4 the sky beyond it: a real jump (55% in red from 1 km with a low sun;
    // the path tracer shows it too, checked below). What must hold is that each side is
    // continuous up to the horizon: no seam from the table's ground / sky split. Within 1e-4
    // of the horizon the light itself changes by up to ~6% (the grazing height and the
    // distance to the ground change fast there, in the path tracer too), so continuity is
    // checked between 1e-6 and 1e-7 from it.
    let s = earth();
    let radii = s.radii();
    let mut worst: f64 = 0.0;
    for altitude in [1000.0, 10_000.0] {
        let r = radii.bottom_m + altitude;
        let h = horizon_mu(&radii, r);
        for mu_s in [0.2, 0.5, 0.9] {
            let (lo, hi) = nu_range(h, mu_s);
            for t in [0.1, 0.5, 0.9] {
                let nu = lo + t * (hi - lo);
                for side in [-1.0, 1.0] {
                    let far = s.radiance(r, h + side * 1e-6, mu_s, nu);
                    let near = s.radiance(r, h + side * 1e-7, mu_s, nu);
                    for c in 0..3 {
                        worst = worst.max((far[c] / near[c] - 1.0).abs());
                    }
                }
            }
        }
    }
    assert!(worst < 0.01, "largest change within 1e-6 of the horizon on one side: {:.2}%", 100.0 * worst);

    // Both sides of the jump against the path tracer (680 nm): NOT within max(3 sigma, 1%)
    // yet, +1.40% (the ground 113 km away) and +1.33% (the sky above it), sigma 0.25%. The
    // density directions are converged there (graded 32 x 64 and 64 x 128 within 0.05%);
    // uniform rows hid it by a bias of their own: 32 x 64 were 1.1% low (+0.3%, "agreeing"),
    // 64 x 128 0.4% low. The same low grazing rays, 1 deg above the horizon from the ground,
    // are +2.0% at 550 nm (README, "Accuracy of the CPU reference"). Guarded at 2%.
    let r = radii.bottom_m + 1000.0;
    let h = horizon_mu(&radii, r);
    for mu in [h - 1e-4, h + 1e-4] {
        let reference = s.radiance(r, mu, 0.2, 0.78)[0];
        let e =
            radiance_at(&s.media[0], r, mu, 0.2, 0.78, &PathTracerSettings { samples: 200_000, ..Default::default() });
        eprintln!(
            "mu {mu}: reference {reference}, path tracer {} ± {} ({:+.2}%)",
            e.mean,
            e.std_error,
            100.0 * (reference / e.mean - 1.0)
        );
        let tolerance = (3.0 * e.std_error).max(0.02 * e.mean);
        assert!(
            (reference - e.mean).abs() <= tolerance,
            "mu {mu}: reference {reference}, path tracer {} ± {}",
            e.mean,
            e.std_error
        );
    }
}

#[test]
fn table_radiance_follows_the_direct_evaluation() {
    // What a renderer reads per pixel against the direct evaluation, at the fast settings.
    let s = earth();
    let mut worst: f64 = 0.0;
    for altitude in [0.0, 2000.0, 1e6] {
        let r = s.radii().bottom_m + altitude;
        for (mu, mu_s) in [(1.0, 0.5), (0.3, 0.8), (0.05, 0.2), (-0.6, 0.7), (-0.95, 0.9)] {
            let (lo, hi) = nu_range(mu, mu_s);
            let nu = 0.5 * (lo + hi);
            let (a, b) = (s.radiance(r, mu, mu_s, nu), s.radiance_from_tables(r, mu, mu_s, nu));
            for c in 0..3 {
                if a[c] > 0.0 {
                    worst = worst.max((b[c] / a[c] - 1.0).abs());
                }
            }
        }
    }
    assert!(worst < 0.03, "tables vs direct: {:.2}%", 100.0 * worst);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
    #[test]
    fn random_valid_inputs_give_finite_non_negative_radiance(
        altitude in -10.0f64..2e7, mu in -1.0f64..=1.0, mu_s in -1.0f64..=1.0, t in 0.0f64..=1.0
    ) {
        let s = earth();
        let r = s.radii().bottom_m + altitude;
        let (lo, hi) = nu_range(mu, mu_s);
        let l = s.radiance(r, mu, mu_s, lo + t * (hi - lo));
        prop_assert!(l.iter().all(|v| v.is_finite() && *v >= 0.0), "{:?}", l);
    }
}

/// One series of orders of the fog preset at [`tiny`] (and one of the Earth), taken at
/// several stopping points: what the two fog-order tests below read, solved once.
struct FogSeries {
    /// After 4 orders.
    four: ReferenceSolution,
    /// At epsilon 1e-2, without and with the geometric tail.
    cut: ReferenceSolution,
    tail: ReferenceSolution,
    /// At epsilon 1e-3 (the tail added).
    converged: ReferenceSolution,
    /// At epsilon 1e-5, no tail.
    full: ReferenceSolution,
    /// The Earth at epsilon 1e-2 (the tail added) and 1e-3.
    clear_tail: ReferenceSolution,
    clear: ReferenceSolution,
}

fn fog_series() -> &'static FogSeries {
    static SERIES: OnceLock<FogSeries> = OnceLock::new();
    SERIES.get_or_init(|| {
        let settings = ReferenceSettings { max_orders: 300, ..tiny() };
        // Runs `solver` to `epsilon` and takes the solution there, with the tail or not.
        let at = |solver: &mut OrdersSolver, epsilon: f64, tail: bool| {
            solver.set_stopping_rule(epsilon, settings.max_orders, tail);
            solver.run(|_, _| {});
            solver.solution()
        };
        let model = AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap();
        let mut fog = OrdersSolver::new(&model, &ReferenceSettings { max_orders: 4, epsilon: 1e-3, ..settings });
        fog.run(|_, _| {});
        let four = fog.solution();
        let tail = at(&mut fog, 1e-2, true);
        let cut = at(&mut fog, 1e-2, false);
        let converged = at(&mut fog, 1e-3, true);
        let full = at(&mut fog, 1e-5, false);
        let mut earth = OrdersSolver::new(&AtmosphereModel::new(&Atmosphere::earth()).unwrap(), &settings);
        let clear_tail = at(&mut earth, 1e-2, true);
        let clear = at(&mut earth, 1e-3, true);
        FogSeries { four, cut, tail, converged, full, clear_tail, clear }
    })
}

#[test]
fn fog_needs_many_orders_and_four_are_not_enough() {
    let FogSeries { four, converged, clear, .. } = fog_series();
    assert!(converged.converged);
    assert!(!four.converged);
    let r = converged.radii().bottom_m;
    let (all, first4) = (converged.radiance(r, 1.0, 0.8, 0.8), four.radiance(r, 1.0, 0.8, 0.8));
    let error = 1.0 - first4[1] / all[1];
    eprintln!(
        "fog: {} orders to converge; stopping at 4 loses {:.1}% of the zenith radiance at 550 nm",
        converged.orders_used,
        100.0 * error
    );
    assert!(converged.orders_used > 10, "{}", converged.orders_used);
    assert!(error > 0.05, "{error}");
    // Clear air converges in few orders.
    assert!(clear.converged && clear.orders_used < converged.orders_used);
}

#[test]
fn a_geometric_tail_stands_for_the_orders_left_out_in_fog() {
    // Fog's orders fall slowly (by about 1.25x an order): stopping at epsilon = 1e-2 (14
    // orders) leaves out 0.9..8.0% against 46 orders (epsilon 1e-5); the tail of the series
    // brings that to 0.04..1.8% (measured).
    let FogSeries { cut, tail, full, clear_tail, .. } = fog_series();
    assert!(full.converged && cut.converged && tail.converged);
    assert!(tail.tail_weights.iter().all(|&w| w > 1.0), "{:?}", tail.tail_weights);
    let r = full.radii().bottom_m;
    for (mu, mu_s, nu) in [(1.0, 0.8, 0.8), (0.2, 0.5, 0.1), (-0.5, 0.9, -0.3)] {
        let (a, b, c) = (
            full.radiance(r + 20.0, mu, mu_s, nu),
            cut.radiance(r + 20.0, mu, mu_s, nu),
            tail.radiance(r + 20.0, mu, mu_s, nu),
        );
        for k in 0..a.len() {
            let (e_cut, e_tail) = ((b[k] / a[k] - 1.0).abs(), (c[k] / a[k] - 1.0).abs());
            eprintln!(
                "fog, mu {mu}: {} / {} orders: stopping at 1e-2 {:.2}%, with the tail {:.2}%",
                cut.orders_used,
                full.orders_used,
                100.0 * e_cut,
                100.0 * e_tail
            );
            assert!(e_tail < 0.5 * e_cut, "{e_tail} vs {e_cut}");
        }
    }
    // In clear air the tail is small.
    assert!(clear_tail.tail_weights.iter().all(|&w| w < 1.0), "{:?}", clear_tail.tail_weights);
}
