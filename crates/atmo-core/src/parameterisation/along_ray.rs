//! Table coordinates along a texel's view ray, formed without cancellation: what the
//! multiple-scattering march reads at each node (`scattering_uvwz_along_ray` in
//! `atmo-gpu/src/shaders/common.wgsl` is the twin).
//!
//! Along a straight ray the impact parameter `p = r sqrt(1 - mu²)` is constant, and so are
//! the half chords `s = sqrt(r_top² - p²)` and `q = sqrt(r_bottom² - p²)` its line cuts from
//! the top and the ground, and the sun's component `γ` across the ray's vertical plane. From
//! them, with `b_d = r mu + d` (`= r_d mu_d`) and `D - d` what remains of the ray:
//!
//! ```text
//! sky rays:    d_top - (r_top - r_d) = p² (A + (D - d)) / ((r_top + s)(r_d + b_d)),
//!              A = r_top - r_d = (s + b_d)(D - d) / (r_top + r_d)
//! ground rays: d_ground - h_d = p² (h_d + (D - d)) / ((r_bottom + q)(r_d - b_d)),
//!              h_d = (q - b_d)(D - d) / (r_d + r_bottom)
//! nu axis:     x = 1/2 + β_d / (2 sqrt(β_d² + γ²)),  β_d = ((r + d mu) β_0 - d (p / r) mu_s) / r_d
//! mu_s (chord axis): 1 - mu_s_d = (β_d² + γ²) / (1 + mu_s_d) for a sun above the horizon,
//!              mu_s_d - mu_s_min = (r (mu_s - mu_s_min) + d nu - mu_s_min (r_d - r)) / r_d,
//!              r_d - r = d (2 r mu + d) / (r + r_d)
//! ```
//!
//! `β` is the sun's component along the view's horizontal direction. Every term is a sum of
//! positive parts: a view straight up or down (`p = 0`) stays exactly on its `mu` row, a
//! nearly vertical one keeps its `nu` coordinate, where `(nu - mu_d mu_s_d) / (2 s_d)` is a
//! quotient of two roundings, and a ray grazing the ground keeps its altitude near the
//! tangent point (from `b_d² - (r_d² - r_bottom²)` at each node the tangent rows were 8e-3
//! off). In f32 those were the largest errors of the multiple scattering pass against its
//! twin (the fog's zenith rows 1.9e-3, its nadir row at the ground 1.5e-2). `p²`, `s` or `q`,
//! `D`, `sqrt(1 - mu_s²)` and `mu_s - mu_s_min` come from the texel's coordinates themselves:
//! `1 - mu = e (d + r + r_top) / (2 r d)` on the sky half and
//! `1 + mu = e (r + r_bottom - d) / (2 r d)` on the ground half, with `e = d - d_min` the
//! coordinate's distance past its half's shortest ray.

use super::{
    CoordinateRay, ScatteringAxes, ScatteringParams, ScatteringTableSize, altitude_axis_unit, coordinate_ray,
    ground_half_axis_unit, ground_half_in_direction, mu_half_axis_unit, mu_s_axis_unit, mu_s_chord_axis_unit,
    nu_axis_cos_azimuth, nu_axis_of_cos_azimuth, nu_axis_unit, params_on_ray, scattering_texel_uvwz, sky_ray_exponent,
    sun_ray_of_axis_unit, texcoord_from_unit, unit_from_texcoord,
};
use crate::geometry::{
    Radii, distance_to_nearest_boundary, mu_at_radius, mu_s_at_radius, radius_along_ray, sphere_discriminant,
};

