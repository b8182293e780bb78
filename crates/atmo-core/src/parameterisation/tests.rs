//! Every mapping and its inverse, over the whole domain: observers at the ground, a
//! millimetre above it, in the middle, a millimetre below the top, at the top and (moved to
//! their entry point) in space; `mu` at -1, 1 and exactly at the horizon and 1e-7 either side.

use super::*;
use crate::atmosphere::THIN_LAYER_GROUND_REFINEMENT;
use crate::geometry::{horizon_mu, move_to_atmosphere_entry};
use std::f64::consts::PI;

const EARTH: Radii = Radii { bottom_m: 6_360_000.0, top_m: 6_420_000.0 };
const MOON: Radii = Radii { bottom_m: 100_000.0, top_m: 110_000.0 };
const GIANT: Radii = Radii { bottom_m: 70_000_000.0, top_m: 70_500_000.0 };
const MU_S_MIN: f64 = -0.2079116908177593; // cos(102 deg)
const AXES: ScatteringAxes = ScatteringAxes {
    mu_s_min: MU_S_MIN,
    ground_refinement: 0.0,
    mu_s_uniform_in_chord: false,
    ground_ray_exponent: 1.0,
    ground_half_direction_height_m: 0.0,
    mu_half_exponent_height_m: 1.0,
    sky_ray_exponent: 1.0,
    nu_axis_in_range: false,
    altitude_interpolation_in_log: false,
    nu_interpolation_cubic: false,
    mu_interpolation_cubic: false,
    nu_axis_uniform_in_azimuth: false,
    altitude_interpolation_cubic: false,
};
/// The fog's axes: the altitude drawn towards the ground, `mu_s` uniform in angle, the
/// ground rays' half uniform in the view's cosine at the ground, then drawn towards the nadir.
const REFINED: ScatteringAxes = ScatteringAxes {
    mu_s_min: MU_S_MIN,
    ground_refinement: THIN_LAYER_GROUND_REFINEMENT,
    mu_s_uniform_in_chord: true,
    ground_ray_exponent: crate::atmosphere::THIN_LAYER_GROUND_RAY_EXPONENT,
    ground_half_direction_height_m: crate::atmosphere::THIN_LAYER_GROUND_HALF_DIRECTION_HEIGHT_M,
    mu_half_exponent_height_m: crate::atmosphere::MU_HALF_EXPONENT_HEIGHT_M,
    sky_ray_exponent: crate::atmosphere::THIN_LAYER_SKY_RAY_EXPONENT,
    nu_axis_in_range: true,
    altitude_interpolation_in_log: true,
    nu_interpolation_cubic: false,
    mu_interpolation_cubic: false,
    nu_axis_uniform_in_azimuth: false,
    altitude_interpolation_cubic: false,
};
/// The fog's axes with the `nu` axis uniform in the azimuth (the CPU reference's option).
const AZIMUTH: ScatteringAxes = ScatteringAxes { nu_axis_uniform_in_azimuth: true, ..REFINED };

fn radii_set() -> [Radii; 3] {
    [EARTH, MOON, GIANT]
}

/// Observer radii of the test domain, for a planet.
fn observer_radii(radii: &Radii) -> Vec<f64> {
    let (b, t) = (radii.bottom_m, radii.top_m);
    let mut rs = vec![b, b + 1e-3, b + 1.0, 0.5 * (b + t), t - 1e-3, t];
    // Observers in space, moved to their entry point along a downward ray: at the top.
    for altitude in [1e-3, 1e6, 1e8] {
        let (r, _, _, _) = move_to_atmosphere_entry(radii, t + altitude, -1.0, 0.0, 0.0).unwrap();
        rs.push(r);
    }
    rs
}

/// View cosines of the test domain at radius `r`, without the degenerate sets.
fn view_cosines(radii: &Radii, r: f64) -> Vec<f64> {
    let h = horizon_mu(radii, r);
    let mut mus = vec![-1.0, 1.0, h, h - 1e-7, h + 1e-7, -0.5, 0.0, 0.5, 0.999];
    for i in 0..=40 {
        mus.push(-1.0 + 2.0 * i as f64 / 40.0);
    }
    mus.retain(|&mu| (-1.0..=1.0).contains(&mu));
    if r >= radii.top_m {
        mus.retain(|&mu| mu < 0.0);
    }
    if r <= radii.bottom_m {
        mus.retain(|&mu| mu >= 0.0);
    }
    mus
}

/// `mu` round-trips to 1e-9, except within a metre below the top boundary: there every
/// upward ray is under a metre long and the whole upward hemisphere fills a sliver of the
/// axis, so the distance the axis encodes is what must come back, to 1e-9 of the axis length.
fn check_mu_round_trip(radii: &Radii, r: f64, mu: f64, r2: f64, mu2: f64, ground: bool) {
    if radii.top_m - r >= 1.0 || mu < 0.0 {
        assert!((mu2 - mu).abs() <= 1e-9, "mu {mu} -> {mu2} at r {r}");
    } else {
        let d = crate::geometry::distance_to_nearest_boundary(radii, r, mu, ground);
        let d2 = crate::geometry::distance_to_nearest_boundary(radii, r2, mu2, ground);
        let axis = radii.distance_to_horizon_m(r) + radii.horizon_distance_m();
        assert!((d2 - d).abs() <= 1e-9 * axis, "d {d} -> {d2} at r {r} mu {mu}");
        // What that leaves of mu: 1e-6 for the 70 000 km giant a millimetre below its top.
        assert!((mu2 - mu).abs() <= 1e-5, "mu {mu} -> {mu2} at r {r}");
    }
}

#[test]
fn texel_centre_mapping_round_trips() {
    for n in [2, 8, 64, 256] {
        assert_eq!(texcoord_from_unit(0.0, n), 0.5 / n as f64);
        assert_eq!(texcoord_from_unit(1.0, n), 1.0 - 0.5 / n as f64);
        for i in 0..=100 {
            let x = i as f64 / 100.0;
            assert!((unit_from_texcoord(texcoord_from_unit(x, n), n) - x).abs() < 1e-15);
        }
    }
}

#[test]
fn table_sizes_have_the_reference_defaults() {
    assert_eq!(TransmittanceTableSize::default(), TransmittanceTableSize { width: 256, height: 64 });
    assert_eq!(IrradianceTableSize::default(), IrradianceTableSize { width: 64, height: 16 });
    assert_eq!(ScatteringTableSize::default().extent_3d(), [256, 128, 32]);
}

#[test]
fn transmittance_mapping_round_trips_over_the_whole_domain() {
    let size = TransmittanceTableSize::default();
    let mut worst: f64 = 0.0;
    for k in [0.0, THIN_LAYER_GROUND_REFINEMENT] {
        for radii in radii_set() {
            for r in observer_radii(&radii) {
                for mu in view_cosines(&radii, r) {
                    if ray_intersects_ground(&radii, r, mu) {
                        continue; // the table holds rays to the top boundary
                    }
                    let uv = transmittance_uv(&radii, size, k, r, mu);
                    assert!(uv.iter().all(|u| (0.0..=1.0).contains(u)), "{uv:?}");
                    let (r2, mu2) = transmittance_r_mu(&radii, size, k, uv);
                    assert!((r2 - r).abs() <= 1e-9 * r, "k {k}: r {r} -> {r2}");
                    // Compare the quantity the axis is built on (the distance to the top,
                    // relative to the axis length) and mu itself.
                    worst = worst.max((mu2 - mu).abs());
                    check_mu_round_trip(&radii, r, mu, r2, mu2, false);
                }
            }
        }
    }
    eprintln!("worst transmittance mu round-trip error {worst:e}");
}

