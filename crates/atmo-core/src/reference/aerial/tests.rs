use super::*;
use crate::atmosphere::{Atmosphere, AtmosphereModel};
use crate::geometry::{distance_to_nearest_boundary, horizon_mu};
use crate::reference::solver::{ReferenceSettings, solve};
use std::sync::OnceLock;

/// The render module's default march (`RenderSettings`): 50 steps, 0.05 optical depth.
const MARCH: MarchSettings = MarchSettings::steps(50);

/// A small Earth solution (3 orders), shared by the tests.
fn small() -> &'static ReferenceSolution {
    static SOLUTION: OnceLock<ReferenceSolution> = OnceLock::new();
    SOLUTION.get_or_init(|| {
        let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
        let settings = ReferenceSettings {
            scattering_size: crate::parameterisation::ScatteringTableSize { r: 16, mu: 64, mu_s: 16, nu: 8 },
            multiple_scattering_size: crate::parameterisation::ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 },
            density_directions: [16, 32],
            irradiance_directions: [8, 16],
            max_orders: 3,
            ..ReferenceSettings::fast()
        };
        solve(&model, &settings, |_, _| {})
    })
}

fn angles(view: [f64; 2], sun: [f64; 2]) -> (f64, f64, f64) {
    let v = crate::place::direction_from_zenith_azimuth(view[0], view[1]);
    let s = crate::place::direction_from_zenith_azimuth(sun[0], sun[1]);
    (v.z, s.z, v.dot(s))
}

#[test]
fn a_shadow_before_the_point_is_its_last_metres_within_the_segment() {
    assert_eq!(ShadowInterval::before_point(1000.0, 300.0), ShadowInterval { start_m: 700.0, end_m: 1000.0 });
    assert_eq!(ShadowInterval::before_point(100.0, 300.0), ShadowInterval { start_m: 0.0, end_m: 100.0 });
    assert_eq!(ShadowInterval::before_point(100.0, -5.0), ShadowInterval { start_m: 100.0, end_m: 100.0 });
}

#[test]
fn the_obstacle_shadow_leaves_out_the_planet_shadow() {
    let radii = small().radii();
    // Noon: no planet shadow; the shadow is marched after an unlit part to it.
    let p = ScatteringParams { r: radii.bottom_m + 100.0, mu: 0.0, mu_s: 0.9, nu: 0.2, hits_ground: false };
    let segments = obstacle_shadow_segments(&radii, &p, 5000.0, ShadowInterval { start_m: 1000.0, end_m: 9000.0 });
    assert_eq!(segments, vec![(0.0, 1000.0, false), (1000.0, 5000.0, true)]);
    assert!(obstacle_shadow_segments(&radii, &p, 5000.0, ShadowInterval { start_m: 6000.0, end_m: 9000.0 }).is_empty());
    assert!(obstacle_shadow_segments(&radii, &p, 5000.0, ShadowInterval::default()).is_empty());
    // Sun 5 deg below the horizon from 10 km, looking away from it, down: the ray goes into
    // the planet's shadow; the obstacle's shadow stops there.
    let r = radii.bottom_m + 10_000.0;
    let (mu, mu_s, nu) = angles([92.0, 180.0], [92.0, 0.0]);
    let p = ScatteringParams { r, mu, mu_s, nu, hits_ground: ray_intersects_ground(&radii, r, mu) };
    let d = distance_to_nearest_boundary(&radii, r, mu, p.hits_ground);
    let (a, b) = planet_shadow_interval(r, mu, mu_s, nu, radii.bottom_m, d).expect("a planet shadow");
    assert!(a > 0.0 && a < d);
    let segments = obstacle_shadow_segments(&radii, &p, d, ShadowInterval { start_m: 0.5 * a, end_m: d });
    assert_eq!(segments[..2], [(0.0, 0.5 * a, false), (0.5 * a, a, true)]);
    assert!(segments.iter().all(|&(t0, t1, lit)| !lit || t1 <= a || t0 >= b), "{segments:?}");
    // The segment's lit parts: lit to the obstacle's shadow, dark through both shadows.
    let parts = lit_parts(&radii, &p, d, ShadowInterval { start_m: 0.5 * a, end_m: d });
    assert_eq!(parts[0], (0.0, 0.5 * a, true));
    assert!(parts[1..].iter().all(|s| !s.2), "{parts:?}");
    assert_eq!(parts.last().unwrap().1, d);
    // No shadow of either kind: one lit part.
    let noon = ScatteringParams { r, mu: 0.3, mu_s: 0.9, nu: 0.5, hits_ground: false };
    assert_eq!(lit_parts(&radii, &noon, 5000.0, ShadowInterval::default()), vec![(0.0, 5000.0, true)]);
    let parts = lit_parts(&radii, &noon, 5000.0, ShadowInterval { start_m: 1000.0, end_m: 2000.0 });
    assert_eq!(parts, vec![(0.0, 1000.0, true), (1000.0, 2000.0, false), (2000.0, 5000.0, true)]);
}

