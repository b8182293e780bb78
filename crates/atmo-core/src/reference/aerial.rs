//! Aerial perspective: the light the air between a camera and a point adds to the point's
//! own, and the transmittance that dims it, with a shadowed part of the segment for light
//! shafts; the sun and sky irradiance of a surface. Evaluated directly (the reference) and
//! from the tables, as the renderer does (the twins of `aerial_perspective.wgsl`).
//!
//! For a camera at `x` looking along `v` at a point `p = x + d v`:
//!
//! - transmittance `T(x, p) = exp(-∫_0^d β^e dt)`;
//! - in-scattered radiance `L(x → p) = ∫_0^d T(x, y) J(y, v) dy`, every order;
//! - from the tables (Bruneton 2017's `GetSkyRadianceToPoint`): the ray's scattering from
//!   `x` to the atmosphere's end minus the same from `p`, dimmed by `T(x, p)`:
//!   `L(x → p) = S(x, v) - T(x, p) S(p, v)`, both read from the same half of the tables
//!   (the ray's, towards the ground or the sky);
//! - a segment `[s_0, s_1]` in an obstacle's shadow loses its single scattering only
//!   (the sun's light; the sky still lights it): `L_1 = E_sun ∫_{s_0}^{s_1} T T_sun Σ β_i P_i dy`
//!   is marched on that part and subtracted.
//!
//! Two choices keep objects free of a seam where they cross the horizon line, and near
//! ones right:
//!
//! - `T(x, p)` is marched on the segment (the march of the render module's single
//!   scattering): the tables' quotients `T_top(r, mu) / T_top(r_d, mu_d)` divide two
//!   near-grazing values at the horizon, and lose a percent there, most of what a short
//!   segment has to lose.
//! - the two halves of the scattering tables (ground, sky) meet at the horizon, where each
//!   is extrapolated a little: within [`HORIZON_BAND_MU`] of the horizon's `mu` the
//!   difference is interpolated between its values at the band's two edges (Bruneton &
//!   Neyret 2008's fix, which the 2017 code lost), the lower edge no lower than the ray that
//!   meets the ground at the point ([`horizon_band`]), so it is continuous.
//!
//! The difference of two table reads is only as good as the tables: for a short segment it is
//! a small part of each read, so its relative error is the tables' times `S / L(x -> p)`.

use super::combined::COMBINED_CHANNELS;
use super::march::MarchSettings;
use super::solver::{Context, ReferenceSolution, gather_multiple_over, march_segments};
use super::table::Table4;
use super::transmittance::Transmittance;
use crate::geometry::{
    Radii, atmosphere_segment, mu_along_ray, mu_at_radius, mu_s_along_ray, mu_s_at_radius, planet_shadow_interval,
    radius_along_ray, ray_intersects_ground,
};
use crate::parameterisation::{ScatteringParams, TexelRay, irradiance_uv, nu_range};

/// The scattered light the tables hold at a ray, `scattered(ctx, p, out, scratch)` (`n`
/// values each): the separate tables' or a combined table's.
type ScatteredLight<'a> = dyn Fn(&Context, &ScatteringParams, &mut [f64], &mut [f64]) + 'a;

/// Half-width, in `mu`, of the band around the horizon where the tables' difference is
/// interpolated between the band's edges: 0.004 (Bruneton & Neyret 2008), 0.23 deg at the
/// ground.
pub const HORIZON_BAND_MU: f64 = 0.004;

/// The part of a view segment in an obstacle's shadow, metres from the camera: from
/// `start_m` to `end_m` (empty when `end_m <= start_m`, the default).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ShadowInterval {
    /// Where the shadow starts, metres from the camera.
    pub start_m: f64,
    /// Where it ends, metres from the camera.
    pub end_m: f64,
}

impl ShadowInterval {
    /// The last `length_m` metres before a point `distance_m` away (Bruneton's
    /// `shadow_length`: a shadow volume's length in front of the point).
    pub fn before_point(distance_m: f64, length_m: f64) -> Self {
        Self { start_m: (distance_m - length_m.max(0.0)).max(0.0), end_m: distance_m }
    }
}

/// What the air between a camera and a point does to the point's light, per wavelength.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRadiance {
    /// Radiance scattered towards the camera by the segment, W/(m^2 sr nm).
    pub radiance: Vec<f64>,
    /// Transmittance from the camera to the point, in [0, 1].
    pub transmittance: Vec<f64>,
}