/// A scattering texel's view ray, with what reading the table along it needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TexelRay {
    /// The texel's parameters ([`super::scattering_texel_params`]).
    pub params: ScatteringParams,
    /// The squared impact parameter `p² = r² (1 - mu²)`, m²: constant along the ray.
    pub impact_parameter_sq_m2: f64,
    /// The origin's altitude `r - r_bottom`, m, as `rho² / (r + r_bottom)` (from the texel's
    /// coordinate: without the 1e-9 m that `r - r_bottom` loses in f64).
    pub altitude_m: f64,
    /// The ray's length to where it leaves the atmosphere (the ground for a ground ray), m,
    /// from the texel's coordinate.
    pub length_m: f64,
    /// Half the chord the ray's line cuts from its boundary sphere (the ground for a ground
    /// ray, the top otherwise), `sqrt(R² - p²)`, m: constant along the ray, from the texel's
    /// `mu` coordinate without the cancellation of `b² - (r² - R²)` near a tangent.
    pub half_chord_m: f64,
    /// The sun's component along the view's horizontal direction at the ray's origin,
    /// `β_0 = (nu - mu mu_s) / sqrt(1 - mu²)`; on the in-range `nu` axis
    /// `(2 x - 1) sqrt(1 - mu_s²)` from the texel's `nu` coordinate `x`. A view straight up
    /// or down (`p² = 0`) has no azimuth: it takes `β_0 = 0`, which reads it at the `nu`
    /// axis's middle, as [`super::nu_axis_unit`] does.
    pub sun_along: f64,
    /// The sun's component across the ray's vertical plane, `γ = sqrt(1 - mu_s² - β_0²)`:
    /// constant along the ray.
    pub sun_across: f64,
    /// How far the sun at the origin is past the `mu_s` axis's lower end, `mu_s - mu_s_min`:
    /// on the chord axis `(1 - mu_s_min) x (2 - x)` from the texel's `mu_s` coordinate `x`
    /// (the round trip `x -> mu_s -> x` in f32 moved a texel by 3e-7, and the fog's twilight
    /// light grows up to 1e4-fold over one `mu_s` texel).
    pub mu_s_past_min: f64,
}

/// The view ray of the texel whose centre is `texel_centre` (as
/// [`super::scattering_texel_params`]).
pub fn scattering_texel_ray(
    radii: &Radii,
    size: ScatteringTableSize,
    axes: ScatteringAxes,
    texel_centre: [f64; 3],
) -> TexelRay {
    let uvwz = scattering_texel_uvwz(size, texel_centre);
    let ray = coordinate_ray(radii, size, axes, uvwz[2], uvwz[3]);
    let mut params = params_on_ray(radii, size, axes, &ray, uvwz);
    // nu in the range of the plain parameters first (scattering_texel_params's): at the
    // vertical, where that range is a rounding wide, the ray's sun then agrees with theirs.
    let (lo, hi) = super::nu_range(params.mu, params.mu_s);
    params.nu = params.nu.clamp(lo, hi);
    let CoordinateRay { r, rho, altitude_m: altitude, fraction: a, past_shortest_m: e, length_m: d, .. } = ray;
    let (rb, rt, h) = (radii.bottom_m, radii.top_m, radii.horizon_distance_m());
    // 1 + mu (ground half) or 1 - mu (sky half, whose mu may be below the horizontal) from
    // the distance e past the half's shortest ray, and the half chord from d = -b ∓ chord:
    // (rho - d)(rho + d) / 2d on the ground half, with rho - d = (rho - h)(1 - a), and
    // ((H - rho)(H + rho) + d²) / 2d on the sky half.
    let (one_off_vertical, half_chord_m) = match (params.hits_ground, d > 0.0) {
        (true, true) => (e * (r + rb - d) / (2.0 * r * d), (rho - altitude) * (1.0 - a) * (rho + d) / (2.0 * d)),
        (false, true) => (e * (d + r + rt) / (2.0 * r * d), ((h - rho) * (h + rho) + d * d) / (2.0 * d)),
        (true, false) => (0.0, rb),
        (false, false) => (0.0, rt),
    };
    let length_m = d.max(0.0);
    let one_off_vertical = one_off_vertical.clamp(0.0, 2.0);
    let impact_parameter_sq_m2 = r * r * one_off_vertical * (2.0 - one_off_vertical);
    let x_mu_s = unit_from_texcoord(uvwz[1], size.mu_s);
    let sin_s = sun_sine_of_texel(radii, axes, x_mu_s);
    // nu inside the range the view and the sun allow, its width 2 sin_v sin_s from p²
    // (from 1 - mu² of a rounded mu near the zenith it is a rounding wide).
    let sin_v = impact_parameter_sq_m2.sqrt() / r;
    let sun_along = if impact_parameter_sq_m2 == 0.0 {
        0.0
    } else if axes.nu_axis_in_range {
        nu_axis_cos_azimuth(axes, uvwz[0]) * sin_s
    } else {
        ((params.nu - params.mu * params.mu_s) / sin_v).clamp(-sin_s, sin_s)
    };
    params.nu = (params.mu * params.mu_s + sin_v * sun_along).clamp(-1.0, 1.0);
    TexelRay {
        params,
        impact_parameter_sq_m2,
        altitude_m: altitude,
        length_m,
        half_chord_m,
        sun_along,
        sun_across: sun_across(sin_s, sun_along),
        mu_s_past_min: mu_s_past_min_of_texel(axes, x_mu_s, params.mu_s),
    }
}