#[test]
fn transmittance_texel_round_trip_from_uv() {
    let size = TransmittanceTableSize::default();
    for k in [0.0, THIN_LAYER_GROUND_REFINEMENT] {
        for radii in radii_set() {
            for j in 0..size.height {
                for i in 0..size.width {
                    let uv = [(i as f64 + 0.5) / size.width as f64, (j as f64 + 0.5) / size.height as f64];
                    let (r, mu) = transmittance_r_mu(&radii, size, k, uv);
                    assert!(r >= radii.bottom_m && r <= radii.top_m * (1.0 + 1e-15));
                    let uv2 = transmittance_uv(&radii, size, k, r, mu);
                    assert!((uv2[0] - uv[0]).abs() < 1e-9 && (uv2[1] - uv[1]).abs() < 1e-9, "{uv:?} -> {uv2:?}");
                }
            }
        }
    }
}

#[test]
fn the_refined_transmittance_rows_lie_inside_a_ground_fog() {
    // 32 rows (the reference's fast()): Bruneton's first rows at 0, 63 and 251 m; refined,
    // six within 200 m (0, 4, 20, 52, 109, 197 m), the axis's ends where they were.
    let radii = Radii { bottom_m: 6_360_000.0, top_m: 6_420_000.0 };
    let size = TransmittanceTableSize { width: 128, height: 32 };
    let altitudes = |k: f64| -> Vec<f64> {
        (0..size.height)
            .map(|j| transmittance_r_mu(&radii, size, k, [0.5 / size.width as f64, (j as f64 + 0.5) / 32.0]).0)
            .map(|r| r - radii.bottom_m)
            .collect()
    };
    let (uniform, refined) = (altitudes(0.0), altitudes(THIN_LAYER_GROUND_REFINEMENT));
    eprintln!("uniform {:.1?}\nrefined {:.1?}", &uniform[..4], &refined[..7]);
    assert!(uniform[1] > 60.0 && uniform.iter().filter(|&&h| h < 200.0).count() == 2);
    assert_eq!(refined.iter().filter(|&&h| h < 200.0).count(), 6);
    assert!(refined[0].abs() < 1e-6 && (refined[31] - 60_000.0).abs() < 1e-3);
    assert!(refined.windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn irradiance_mapping_round_trips() {
    let size = IrradianceTableSize::default();
    for radii in radii_set() {
        for r in observer_radii(&radii) {
            for k in 0..=20 {
                let mu_s = -1.0 + k as f64 / 10.0;
                let uv = irradiance_uv(&radii, size, r, mu_s);
                let (r2, mu_s2) = irradiance_r_mu_s(&radii, size, uv);
                assert!((r2 - r).abs() <= 1e-9 * r && (mu_s2 - mu_s).abs() <= 1e-9);
            }
        }
    }
}

fn sun_cosines() -> Vec<f64> {
    let mut v = vec![MU_S_MIN, 0.0, 1.0, -1e-7, 1e-7];
    for i in 0..=12 {
        v.push(MU_S_MIN + (1.0 - MU_S_MIN) * i as f64 / 12.0);
    }
    v
}

#[test]
fn scattering_mapping_round_trips_over_the_whole_domain() {
    let size = ScatteringTableSize::default();
    let mut worst = [0.0f64; 4];
    for (axes, radii) in [AXES, REFINED, AZIMUTH].into_iter().flat_map(|a| radii_set().map(|r| (a, r))) {
        for r in observer_radii(&radii) {
            for mu in view_cosines(&radii, r) {
                let ground = ray_intersects_ground(&radii, r, mu);
                for mu_s in sun_cosines() {
                    let (lo, hi) = nu_range(mu, mu_s);
                    for t in [0.0, 0.3, 1.0] {
                        let nu = lo + t * (hi - lo);
                        let uvwz = scattering_uvwz(
                            &radii,
                            size,
                            axes,
                            &ScatteringParams { r, mu, mu_s, nu, hits_ground: ground },
                        );
                        assert!(uvwz.iter().all(|u| (0.0..=1.0).contains(u)), "{uvwz:?}");
                        let p = scattering_params(&radii, size, axes, uvwz);
                        assert_eq!(p.hits_ground, ground);
                        let errs = [(p.r - r).abs() / r, (p.mu - mu).abs(), (p.mu_s - mu_s).abs(), (p.nu - nu).abs()];
                        for k in 0..4 {
                            worst[k] = worst[k].max(errs[k]);
                        }
                        // On the in-range nu axis nu follows mu's round trip (the range moves
                        // with mu, checked below): the nu axis itself must invert at this
                        // (mu, mu_s).
                        let nu_ok = if axes.nu_axis_in_range {
                            (super::nu_from_axis_unit(axes, mu, mu_s, uvwz[0]) - nu).abs() <= 1e-9
                        } else {
                            errs[3] <= 1e-9
                        };
                        assert!(errs[0] <= 1e-9 && errs[2] <= 1e-9 && nu_ok, "{r} {mu} {mu_s} {nu}: {p:?}");
                        check_mu_round_trip(&radii, r, mu, p.r, p.mu, ground);
                    }
                }
            }
        }
    }
    eprintln!("worst scattering round-trip errors (r rel, mu, mu_s, nu): {worst:?}");
}

#[test]
fn a_texel_moved_to_another_table_reads_where_its_parameters_map() {
    // The coordinates of every texel of a table in a coarser one and a finer one, against
    // the mapping of the texel's parameters: the same point, Earth's axes and the fog's.
    // Measured: within 8.8e-7 texel; up to 2.3e-4 on the ground half's two end rows, where
    // the f64 round trip through the parameters is itself steep (the grazing ray, and the
    // fog's ground row 0.51 texel above the ground): what the rescaling does without.
    let from = ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 };
    for axes in [AXES, REFINED, AZIMUTH] {
        for to in [
            ScatteringTableSize { r: 4, mu: 16, mu_s: 4, nu: 2 },
            ScatteringTableSize { r: 16, mu: 64, mu_s: 32, nu: 8 },
        ] {
            let [w, h, d] = from.extent_3d();
            let mut worst = (0.0f64, [0u32; 4]);
            let mut worst_ends = 0.0f64;
            for z in 0..d {
                for y in 0..h {
                    for x in 0..w {
                        let centre = [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5];
                        let moved = scattering_uvw_in_table(from, to, scattering_texel_uvwz(from, centre));
                        let p = scattering_texel_params(&EARTH, from, axes, centre);
                        let mapped = scattering_uvwz(&EARTH, to, axes, &p);
                        let extent = [to.mu_s, to.mu, to.r].map(|n| n as f64);
                        for k in 0..3 {
                            let e = (moved[k] - mapped[k + 1]).abs() * extent[k];
                            let ends = y == 0 || y == h / 2 - 1;
                            if ends {
                                worst_ends = worst_ends.max(e);
                            } else if e > worst.0 {
                                worst = (e, [x, y, z, k as u32]);
                            }
                        }
                    }
                }
            }
            eprintln!("to {to:?}: {worst:?}, ends {worst_ends:e}");
            assert!(worst.0 < 2e-6 && worst_ends < 5e-4, "{axes:?} to {to:?}: {worst:?} {worst_ends:e} texel");
        }
    }
}

#[test]
fn the_chord_axis_keeps_its_relative_precision_at_its_lower_end() {
    let m = MU_S_MIN;
    let chord = |mu_s: f64| mu_s_chord_axis_unit(m, mu_s - m, 1.0 - mu_s);
    assert_eq!(chord(m), 0.0);
    assert_eq!(chord(m - 0.1), 0.0, "suns below mu_s_min read its row");
    assert_eq!(chord(1.0), 1.0);
    for i in 0..=1000 {
        let mu_s = m + (1.0 - m) * i as f64 / 1000.0;
        let plain = 1.0 - ((1.0 - mu_s) / (1.0 - m)).sqrt();
        assert!((chord(mu_s) - plain).abs() < 1e-15, "{mu_s}");
    }
    // A sun eps past mu_s_min: x = eps / (2 (1 - mu_s_min)) (1 + eps / (4 (1 - mu_s_min)) + ...),
    // where 1 - sqrt(q) keeps only the digits of eps that survive 1 - eps / (1 - mu_s_min).
    for eps in [1e-6, 1e-9, 1e-12] {
        let expected = eps / (2.0 * (1.0 - m)) * (1.0 + eps / (4.0 * (1.0 - m)));
        let x = mu_s_chord_axis_unit(m, eps, 1.0 - m - eps);
        assert!((x / expected - 1.0).abs() < 1e-12, "eps {eps}: {x} for {expected}");
    }
}

#[test]
fn mu_s_axes_round_trip_and_the_uniform_one_resolves_high_suns() {
    for axes in [AXES, REFINED, AZIMUTH] {
        assert!((mu_s_axis_unit(&EARTH, axes, 1.0) - 1.0).abs() < 1e-12);
        assert_eq!(mu_s_axis_unit(&EARTH, axes, MU_S_MIN), 0.0);
        assert_eq!(mu_s_axis_unit(&EARTH, axes, -1.0), 0.0, "suns below mu_s_min read its row");
        let mut last = -1.0;
        for i in 0..=1000 {
            let x = i as f64 / 1000.0;
            let mu_s = mu_s_from_axis_unit(&EARTH, axes, x);
            assert!(mu_s > last, "{axes:?}: not increasing at {x}");
            last = mu_s;
            assert!((mu_s_axis_unit(&EARTH, axes, mu_s) - x).abs() < 1e-9, "{axes:?} x {x}");
        }
    }
    // The sun zenith angles of the last texel centres of 64 (the reference's fast()):
    // Bruneton's jump from the zenith to 31 deg; uniform in the chord, 1.4 deg apart there
    // (chord sqrt(2 (1 - mu_s_min)) / 63 at the zenith) and 2.0 deg at the horizon.
    let zenith_deg = |axes: ScatteringAxes, m: u32| {
        mu_s_from_axis_unit(&EARTH, axes, unit_from_texcoord((m as f64 + 0.5) / 64.0, 64)).acos().to_degrees()
    };
    let (bruneton, uniform) =
        ((zenith_deg(AXES, 63), zenith_deg(AXES, 62)), (zenith_deg(REFINED, 63), zenith_deg(REFINED, 62)));
    eprintln!("last two mu_s texels: Bruneton {bruneton:.1?} deg, uniform in the chord {uniform:.2?} deg");
    assert!(bruneton.0.abs() < 1e-6 && bruneton.1 > 30.0);
    let chord_step = (2.0 * (1.0 - MU_S_MIN)).sqrt() / 63.0;
    assert!(uniform.0.abs() < 1e-6 && (uniform.1.to_radians() - 2.0 * (chord_step / 2.0).asin()).abs() < 1e-9);
    // Near the horizon, the step in angle stays within 1.5x of the zenith's.
    let horizon = (0..64).find(|&m| zenith_deg(REFINED, m) < 90.0).unwrap();
    let step = zenith_deg(REFINED, horizon - 1) - zenith_deg(REFINED, horizon);
    eprintln!("uniform in the chord: {step:.2} deg apart at the horizon");
    assert!(step < 1.5 * uniform.1, "{step}");
}

#[test]
fn the_fog_sky_half_resolves_the_zenith_and_keeps_the_horizon() {
    // At the ground, Bruneton's sky half (uniform in the distance to the top) has no texel
    // between the zenith and 46 deg from it, where a fog's single scattering peaks (looking
    // up near the sun's zenith angle); the fog's (x = a^q, q_0 = 0.5) has six, and its
    // texels near the horizon stay within 2 deg of each other (9.6 deg apart at the zenith,
    // 1.3 at 80 deg, 0.5 at the horizon).
    let size = ScatteringTableSize { r: 32, mu: 64, mu_s: 64, nu: 8 };
    let zenith_deg = |axes: ScatteringAxes, m: u32| {
        let u_mu = 0.5 + 0.5 * ((m as f64 + 0.5) / 32.0);
        scattering_params(&EARTH, size, axes, [0.5, 0.5, u_mu, 0.5 / 32.0]).mu.acos().to_degrees()
    };
    assert!(zenith_deg(AXES, 0) < 1e-6 && zenith_deg(AXES, 1) > 45.0, "{}", zenith_deg(AXES, 1));
    let within_46 = (0..32).filter(|&m| zenith_deg(REFINED, m) < 46.0).count();
    assert!(within_46 >= 6, "{within_46}");
    for m in 1..32 {
        let step = zenith_deg(REFINED, m) - zenith_deg(REFINED, m - 1);
        assert!(step > 0.0 && step < 10.0, "texel {m}: {step} deg");
        if zenith_deg(REFINED, m) > 80.0 {
            assert!(step < 2.0, "texel {m}: {step} deg");
        }
    }
    assert_eq!(sky_ray_exponent(&EARTH, REFINED, EARTH.bottom_m), REFINED.sky_ray_exponent);
    assert!((sky_ray_exponent(&EARTH, REFINED, EARTH.top_m) - 1.0).abs() < 1e-8);
}

#[test]
fn altitude_axis_round_trips_and_refines_the_ground() {
    for k in [0.0, 0.3, THIN_LAYER_GROUND_REFINEMENT, 0.99] {
        assert_eq!(altitude_axis_rho(0.0, k), 0.0);
        assert!((altitude_axis_rho(1.0, k) - 1.0).abs() < 1e-15);
        let mut last = -1.0;
        for i in 0..=1000 {
            let x = i as f64 / 1000.0;
            let g = altitude_axis_rho(x, k);
            assert!(g > last, "k {k}: not increasing at {x}");
            last = g;
            assert!((altitude_axis_unit(g, k) - x).abs() < 1e-14, "k {k} x {x}");
        }
    }
    // k = 0 is Bruneton's axis, exactly.
    for g in [0.0, 1e-9, 0.25, 0.7, 1.0] {
        assert_eq!(altitude_axis_unit(g, 0.0), g);
    }
    // The refined axis's first texels above the ground on Earth (32 of them), against
    // Bruneton's 0, 62, 250 m: inside a 100 m fog and its fall-off.
    let size = ScatteringTableSize::default();
    let altitude = |axes: ScatteringAxes, z: u32| {
        let u = (z as f64 + 0.5) / size.r as f64;
        scattering_params(&EARTH, size, axes, [0.5, 0.5, 0.75, u]).r - EARTH.bottom_m
    };
    let uniform: Vec<f64> = (0..4).map(|z| altitude(AXES, z)).collect();
    let refined: Vec<f64> = (0..7).map(|z| altitude(REFINED, z)).collect();
    eprintln!("first altitude texels, m: uniform {uniform:.1?}, refined {refined:.1?}");
    assert!((uniform[1] - 62.7).abs() < 1.0 && (uniform[2] - 250.9).abs() < 1.0, "{uniform:?}");
    assert!(refined[1] < 5.0 && refined[4] > 90.0 && refined[4] < 120.0, "{refined:?}");
    assert!(refined.iter().filter(|&&h| h <= 200.0).count() == 6, "{refined:?}");
}

#[test]
fn ground_ray_axis_round_trips_and_resolves_the_nadir_in_a_fog() {
    for p in [0.1, 0.25, 0.5, 0.97, 1.0] {
        assert_eq!(mu_half_axis_unit(0.0, p), 0.0);
        assert!((mu_half_axis_unit(1.0, p) - 1.0).abs() < 1e-15, "p {p}");
        let mut last = -1.0;
        for i in 0..=1000 {
            let a = i as f64 / 1000.0;
            let x = mu_half_axis_unit(a, p);
            assert!(x > last, "p {p}: not increasing at {a}");
            last = x;
            assert!((mu_half_axis_fraction(x, p) - a).abs() < 1e-12, "p {p} a {a}");
        }
    }
    // Bruneton's axis exactly without a thin layer; the fog's returns to it high up.
    for a in [1e-9, 0.3, 1.0] {
        assert_eq!(mu_half_axis_unit(a, ground_ray_exponent(&EARTH, AXES, EARTH.bottom_m + 10.0)), a);
    }
    // Bruneton's half drawn towards the nadir at the ground by p_0; on the bent half the
    // exponent comes in as the bend goes out: 1 at the ground, back to 1 high up.
    let drawn = ScatteringAxes { ground_half_direction_height_m: 0.0, ..REFINED };
    assert_eq!(ground_ray_exponent(&EARTH, drawn, EARTH.bottom_m), REFINED.ground_ray_exponent);
    assert_eq!(ground_ray_exponent(&EARTH, REFINED, EARTH.bottom_m), 1.0);
    for axes in [drawn, REFINED] {
        assert!((ground_ray_exponent(&EARTH, axes, EARTH.top_m) - 1.0).abs() < 1e-8);
    }
    // From 4 m, Bruneton's second texel (of 32) off the nadir lies within 2 deg of the
    // horizon; the drawn half's within a few degrees of the nadir, with 13 texels on the rays
    // that meet the ground within 200 m; the bent half's 14 deg from the nadir (nearly uniform
    // in the cosine), with all but the horizon's texel within 200 m.
    let size = ScatteringTableSize { r: 32, mu: 64, mu_s: 64, nu: 8 };
    let r = EARTH.bottom_m + 4.0;
    let rho = EARTH.distance_to_horizon_m(r);
    let u_r = texcoord_from_unit(altitude_axis_unit(rho / EARTH.horizon_distance_m(), 0.0), size.r);
    let ground_texel = |axes: ScatteringAxes, m: u32| {
        let u_mu = 0.5 - 0.5 * ((m as f64 + 0.5) / 32.0);
        scattering_params(&EARTH, size, axes, [0.5, 0.5, u_mu, u_r])
    };
    let below_horizon_deg = |p: ScatteringParams| (-p.mu).asin().to_degrees();
    let within_200_m = |axes: ScatteringAxes| {
        (0..32).filter(|&m| distance_to_bottom_boundary(&EARTH, r, ground_texel(axes, m).mu) < 200.0).count()
    };
    let drawn_unrefined = ScatteringAxes { ground_refinement: 0.0, ..drawn };
    let bent = ScatteringAxes { ground_refinement: 0.0, ..REFINED };
    let (bruneton, refined, bent_deg) = (
        below_horizon_deg(ground_texel(AXES, 1)),
        below_horizon_deg(ground_texel(drawn_unrefined, 1)),
        below_horizon_deg(ground_texel(bent, 1)),
    );
    let (drawn_200, bent_200) = (within_200_m(drawn_unrefined), within_200_m(bent));
    eprintln!(
        "second ground texel from 4 m: {bruneton:.2} deg below the horizon (Bruneton), {refined:.2} (drawn), \
         {bent_deg:.2} (bent); {drawn_200} / {bent_200} texels within 200 m"
    );
    assert!(bruneton < 2.0 && refined > 80.0 && drawn_200 >= 12, "{bruneton} {refined} {drawn_200}");
    assert!(bent_deg > 70.0 && bent_200 >= 30, "{bent_deg} {bent_200}");
}

/// The bent ground half ([`ground_half_axis_unit`]): increasing from 0 at the nadir to 1 at
/// the horizon, its inverse, the direction's `1 + mu` in the limit at the ground, the same
/// direction in each of the fog's lowest rows (where Bruneton's coordinates stand for views
/// ever nearer the horizon), and Bruneton's from 1 km up.
#[test]
fn bent_ground_half_keeps_its_directions_near_the_ground() {
    let fog = REFINED;
    let rb = EARTH.bottom_m;
    for h in [1e-6, 2.5e-3, 4.0, 50.0, 300.0, 1000.0, 30_000.0] {
        let r = rb + h;
        let rho = EARTH.distance_to_horizon_m(r);
        let range = rho - h;
        let mut last = -1.0;
        for i in 0..=1000 {
            let s = i as f64 / 1000.0;
            let x = ground_half_axis_unit(&EARTH, fog, h, s * range, range, f64::NAN);
            assert!(x > last, "h {h}: not increasing at {s}: {x} after {last}");
            last = x;
            let back = ground_half_axis_fraction(&EARTH, fog, h, x, range);
            assert!((back - s).abs() < 1e-9 * (1.0 + s / (1.0 - s + 1e-300)).min(1e6), "h {h} s {s}: {back}");
        }
        assert!((last - 1.0).abs() < 1e-12, "h {h}: horizon at {last}");
    }
    // The limit at the ground: the direction's 1 + mu from 1 um up.
    for mu in [-1.0, -0.9, -0.5, -0.1, -0.01] {
        let (r, h) = (rb + 1e-6, 1e-6);
        let d = distance_to_bottom_boundary(&EARTH, r, mu);
        let rho = EARTH.distance_to_horizon_m(r);
        let x = ground_half_axis_unit(&EARTH, fog, h, d - h, rho - h, f64::NAN);
        let limit = ground_half_axis_unit(&EARTH, fog, 0.0, 0.0, 0.0, 1.0 + mu);
        assert!((x - limit).abs() < 1e-3 && (limit - (1.0 + mu)).abs() < 1e-15, "mu {mu}: {x} {limit}");
    }
    // The same coordinate in the fog's rows at 2.5 mm, 4 m and 16 m: the same direction
    // within a degree or two; on Bruneton's half at 2.5 mm every texel but the nadir's within
    // 0.2 deg of the horizon.
    let below_horizon_deg = |axes: ScatteringAxes, h: f64, x: f64| {
        let r = rb + h;
        let rho = EARTH.distance_to_horizon_m(r);
        let e = ground_half_axis_fraction(&EARTH, axes, h, x, rho - h) * (rho - h);
        let d = h + e;
        (((rho * rho + d * d) / (2.0 * r * d)).min(1.0)).asin().to_degrees()
    };
    let mut worst = 0.0_f64;
    for m in 0..32 {
        let x = (m as f64 + 0.5) / 32.0;
        let angles = [2.5e-3, 4.0, 16.0].map(|h| below_horizon_deg(fog, h, x));
        worst = worst.max(angles.iter().map(|a| (a - angles[0]).abs()).fold(0.0, f64::max));
        if m > 0 {
            assert!(below_horizon_deg(AXES, 2.5e-3, x) < 0.2, "Bruneton's texel {m}");
        }
    }
    eprintln!("bent ground half: a texel's direction moves by {worst:.2} deg from 2.5 mm to 16 m");
    assert!(worst < 2.0, "{worst}");
    // From 1 km up Bruneton's half (with its exponent) within 1e-2 of a coordinate.
    let drawn = ScatteringAxes { ground_half_direction_height_m: 0.0, ..fog };
    let (h, r) = (1000.0, rb + 1000.0);
    let range = EARTH.distance_to_horizon_m(r) - h;
    for i in 0..=100 {
        let e = i as f64 / 100.0 * range;
        let (b, d) = (
            ground_half_axis_unit(&EARTH, fog, h, e, range, 0.0),
            ground_half_axis_unit(&EARTH, drawn, h, e, range, 0.0),
        );
        assert!((b - d).abs() < 1e-2, "e {e}: {b} against {d}");
    }
}

#[test]
fn scattering_mapping_is_monotone_in_mu_on_each_half() {
    let size = ScatteringTableSize::default();
    let r = EARTH.bottom_m + 5000.0;
    let h = horizon_mu(&EARTH, r);
    let mut last = -1.0;
    for i in 0..=1000 {
        let mu = -1.0 + 2.0 * i as f64 / 1000.0;
        let g = ray_intersects_ground(&EARTH, r, mu);
        let u = scattering_uvwz(&EARTH, size, AXES, &ScatteringParams { r, mu, mu_s: 0.5, nu: 0.0, hits_ground: g })[2];
        if mu < h {
            assert!(u < 0.5);
        } else {
            assert!(u > 0.5);
        }
        // Within each half u decreases as mu grows: the lower half runs from 0.5 at the
        // nadir to 0 at the horizon, the upper one from 1 at the horizon to 0.5 at the zenith.
        if i > 0 && (u < 0.5) == (last < 0.5) {
            assert!(u <= last, "mu {mu}: {u} after {last}");
        }
        last = u;
    }
}

#[test]
fn mu_s_below_its_minimum_is_clamped() {
    let size = ScatteringTableSize::default();
    let a = scattering_uvwz(
        &EARTH,
        size,
        AXES,
        &ScatteringParams { r: EARTH.bottom_m, mu: 0.5, mu_s: -0.9, nu: 0.0, hits_ground: false },
    );
    let b = scattering_uvwz(
        &EARTH,
        size,
        AXES,
        &ScatteringParams { r: EARTH.bottom_m, mu: 0.5, mu_s: MU_S_MIN, nu: 0.0, hits_ground: false },
    );
    assert_eq!(a[1], b[1]);
    assert_eq!(a[1], texcoord_from_unit(0.0, size.mu_s));
}

#[test]
fn degenerate_sets_map_to_their_documented_limits() {
    let size = ScatteringTableSize::default();
    let up_at_top = scattering_uvwz(
        &EARTH,
        size,
        AXES,
        &ScatteringParams { r: EARTH.top_m, mu: 0.3, mu_s: 0.5, nu: 0.0, hits_ground: false },
    );
    assert!((scattering_params(&EARTH, size, AXES, up_at_top).mu - 1.0).abs() < 1e-12);
    let down_at_ground = scattering_uvwz(
        &EARTH,
        size,
        AXES,
        &ScatteringParams { r: EARTH.bottom_m, mu: -0.3, mu_s: 0.5, nu: 0.0, hits_ground: true },
    );
    assert_eq!(scattering_params(&EARTH, size, AXES, down_at_ground).mu, -1.0);
}

#[test]
fn nu_range_bounds() {
    assert_eq!(nu_range(1.0, 0.3), (0.3, 0.3));
    let (lo, hi) = nu_range(0.0, 0.0);
    assert_eq!((lo, hi), (-1.0, 1.0));
}

#[test]
fn texel_params_round_trip_through_the_3d_texture() {
    let size = ScatteringTableSize { r: 8, mu: 16, mu_s: 8, nu: 4 };
    let [w, h, d] = size.extent_3d();
    for (axes, z) in [AXES, REFINED, AZIMUTH].into_iter().flat_map(|a| (0..d).map(move |z| (a, z))) {
        for y in 0..h {
            for x in 0..w {
                let c = [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5];
                let p = scattering_texel_params(&EARTH, size, axes, c);
                let (lo, hi) = nu_range(p.mu, p.mu_s);
                assert!(p.nu >= lo && p.nu <= hi);
                assert_eq!(p.hits_ground, y < h / 2);
                // Back to texture coordinates: the same texel centre (nu is exact at its slice
                // unless it was clamped).
                let uvwz = scattering_uvwz(&EARTH, size, axes, &p);
                assert!((uvwz[1] * size.mu_s as f64 - (x % size.mu_s) as f64 - 0.5).abs() < 1e-6);
                // Texel space is compared away from the degenerate rows and from y = 0, the
                // texel that lies exactly on the horizon, where d(mu) has an infinite slope;
                // the parameters themselves round-trip there too.
                // The degenerate rows hold the limit 1/100 texel inside (see the function).
                let degenerate = (z == 0 && p.hits_ground) || (z == d - 1 && !p.hits_ground);
                let q = scattering_params(&EARTH, size, axes, uvwz);
                assert!((q.mu - p.mu).abs() < 1e-9 && (q.mu_s - p.mu_s).abs() < 1e-9 && (q.r - p.r).abs() < 1e-6);
                if degenerate {
                    assert!((uvwz[3] * d as f64 - c[2]).abs() < 0.02);
                    assert!(p.r > EARTH.bottom_m && p.r < EARTH.top_m, "{p:?} at {c:?}");
                }
                if !degenerate && y != 0 {
                    assert!((uvwz[2] * h as f64 - c[1]).abs() < 1e-6, "{uvwz:?} {c:?}");
                }
                if !degenerate {
                    assert!((uvwz[3] * d as f64 - c[2]).abs() < 1e-6);
                }
            }
        }
    }
}

#[test]
fn nu_axis_in_range_maps_every_slice_inside_the_range() {
    use super::{nu_axis_unit, nu_from_axis_unit};
    // Bruneton's axis is unchanged: (nu + 1) / 2, whatever mu and mu_s.
    assert_eq!(nu_axis_unit(AXES, 0.5, 0.866, 0.2), 0.6);
    assert!((nu_from_axis_unit(AXES, 0.5, 0.866, 0.6) - 0.2).abs() < 1e-15);
    // In range: the range's ends at 0 and 1, its middle (the azimuth 90 deg from the sun's)
    // at 1/2, nu outside clamped, a point range (zenith view, zenith sun) at 1/2.
    let (lo, hi) = nu_range(0.5, 0.866);
    assert_eq!(nu_axis_unit(REFINED, 0.5, 0.866, lo), 0.0);
    assert_eq!(nu_axis_unit(REFINED, 0.5, 0.866, hi), 1.0);
    assert!((nu_axis_unit(REFINED, 0.5, 0.866, 0.5 * 0.866) - 0.5).abs() < 1e-12);
    assert_eq!(nu_axis_unit(REFINED, 0.5, 0.866, lo - 0.1), 0.0);
    assert_eq!(nu_axis_unit(REFINED, 1.0, 0.3, 0.3), 0.5);
    assert_eq!(nu_axis_unit(REFINED, 0.2, -1.0, -0.2), 0.5);
    for (mu, mu_s) in [(0.5, 0.866), (-0.99, 0.1), (0.0, 0.0), (1e-7, -0.2)] {
        for x in [0.0, 0.1, 0.5, 0.9, 1.0] {
            let nu = nu_from_axis_unit(REFINED, mu, mu_s, x);
            assert!((nu_axis_unit(REFINED, mu, mu_s, nu) - x).abs() < 1e-12, "{mu} {mu_s} {x}");
        }
    }
    // Every texel's nu lies on its own slice, none clamped: a view 30 deg up with a sun 30 deg
    // from the zenith spreads its 8 slices over [0, 0.866], where Bruneton's axis has 3.5.
    let size = ScatteringTableSize { r: 8, mu: 16, mu_s: 8, nu: 8 };
    let [w, h, d] = size.extent_3d();
    for (x, y, z) in (0..w).flat_map(|x| (0..h).flat_map(move |y| (0..d).map(move |z| (x, y, z)))) {
        let p = scattering_texel_params(&EARTH, size, REFINED, [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5]);
        let slice = x / size.mu_s;
        let uvwz = scattering_uvwz(&EARTH, size, REFINED, &p);
        let (lo, hi) = nu_range(p.mu, p.mu_s);
        if hi - lo > 1e-6 {
            assert!((uvwz[0] * (size.nu - 1) as f64 - slice as f64).abs() < 1e-6, "{x} {y} {z}: {uvwz:?}");
        }
    }
    let slices_in = |axes| {
        (0..8)
            .filter(|&j| {
                let nu = nu_from_axis_unit(axes, 0.5, 0.866, j as f64 / 7.0);
                nu > lo && nu < hi
            })
            .count()
    };
    assert_eq!((slices_in(AXES), slices_in(REFINED)), (3, 6));
}

#[test]
fn texture_lookup_splits_nu_between_slices() {
    let size = ScatteringTableSize::default();
    let (a, b, t) = scattering_texture_lookup(size, [0.5, 0.25, 0.1, 0.2]);
    // u_nu 0.5 on 8 slices: coordinate 3.5, between slices 3 and 4, halfway.
    assert!((t - 0.5).abs() < 1e-12);
    assert!((a[0] - 3.25 / 8.0).abs() < 1e-12 && (b[0] - 4.25 / 8.0).abs() < 1e-12);
    let (_, b, t) = scattering_texture_lookup(size, [1.0, 0.0, 0.0, 0.0]);
    assert!((t - 1.0).abs() < 1e-12 && (b[0] - 7.0 / 8.0).abs() < 1e-12);
}

#[test]
fn hits_ground_agrees_with_geometry() {
    assert!(hits_ground(&EARTH, EARTH.bottom_m + 1.0, -0.5));
    assert!(!hits_ground(&EARTH, EARTH.bottom_m + 1.0, 0.5));
}

#[test]
fn sky_view_mapping_round_trips_and_keeps_the_horizon_between_its_halves() {
    let size = SkyViewTableSize::default();
    let radii = Radii { bottom_m: 6_360_000.0, top_m: 6_420_000.0 };
    for alt in [0.0, 10_000.0, 60_000.0, 1e6, 1e8] {
        let range = sky_view_zenith_range(&radii, radii.bottom_m + alt);
        let (theta_min, theta_h) = range;
        assert!((theta_h.cos() - horizon_mu(&radii, radii.bottom_m + alt)).abs() < 1e-12);
        assert_eq!(theta_min == 0.0, alt <= 60_000.0);
        for i in 0..=40 {
            for j in 0..=10 {
                let theta = theta_min + (PI - theta_min) * i as f64 / 40.0;
                let phi = PI * j as f64 / 10.0;
                let uv = sky_view_uv(size, range, theta, phi);
                let (t2, p2) = sky_view_angles(size, range, uv);
                assert!((t2 - theta).abs() < 1e-9 && (p2 - phi).abs() < 1e-9, "{alt}: {theta} {phi}: {t2} {p2}");
                // Above the horizon in the upper half, below in the lower, inside texel centres.
                let half = size.height as f64 / 2.0;
                if theta < theta_h {
                    assert!(uv[1] <= 0.5 - 0.25 / half + 1e-12 && uv[1] >= 0.5 / size.height as f64 - 1e-12);
                } else {
                    assert!(uv[1] >= 0.5 + 0.25 / half - 1e-12 && uv[1] <= 1.0 - 0.5 / size.height as f64 + 1e-12);
                }
            }
        }
        // Just above and just below the horizon (1e-9 rad: the square root makes that up to
        // 1e-4 of the half): the centres of the two texel rows next to the boundary.
        let above = sky_view_uv(size, range, theta_h - 1e-12, 0.0)[1];
        let below = sky_view_uv(size, range, theta_h + 1e-12, 0.0)[1];
        assert!((above - (0.5 - 0.5 / size.height as f64)).abs() < 1e-4, "{above}");
        assert!((below - (0.5 + 0.5 / size.height as f64)).abs() < 1e-4, "{below}");
    }
}

#[test]
fn ground_rays_below_the_ground_after_rounding_map_as_on_the_ground() {
    let radii = Radii { bottom_m: 6_360_000.0, top_m: 6_420_000.0 };
    let size = ScatteringTableSize::default();
    for mu in [-1.0, -0.5, -0.05] {
        let at = |r: f64| {
            scattering_uvwz(
                &radii,
                size,
                ScatteringAxes::uniform(-0.2),
                &ScatteringParams { r, mu, mu_s: 0.3, nu: 0.3 * mu, hits_ground: true },
            )
        };
        let ground = at(radii.bottom_m);
        // x = 0 on the ground: the half's first texel centre, 1/2 - 1/(2 n_mu).
        assert!((ground[2] - (0.5 - 0.5 / size.mu as f64)).abs() < 1e-12, "{ground:?}");
        for below in [1e-9, 5e-3, 0.5] {
            assert_eq!(at(radii.bottom_m - below)[2], ground[2], "mu {mu}, {below} m below");
        }
        // The limit from above.
        assert!((at(radii.bottom_m + 1e-6)[2] - ground[2]).abs() < 1e-4, "mu {mu}");
    }
}

/// [`scattering_uvwz_along_ray`] is [`scattering_uvwz`] at the node (the same mapping in
/// cancellation-free forms), on every texel of a table with Earth's axes and the fog's, at
/// nodes from the origin to the end of the ray; and [`TexelRay`]'s invariants are those of
/// the texel's `(r, mu, mu_s, nu)`.
#[test]
fn the_mapping_along_a_texel_ray_is_the_mapping_at_its_nodes() {
    use crate::geometry::{distance_to_nearest_boundary, mu_along_ray, mu_s_along_ray, radius_along_ray};
    let size = ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 };
    let [w, h, d] = size.extent_3d();
    for axes in [AXES, REFINED, AZIMUTH] {
        let mut worst: f64 = 0.0;
        for z in 0..d {
            for y in 0..h {
                for x in 0..w {
                    let centre = [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5];
                    let ray = scattering_texel_ray(&EARTH, size, axes, centre);
                    let p = ray.params;
                    let plain = scattering_texel_params(&EARTH, size, axes, centre);
                    assert_eq!(ScatteringParams { nu: plain.nu, ..p }, plain);
                    // (nu from p²: the plain range is a rounding wide at the vertical, 1e-8.)
                    assert!((p.nu - plain.nu).abs() < 1e-7, "{centre:?}: {} {}", p.nu, plain.nu);
                    let length = distance_to_nearest_boundary(&EARTH, p.r, p.mu, p.hits_ground);
                    // (The plain length from r - r_bottom: 3e-8 of it at the lowest rows; on
                    // the tangent rows from the square root of a rounding.)
                    assert!(
                        y == 0 || y == h - 1 || (ray.length_m - length).abs() <= 1e-6 + 1e-7 * length,
                        "{centre:?} {} {length}",
                        ray.length_m
                    );
                    let p2 = p.r * p.r * (1.0 - p.mu * p.mu);
                    assert!(
                        (ray.impact_parameter_sq_m2 - p2).abs() <= 1e-9 * p.r * p.r,
                        "{centre:?} {} {p2} {}",
                        ray.impact_parameter_sq_m2,
                        p.mu
                    );
                    let sphere = if p.hits_ground { EARTH.bottom_m } else { EARTH.top_m };
                    assert!((ray.half_chord_m.powi(2) - (sphere * sphere - p2)).abs() <= 1e-9 * p.r * p.r);
                    let sin_s2 = 1.0 - p.mu_s * p.mu_s;
                    assert!((ray.sun_along.powi(2) + ray.sun_across.powi(2) - sin_s2).abs() < 1e-12);
                    assert!(ray.sun_across >= 0.0);
                    let sin_v = ray.impact_parameter_sq_m2.sqrt() / p.r;
                    // (1e-7: a view straight up or down takes beta_0 = 0, where the plain mu is
                    // 1e-16 off the vertical and nu's range 1e-8 wide.)
                    assert!((p.mu * p.mu_s + sin_v * ray.sun_along - p.nu).abs() < 1e-7, "{centre:?}");
                    // At its origin the ray reads its own texel (the plain form 1e-8 off it
                    // at the ground fog's lowest row, from r - r_bottom in f64).
                    let own = scattering_texel_uvwz(size, centre);
                    let origin = scattering_uvwz_along_ray(&EARTH, size, axes, &ray, 0.0);
                    for k in 1..4 {
                        assert!((origin[k] - own[k]).abs() < 1e-11, "{centre:?}: {origin:?} {own:?}");
                    }
                    // (A view or a sun straight up or down has no azimuth: the axis's middle.)
                    if axes.nu_axis_in_range && ray.impact_parameter_sq_m2 > 0.0 && sin_s2 > 0.0 {
                        assert!((origin[0] - own[0]).abs() < 1e-11, "{centre:?}: {origin:?} {own:?}");
                    }
                    for f in [0.0, 1e-6, 0.01, 0.3, 0.7, 0.999, 1.0] {
                        let t = f * length;
                        let node = ScatteringParams {
                            r: radius_along_ray(p.r, p.mu, t),
                            mu: mu_along_ray(p.r, p.mu, t),
                            mu_s: mu_s_along_ray(p.r, p.mu, p.mu_s, p.nu, t),
                            nu: p.nu,
                            hits_ground: p.hits_ground,
                        };
                        let plain = scattering_uvwz(&EARTH, size, axes, &node);
                        let along = scattering_uvwz_along_ray(&EARTH, size, axes, &ray, t);
                        // Along the rays tangent to the ground (the halves' last rows) both
                        // forms take the distance to the ground from a difference of
                        // roundings (q² = b_d² - h_d (r_d + r_bottom) near 0).
                        // Below 1 m (the ends of ground rays, the lowest rows) the plain
                        // form's r - r_bottom loses 1e-9 m of the altitude, 1e-5 of it at
                        // 0.1 mm: not a reference there (the origin's check above is).
                        if y == 0 || y == h - 1 || node.r - EARTH.bottom_m < 1.0 {
                            continue;
                        }
                        // Where the node's view or sun is within 1e-4 rad of the vertical the
                        // plain form's azimuth is a quotient of roundings (a sun at the
                        // origin's zenith is exactly there in f64 a millimetre on, and reads
                        // the axis's middle), while the sun's components across the ray keep
                        // it; and a view that close to the nadir reads the fog's ground half,
                        // x = a^0.25, through roundings of d - d_min (1e-21 of a moves x by
                        // 1e-5). The plain form is not a reference there (the rows of views
                        // straight up and down: vertical_texel_rays_stay_on_their_rows).
                        // On the axis uniform in the azimuth the plain form takes the azimuth
                        // from its cosine, acos(c), whose roundings near c = ±1 (the sun's
                        // azimuth and the opposite one) grow as 1 / sqrt(1 - c²): 3e-8 of x at
                        // 1e-7 rad. The form along the ray takes it from both components.
                        let vertical = |c: f64| (1.0 - c) * (1.0 + c) < 1e-8;
                        let azimuth_end = axes.nu_axis_uniform_in_azimuth && along[0].min(1.0 - along[0]) < 1e-4;
                        for k in 0..4 {
                            if (k == 0 && (vertical(node.mu) || vertical(node.mu_s) || azimuth_end))
                                || (k == 2 && vertical(node.mu))
                            {
                                continue;
                            }
                            let e = (plain[k] - along[k]).abs();
                            assert!(e < 1e-8, "{centre:?} at {f}: {plain:?} {along:?}");
                            worst = worst.max(e);
                        }
                    }
                }
            }
        }
        // Measured: 4.9e-12 on Earth's axes, 8.4e-9 on the fog's (the plain form's roundings
        // through x = a^0.25 off the vertical and sqrt(1 - mu_s) near the zenith).
        eprintln!("along a texel ray against the plain mapping: {worst:.1e}");
    }
}