impl PointRadiance {
    /// Nothing in between: no light added, nothing dimmed.
    fn empty(n: usize) -> Self {
        Self { radiance: vec![0.0; n], transmittance: vec![1.0; n] }
    }

    /// What the camera sees of a point of radiance `object` (per wavelength) through the
    /// segment: `T L_object + L(x -> p)`.
    pub fn seen(&self, object: &[f64]) -> Vec<f64> {
        self.radiance.iter().zip(&self.transmittance).zip(object).map(|((l, t), o)| l + t * o).collect()
    }
}

/// The sun's and the sky's irradiance of a surface, per wavelength, W/(m^2 nm).
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceIrradiance {
    /// From the sun's disc (a point), through the atmosphere.
    pub sun: Vec<f64>,
    /// From the sky.
    pub sky: Vec<f64>,
}

/// A view segment moved inside the atmosphere: the camera at `(r, mu, mu_s)` where it
/// enters, `nu` clamped to its range, `distance_m` to the point from there, the shadow
/// shifted with it; `None` when the segment has no air.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentInAtmosphere {
    /// The ray at the camera or where it enters the atmosphere.
    pub params: ScatteringParams,
    /// From there to the point, clipped to where the ray leaves the atmosphere or meets the ground.
    pub distance_m: f64,
    /// The obstacle's shadow, from there.
    pub shadow: ShadowInterval,
    /// Whether the segment was clipped where the ray meets the ground: its end lies on the
    /// ground by construction, not at an altitude recomputed from `distance_m` (which f32
    /// rounds to centimetres there, where the tables' ground rows read it through a square root).
    pub ends_on_ground: bool,
}

/// The segment of length `distance_m` from radius `r` along `mu` (sun at `mu_s`, `nu`) within
/// the atmosphere: cameras in space are moved to where the ray enters it.
pub fn segment_in_atmosphere(
    radii: &Radii,
    r: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    distance_m: f64,
    shadow: ShadowInterval,
) -> Option<SegmentInAtmosphere> {
    if distance_m.is_nan() || distance_m <= 0.0 {
        return None;
    }
    let r = r.max(radii.bottom_m);
    let (enter, exit) = atmosphere_segment(radii, r, mu)?;
    let end = distance_m.min(exit);
    if end <= enter {
        return None;
    }
    let (r0, mu0, mu_s0) = if enter > 0.0 {
        (radii.top_m, mu_along_ray(r, mu, enter), mu_s_along_ray(r, mu, mu_s, nu, enter))
    } else {
        (r, mu, mu_s)
    };
    let (lo, hi) = nu_range(mu0, mu_s0);
    let hits_ground = ray_intersects_ground(radii, r0, mu0);
    let params = ScatteringParams { r: r0, mu: mu0, mu_s: mu_s0, nu: nu.clamp(lo, hi), hits_ground };
    let shadow = ShadowInterval { start_m: shadow.start_m - enter, end_m: shadow.end_m - enter };
    let ends_on_ground = hits_ground && distance_m >= exit;
    Some(SegmentInAtmosphere { params, distance_m: end - enter, shadow, ends_on_ground })
}

/// The parts `(start, end, lit)` of the first `d` metres of the ray of `p` to march for the
/// single scattering an obstacle's shadow `[s_0, s_1]` (clipped to `[0, d]`) takes away:
/// unlit to `s_0`, then the shadow with the planet's own shadow `(a, b)` left out (it is
/// already dark): `[s_0, c_1]` lit, `[c_1, c_2]` unlit, `[c_2, s_1]` lit with
/// `c_1 = clamp(a, s_0, s_1)`, `c_2 = clamp(b, c_1, s_1)`. Empty parts are dropped.
pub fn obstacle_shadow_segments(
    radii: &Radii,
    p: &ScatteringParams,
    d: f64,
    shadow: ShadowInterval,
) -> Vec<(f64, f64, bool)> {
    let s0 = shadow.start_m.clamp(0.0, d);
    let s1 = shadow.end_m.clamp(s0, d);
    if s1 <= s0 {
        return Vec::new();
    }
    let (a, b) = planet_shadow_interval(p.r, p.mu, p.mu_s, p.nu, radii.bottom_m, d).unwrap_or((0.0, 0.0));
    let c1 = a.clamp(s0, s1);
    let c2 = b.clamp(c1, s1);
    [(0.0, s0, false), (s0, c1, true), (c1, c2, false), (c2, s1, true)].into_iter().filter(|s| s.1 > s.0).collect()
}