#[test]
fn a_camera_in_space_starts_the_segment_where_its_ray_enters() {
    let radii = small().radii();
    let r = radii.top_m + 1000e3;
    let (mu, mu_s, nu) = (-0.9, 0.5, -0.3);
    let (enter, _) = crate::geometry::atmosphere_segment(&radii, r, mu).unwrap();
    let s = segment_in_atmosphere(&radii, r, mu, mu_s, nu, enter + 5000.0, ShadowInterval::default()).unwrap();
    assert!((s.params.r - radii.top_m).abs() < 1e-6);
    assert!((s.distance_m - 5000.0).abs() < 1e-6);
    assert!((s.shadow.start_m + enter).abs() < 1e-6);
    // Only a segment clipped where the ray meets the ground ends on it (then read at the
    // bottom radius itself); one that ends in the air or leaves at the top does not.
    let (_, ground) = crate::geometry::atmosphere_segment(&radii, r, mu).unwrap();
    assert!(!s.ends_on_ground);
    let beyond = segment_in_atmosphere(&radii, r, mu, mu_s, nu, ground + 1e3, ShadowInterval::default()).unwrap();
    assert!(beyond.ends_on_ground && (beyond.distance_m - (ground - enter)).abs() < 1e-6);
    let up = segment_in_atmosphere(&radii, radii.bottom_m + 10.0, 0.5, mu_s, nu, 1e9, ShadowInterval::default());
    assert!(!up.unwrap().ends_on_ground);
    // A point before the atmosphere, or a ray that misses it: nothing in between.
    assert!(segment_in_atmosphere(&radii, r, mu, mu_s, nu, 0.5 * enter, ShadowInterval::default()).is_none());
    assert!(segment_in_atmosphere(&radii, r, 0.5, mu_s, nu, 1e9, ShadowInterval::default()).is_none());
    let empty = small().radiance_to_point_from_tables(r, 0.5, mu_s, nu, 1e9, ShadowInterval::default(), &MARCH);
    assert_eq!(empty, PointRadiance::empty(3));
}

#[test]
fn the_reference_to_a_point_beyond_the_atmosphere_is_the_sky_radiance() {
    let s = small();
    let radii = s.radii();
    for (altitude, view) in [(0.0, [60.0, 30.0]), (10_000.0, [80.0, 200.0]), (2000e3, [160.0, 10.0])] {
        let (mu, mu_s, nu) = angles(view, [50.0, 0.0]);
        let r = radii.bottom_m + altitude;
        let sky = s.radiance(r, mu, mu_s, nu);
        let to_point = s.radiance_to_point(r, mu, mu_s, nu, 1e12, ShadowInterval::default());
        for c in 0..3 {
            // From 2000 km the view hits the ground, whose reflection the sky adds.
            let ground = if mu < 0.0 && altitude > 0.0 { 1.0 } else { 0.0 };
            if ground == 0.0 {
                assert!((to_point.radiance[c] / sky[c] - 1.0).abs() < 1e-12, "{altitude}: {to_point:?} vs {sky:?}");
            } else {
                assert!(to_point.radiance[c] < sky[c]);
            }
            assert!(to_point.transmittance[c] > 0.0 && to_point.transmittance[c] < 1.0);
        }
    }
}

