//! Ray and sphere geometry in a spherical planet, in f64 metres.
//!
//! A point at distance `r` from the planet's centre looks along a unit vector whose cosine
//! with the local vertical is `mu`. Along the ray, the distance to the centre after a length
//! `d` is `sqrt(d² + 2 r mu d + r²)`, so the ray meets the sphere of radius `R` where
//!
//! `d² + 2 r mu d + r² - R² = 0`, i.e. `d = -r mu ± sqrt(Δ)`, `Δ = r² (mu² - 1) + R²`.
//!
//! `Δ` is evaluated as `(R - r)(R + r) + (r mu)²` and the smaller-magnitude root through
//! `c / q` (Numerical Recipes' stable quadratic), so that rays starting a millimetre from a
//! boundary get millimetre distances, not rounding noise of the square of 6 360 km.

use glam::DVec3;

/// How far above the top boundary, as a fraction of `r_top`, a point still reads the top's
/// density ([`Radii::empty_above_altitude_m`]): 1e-6, 6.4 m on Earth.
pub const TOP_BOUNDARY_ROUNDING: f64 = 1e-6;

/// The two radii that bound an atmosphere, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Radii {
    /// Radius of the ground sphere, m.
    pub bottom_m: f64,
    /// Radius of the top of the atmosphere, m (`> bottom_m`).
    pub top_m: f64,
}

impl Radii {
    /// `H = sqrt(r_top² - r_bottom²)`: the distance to the top boundary along a horizontal
    /// ray from the ground, the largest length any table maps.
    pub fn horizon_distance_m(&self) -> f64 {
        ((self.top_m - self.bottom_m) * (self.top_m + self.bottom_m)).sqrt()
    }

    /// The altitude above which the media are empty: the top boundary
    /// `r_top - r_bottom` plus [`TOP_BOUNDARY_ROUNDING`]` r_top`. Between the two a point
    /// reads the top's density: the last node of a march to the top lies on the boundary,
    /// and rounding puts it a hair above as often as below (a few ulps in f64, millimetres in
    /// f32). Cut exactly at the boundary, that node read no air, an error of first order in
    /// the step that flipped with the rounding (measured: single scattering in twilight
    /// 0.9% off at 200 steps, converging only linearly; the GPU's f32 and the CPU rounded
    /// differently, 0.9% apart in one texel).
    pub fn empty_above_altitude_m(&self) -> f64 {
        (self.top_m - self.bottom_m) + TOP_BOUNDARY_ROUNDING * self.top_m
    }

    /// `rho = sqrt(r² - r_bottom²)`: the distance to the ground's horizon from radius `r`.
    pub fn distance_to_horizon_m(&self, r: f64) -> f64 {
        ((r - self.bottom_m) * (r + self.bottom_m)).max(0.0).sqrt()
    }
}

/// `Δ = (R - r)(R + r) + (r mu)²`: positive when the ray's line meets the sphere of radius `R`.
pub fn sphere_discriminant(r: f64, mu: f64, sphere_radius_m: f64) -> f64 {
    (sphere_radius_m - r) * (sphere_radius_m + r) + (r * mu) * (r * mu)
}

/// The two distances `d0 <= d1` at which the ray's line meets the sphere of radius `R`, or
/// `None` when it misses (`Δ < 0`). Either may be negative (behind the origin).
pub fn ray_sphere_intersections(r: f64, mu: f64, sphere_radius_m: f64) -> Option<(f64, f64)> {
    let disc = sphere_discriminant(r, mu, sphere_radius_m);
    if disc.is_nan() || disc < 0.0 {
        return None;
    }
    Some(stable_roots(r, mu, sphere_radius_m, disc))
}