/// The parts `(start, end, lit)` of the first `d` metres of the ray of `p`, split where it
/// enters and leaves the planet's shadow `(a, b)` and the obstacle's `[s_0, s_1]` (each
/// clipped to `[0, d]`): the four boundaries sorted, a part lit when its middle lies in
/// neither shadow. Empty parts are dropped. What a march of the segment's single scattering
/// visits.
pub fn lit_parts(radii: &Radii, p: &ScatteringParams, d: f64, shadow: ShadowInterval) -> Vec<(f64, f64, bool)> {
    let (a, b) = planet_shadow_interval(p.r, p.mu, p.mu_s, p.nu, radii.bottom_m, d).unwrap_or((0.0, 0.0));
    let (s0, s1) = (shadow.start_m.clamp(0.0, d), shadow.end_m.clamp(0.0, d));
    let mut inner = [a.clamp(0.0, d), b.clamp(0.0, d), s0, s1];
    inner.sort_by(f64::total_cmp);
    let bounds = [0.0, inner[0], inner[1], inner[2], inner[3], d];
    bounds
        .windows(2)
        .map(|w| {
            let m = 0.5 * (w[0] + w[1]);
            let in_shadow = (m > a && m < b) || (m > s0 && m < s1);
            (w[0], w[1], !in_shadow)
        })
        .filter(|s| s.1 > s.0)
        .collect()
}

/// The band `(mu_lo, mu_hi)` around the horizon's `mu` where a segment of length `d` from
/// radius `r` has its tables' difference interpolated, when `mu` lies in it: `mu_h ± ε`
/// ([`HORIZON_BAND_MU`]), its lower edge no lower than the ray that meets the ground at `d`,
/// `mu_g = -(h (r + r_b) + d²) / (2 r d)` (the lowest ray that still sees the point; near
/// the ground the tables' lowest altitude texel is far above the camera, and their ground
/// half is steep and poor for points just before the ground: the band spans all of it).
/// `None` outside, and for points beyond the horizon's distance, which no ray below the
/// horizon reaches.
pub fn horizon_band(radii: &Radii, r: f64, d: f64, mu: f64) -> Option<(f64, f64)> {
    let h = (r - radii.bottom_m).max(0.0);
    let horizon_d2 = h * (r + radii.bottom_m);
    if d * d >= horizon_d2 {
        return None;
    }
    let mu_h = -horizon_d2.sqrt() / r;
    let mu_g = -(horizon_d2 + d * d) / (2.0 * r * d);
    let (lo, hi) = ((mu_h - HORIZON_BAND_MU).max(mu_g), mu_h + HORIZON_BAND_MU);
    (mu > lo && mu < hi).then_some((lo, hi))
}

impl ReferenceSolution {
    /// The segment within the atmosphere ([`segment_in_atmosphere`]) and the solver's
    /// context; `None` when the segment has no air.
    fn segment_context(
        &self,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
        distance_m: f64,
        shadow: ShadowInterval,
    ) -> Option<(SegmentInAtmosphere, Context<'_>)> {
        let radii = self.radii();
        let segment = segment_in_atmosphere(&radii, r, mu, mu_s, nu, distance_m, shadow)?;
        Some((
            segment,
            Context {
                media: &self.media,
                radii,
                axes: self.axes,
                step_rule: self.settings.multiple_scattering_step_rule,
            },
        ))
    }

    /// The reference: the segment's radiance and transmittance integrated on it, single
    /// scattering marched on its lit parts (the planet's and the obstacle's shadows left
    /// out), orders 2+ from the incident-light tables, transmittance marched. Camera at
    /// radius `r` (space included) looking along `mu`, sun at `mu_s`, `nu`; the point
    /// `distance_m` away.
    pub fn radiance_to_point(
        &self,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
        distance_m: f64,
        shadow: ShadowInterval,
    ) -> PointRadiance {
        let Some((segment, ctx)) = self.segment_context(r, mu, mu_s, nu, distance_m, shadow) else {
            return PointRadiance::empty(self.media.len());
        };
        let (p, d, radii, n) = (segment.params, segment.distance_m, ctx.radii, self.media.len());
        let mut radiance = vec![0.0; n];
        gather_multiple_over(
            &ctx,
            &TexelRay::from_params(&radii, self.axes, p),
            d,
            &self.incident_light,
            &self.settings.direct_march,
            &mut radiance,
        );
        // Single scattering on the lit parts: the planet's and the obstacle's shadows left out.
        let segments = lit_parts(&radii, &p, d, segment.shadow);
        let (single, transmittance) =
            ctx.single_scattering_on(&p, &segments, &self.direct_transmittance(), &self.settings.direct_march);
        for (l, s) in radiance.iter_mut().zip(single) {
            *l += s;
        }
        PointRadiance { radiance, transmittance }
    }