#[test]
fn a_shadow_removes_single_scattering_only() {
    let s = small();
    let r = s.radii().bottom_m + 100.0;
    let (mu, mu_s, nu) = angles([88.0, 20.0], [40.0, 0.0]);
    let d = 30_000.0;
    let lit = s.radiance_to_point(r, mu, mu_s, nu, d, ShadowInterval::default());
    let dark = s.radiance_to_point(r, mu, mu_s, nu, d, ShadowInterval { start_m: 0.0, end_m: d });
    let half = s.radiance_to_point(r, mu, mu_s, nu, d, ShadowInterval::before_point(d, 0.5 * d));
    let lit_tables = s.radiance_to_point_from_tables(r, mu, mu_s, nu, d, ShadowInterval::default(), &MARCH);
    let dark_tables =
        s.radiance_to_point_from_tables(r, mu, mu_s, nu, d, ShadowInterval { start_m: 0.0, end_m: d }, &MARCH);
    for c in 0..3 {
        // Orders 2+ stay: a shaft's shadow keeps the sky's light (Bruneton 2017 removed all).
        assert!(dark.radiance[c] > 0.05 * lit.radiance[c], "c{c}: {} vs {}", dark.radiance[c], lit.radiance[c]);
        assert!(dark.radiance[c] < 0.6 * lit.radiance[c]);
        assert!(half.radiance[c] > dark.radiance[c] && half.radiance[c] < lit.radiance[c]);
        assert_eq!(dark.transmittance[c], lit.transmittance[c]);
        // The tables' version removes the same marched light.
        let removed = lit.radiance[c] - dark.radiance[c];
        let removed_tables = lit_tables.radiance[c] - dark_tables.radiance[c];
        assert!((removed_tables / removed - 1.0).abs() < 0.01, "c{c}: {removed_tables} vs {removed}");
    }
}

/// The tables' segment radiance against the reference, for points at 1..100 km around the
/// sky from the ground and 10 km: within the tables' own accuracy (these small tables:
/// measured up to 1.85% of the seen radiance, 1.57% with single scattering marched, whose
/// remaining error is the orders 2+ table's; transmittance, marched, within 5.6e-4).
#[test]
fn the_tables_segment_radiance_follows_the_reference() {
    let s = small();
    let radii = s.radii();
    let (mut worst, mut worst_marched) = ((0.0f64, 0.0f64), 0.0f64);
    for altitude in [2.0, 10_000.0] {
        for view in [[60.0, 30.0], [89.0, 180.0], [91.0, 90.0], [95.0, 0.0], [120.0, 300.0]] {
            for sun in [[30.0, 0.0], [85.0, 270.0]] {
                for d in [1e3, 1e4, 1e5] {
                    let (mu, mu_s, nu) = angles(view, sun);
                    let r = radii.bottom_m + altitude;
                    let reference = s.radiance_to_point(r, mu, mu_s, nu, d, ShadowInterval::default());
                    let tables = s.radiance_to_point_from_tables(r, mu, mu_s, nu, d, ShadowInterval::default(), &MARCH);
                    let marched = s.radiance_to_point_marched(r, mu, mu_s, nu, d, ShadowInterval::default(), &MARCH);
                    for c in 0..3 {
                        let e_t = (tables.transmittance[c] - reference.transmittance[c]).abs();
                        let l = reference.radiance[c];
                        // Errors relative to what the camera sees of a point as bright as the sky.
                        let seen = l + reference.transmittance[c] * s.radiance(r, mu.abs(), mu_s, nu)[c];
                        let e_l = (tables.radiance[c] - l).abs() / seen;
                        worst = (worst.0.max(e_l), worst.1.max(e_t));
                        worst_marched = worst_marched.max((marched.radiance[c] - l).abs() / seen);
                    }
                }
            }
        }
    }
    eprintln!(
        "segment radiance: largest error {:.2e} of the seen radiance ({worst_marched:.2e} with single scattering marched), transmittance {:.2e}",
        worst.0, worst.1
    );
    assert!(worst.0 < 0.03 && worst.1 < 1e-3, "{worst:?}");
    assert!(worst_marched < worst.0, "{worst_marched} {worst:?}");
}