/// A view straight up or down (the first row of each half: `p² = 0` from its coordinate)
/// stays exactly on its `mu` row along the ray, at the `nu` axis's middle, at every
/// altitude, the ground fog's lowest row included (where `r - r_bottom` is 7 mm).
#[test]
fn vertical_texel_rays_stay_on_their_rows() {
    let size = ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 };
    for axes in [AXES, REFINED, AZIMUTH] {
        for (x, y, z) in [(27u32, 16u32, 1u32), (3, 16, 7), (27, 15, 0), (12, 15, 5)] {
            let ray = scattering_texel_ray(&EARTH, size, axes, [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5]);
            assert_eq!(ray.impact_parameter_sq_m2, 0.0, "{x} {y} {z}");
            let p = ray.params;
            assert!((p.mu.abs() - 1.0).abs() < 1e-15, "{}", p.mu);
            let length = crate::geometry::distance_to_nearest_boundary(&EARTH, p.r, p.mu, p.hits_ground);
            for f in [0.0, 1e-3, 0.1, 0.5, 0.99, 1.0] {
                let along = scattering_uvwz_along_ray(&EARTH, size, axes, &ray, f * length);
                assert_eq!(along[2], (y as f64 + 0.5) / size.mu as f64, "{x} {y} {z} at {f}");
                if axes.nu_axis_in_range {
                    assert_eq!(along[0], 0.5);
                }
            }
        }
    }
}