    /// The twin of `aerial_perspective.wgsl`'s `radiance_to_point` on the separate tables,
    /// its transmittance and shadow marched with `march`.
    #[allow(clippy::too_many_arguments)]
    pub fn radiance_to_point_from_tables(
        &self,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
        distance_m: f64,
        shadow: ShadowInterval,
        march: &MarchSettings,
    ) -> PointRadiance {
        self.radiance_to_point_with(r, mu, mu_s, nu, distance_m, shadow, march, &|ctx, p, l, scratch| {
            self.scattered_from_tables(ctx, p, l, scratch)
        })
    }

    /// The twin of `aerial_perspective.wgsl`'s `radiance_to_point` on a combined table and
    /// its Mie colour table (the renderer's default layout).
    #[allow(clippy::too_many_arguments)]
    pub fn radiance_to_point_from_combined_table(
        &self,
        combined: &Table4,
        mie_colour: &Table4,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
        distance_m: f64,
        shadow: ShadowInterval,
        march: &MarchSettings,
    ) -> PointRadiance {
        debug_assert_eq!(combined.channels, COMBINED_CHANNELS);
        self.radiance_to_point_with(r, mu, mu_s, nu, distance_m, shadow, march, &|ctx, p, l, scratch| {
            self.scattered_from_combined(combined, mie_colour, ctx, p, l, scratch)
        })
    }

    /// The twin of `aerial_perspective.wgsl`'s `radiance_to_point` with single scattering
    /// marched (`RenderSettings::march_single_scattering`, separate tables): single
    /// scattering marched on the segment's lit parts ([`lit_parts`]), exact in an obstacle's
    /// shadow and for short segments; orders 2+ from the tables' difference.
    #[allow(clippy::too_many_arguments)]
    pub fn radiance_to_point_marched(
        &self,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
        distance_m: f64,
        shadow: ShadowInterval,
        march: &MarchSettings,
    ) -> PointRadiance {
        let Some((segment, ctx)) = self.segment_context(r, mu, mu_s, nu, distance_m, shadow) else {
            return PointRadiance::empty(self.media.len());
        };
        let (p, d, radii) = (segment.params, segment.distance_m, ctx.radii);
        let segments = lit_parts(&radii, &p, d, segment.shadow);
        let (single, transmittance) = ctx.single_scattering_on(&p, &segments, &self.transmittance, march);
        let multiple = |ctx: &Context, q: &ScatteringParams, l: &mut [f64], _: &mut [f64]| {
            self.multiple_scattering.lookup_all(&ctx.radii, self.axes, q, l)
        };
        let mut radiance = self.banded_difference(&ctx, &p, d, segment.ends_on_ground, &transmittance, &multiple);
        for (l, s) in radiance.iter_mut().zip(single) {
            *l += s;
        }
        PointRadiance { radiance, transmittance }
    }

    /// The tables' difference for the segment of `p` (length `d`, transmittance `t`, ending on
    /// the ground when `ends_on_ground`), interpolated across the horizon's band
    /// ([`horizon_band`]; the band's two rays end in the air).
    fn banded_difference(
        &self,
        ctx: &Context,
        p: &ScatteringParams,
        d: f64,
        ends_on_ground: bool,
        t: &[f64],
        scattered: &ScatteredLight,
    ) -> Vec<f64> {
        match horizon_band(&ctx.radii, p.r, d, p.mu) {
            Some((lo, hi)) => {
                let a = self.table_difference(ctx, p, lo, d, false, t, scattered);
                let b = self.table_difference(ctx, p, hi, d, false, t, scattered);
                let f = (p.mu - lo) / (hi - lo);
                a.iter().zip(&b).map(|(a, b)| a + f * (b - a)).collect()
            }
            None => self.table_difference(ctx, p, p.mu, d, ends_on_ground, t, scattered),
        }
    }