/// An object crossing the horizon line: what the camera sees of it (a grey surface lit by
/// the sun and sky seen through the air) moves on no more than 2% between view directions
/// 0.01 deg apart, from 2 m, 300 m and 10 km, for objects 2 to 200 km away, in the
/// directions where the ground does not hide it.
#[test]
fn an_object_crossing_the_horizon_shows_no_seam() {
    let s = small();
    let radii = s.radii();
    let mut worst = 0.0f64;
    for altitude in [2.0, 300.0, 10_000.0] {
        let r = radii.bottom_m + altitude;
        let horizon_deg = 90.0 + horizon_mu(&radii, r).asin().abs().to_degrees();
        for sun in [[40.0, 0.0], [87.0, 180.0]] {
            for d in [2e3, 2e4, 2e5] {
                let mut previous: Option<Vec<f64>> = None;
                for k in -100..=100 {
                    let zenith = horizon_deg + 0.01 * k as f64;
                    let (mu, mu_s, nu) = angles([zenith, 90.0], sun);
                    if ray_intersects_ground(&radii, r, mu) && distance_to_nearest_boundary(&radii, r, mu, true) < d {
                        // The ground hides the object.
                        previous = None;
                        continue;
                    }
                    let e = s.surface_irradiance_from_tables(r, mu_s, 1.0, mu_s);
                    let object: Vec<f64> = (0..3).map(|c| 0.2 / std::f64::consts::PI * (e.sun[c] + e.sky[c])).collect();
                    let seen = s
                        .radiance_to_point_from_tables(r, mu, mu_s, nu, d, ShadowInterval::default(), &MARCH)
                        .seen(&object);
                    if let Some(p) = &previous {
                        for c in 0..3 {
                            worst = worst.max((seen[c] / p[c] - 1.0).abs());
                        }
                    }
                    previous = Some(seen);
                }
            }
        }
    }
    eprintln!("largest change between neighbouring directions: {worst:.2e}");
    assert!(worst <= 0.02, "{worst}");
}

#[test]
fn surface_irradiance_splits_sun_and_sky_by_the_normal() {
    let s = small();
    let r = s.radii().bottom_m;
    let up = s.surface_irradiance_from_tables(r, 0.5, 1.0, 0.5);
    let wall = s.surface_irradiance_from_tables(r, 0.5, 0.0, 0.0);
    let down = s.surface_irradiance_from_tables(r, 0.5, -1.0, -0.5);
    let night = s.surface_irradiance_from_tables(r, -0.2, 1.0, -0.2);
    for c in 0..3 {
        assert!(up.sun[c] > 0.0 && up.sky[c] > 0.0);
        assert!((wall.sky[c] - 0.5 * up.sky[c]).abs() < 1e-12 && wall.sun[c] == 0.0);
        assert_eq!((down.sun[c], down.sky[c]), (0.0, 0.0));
        assert_eq!(night.sun[c], 0.0);
        assert!(night.sky[c] >= 0.0 && night.sky[c] < up.sky[c]);
    }
    // The horizontal surface's direct sun is the irradiance table's E_0 (same transmittance).
    let uv = irradiance_uv(&s.radii(), s.settings.irradiance_size, r, 0.5);
    let e0 = s.direct_irradiance.sample(uv, 1);
    assert!((up.sun[1] / e0 - 1.0).abs() < 0.02, "{} vs {e0}", up.sun[1]);
}