/// `mu_s - mu_s_min` of the `mu_s` axis's unit coordinate `x` (whose cosine is `mu_s`): on
/// the chord axis, whose `mu_s = 1 - (1 - x)² (1 - mu_s_min)`, as `(1 - mu_s_min) x (2 - x)`,
/// exact near `x = 0`.
fn mu_s_past_min_of_texel(axes: ScatteringAxes, x: f64, mu_s: f64) -> f64 {
    if axes.mu_s_uniform_in_chord {
        let x = x.clamp(0.0, 1.0);
        (1.0 - axes.mu_s_min) * x * (2.0 - x)
    } else {
        mu_s - axes.mu_s_min
    }
}

/// `sqrt(1 - mu_s²)` of the `mu_s` axis's unit coordinate `x` ([`super::mu_s_from_axis_unit`])
/// from `1 - mu_s` without forming it from `mu_s` (a sun near the zenith would be a rounding
/// off it in f32: 3.5e-4 rad): `(1 - x)² (1 - mu_s_min)` on the chord axis, and on Bruneton's
/// `e (d + r_top + r_bottom) / (2 r_bottom d)` with `e = d - d_min` the coordinate's distance
/// past the shortest ray to the top.
fn sun_sine_of_texel(radii: &Radii, axes: ScatteringAxes, x: f64) -> f64 {
    let one_minus_mu_s = if axes.mu_s_uniform_in_chord {
        let y = 1.0 - x.clamp(0.0, 1.0);
        y * y * (1.0 - axes.mu_s_min)
    } else {
        let (rb, rt) = (radii.bottom_m, radii.top_m);
        let (e, d) = sun_ray_of_axis_unit(radii, axes, x);
        e * (d + rt + rb) / (2.0 * rb * d)
    }
    .clamp(0.0, 2.0);
    (one_minus_mu_s * (2.0 - one_minus_mu_s)).sqrt()
}

/// `γ = sqrt(sin_s² - β²)` as `(sin_s - β)(sin_s + β)`.
fn sun_across(sin_s: f64, sun_along: f64) -> f64 {
    ((sin_s - sun_along) * (sin_s + sun_along)).max(0.0).sqrt()
}

impl TexelRay {
    /// The ray of any `(r, mu, mu_s, nu)` (not a texel's: `p² = r² (1 - mu)(1 + mu)` from
    /// `mu` itself). A vertical view takes the sun in its plane's normal (`β_0 = 0`), which
    /// reads it at the `nu` axis's middle, as [`super::nu_axis_unit`] does.
    pub fn from_params(radii: &Radii, axes: ScatteringAxes, params: ScatteringParams) -> Self {
        let ScatteringParams { r, mu, mu_s, nu, hits_ground } = params;
        let impact_parameter_sq_m2 = (r * r * (1.0 - mu) * (1.0 + mu)).max(0.0);
        let sphere = if hits_ground { radii.bottom_m } else { radii.top_m };
        let half_chord_m = sphere_discriminant(r, mu, sphere).max(0.0).sqrt();
        let sin_s = ((1.0 - mu_s) * (1.0 + mu_s)).max(0.0).sqrt();
        let sin_v = impact_parameter_sq_m2.sqrt() / r;
        let sun_along = if sin_v > 0.0 { ((nu - mu * mu_s) / sin_v).clamp(-sin_s, sin_s) } else { 0.0 };
        TexelRay {
            params,
            impact_parameter_sq_m2,
            altitude_m: (r - radii.bottom_m).max(0.0),
            length_m: distance_to_nearest_boundary(radii, r, mu, hits_ground),
            half_chord_m,
            sun_along,
            sun_across: sun_across(sin_s, sun_along),
            mu_s_past_min: mu_s - axes.mu_s_min,
        }
    }
}