#[test]
fn the_azimuth_axis_is_uniform_in_the_azimuth_and_inverts() {
    use super::{nu_axis_cos_azimuth, nu_axis_of_cos_azimuth, nu_axis_unit, nu_from_axis_unit};
    // 1 at the sun's azimuth, 0 opposite, the texels 180 / (n - 1) degrees apart.
    assert_eq!((nu_axis_of_cos_azimuth(AZIMUTH, 1.0), nu_axis_of_cos_azimuth(AZIMUTH, -1.0)), (1.0, 0.0));
    assert!((nu_axis_of_cos_azimuth(AZIMUTH, 0.0) - 0.5).abs() < 1e-15);
    for k in 0..8 {
        let x = k as f64 / 7.0;
        let phi = nu_axis_cos_azimuth(AZIMUTH, x).acos().to_degrees();
        assert!((phi - 180.0 * (1.0 - x)).abs() < 1e-9, "{k}: {phi}");
        assert!((nu_axis_of_cos_azimuth(AZIMUTH, nu_axis_cos_azimuth(AZIMUTH, x)) - x).abs() < 1e-12);
        assert!((nu_axis_of_cos_azimuth(REFINED, nu_axis_cos_azimuth(REFINED, x)) - x).abs() < 1e-15);
    }
    // Past the range, clamped; the view and sun cosines' nu through the full mapping.
    assert_eq!(nu_axis_of_cos_azimuth(AZIMUTH, 1.5), 1.0);
    for (mu, mu_s) in [(0.5, 0.866), (-0.3, 0.1), (0.99, -0.4)] {
        for k in 0..=20 {
            let x = k as f64 / 20.0;
            let nu = nu_from_axis_unit(AZIMUTH, mu, mu_s, x);
            assert!((nu_axis_unit(AZIMUTH, mu, mu_s, nu) - x).abs() < 1e-7, "{mu} {mu_s} {x}");
        }
    }
    // The first texel off the sun's azimuth: 25.7 deg uniform in it, 44.4 deg in its cosine.
    let first = |axes| nu_axis_cos_azimuth(axes, 6.0 / 7.0).acos().to_degrees();
    assert!((first(AZIMUTH) - 25.71).abs() < 0.01 && (first(REFINED) - 44.42).abs() < 0.01);
}