/// The roots `d0 <= d1` for a discriminant `disc >= 0`:
/// `q = -(b + sign(b) sqrt(Δ))` with `b = r mu`, roots `q` and `c / q` with `c = r² - R²`.
fn stable_roots(r: f64, mu: f64, sphere_radius_m: f64, disc: f64) -> (f64, f64) {
    let b = r * mu;
    let q = -(b + b.signum() * disc.sqrt());
    let c = (r - sphere_radius_m) * (r + sphere_radius_m);
    let (a, other) = if q != 0.0 { (q, c / q) } else { (0.0, 0.0) };
    (a.min(other), a.max(other))
}

/// The roots with a negative discriminant (a tangent ray, or rounding) taken as 0, as a
/// ray that grazes a sphere must still get the distance to its tangent point.
fn grazing_roots(r: f64, mu: f64, sphere_radius_m: f64) -> (f64, f64) {
    let disc = sphere_discriminant(r, mu, sphere_radius_m);
    stable_roots(r, mu, sphere_radius_m, if disc.is_nan() { 0.0 } else { disc.max(0.0) })
}

/// Distance from radius `r` (inside the atmosphere, `r <= top`) to the top boundary along
/// `mu`: the positive root `d = -r mu + sqrt(r² (mu² - 1) + r_top²)`, clamped at 0.
pub fn distance_to_top_boundary(radii: &Radii, r: f64, mu: f64) -> f64 {
    grazing_roots(r, mu, radii.top_m).1.max(0.0)
}

/// Distance from radius `r` to the ground along `mu`: the smaller root
/// `d = -r mu - sqrt(r² (mu² - 1) + r_bottom²)`, clamped at 0. Meaningful when
/// [`ray_intersects_ground`] holds.
pub fn distance_to_bottom_boundary(radii: &Radii, r: f64, mu: f64) -> f64 {
    grazing_roots(r, mu, radii.bottom_m).0.max(0.0)
}

/// Whether the ray from radius `r` along `mu` hits the ground: `mu < 0` and
/// `r² (mu² - 1) + r_bottom² >= 0`.
pub fn ray_intersects_ground(radii: &Radii, r: f64, mu: f64) -> bool {
    mu < 0.0 && sphere_discriminant(r, mu, radii.bottom_m) >= 0.0
}

/// Distance to the end of the ray inside the atmosphere: the ground if it hits it
/// (`hits_ground`), else the top boundary.
pub fn distance_to_nearest_boundary(radii: &Radii, r: f64, mu: f64, hits_ground: bool) -> f64 {
    if hits_ground { distance_to_bottom_boundary(radii, r, mu) } else { distance_to_top_boundary(radii, r, mu) }
}

/// The cosine of the ground's horizon seen from radius `r >= r_bottom`:
/// `mu_h = -sqrt(1 - (r_bottom / r)²)`; rays below it hit the ground.
pub fn horizon_mu(radii: &Radii, r: f64) -> f64 {
    if r <= radii.bottom_m { 0.0 } else { -radii.distance_to_horizon_m(r) / r }
}

/// Radius after moving a distance `d` along `mu` from radius `r`:
/// `r_d = sqrt(d² + 2 r mu d + r²)`.
pub fn radius_along_ray(r: f64, mu: f64, d: f64) -> f64 {
    (d * d + 2.0 * r * mu * d + r * r).max(0.0).sqrt()
}

/// Cosine with the local vertical after moving `d` along `mu`: `mu_d = (r mu + d) / r_d`.
pub fn mu_along_ray(r: f64, mu: f64, d: f64) -> f64 {
    mu_at_radius(r, mu, d, radius_along_ray(r, mu, d))
}

/// [`mu_along_ray`] given the radius `r_d` reached (a point known to lie on the ground
/// takes `r_bottom` itself); 1 at the centre.
pub fn mu_at_radius(r: f64, mu: f64, d: f64, r_d: f64) -> f64 {
    if r_d == 0.0 { 1.0 } else { ((r * mu + d) / r_d).clamp(-1.0, 1.0) }
}