    /// The tables' segment radiance with the scattered light of `scattered`.
    #[allow(clippy::too_many_arguments)]
    fn radiance_to_point_with(
        &self,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
        distance_m: f64,
        shadow: ShadowInterval,
        march: &MarchSettings,
        scattered: &ScatteredLight,
    ) -> PointRadiance {
        let Some((segment, ctx)) = self.segment_context(r, mu, mu_s, nu, distance_m, shadow) else {
            return PointRadiance::empty(self.media.len());
        };
        let (p, d, radii, n) = (segment.params, segment.distance_m, ctx.radii, self.media.len());
        // The transmittance marched: the tables' quotients of two near-grazing values lose
        // a percent near the horizon, most of what a short segment has to lose.
        let mut transmittance = vec![0.0; n];
        march_segments(
            &self.media,
            &self.transmittance,
            0,
            &p,
            &[(0.0, d, false)],
            march,
            &mut transmittance,
            |_, _, _, _| {},
        );
        let mut radiance = self.banded_difference(&ctx, &p, d, segment.ends_on_ground, &transmittance, scattered);
        let shadowed = obstacle_shadow_segments(&radii, &p, d, segment.shadow);
        if !shadowed.is_empty() {
            // Twin of the render module's march: the sun's transmittance from the table.
            let (single, _) = ctx.single_scattering_on(&p, &shadowed, &self.transmittance, march);
            for (l, s) in radiance.iter_mut().zip(single) {
                *l -= s;
            }
        }
        radiance.iter_mut().for_each(|l| *l = l.max(0.0));
        PointRadiance { radiance, transmittance }
    }

    /// `S(x, v) - T(x, p) S(p, v)` for the ray of `p` with its `mu` set to `mu` and the
    /// segment's transmittance `t`, from the tables (each term's half of the tables is that
    /// ray's), at least 0. A point `on_ground` is read at the bottom radius itself.
    #[allow(clippy::too_many_arguments)]
    fn table_difference(
        &self,
        ctx: &Context,
        p: &ScatteringParams,
        mu: f64,
        d: f64,
        on_ground: bool,
        t: &[f64],
        scattered: &ScatteredLight,
    ) -> Vec<f64> {
        let n = self.media.len();
        let radii = ctx.radii;
        let hits_ground = ray_intersects_ground(&radii, p.r, mu);
        let (lo, hi) = nu_range(mu, p.mu_s);
        let at_camera = ScatteringParams { mu, nu: p.nu.clamp(lo, hi), hits_ground, ..*p };
        let r_ray = if on_ground { radii.bottom_m } else { radius_along_ray(p.r, mu, d) };
        let r_d = r_ray.clamp(radii.bottom_m, radii.top_m);
        let mu_d = mu_at_radius(p.r, mu, d, r_ray);
        let mu_s_d = mu_s_at_radius(p.r, p.mu_s, at_camera.nu, d, r_ray);
        let (lo_d, hi_d) = nu_range(mu_d, mu_s_d);
        let at_point =
            ScatteringParams { r: r_d, mu: mu_d, mu_s: mu_s_d, nu: at_camera.nu.clamp(lo_d, hi_d), hits_ground };
        let (mut s_camera, mut s_point, mut scratch) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        scattered(ctx, &at_camera, &mut s_camera, &mut scratch);
        scattered(ctx, &at_point, &mut s_point, &mut scratch);
        (0..n).map(|c| (s_camera[c] - t[c] * s_point[c]).max(0.0)).collect()
    }

    /// The sun's and the sky's irradiance of a surface at radius `r` whose normal makes
    /// cosine `normal_dot_up` with the zenith and `normal_dot_sun` with the sun (at `mu_s`):
    /// `E_sun T_sun(r, mu_s) max(n·s, 0)` and `E_sky(r, mu_s) (1 + n·up) / 2` (the sky's
    /// light of a horizontal surface, from the irradiance table, scaled by the part of the
    /// sky a tilted one sees, as if the sky were uniform: Bruneton 2017's approximation).
    pub fn surface_irradiance_from_tables(
        &self,
        r: f64,
        mu_s: f64,
        normal_dot_up: f64,
        normal_dot_sun: f64,
    ) -> SurfaceIrradiance {
        let radii = self.radii();
        let r = r.clamp(radii.bottom_m, radii.top_m);
        let uv = irradiance_uv(&radii, self.settings.irradiance_size, r, mu_s);
        let n = self.media.len();
        let mut sun = vec![0.0; n];
        let mut sky = vec![0.0; n];
        for c in 0..n {
            sun[c] = self.media[c].solar_irradiance * self.transmittance.to_sun(c, r, mu_s) * normal_dot_sun.max(0.0);
            sky[c] = self.indirect_irradiance.sample(uv, c) * 0.5 * (1.0 + normal_dot_up.clamp(-1.0, 1.0));
        }
        SurfaceIrradiance { sun, sky }
    }
}

#[cfg(test)]
mod tests;