#[test]
fn a_linear_read_uniform_in_the_azimuth_integrates_an_aureole_over_it() {
    // The Cornette-Shanks phase (g = 0.8) of the views of one (mu, mu_s), sampled on the 8
    // nu texels and read linearly between them, integrated over the azimuth (as the density
    // integrates the light), against the phase itself: in the cosine's axis the aureole lies
    // between the texels at the sun's azimuth and 44 deg from it and is read bright; uniform
    // in the azimuth the read is the trapezoid rule of a periodic function.
    use super::{nu_axis_unit, nu_from_axis_unit};
    use crate::phase::cornette_shanks_phase;
    let integral_read = |axes: ScatteringAxes, mu: f64, mu_s: f64| {
        let slices: Vec<f64> =
            (0..8).map(|k| cornette_shanks_phase(0.8, nu_from_axis_unit(axes, mu, mu_s, k as f64 / 7.0))).collect();
        let (mut read, mut exact) = (0.0, 0.0);
        let n = 4000;
        for i in 0..=n {
            let phi = PI * i as f64 / n as f64;
            let w = if i == 0 || i == n { 0.5 } else { 1.0 };
            let s = ((1.0 - mu * mu) * (1.0 - mu_s * mu_s)).sqrt();
            let nu = mu * mu_s + s * phi.cos();
            let x = 7.0 * nu_axis_unit(axes, mu, mu_s, nu);
            let k = (x.floor() as usize).min(6);
            read += w * (slices[k] + (x - k as f64) * (slices[k + 1] - slices[k]));
            exact += w * cornette_shanks_phase(0.8, nu);
        }
        read / exact - 1.0
    };
    for (mu, mu_s, cosine_at_least) in [(0.5, 0.866, 0.07), (0.866, 0.866, 0.3), (0.2, 0.5, 0.4)] {
        let (cosine, azimuth) = (integral_read(REFINED, mu, mu_s), integral_read(AZIMUTH, mu, mu_s));
        eprintln!("mu {mu} mu_s {mu_s}: cosine's axis {:+.1}%, azimuth's {:+.1}%", 100.0 * cosine, 100.0 * azimuth);
        assert!(cosine > cosine_at_least && azimuth.abs() < 0.025, "{cosine} {azimuth}");
    }
}