/// Cosine of the sun's zenith angle after moving `d` along the view ray, whose cosine with
/// the sun is `nu`: `mu_s_d = (r mu_s + d nu) / r_d`.
pub fn mu_s_along_ray(r: f64, mu: f64, mu_s: f64, nu: f64, d: f64) -> f64 {
    mu_s_at_radius(r, mu_s, nu, d, radius_along_ray(r, mu, d))
}

/// [`mu_s_along_ray`] given the radius `r_d` reached; `mu_s` itself at the centre.
pub fn mu_s_at_radius(r: f64, mu_s: f64, nu: f64, d: f64, r_d: f64) -> f64 {
    if r_d == 0.0 { mu_s } else { ((r * mu_s + d * nu) / r_d).clamp(-1.0, 1.0) }
}

/// The part of a ray from radius `r` along `mu` that lies inside the atmosphere, as
/// `(d_enter, d_exit)` distances from the origin; `None` when it misses the atmosphere.
///
/// Inside the atmosphere `d_enter = 0`. From space (`r > r_top`) the ray enters at the top
/// boundary where it first meets it, or misses. The segment ends at the ground when the ray
/// hits it, else at the top boundary.
pub fn atmosphere_segment(radii: &Radii, r: f64, mu: f64) -> Option<(f64, f64)> {
    let (t0, t1) = ray_sphere_intersections(r, mu, radii.top_m)?;
    if t1 <= 0.0 {
        return None;
    }
    let enter = t0.max(0.0);
    let (r_in, mu_in) =
        if enter > 0.0 { (radii.top_m, mu_along_ray(r, mu, enter)) } else { (r.max(radii.bottom_m), mu) };
    let exit = if ray_intersects_ground(radii, r_in, mu_in) {
        enter + distance_to_bottom_boundary(radii, r_in, mu_in)
    } else {
        t1
    };
    Some((enter, exit))
}

/// An observer in space moved to where its view ray enters the atmosphere:
/// `(r, mu, mu_s, d_enter)` at the entry point, with `nu` unchanged. Observers inside are
/// returned as they are (`d_enter = 0`); `None` when the ray misses the atmosphere.
pub fn move_to_atmosphere_entry(radii: &Radii, r: f64, mu: f64, mu_s: f64, nu: f64) -> Option<(f64, f64, f64, f64)> {
    if r <= radii.top_m {
        return Some((r, mu, mu_s, 0.0));
    }
    let (enter, _) = atmosphere_segment(radii, r, mu)?;
    Some((radii.top_m, mu_along_ray(r, mu, enter), mu_s_along_ray(r, mu, mu_s, nu, enter), enter))
}

/// The sun's unit vector for cosine `mu_s` in the local frame where z is up and the sun lies
/// in the x-z plane: `s = (sqrt(1 - mu_s²), 0, mu_s)`.
pub fn sun_vector(mu_s: f64) -> DVec3 {
    DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s)
}

/// The view's unit vector in the frame of [`sun_vector`], from its cosines with the zenith
/// (`mu`) and with the sun (`nu`): `v = (v_x, v_y, mu)` with `v_x = (nu - mu mu_s) / sqrt(1 - mu_s²)`.
pub fn view_vector(mu: f64, mu_s: f64, nu: f64) -> DVec3 {
    let sin_s = (1.0 - mu_s * mu_s).max(0.0).sqrt();
    let vx = if sin_s > 1e-12 { (nu - mu * mu_s) / sin_s } else { (1.0 - mu * mu).max(0.0).sqrt() };
    let vx = vx.clamp(-1.0, 1.0);
    let vy = (1.0 - mu * mu - vx * vx).max(0.0).sqrt();
    DVec3::new(vx, vy, mu)
}