/// Scattering table coordinates (as [`super::scattering_uvwz`]) of the point `d` metres
/// along `ray`, looking along it, by the module's cancellation-free forms.
pub fn scattering_uvwz_along_ray(
    radii: &Radii,
    size: ScatteringTableSize,
    axes: ScatteringAxes,
    ray: &TexelRay,
    d: f64,
) -> [f64; 4] {
    let ScatteringParams { r, mu, mu_s, nu, hits_ground } = ray.params;
    let (rb, rt, p2) = (radii.bottom_m, radii.top_m, ray.impact_parameter_sq_m2);
    let horizon = radii.horizon_distance_m();
    let b_d = r * mu + d;
    let r_d = radius_along_ray(r, mu, d);
    // What remains of the ray, and from it and the half chord, without r_d - r_bottom (both
    // from r_d² = p² + b_d²): on a ground ray the altitude h_d = (q - b_d)(D - d) / (r_d +
    // r_bottom) (0 at its end), on a sky ray the distance to the top r_top - r_d =
    // (s + b_d)(D - d) / (r_top + r_d), and its altitude as the march's,
    // (d (d + 2 b) + h (r + r_bottom)) / (r_d + r_bottom).
    let remaining = (ray.length_m - d).max(0.0);
    let chord = ray.half_chord_m;
    let (h_d, to_top) = if hits_ground {
        ((chord - b_d) * remaining / (r_d + rb), 0.0)
    } else {
        let h_d = (d * (d + 2.0 * r * mu) + ray.altitude_m * (r + rb)) / (r_d + rb);
        (h_d, (chord + b_d) * remaining / (rt + r_d))
    };
    let h_d = h_d.max(0.0);
    let rho = (h_d * (r_d + rb)).sqrt();
    let u_r = texcoord_from_unit(altitude_axis_unit(rho / horizon, axes.ground_refinement), size.r);
    let half_mu = size.mu / 2;
    let u_mu = if hits_ground {
        let past_nadir = if p2 > 0.0 { p2 * (h_d + remaining) / ((rb + chord) * (r_d - b_d)) } else { 0.0 };
        // On the ground (the ray's end) the limit along the ray: on Bruneton's half 0 (every
        // ground ray's a falls as sqrt(D - d)) but for the ray tangent to the ground (q = 0),
        // whose a stays 1; on the bent half the direction's 1 + mu_d = p² / (r_d (r_d - b_d)).
        let at_ground = if ground_half_in_direction(axes) {
            p2 / (r_d * (r_d - b_d))
        } else if chord == 0.0 {
            1.0
        } else {
            0.0
        };
        // (ground_half_axis_unit takes a range rho - h_d <= 0, the ground's, as at_ground.)
        let x = ground_half_axis_unit(radii, axes, h_d, past_nadir, rho - h_d, at_ground);
        0.5 - 0.5 * texcoord_from_unit(x, half_mu)
    } else {
        let past_zenith = if p2 > 0.0 { p2 * (to_top + remaining) / ((rt + chord) * (r_d + b_d)) } else { 0.0 };
        let range = rho + horizon - to_top;
        let a = if range > 0.0 { past_zenith / range } else { 0.0 };
        0.5 + 0.5 * texcoord_from_unit(mu_half_axis_unit(a, sky_ray_exponent(radii, axes, rb + h_d)), half_mu)
    };
    let mu_s_d = mu_s_at_radius(r, mu_s, nu, d, r_d);
    let beta = ((r + d * mu) * ray.sun_along - d * (p2.sqrt() / r) * mu_s) / r_d;
    let sin_s_d = beta.hypot(ray.sun_across);
    // 1 - mu_s_d as sin² / (1 + mu_s_d) for a sun above the horizon: the chord axis reads it
    // through a square root, steepest at the zenith.
    let one_minus_mu_s = if mu_s_d > 0.0 { sin_s_d * sin_s_d / (1.0 + mu_s_d) } else { 1.0 - mu_s_d };
    let x_mu_s = if axes.mu_s_uniform_in_chord {
        // mu_s_d - mu_s_min from the origin's, r_d - r = d (2 r mu + d) / (r + r_d).
        let m = axes.mu_s_min;
        let past_min = (r * ray.mu_s_past_min + d * nu - m * d * (2.0 * r * mu + d) / (r + r_d)) / r_d;
        mu_s_chord_axis_unit(m, past_min, one_minus_mu_s)
    } else {
        mu_s_axis_unit(radii, axes, mu_s_d)
    };
    let u_mu_s = texcoord_from_unit(x_mu_s, size.mu_s);
    let u_nu = if axes.nu_axis_in_range {
        if sin_s_d <= 0.0 {
            0.5
        } else if axes.nu_axis_uniform_in_azimuth {
            // The azimuth from both of the sun's components: acos(beta / sin_s_d) would take
            // it from a cosine's roundings near the sun's azimuth and the opposite one.
            1.0 - ray.sun_across.abs().atan2(beta) / std::f64::consts::PI
        } else {
            nu_axis_of_cos_azimuth(axes, beta / sin_s_d)
        }
    } else {
        nu_axis_unit(axes, mu_at_radius(r, mu, d, r_d), mu_s_d, nu)
    };
    [u_nu, u_mu_s, u_mu, u_r]
}