#[test]
fn a_mirrored_cubic_nu_read_is_exact_for_even_quadratics_at_both_ends() {
    // v_k = (k - e)² about either end e of 8 slices: flat there, as the light is at the sun's
    // azimuth and opposite it on the axis uniform in the azimuth. The mirrored cubic reads
    // it exactly up to the ends, the line-extrapolating one does not.
    use super::nu_slice_weights;
    let size = ScatteringTableSize { r: 2, mu: 4, mu_s: 2, nu: 8 };
    let read = |end: f64, x: f64, mirrored: bool| {
        nu_slice_weights(size, x / 7.0, true, mirrored).iter().map(|&(k, w)| w * (k as f64 - end).powi(2)).sum::<f64>()
    };
    for (end, x) in [(0.0f64, 0.3f64), (0.0, 0.8), (7.0, 6.5), (7.0, 6.9)] {
        let exact = (x - end).powi(2);
        assert!((read(end, x, true) - exact).abs() < 1e-12, "{end} {x}: {}", read(end, x, true));
        assert!((read(end, x, false) - exact).abs() > 1e-3, "{end} {x}");
    }
    // Inside, both are Catmull-Rom's.
    assert!((read(0.0, 3.4, true) - read(0.0, 3.4, false)).abs() < 1e-15);
}