/// The part `[t_a, t_b]` of the ray from radius `r` along `mu` (over `0..=d_end`) that lies
/// in the planet's shadow, for a sun at `mu_s` with `nu` between view and sun: the points
/// from which the sun ray hits the ground, exactly those where
/// `ray_intersects_ground(r_t, mu_s_t)` holds.
///
/// With `p(t) = r z + t v` and the sun direction `s`, a point is shadowed when
/// `a(t) = p·s = r mu_s + t nu < 0` and it is within `r_bottom` of the sun's axis:
/// `f(t) = |p|² - (p·s)² - r_bottom² = (1 - nu²) t² + 2 r (mu - mu_s nu) t + r² (1 - mu_s²) - r_bottom² <= 0`.
/// The shadow is one interval (the inside of a cylinder, cut by a plane), so a ray that
/// enters it leaves it at most once: marching the lit and shadowed parts separately keeps
/// the integrand of single scattering continuous on each.
///
/// The coefficients are formed without cancellation: `1 - nu² = (1 - nu)(1 + nu)` and
/// `r² (1 - mu_s²) - r_bottom² = h (r + r_bottom) - (r mu_s)²` with the altitude `h` (in f32
/// `r sqrt(1 - mu_s²) - r_bottom` kept 0.4 m of the few kilometres a ray grazing the
/// shadow's edge has, and the single scattering of a sun 5 deg down seen towards it from
/// 27 km moved 1.4e-3).
pub fn planet_shadow_interval(r: f64, mu: f64, mu_s: f64, nu: f64, bottom_m: f64, d_end: f64) -> Option<(f64, f64)> {
    // {t : f(t) <= 0}.
    let qa = (1.0 - nu) * (1.0 + nu);
    let qb = 2.0 * r * (mu - mu_s * nu);
    let qc = (r - bottom_m) * (r + bottom_m) - (r * mu_s) * (r * mu_s);
    let (mut lo, mut hi) = if qa > 1e-12 {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc.is_nan() || disc < 0.0 {
            return None;
        }
        let q = -0.5 * (qb + qb.signum() * disc.sqrt());
        let (x, y) = if q != 0.0 { (q / qa, qc / q) } else { (0.0, 0.0) };
        (x.min(y), x.max(y))
    } else if qb > 0.0 {
        (f64::NEG_INFINITY, -qc / qb)
    } else if qb < 0.0 {
        (-qc / qb, f64::INFINITY)
    } else if qc <= 0.0 {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        return None;
    };
    // {t : a(t) < 0}.
    if nu > 0.0 {
        hi = hi.min(-r * mu_s / nu);
    } else if nu < 0.0 {
        lo = lo.max(-r * mu_s / nu);
    } else if mu_s >= 0.0 {
        return None;
    }
    let (lo, hi) = (lo.max(0.0), hi.min(d_end));
    (lo < hi).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    const EARTH: Radii = Radii { bottom_m: 6_360_000.0, top_m: 6_420_000.0 };

    #[test]
    fn horizon_distances() {
        let h = EARTH.horizon_distance_m();
        assert!((h * h - (6_420_000.0f64.powi(2) - 6_360_000.0f64.powi(2))).abs() < 1.0);
        assert_eq!(EARTH.distance_to_horizon_m(EARTH.bottom_m), 0.0);
        assert!((EARTH.distance_to_horizon_m(EARTH.top_m) - h).abs() < 1e-6);
    }

    #[test]
    fn discriminant_and_intersections() {
        assert_eq!(sphere_discriminant(1.0, 1.0, 2.0), 4.0);
        assert_eq!(ray_sphere_intersections(1.0, 1.0, 2.0), Some((-3.0, 1.0)));
        assert_eq!(ray_sphere_intersections(3.0, 0.0, 2.0), None);
        assert_eq!(ray_sphere_intersections(2.0, 0.0, 2.0), Some((0.0, 0.0)));
    }

    #[test]
    fn distance_to_top_is_exact_for_vertical_and_tiny_rays() {
        assert!((distance_to_top_boundary(&EARTH, EARTH.bottom_m, 1.0) - 60_000.0).abs() < 1e-8);
        assert!((distance_to_top_boundary(&EARTH, EARTH.bottom_m, -1.0) - 12_780_000.0).abs() < 1e-6);
        // One millimetre below the top, straight up: the exact gap (f64 holds 6 419 999.999
        // to 1e-9 m, so the gap is that of the stored numbers), to 1e-15 m.
        let r = EARTH.top_m - 1e-3;
        let d = distance_to_top_boundary(&EARTH, r, 1.0);
        assert!((d - (EARTH.top_m - r)).abs() < 1e-15, "{d}");
        // Horizontal from the ground: H.
        let d = distance_to_top_boundary(&EARTH, EARTH.bottom_m, 0.0);
        assert!((d / EARTH.horizon_distance_m() - 1.0).abs() < 1e-14);
        assert_eq!(distance_to_top_boundary(&EARTH, EARTH.top_m, 1.0), 0.0);
    }

    #[test]
    fn distance_to_bottom_and_ground_test() {
        let r = EARTH.bottom_m + 1000.0;
        assert!((distance_to_bottom_boundary(&EARTH, r, -1.0) - 1000.0).abs() < 1e-9);
        assert!(ray_intersects_ground(&EARTH, r, -1.0));
        assert!(!ray_intersects_ground(&EARTH, r, 0.0));
        let mu_h = horizon_mu(&EARTH, r);
        assert!(ray_intersects_ground(&EARTH, r, mu_h - 1e-9));
        assert!(!ray_intersects_ground(&EARTH, r, mu_h + 1e-9));
        assert!(!ray_intersects_ground(&EARTH, EARTH.bottom_m, 0.0));
        // Grazing the ground at the horizon: the tangent point at distance rho.
        let d = distance_to_bottom_boundary(&EARTH, r, mu_h);
        assert!((d - EARTH.distance_to_horizon_m(r)).abs() < 1.0);
        assert_eq!(distance_to_nearest_boundary(&EARTH, r, -1.0, true), distance_to_bottom_boundary(&EARTH, r, -1.0));
        assert_eq!(distance_to_nearest_boundary(&EARTH, r, 1.0, false), distance_to_top_boundary(&EARTH, r, 1.0));
    }

    #[test]
    fn horizon_mu_values() {
        assert_eq!(horizon_mu(&EARTH, EARTH.bottom_m), 0.0);
        let r = 2.0 * EARTH.bottom_m;
        assert!((horizon_mu(&EARTH, r) + (0.75f64).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn along_ray_quantities() {
        let r = EARTH.bottom_m;
        assert!((radius_along_ray(r, 1.0, 10.0) - (r + 10.0)).abs() < 1e-8);
        assert!(
            (mu_along_ray(r, 0.0, EARTH.horizon_distance_m()) - EARTH.horizon_distance_m() / EARTH.top_m).abs() < 1e-12
        );
        // Sun straight ahead on the horizon: after moving, the sun is lower... its cosine
        // is (r mu_s + d nu) / r_d.
        let d = 1000.0;
        let want = (r * 0.0 + d * 1.0) / radius_along_ray(r, 0.0, d);
        assert!((mu_s_along_ray(r, 0.0, 0.0, 1.0, d) - want).abs() < 1e-15);
        assert_eq!(radius_along_ray(0.0, 0.0, 0.0), 0.0);
        assert_eq!(mu_along_ray(0.0, 0.0, 0.0), 1.0);
    }

    #[test]
    fn segments_inside_and_from_space() {
        let (a, b) = atmosphere_segment(&EARTH, EARTH.bottom_m, 1.0).unwrap();
        assert_eq!(a, 0.0);
        assert!((b - 60_000.0).abs() < 1e-8);
        // From 1000 km above the top, straight down: enter after 1000 km, hit the ground 60 km later.
        let r = EARTH.top_m + 1e6;
        let (a, b) = atmosphere_segment(&EARTH, r, -1.0).unwrap();
        assert!((a - 1e6).abs() < 1e-6 && (b - 1.06e6).abs() < 1e-6);
        // Looking away: misses.
        assert!(atmosphere_segment(&EARTH, r, 0.5).is_none());
        // Looking at the limb above the ground: passes through and leaves.
        let mu_graze = -(1.0 - (EARTH.top_m - 10_000.0).powi(2) / (r * r)).sqrt();
        let (a, b) = atmosphere_segment(&EARTH, r, mu_graze).unwrap();
        assert!(a > 0.0 && b > a);
    }

    #[test]
    fn move_to_entry_keeps_the_ray_and_the_sun() {
        let r = EARTH.top_m + 1e6;
        let (r1, mu1, mu_s1, d) = move_to_atmosphere_entry(&EARTH, r, -1.0, 0.3, -0.3).unwrap();
        assert!((r1 - EARTH.top_m).abs() < 1e-9 && (mu1 + 1.0).abs() < 1e-12 && (d - 1e6).abs() < 1e-6);
        assert!((mu_s1 - 0.3).abs() < 1e-12, "straight down, the vertical does not change");
        assert_eq!(
            move_to_atmosphere_entry(&EARTH, EARTH.bottom_m, 0.2, 0.1, 0.0),
            Some((EARTH.bottom_m, 0.2, 0.1, 0.0))
        );
        assert!(move_to_atmosphere_entry(&EARTH, r, 1.0, 0.0, 0.0).is_none());
    }

    #[test]
    fn view_and_sun_vectors_have_the_requested_cosines() {
        for (mu, mu_s) in [(0.3, 0.5), (-0.7, 0.1), (1.0, 0.2), (0.2, 1.0)] {
            let (lo, hi) = crate::parameterisation::nu_range(mu, mu_s);
            for nu in [lo, 0.5 * (lo + hi), hi] {
                let v = view_vector(mu, mu_s, nu);
                let s = sun_vector(mu_s);
                assert!((v.length() - 1.0).abs() < 1e-9 && (v.z - mu).abs() < 1e-12);
                assert!((v.dot(s) - nu).abs() < 1e-9, "{mu} {mu_s} {nu}");
            }
        }
    }

    #[test]
    fn planet_shadow_interval_is_where_the_ground_hides_the_sun() {
        let radii = Radii { bottom_m: 6_360_000.0, top_m: 6_420_000.0 };
        let mut seed = 1u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut shadowed = 0;
        for _ in 0..3000 {
            let r = radii.bottom_m + 60_000.0 * next();
            let (mu, mu_s) = (2.0 * next() - 1.0, 0.6 * next() - 0.5);
            let (lo, hi) = crate::parameterisation::nu_range(mu, mu_s);
            let nu = lo + (hi - lo) * next();
            let d_end = distance_to_nearest_boundary(&radii, r, mu, ray_intersects_ground(&radii, r, mu));
            let interval = planet_shadow_interval(r, mu, mu_s, nu, radii.bottom_m, d_end);
            for k in 0..=200 {
                let t = d_end * k as f64 / 200.0;
                let (rt, mst) = (radius_along_ray(r, mu, t), mu_s_along_ray(r, mu, mu_s, nu, t));
                let hidden = ray_intersects_ground(&radii, rt, mst);
                let inside = interval.is_some_and(|(a, b)| t > a + 1e-6 * d_end && t < b - 1e-6 * d_end);
                let outside = interval.is_none_or(|(a, b)| t < a - 1e-6 * d_end || t > b + 1e-6 * d_end);
                if inside {
                    assert!(hidden, "r {r} mu {mu} mu_s {mu_s} nu {nu} t {t}: inside {interval:?} but lit");
                    shadowed += 1;
                }
                if outside {
                    assert!(!hidden, "r {r} mu {mu} mu_s {mu_s} nu {nu} t {t}: outside {interval:?} but hidden");
                }
            }
        }
        assert!(shadowed > 1000);
    }
}
