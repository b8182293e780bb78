//! The mappings between physical parameters and table coordinates (Bruneton 2017, §4),
//! each with its exact inverse.
//!
//! Tables are indexed by texture coordinates in `[0, 1]`. A value `x` in the unit range is
//! placed so that `x = 0` and `x = 1` fall on the centres of the first and last texels of an
//! `n`-texel axis: `u = 1/(2n) + x (1 - 1/n)` ([`texcoord_from_unit`]).
//!
//! Notation: `r` distance to the planet's centre, `mu` cosine of the view zenith angle,
//! `mu_s` cosine of the sun zenith angle, `nu` cosine of the view-sun angle,
//! `H = sqrt(r_top² - r_bottom²)`, `rho = sqrt(r² - r_bottom²)`.
//!
//! The tables cover observers inside the atmosphere (`r_bottom <= r <= r_top`). An observer
//! in space first moves along its view ray to where the ray enters the atmosphere
//! ([`crate::geometry::move_to_atmosphere_entry`]); a ray that misses sees no atmosphere.
//!
//! Degenerate sets, where a mapping is not one-to-one because the ray has no length in the
//! atmosphere: `r = r_top` with `mu >= 0` (all map to `mu = 1`), `r = r_bottom` with `mu < 0`
//! (all map to `mu = -1`), and `mu_s < mu_s_min` (clamped to `mu_s_min`).

use crate::geometry::{Radii, distance_to_bottom_boundary, distance_to_top_boundary, ray_intersects_ground};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// `u = 1/(2n) + x (1 - 1/n)`: a unit-range value to a texture coordinate on texel centres.
pub fn texcoord_from_unit(x: f64, n: u32) -> f64 {
    0.5 / n as f64 + x * (1.0 - 1.0 / n as f64)
}

/// `x = (u - 1/(2n)) / (1 - 1/n)`: the inverse of [`texcoord_from_unit`].
pub fn unit_from_texcoord(u: f64, n: u32) -> f64 {
    (u - 0.5 / n as f64) / (1.0 - 1.0 / n as f64)
}

/// `(x - x_min) / (x_max - x_min)`, 0 when the range is empty.
fn unit_range(x: f64, x_min: f64, x_max: f64) -> f64 {
    if x_max > x_min { (x - x_min) / (x_max - x_min) } else { 0.0 }
}

/// Size of the transmittance table: `mu` along the width, `r` along the height.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransmittanceTableSize {
    /// Texels along `mu`. Default 256.
    pub width: u32,
    /// Texels along `r`. Default 64.
    pub height: u32,
}

impl Default for TransmittanceTableSize {
    fn default() -> Self {
        Self { width: 256, height: 64 }
    }
}

/// Size of the ground irradiance table: `mu_s` along the width, `r` along the height.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct IrradianceTableSize {
    /// Texels along `mu_s`. Default 64.
    pub width: u32,
    /// Texels along `r`. Default 16.
    pub height: u32,
}

impl Default for IrradianceTableSize {
    fn default() -> Self {
        Self { width: 64, height: 16 }
    }
}

/// Size of the 4D scattering table, packed in a 3D texture of
/// `(nu * mu_s) x mu x r` texels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ScatteringTableSize {
    /// Texels along `r`. Default 32.
    pub r: u32,
    /// Texels along `mu` (half for rays that hit the ground, half for the others). Default 128.
    pub mu: u32,
    /// Texels along `mu_s`. Default 32.
    pub mu_s: u32,
    /// Texels along `nu`. Default 8.
    pub nu: u32,
}

impl Default for ScatteringTableSize {
    fn default() -> Self {
        Self { r: 32, mu: 128, mu_s: 32, nu: 8 }
    }
}

impl ScatteringTableSize {
    /// Extent of the 3D texture that holds the table: `[nu * mu_s, mu, r]`.
    pub fn extent_3d(&self) -> [u32; 3] {
        [self.nu * self.mu_s, self.mu, self.r]
    }
}

/// Transmittance table coordinates of a ray from `r` along `mu` (a ray that does not hit
/// the ground): `x_mu = (d - d_min) / (d_max - d_min)` with `d` the distance to the top,
/// `d_min = r_top - r`, `d_max = rho + H`; `x_r` from `rho / H = (1 - k) x_r + k x_r²`
/// ([`altitude_axis_unit`], the scattering tables' altitude axis; `k = 0`, Bruneton's:
/// `x_r = rho / H`). `k` is the atmosphere's ground refinement
/// ([`crate::Atmosphere::altitude_ground_refinement`]): in a 100 m fog the sun's
/// transmittance falls 30-fold between the top of the fog and the ground, and Bruneton's
/// rows (0, 63, 251 m for 32 of them) read it 30..38% too bright inside it (measured on the
/// fog's scattering density at the ground, README "Fog").
pub fn transmittance_uv(radii: &Radii, size: TransmittanceTableSize, k: f64, r: f64, mu: f64) -> [f64; 2] {
    let h = radii.horizon_distance_m();
    let rho = radii.distance_to_horizon_m(r);
    let d = distance_to_top_boundary(radii, r, mu);
    let x_mu = unit_range(d, radii.top_m - r, rho + h);
    [texcoord_from_unit(x_mu, size.width), texcoord_from_unit(altitude_axis_unit(rho / h, k), size.height)]
}

/// `mu` from the distance `d` to the top boundary at radius `r`:
/// `mu = (r_top² - r² - d²) / (2 r d)`, 1 for `d = 0`.
fn mu_from_distance_to_top(radii: &Radii, r: f64, d: f64) -> f64 {
    if d == 0.0 { 1.0 } else { (((radii.top_m - r) * (radii.top_m + r) - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0) }
}

/// The inverse of [`transmittance_uv`]: `(r, mu)` with `rho = H ((1 - k) x_r + k x_r²)`,
/// `r = sqrt(rho² + r_bottom²)`, `d = d_min + x_mu (d_max - d_min)`,
/// `mu = (H² - rho² - d²) / (2 r d)`.
pub fn transmittance_r_mu(radii: &Radii, size: TransmittanceTableSize, k: f64, uv: [f64; 2]) -> (f64, f64) {
    let h = radii.horizon_distance_m();
    let rho = h * altitude_axis_rho(unit_from_texcoord(uv[1], size.height), k);
    let r = (rho * rho + radii.bottom_m * radii.bottom_m).sqrt();
    let (d_min, d_max) = (radii.top_m - r, rho + h);
    let d = d_min + unit_from_texcoord(uv[0], size.width) * (d_max - d_min);
    (r, mu_from_distance_to_top(radii, r, d))
}

/// Irradiance table coordinates: `x_r = (r - r_bottom) / (r_top - r_bottom)`,
/// `x_mu_s = (mu_s + 1) / 2`, on texel centres.
pub fn irradiance_uv(radii: &Radii, size: IrradianceTableSize, r: f64, mu_s: f64) -> [f64; 2] {
    let x_r = (r - radii.bottom_m) / (radii.top_m - radii.bottom_m);
    [texcoord_from_unit(0.5 * mu_s + 0.5, size.width), texcoord_from_unit(x_r, size.height)]
}

/// The inverse of [`irradiance_uv`]: `(r, mu_s)`.
pub fn irradiance_r_mu_s(radii: &Radii, size: IrradianceTableSize, uv: [f64; 2]) -> (f64, f64) {
    let x_mu_s = unit_from_texcoord(uv[0], size.width);
    let x_r = unit_from_texcoord(uv[1], size.height);
    (radii.bottom_m + x_r * (radii.top_m - radii.bottom_m), (2.0 * x_mu_s - 1.0).clamp(-1.0, 1.0))
}

/// The parameters of the scattering tables' axes that come from the atmosphere (with a
/// [`ScatteringTableSize`], the whole layout of a table).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScatteringAxes {
    /// The lowest sun cosine the `mu_s` axis covers (`cos` of the atmosphere's largest sun
    /// zenith angle); suns below it read its row.
    pub mu_s_min: f64,
    /// `k` in `[0, 1)`: how far the altitude axis draws its texels towards the ground,
    /// `rho / H = (1 - k) x + k x²` ([`altitude_axis_rho`]). 0 is Bruneton's axis, uniform in
    /// `rho` (its first texels at 0, 63 and 251 m for 32 of them on Earth); a ground fog a
    /// hundred metres deep needs more of them inside it
    /// ([`crate::Atmosphere::altitude_ground_refinement`]).
    pub ground_refinement: f64,
    /// Whether the `mu_s` axis is uniform in the chord from the zenith to the sun,
    /// `sqrt(2 (1 - mu_s)) = 2 sin(θ_s / 2)` ([`mu_s_axis_unit`]): nearly uniform in angle
    /// (64 texels down to `mu_s = -0.5`: 1.6° apart at the zenith, 2.2° at the horizon) and
    /// without trigonometry in the shaders, rather than Bruneton's axis, which spends most
    /// texels near the horizon and has none between a sun at the zenith and one 31..33° from it
    /// (64 texels, `mu_s_min` -0.2..-0.5).
    /// Orders 2+ are stored with their phase, and in a thick fog they keep a bright aureole:
    /// a sun 30° from the zenith read between the zenith texel (looking into the sun) and
    /// the 33° one came out +79% at the zenith at order 2 (+6% uniform in the chord)
    /// ([`crate::Atmosphere::mu_s_axis_uniform_in_chord`]).
    pub mu_s_uniform_in_chord: bool,
    /// `p_0` in `(0, 1]`: the exponent of the ground rays' half of the `mu` axis at the
    /// ground ([`ground_ray_exponent`], [`mu_half_axis_unit`]); 1 for Bruneton's axis,
    /// uniform in the distance to the ground. In a fog the light along a ray to the ground
    /// changes within a few of its extinction lengths (50 m) while the distance runs to the
    /// horizon's (7 km from 4 m up): uniform in it, the second texel off the nadir lay within
    /// 1..3° of the horizon, and the single scattering of the directions between was read
    /// 20..60% dark ([`crate::Atmosphere::ground_ray_exponent`]). The sky half has an
    /// exponent of its own ([`ScatteringAxes::sky_ray_exponent`]).
    pub ground_ray_exponent: f64,
    /// `H_c`, m, or 0: the height over which the ground rays' half of the `mu` axis goes from
    /// one uniform in the view's cosine at the ground to Bruneton's
    /// ([`ground_half_axis_unit`]); 0 for Bruneton's at every altitude. On Bruneton's half
    /// the coordinates of a row near the ground stand for directions ever nearer the horizon
    /// (`(d - h) / (rho - h) ≈ sqrt(h / 2 r) (1 / |mu| - 1)`): on a fog's lowest row (2.5 mm
    /// up) a view 30° down is read where the texels stand for views within 0.2° of the
    /// horizon, whose light crossed the fog, and a read between that row and the next (4 m)
    /// mixed that light into the views down: measured (`--example fog_all_orders`,
    /// `GROUND_VIEWS=1`), the light scattered up by the fog +2..+6% against the path tracer
    /// ([`crate::Atmosphere::ground_half_direction_height_m`]).
    pub ground_half_direction_height_m: f64,
    /// `H_p`, m: the altitude over which either half's exponent's distance from 1 falls
    /// e-fold, so that high above the layer the axis is Bruneton's.
    pub mu_half_exponent_height_m: f64,
    /// `q_0` in `(0, 1]`: the exponent of the sky rays' half of the `mu` axis at the ground,
    /// `x = a^q` of Bruneton's `a` (uniform in the distance to the top), `q` back to 1 over
    /// the same height as the ground rays' ([`sky_ray_exponent`]); 1 for Bruneton's axis.
    /// At the ground Bruneton's half has no texel between the zenith and 46° from it (0.2°
    /// apart at the horizon), where a fog's single scattering peaks: looking up near the
    /// sun's zenith angle the sun's transmittance grows up the ray about as fast as the
    /// view's falls. With `q_0` = 0.5 the texels are 9.6° apart at the zenith, 1.3° at 80°,
    /// 0.5° at the horizon ([`crate::Atmosphere::sky_ray_exponent`]).
    pub sky_ray_exponent: f64,
    /// Whether the `nu` axis spans each `(mu, mu_s)`'s own range `[nu_min, nu_max]`
    /// ([`nu_range`], [`nu_axis_unit`]) rather than Bruneton's `[-1, 1]`. On Bruneton's axis
    /// most `(mu, mu_s)` use a few of the `nu` texels (a view 30° up with a sun 30° from the
    /// zenith: 3.5 of 8), and the texels outside the range hold a clamped copy of its edge,
    /// so a view at the edge (the sun's azimuth or the opposite one) is read halfway to the
    /// next texel in. Measured on the fog preset (`--example fog_density_orders`): its order-2
    /// density 30° up away from the sun read from the table 15% high at every altitude, at
    /// the zenith 0.2% ([`crate::Atmosphere::nu_axis_in_range`]).
    pub nu_axis_in_range: bool,
    /// Whether a table read between two altitude texels interpolates the logarithm of the
    /// values (geometrically, `v = v_0^(1 - f) v_1^f`, where both are positive; linearly
    /// otherwise) rather than the values. Inside a fog the sunlight grows about e-fold
    /// between two texels (52 and 109 m on the fog's axis, extinction 0.02 per metre), which
    /// linear interpolation reads up to 16% high halfway; an exponential is read exactly
    /// ([`crate::Atmosphere::altitude_interpolation_in_log`]).
    pub altitude_interpolation_in_log: bool,
    /// Whether a CPU table read interpolates between `nu` slices with a cubic (Catmull-Rom
    /// through the four slices around the read, [`nu_slice_weights`]) rather than linearly.
    /// The CPU reference's alone, for accuracy (`ReferenceSettings::cubic_nu_reads`): the
    /// GPU reads linearly, and an atmosphere's axes never set it. A linear read overreads
    /// a convex radiance (a fog's aureole, order after order) between slices, and in a
    /// thick medium each order passes the excess on: the fog preset's views from the ground
    /// (zenith / horizon / 30° up, all orders, 64 altitude rows, 128 transmittance rows, 8
    /// `nu` texels) +2.6 / +6.5 / +5.7% against the path tracer read linearly, +0.7 / +2.7 /
    /// +3.0% cubically, -0.3 / +1.5 / +1.9% on 16 texels read linearly (README, "Fog").
    #[serde(default)]
    pub nu_interpolation_cubic: bool,
    /// Whether the `nu` axis over each `(mu, mu_s)`'s range (`nu_axis_in_range`) is uniform
    /// in the view's azimuth `φ` from the sun's, `x = 1 - φ / π` ([`nu_axis_of_cos_azimuth`]),
    /// rather than in its cosine, `x = (1 + cos φ) / 2`. The CPU reference's alone
    /// (`ReferenceSettings::nu_axis_uniform_in_azimuth`; the GPU's axis is uniform in the
    /// cosine). Uniform in the cosine, the first texel off the sun's azimuth is 44° from it
    /// (8 texels), so a fog's aureole lies between two texels and a linear read of it is
    /// bright over the azimuths: the Cornette-Shanks phase (g = 0.8) of a view 30° up under a
    /// sun 30° from the zenith integrated over `φ` from its 8-texel read +7.3% (a view at the
    /// sun's elevation +37%). Uniform in `φ`, a linear read integrated over the azimuth is the
    /// trapezoid rule of a smooth periodic function, which converges faster than any power of
    /// the texels' spacing: the same integrals within 0.0 / +1.3%.
    #[serde(default)]
    pub nu_axis_uniform_in_azimuth: bool,
    /// Whether a CPU table read interpolates between altitude planes with a cubic
    /// (Catmull-Rom through the four planes around the read, in the logarithm where
    /// `altitude_interpolation_in_log`) rather than between the two around it. The CPU
    /// reference's alone (`ReferenceSettings::cubic_altitude_reads`). Across a fog's top the
    /// light's logarithm is curved between the rows (it saturates above the layer), which a
    /// geometric read of two rows reads low: light lost from each order.
    #[serde(default)]
    pub altitude_interpolation_cubic: bool,
    /// Whether a CPU table read interpolates between `mu` rows with a cubic (Catmull-Rom
    /// through the four rows around the read within its half of the axis, the ground rays'
    /// or the sky rays', never across the horizon) rather than linearly. The CPU
    /// reference's alone, as `nu_interpolation_cubic` (`ReferenceSettings::cubic_mu_reads`).
    /// A linear read of a peak is low: a fog's aureole peaks at the sun's zenith angle,
    /// between the sky rays' texels, and its zenith (30° from the sun) read 1.2..1.3 points
    /// darker against the path tracer on 64 texels read linearly than on 128 or cubically.
    #[serde(default)]
    pub mu_interpolation_cubic: bool,
}

impl ScatteringAxes {
    /// Bruneton's axes: `mu_s` down to `mu_s_min`, the altitude uniform in `rho`.
    pub fn uniform(mu_s_min: f64) -> Self {
        Self {
            mu_s_min,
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
        }
    }
}

/// The `nu` axis's unit coordinate `x` in `[0, 1]` of a view-sun cosine `nu` for view and sun
/// cosines `mu`, `mu_s` (the table coordinate itself: `nu` has no texel-centre offset).
/// - Bruneton's: `x = (nu + 1) / 2`.
/// - In range (`axes.nu_axis_in_range`): `x = (nu - nu_min) / (nu_max - nu_min)
///   = 1/2 + (nu - mu mu_s) / (2 s)`, `s = sqrt((1 - mu²)(1 - mu_s²))` ([`nu_range`]),
///   clamped to `[0, 1]`; `1/2` where `s = 0` (`mu` or `mu_s` = ±1, where every `nu` texel
///   holds the same direction). `x = (1 + cos φ) / 2` of the view's azimuth `φ` from the
///   sun's: the radiance is even in `φ`, so it is linear in `x` near both ends.
/// - In range and uniform in the azimuth (`axes.nu_axis_uniform_in_azimuth`): `x = 1 - φ / π`
///   ([`nu_axis_of_cos_azimuth`]), which resolves an aureole narrower than the cosine's
///   texels.
pub fn nu_axis_unit(axes: ScatteringAxes, mu: f64, mu_s: f64, nu: f64) -> f64 {
    if !axes.nu_axis_in_range {
        return 0.5 * (nu + 1.0);
    }
    let s = nu_range_half_width(mu, mu_s);
    if s > 0.0 { nu_axis_of_cos_azimuth(axes, (nu - mu * mu_s) / s) } else { 0.5 }
}

/// The in-range `nu` axis's unit coordinate of the cosine `c = cos φ` of the view's azimuth
/// from the sun's (`nu = mu mu_s + s c`), `c` clamped to `[-1, 1]`: `x = (1 + c) / 2`, or
/// `x = 1 - acos(c) / π` uniform in the azimuth (`axes.nu_axis_uniform_in_azimuth`). Both
/// are 1 at the sun's azimuth and 0 opposite it.
pub fn nu_axis_of_cos_azimuth(axes: ScatteringAxes, c: f64) -> f64 {
    let c = c.clamp(-1.0, 1.0);
    if axes.nu_axis_uniform_in_azimuth { 1.0 - c.acos() / PI } else { 0.5 + 0.5 * c }
}

/// The inverse of [`nu_axis_of_cos_azimuth`]: `cos φ = 2 x - 1`, or `-cos(π x)` uniform in
/// the azimuth, `x` clamped to `[0, 1]`.
pub fn nu_axis_cos_azimuth(axes: ScatteringAxes, x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    if axes.nu_axis_uniform_in_azimuth { -(PI * x).cos() } else { 2.0 * x - 1.0 }
}

/// The inverse of [`nu_axis_unit`]: `nu = mu mu_s + s cos φ(x)` with `cos φ = 2 x - 1`, or
/// `-cos(π x)` uniform in the azimuth ([`nu_axis_cos_azimuth`]); `2 x - 1` on Bruneton's
/// axis (clamped to `[-1, 1]`).
pub fn nu_from_axis_unit(axes: ScatteringAxes, mu: f64, mu_s: f64, x: f64) -> f64 {
    if !axes.nu_axis_in_range {
        return (2.0 * x - 1.0).clamp(-1.0, 1.0);
    }
    let s = nu_range_half_width(mu, mu_s);
    (mu * mu_s + s * nu_axis_cos_azimuth(axes, x)).clamp(-1.0, 1.0)
}

/// `s = sqrt((1 - mu²)(1 - mu_s²))`, half the width of [`nu_range`], with `1 - c²` as
/// `(1 - c)(1 + c)` (no cancellation near `c = ±1`, which f32 needs).
fn nu_range_half_width(mu: f64, mu_s: f64) -> f64 {
    ((1.0 - mu) * (1.0 + mu) * (1.0 - mu_s) * (1.0 + mu_s)).max(0.0).sqrt()
}

/// The exponent `p = 1 - (1 - p_0) exp(-h / H_p)` of the ground rays' half of the `mu` axis
/// at radius `r` ([`mu_half_axis_unit`]): `p_0` at the ground, Bruneton's 1 high above it.
/// Where the half is uniform in the view's cosine at the ground
/// (`axes.ground_half_direction_height_m = H_c > 0`, [`ground_half_axis_unit`]), the
/// exponent comes in as that goes out, `p = 1 - (1 - p_0) exp(-h / H_p) (1 - exp(-h / H_c))`:
/// near the ground the cosine's texels already cover the short rays, which an exponent below
/// 1 would crowd towards the nadir.
pub fn ground_ray_exponent(radii: &Radii, axes: ScatteringAxes, r: f64) -> f64 {
    ground_ray_exponent_under_bend(radii, axes, r, ground_half_bend(axes, r - radii.bottom_m))
}

/// [`ground_ray_exponent`] at radius `r` of the bend `exp(-h / H_c)` there
/// ([`ground_half_bend`]), which [`ground_half_axis_unit`] needs too:
/// `1 - (1 - p_drawn) (1 - bend)` with `p_drawn` the half's exponent without the bend.
fn ground_ray_exponent_under_bend(radii: &Radii, axes: ScatteringAxes, r: f64, bend: Option<f64>) -> f64 {
    let drawn = mu_half_exponent(radii, axes, axes.ground_ray_exponent, r);
    bend.map_or(drawn, |b| 1.0 - (1.0 - drawn) * (1.0 - b))
}

/// `exp(-h / H_c)` at altitude `h` where the ground rays' half is uniform in the view's cosine
/// at the ground (`axes.ground_half_direction_height_m = H_c > 0`), `None` on Bruneton's.
fn ground_half_bend(axes: ScatteringAxes, h: f64) -> Option<f64> {
    ground_half_in_direction(axes).then(|| (-h.max(0.0) / axes.ground_half_direction_height_m).exp())
}

/// Whether the ground rays' half of the `mu` axis is uniform in the view's cosine at the
/// ground ([`ground_half_axis_unit`]).
pub fn ground_half_in_direction(axes: ScatteringAxes) -> bool {
    axes.ground_half_direction_height_m > 0.0
}

/// The ground rays' half of the `mu` axis: the unit coordinate `x` of a ray down from
/// altitude `h` whose length is `e` past the half's shortest ray (the nadir's, `h`), of a
/// range `E = rho - h` (to the horizon's, `rho`), with `p` = [`ground_ray_exponent`]:
///
/// ```text
/// Bruneton's:  x = s^p,                     s = e / E
/// bent:        x = M^p,  M = s (1 + λ) / (1 + λ s),  λ = (E / h) exp(-h / H_c)
/// ```
///
/// `M` is a Möbius map of `[0, 1]` onto itself, `λ s = e / (c h)` with `c = exp(h / H_c)`:
/// at the ground (`E / h → ∞`) `M → t / (t + 1)`, `t = e / h = 1 / |mu| - 1` over a flat
/// ground, that is `M = 1 + mu`, uniform in the view's cosine, the same direction in every row;
/// high above (`λ → 0`) `M = s`, Bruneton's. `at_ground` is the value where `h` or `E` is 0
/// (there `e` = `E` = 0): `1 + mu` of the direction on the bent half, the limit of `M`;
/// on Bruneton's the caller's limit.
pub fn ground_half_axis_unit(radii: &Radii, axes: ScatteringAxes, h: f64, e: f64, range: f64, at_ground: f64) -> f64 {
    let bend = ground_half_bend(axes, h);
    let p = ground_ray_exponent_under_bend(radii, axes, radii.bottom_m + h, bend);
    let m = if h <= 0.0 || range <= 0.0 {
        at_ground
    } else {
        let s = e / range;
        match bend {
            Some(b) => {
                let lambda = range / h * b;
                s * (1.0 + lambda) / (1.0 + lambda * s)
            }
            None => s,
        }
    };
    mu_half_axis_unit(m.clamp(0.0, 1.0), p)
}

/// The inverse of [`ground_half_axis_unit`] at altitude `h > 0`: the fraction `s = e / E` of
/// the unit coordinate `x`, `M = x^(1/p)`, `s = M / (1 + λ (1 - M))` on the bent half, `M`
/// on Bruneton's. At `h = 0` (`λ = ∞`) every ray down has length 0: `s = 0`.
pub fn ground_half_axis_fraction(radii: &Radii, axes: ScatteringAxes, h: f64, x: f64, range: f64) -> f64 {
    let bend = ground_half_bend(axes, h);
    let p = ground_ray_exponent_under_bend(radii, axes, radii.bottom_m + h, bend);
    let m = mu_half_axis_fraction(x, p).clamp(0.0, 1.0);
    match bend {
        Some(_) if h <= 0.0 || range <= 0.0 => 0.0,
        Some(b) => m / (1.0 + range / h * b * (1.0 - m)),
        None => m,
    }
}

/// The exponent `q = 1 - (1 - q_0) exp(-h / H_p)` of the sky rays' half of the `mu` axis at
/// radius `r`: `q_0` at the ground, Bruneton's 1 high above it.
pub fn sky_ray_exponent(radii: &Radii, axes: ScatteringAxes, r: f64) -> f64 {
    mu_half_exponent(radii, axes, axes.sky_ray_exponent, r)
}

/// `1 - (1 - e_0) exp(-h / H_p)`: a half's exponent `e_0` at the ground relaxed to 1 over
/// `H_p` ([`ScatteringAxes::mu_half_exponent_height_m`]).
fn mu_half_exponent(radii: &Radii, axes: ScatteringAxes, at_ground: f64, r: f64) -> f64 {
    if at_ground == 1.0 {
        return 1.0; // Bruneton's at every altitude: no exponential to take (a hot path).
    }
    let h = (r - radii.bottom_m).max(0.0);
    1.0 - (1.0 - at_ground) * (-h / axes.mu_half_exponent_height_m).exp()
}

/// The unit coordinate `x` along a half of the `mu` axis of Bruneton's
/// `a = (d - d_min) / (d_max - d_min)`: `x = a^p`, which spends the texels of small `p` near
/// `a = 0`, the nadir on the ground rays' half ([`ground_ray_exponent`]) and the zenith on the
/// sky rays' ([`sky_ray_exponent`]); `x = a` (Bruneton's) for `p = 1`.
pub fn mu_half_axis_unit(a: f64, p: f64) -> f64 {
    if a <= 0.0 {
        0.0
    } else if p == 1.0 {
        a // a^1, without the power's logarithm and exponential (a hot path)
    } else {
        a.powf(p)
    }
}

/// The inverse of [`mu_half_axis_unit`]: `a = x^(1/p)`.
pub fn mu_half_axis_fraction(x: f64, p: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if p == 1.0 {
        x
    } else {
        x.powf(1.0 / p)
    }
}

/// The `mu_s` axis's unit coordinate `x` (1 for a sun at the zenith, 0 at `mu_s_min` and
/// below) of the sun cosine `mu_s`.
///
/// - Bruneton's: `x = max(1 - a/A, 0) / (1 + a)` with `a = (d - d_min) / (d_max - d_min)`
///   for the distance `d` from the ground to the top along the sun direction,
///   `d_min = r_top - r_bottom`, `d_max = H`, and `A` the same for `mu_s_min`: denser near
///   the horizon, and nothing spent on suns below `mu_s_min`.
/// - Uniform in the chord (`axes.mu_s_uniform_in_chord`):
///   `x = max(1 - sqrt((1 - mu_s) / (1 - mu_s_min)), 0)` ([`mu_s_chord_axis_unit`]).
pub fn mu_s_axis_unit(radii: &Radii, axes: ScatteringAxes, mu_s: f64) -> f64 {
    if axes.mu_s_uniform_in_chord {
        return mu_s_chord_axis_unit(axes.mu_s_min, mu_s - axes.mu_s_min, 1.0 - mu_s);
    }
    let (d_min, d_max) = (radii.top_m - radii.bottom_m, radii.horizon_distance_m());
    let a = unit_range(distance_to_top_boundary(radii, radii.bottom_m, mu_s), d_min, d_max);
    let big_a = unit_range(distance_to_top_boundary(radii, radii.bottom_m, axes.mu_s_min), d_min, d_max);
    (1.0 - a / big_a).max(0.0) / (1.0 + a)
}

/// The chord axis's `x = 1 - sqrt(q)`, `q = (1 - mu_s) / (1 - mu_s_min)`, of a sun given by
/// `mu_s - mu_s_min` and `1 - mu_s` (which a caller may have formed without cancellation), as
///
/// ```text
/// x = (1 - q) / (1 + sqrt(q)),   1 - q = (mu_s - mu_s_min) / (1 - mu_s_min)
/// ```
///
/// so that `x` keeps its relative precision at both ends: near the zenith from `q`, near
/// `mu_s_min` from `mu_s - mu_s_min` (`1 - sqrt(q)` there is a difference of two numbers near
/// 1: in f32 6e-8 absolute, 4e-7 of a texel of 8, and in the fog's twilight, where the light
/// grows up to 1e4-fold over one `mu_s` texel, 1e-3 of a table read). 0 at and below `mu_s_min`.
pub fn mu_s_chord_axis_unit(mu_s_min: f64, mu_s_past_min: f64, one_minus_mu_s: f64) -> f64 {
    let width = 1.0 - mu_s_min;
    let q = one_minus_mu_s.max(0.0) / width;
    (mu_s_past_min.max(0.0) / width / (1.0 + q.sqrt())).min(1.0)
}

/// The inverse of [`mu_s_axis_unit`] for `x` in `[0, 1]`: Bruneton's
/// `a = (A - x A) / (1 + x A)`, `d = d_min + a (d_max - d_min)`, `mu_s` from `d`; uniform in
/// the chord `mu_s = 1 - (1 - x)² (1 - mu_s_min)`.
pub fn mu_s_from_axis_unit(radii: &Radii, axes: ScatteringAxes, x: f64) -> f64 {
    if axes.mu_s_uniform_in_chord {
        let y = 1.0 - x.clamp(0.0, 1.0);
        return 1.0 - y * y * (1.0 - axes.mu_s_min);
    }
    mu_from_distance_to_top(radii, radii.bottom_m, sun_ray_of_axis_unit(radii, axes, x).1)
}

/// On Bruneton's `mu_s` axis, the sun ray of the unit coordinate `x` from the ground to the
/// top: `(e, d)` with its length `d = d_min + e`, `e = min(a, A) (d_max - d_min)`,
/// `a = (A - x A) / (1 + x A)` (the inverse of [`mu_s_axis_unit`]'s).
pub(crate) fn sun_ray_of_axis_unit(radii: &Radii, axes: ScatteringAxes, x: f64) -> (f64, f64) {
    let (d_min, d_max) = (radii.top_m - radii.bottom_m, radii.horizon_distance_m());
    let big_a = unit_range(distance_to_top_boundary(radii, radii.bottom_m, axes.mu_s_min), d_min, d_max);
    let e = ((big_a - x * big_a) / (1.0 + x * big_a)).min(big_a) * (d_max - d_min);
    (e, d_min + e)
}

/// `rho / H = (1 - k) x + k x²`: the altitude axis's unit coordinate `x` to the fraction of
/// `H` it stands for. Increasing for `k` in `[0, 1)`, `x = 0` and `x = 1` fixed; the first
/// texel above the ground lies about `(1 - k)²` times lower in altitude (`h ≈ rho² / 2 r_bottom`).
pub fn altitude_axis_rho(x: f64, k: f64) -> f64 {
    x * ((1.0 - k) + k * x)
}

/// The inverse of [`altitude_axis_rho`]: the root of `k x² + (1 - k) x - g = 0` in `[0, 1]`,
/// `x = 2 g / ((1 - k) + sqrt((1 - k)² + 4 k g))` (no cancellation at `k = 0`).
pub fn altitude_axis_unit(rho_over_h: f64, k: f64) -> f64 {
    let g = rho_over_h.max(0.0);
    2.0 * g / ((1.0 - k) + ((1.0 - k) * (1.0 - k) + 4.0 * k * g).sqrt())
}

/// Scattering table coordinates `[u_nu, u_mu_s, u_mu, u_r]` of `(r, mu, mu_s, nu)`;
/// `hits_ground` picks the half of the `mu` axis.
///
/// - `u_r = tc(x)` with `rho / H = (1 - k) x + k x²` ([`altitude_axis_unit`]; `k = 0`:
///   `x = rho / H`).
/// - Rays that hit the ground (`hits_ground`) use the lower half of `u_mu`:
///   `u_mu = 1/2 - tc(((d - d_min) / (d_max - d_min))^p) / 2` with `d` the distance to the
///   ground, `d_min = r - r_bottom`, `d_max = rho`, and `p` = 1 (Bruneton's) but near the
///   ground of an atmosphere with a fog ([`ground_ray_exponent`]); the others the upper half:
///   `u_mu = 1/2 + tc((d - d_min) / (d_max - d_min)) / 2` with `d` the distance to the top,
///   `d_min = r_top - r`, `d_max = rho + H` (`tc` on `n_mu / 2` texels). The split keeps the
///   discontinuity of the radiance at the horizon on a texel boundary.
/// - `u_mu_s = tc(x)` with `x` from [`mu_s_axis_unit`] (Bruneton's
///   `max(1 - a/A, 0) / (1 + a)`, or uniform in the chord from the zenith to the sun).
/// - `u_nu` from [`nu_axis_unit`] (Bruneton's `(nu + 1) / 2`, or relative to the range of
///   `nu` that `mu` and `mu_s` allow).
pub fn scattering_uvwz(
    radii: &Radii,
    size: ScatteringTableSize,
    axes: ScatteringAxes,
    p: &ScatteringParams,
) -> [f64; 4] {
    let ScatteringParams { r, mu, mu_s, nu, hits_ground } = *p;
    let h = radii.horizon_distance_m();
    let rho = radii.distance_to_horizon_m(r);
    let u_r = texcoord_from_unit(altitude_axis_unit(rho / h, axes.ground_refinement), size.r);
    let half_mu = size.mu / 2;
    let u_mu = if hits_ground {
        // At the ground (r <= r_bottom after rounding) d = d_min = d_max = 0: x = 0, the
        // limit from above ((d - d_min) / (d_max - d_min) falls as sqrt(r - r_bottom)).
        // On the bent half the limit is the direction's, 1 + mu.
        let d = distance_to_bottom_boundary(radii, r, mu);
        let d_min = (r - radii.bottom_m).max(0.0);
        let at_ground = if ground_half_in_direction(axes) { 1.0 + mu } else { 0.0 };
        let x = ground_half_axis_unit(radii, axes, d_min, d - d_min, rho - d_min, at_ground);
        0.5 - 0.5 * texcoord_from_unit(x, half_mu)
    } else {
        let d = distance_to_top_boundary(radii, r, mu);
        let q = sky_ray_exponent(radii, axes, r);
        0.5 + 0.5 * texcoord_from_unit(mu_half_axis_unit(unit_range(d, radii.top_m - r, rho + h), q), half_mu)
    };
    let x_mu_s = mu_s_axis_unit(radii, axes, mu_s);
    [nu_axis_unit(axes, mu, mu_s, nu), texcoord_from_unit(x_mu_s, size.mu_s), u_mu, u_r]
}

/// Physical parameters of a scattering table entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScatteringParams {
    /// Distance to the planet's centre, m.
    pub r: f64,
    /// Cosine of the view zenith angle.
    pub mu: f64,
    /// Cosine of the sun zenith angle.
    pub mu_s: f64,
    /// Cosine of the angle between view and sun.
    pub nu: f64,
    /// Whether the view ray hits the ground.
    pub hits_ground: bool,
}

/// The view ray that a scattering table's altitude and `mu` coordinates `(u_mu, u_r)` stand
/// for, before its cosine is formed: what [`scattering_params`] and
/// [`scattering_texel_ray`] both invert.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CoordinateRay {
    /// Distance to the planet's centre, m.
    pub r: f64,
    /// Distance to the horizon `sqrt(r² - r_bottom²)`, m.
    pub rho: f64,
    /// The altitude `rho² / (r + r_bottom)`, m (`r - r_bottom` loses 1e-9 m to f64 rounding,
    /// 1e-7 of a ground fog's lowest row: a nadir texel 1.4e-4 rad off the nadir).
    pub altitude_m: f64,
    /// Whether the coordinate is on the ground rays' half of the `mu` axis.
    pub hits_ground: bool,
    /// The coordinate's fraction `a` of its half's range of ray lengths `[d_min, d_max]`.
    pub fraction: f64,
    /// `e = d - d_min = a (d_max - d_min)`, m: how far past its half's shortest ray.
    pub past_shortest_m: f64,
    /// The ray's length `d = d_min + e` to the ground or the top, m.
    pub length_m: f64,
}

/// The [`CoordinateRay`] of `(u_mu, u_r)`: `rho = H rho(x_r)`, and on the ground half
/// `d_min = h`, `d_max = rho`, on the sky half `d_min = r_top - r`, `d_max = rho + H`
/// (`d_min` as `(r_top - r_bottom) - h`, from the altitude: the GPU's twin holds `r` to
/// 0.5 m, which the top row's zenith ray, about 130 m long, would lose 0.4% to), with `a`
/// the half's fraction of its unit coordinate.
pub(crate) fn coordinate_ray(
    radii: &Radii,
    size: ScatteringTableSize,
    axes: ScatteringAxes,
    u_mu: f64,
    u_r: f64,
) -> CoordinateRay {
    let h = radii.horizon_distance_m();
    let rho = h * altitude_axis_rho(unit_from_texcoord(u_r, size.r), axes.ground_refinement);
    let r = (rho * rho + radii.bottom_m * radii.bottom_m).sqrt();
    let altitude_m = rho * rho / (r + radii.bottom_m);
    let half_mu = size.mu / 2;
    let hits_ground = u_mu < 0.5;
    let (fraction, d_min, d_max) = if hits_ground {
        let x = unit_from_texcoord(1.0 - 2.0 * u_mu, half_mu);
        (ground_half_axis_fraction(radii, axes, altitude_m, x, rho - altitude_m), altitude_m, rho)
    } else {
        let q = sky_ray_exponent(radii, axes, r);
        let thickness = radii.top_m - radii.bottom_m;
        (mu_half_axis_fraction(unit_from_texcoord(2.0 * u_mu - 1.0, half_mu), q), thickness - altitude_m, rho + h)
    };
    let past_shortest_m = fraction * (d_max - d_min);
    CoordinateRay { r, rho, altitude_m, hits_ground, fraction, past_shortest_m, length_m: d_min + past_shortest_m }
}

/// The inverse of [`scattering_uvwz`].
pub fn scattering_params(
    radii: &Radii,
    size: ScatteringTableSize,
    axes: ScatteringAxes,
    uvwz: [f64; 4],
) -> ScatteringParams {
    params_on_ray(radii, size, axes, &coordinate_ray(radii, size, axes, uvwz[2], uvwz[3]), uvwz)
}

/// [`scattering_params`] of `uvwz` whose ray is `ray`: on the ground half
/// `mu = -(rho² + d²) / (2 r d)`, on the sky half `mu` from the distance to the top; each
/// half's shortest ray (`e = 0`) straight down or up, `mu = ∓1` exactly (the formulas leave
/// the GPU's f32 1e-7 off, which `sqrt(1 - mu²)` makes a `nu` range 4.5e-4 wide).
pub(crate) fn params_on_ray(
    radii: &Radii,
    size: ScatteringTableSize,
    axes: ScatteringAxes,
    ray: &CoordinateRay,
    uvwz: [f64; 4],
) -> ScatteringParams {
    let CoordinateRay { r, rho, hits_ground, length_m: d, past_shortest_m: e, .. } = *ray;
    let mu = if e == 0.0 {
        if hits_ground { -1.0 } else { 1.0 }
    } else if !hits_ground {
        mu_from_distance_to_top(radii, r, d)
    } else {
        (-(rho * rho + d * d) / (2.0 * r * d)).clamp(-1.0, 1.0)
    };
    let mu_s = mu_s_from_axis_unit(radii, axes, unit_from_texcoord(uvwz[1], size.mu_s));
    ScatteringParams { r, mu, mu_s, nu: nu_from_axis_unit(axes, mu, mu_s, uvwz[0]), hits_ground }
}

/// The range `[nu_min, nu_max] = mu mu_s ∓ sqrt((1 - mu²)(1 - mu_s²))` of view-sun cosines
/// that directions with cosines `mu` and `mu_s` to the vertical can have.
pub fn nu_range(mu: f64, mu_s: f64) -> (f64, f64) {
    let s = ((1.0 - mu * mu) * (1.0 - mu_s * mu_s)).max(0.0).sqrt();
    ((mu * mu_s - s).max(-1.0), (mu * mu_s + s).min(1.0))
}

/// Parameters of the texel whose centre is `texel_centre` (`[x + 0.5, y + 0.5, z + 0.5]` in a
/// 3D texture of [`ScatteringTableSize::extent_3d`]). `nu` has no texel-centre offset (it is
/// interpolated between slices by hand) and is clamped to [`nu_range`].
///
/// The two degenerate rows, ground rays at `r = r_bottom` and sky rays at `r = r_top`, where
/// every `mu` texel would map to the same zero-length ray, are taken 1/100 texel inside, so
/// that they hold the limit of the table as `r` approaches the boundary: the light along
/// grazing rays there is not zero, and interpolation towards the row must see it.
pub fn scattering_texel_params(
    radii: &Radii,
    size: ScatteringTableSize,
    axes: ScatteringAxes,
    texel_centre: [f64; 3],
) -> ScatteringParams {
    let mut p = scattering_params(radii, size, axes, scattering_texel_uvwz(size, texel_centre));
    let (lo, hi) = nu_range(p.mu, p.mu_s);
    p.nu = p.nu.clamp(lo, hi);
    p
}

/// The table coordinates `[u_nu, u_mu_s, u_mu, u_r]` that [`scattering_texel_params`] reads
/// the texel at `texel_centre` at: its two degenerate rows 1/100 texel inside.
pub fn scattering_texel_uvwz(size: ScatteringTableSize, texel_centre: [f64; 3]) -> [f64; 4] {
    let mut texel_centre = texel_centre;
    let ground_half = texel_centre[1] < (size.mu / 2) as f64;
    if ground_half && texel_centre[2] < 1.0 {
        texel_centre[2] = 0.51;
    } else if !ground_half && texel_centre[2] > (size.r - 1) as f64 {
        texel_centre[2] = size.r as f64 - 0.51;
    }
    let x = texel_centre[0];
    let nu_index = (x / size.mu_s as f64).floor();
    let mu_s_coord = x - nu_index * size.mu_s as f64;
    [
        nu_index / (size.nu - 1).max(1) as f64,
        mu_s_coord / size.mu_s as f64,
        texel_centre[1] / size.mu as f64,
        texel_centre[2] / size.r as f64,
    ]
}

/// The coordinates `[u_mu_s, u_mu, u_r]` in a table of size `to` of the point at `uvwz` in a
/// table of size `from` with the same axes: each axis's unit coordinate kept, only the texel
/// centres moved (`u' = texcoord(unit(u, n), n')`, the `mu` axis per half). What
/// [`scattering_uvwz`] gives of the parameters read at `uvwz`, without their round trip:
/// in f32 a ground ray from the top boundary, where the `mu` axis is steep in `mu`, read a
/// coarser table 2e-3 off from its own parameters.
pub fn scattering_uvw_in_table(from: ScatteringTableSize, to: ScatteringTableSize, uvwz: [f64; 4]) -> [f64; 3] {
    let rescale = |u: f64, n: u32, n_to: u32| texcoord_from_unit(unit_from_texcoord(u, n), n_to);
    let (half, half_to) = (from.mu / 2, to.mu / 2);
    let u_mu = if uvwz[2] < 0.5 {
        0.5 - 0.5 * rescale(1.0 - 2.0 * uvwz[2], half, half_to)
    } else {
        0.5 + 0.5 * rescale(2.0 * uvwz[2] - 1.0, half, half_to)
    };
    [rescale(uvwz[1], from.mu_s, to.mu_s), u_mu, rescale(uvwz[3], from.r, to.r)]
}

/// Where `uvwz` is read in the 3D texture: two points in neighbouring `nu` slices and the
/// interpolation weight of the second, `(uvw0, uvw1, t)`.
pub fn scattering_texture_lookup(size: ScatteringTableSize, uvwz: [f64; 4]) -> ([f64; 3], [f64; 3], f64) {
    let (slice, t) = nu_slice(size, uvwz[0]);
    let slice = slice as f64;
    let n = size.nu as f64;
    ([(slice + uvwz[1]) / n, uvwz[2], uvwz[3]], [(slice + 1.0 + uvwz[1]) / n, uvwz[2], uvwz[3]], t)
}

/// The lower of the two `nu` slices a read at `u_nu` interpolates between and the weight of
/// the upper one: `u_nu (n_nu - 1)` split into its whole part, at most `n_nu - 2`, and the rest.
pub fn nu_slice(size: ScatteringTableSize, u_nu: f64) -> (u32, f64) {
    let coord = u_nu * (size.nu - 1) as f64;
    let slice = coord.floor().min((size.nu - 1) as f64 - 1.0).max(0.0);
    (slice as u32, coord - slice)
}

/// Catmull-Rom's weights of the four points `v_{-1}, v_0, v_1, v_2` around a read a
/// fraction `t` of the way from `v_0` to `v_1`:
/// `w = ((-t + 2t² - t³), (2 - 5t² + 3t³), (t + 4t² - 3t³), (-t² + t³)) / 2`. Where the
/// point before (`first_missing`) or after (`last_missing`) is past the end of the axis it
/// is taken as the line through the two inside (`v_{-1} = 2 v_0 - v_1`, `v_2 = 2 v_1 -
/// v_0`), its weight moved onto them and itself 0; with both missing the read is linear.
/// Exact for quadratics with all four points, for lines always; a weight may be negative.
pub fn catmull_rom_weights(t: f64, first_missing: bool, last_missing: bool) -> [f64; 4] {
    let (t2, t3) = (t * t, t * t * t);
    let mut w = [
        (-t + 2.0 * t2 - t3) / 2.0,
        (2.0 - 5.0 * t2 + 3.0 * t3) / 2.0,
        (t + 4.0 * t2 - 3.0 * t3) / 2.0,
        (t3 - t2) / 2.0,
    ];
    if first_missing {
        w = [0.0, w[1] + 2.0 * w[0], w[2] - w[0], w[3]];
    }
    if last_missing {
        w = [w[0], w[1] - w[3], w[2] + 2.0 * w[3], 0.0];
    }
    w
}

/// The `nu` slices a read at `u_nu` takes and their weights: the two around it
/// ([`nu_slice`], weights `1 - t` and `t`), or with `cubic` the four around it with
/// [`catmull_rom_weights`] (with two slices the read is the linear one). A slice past either
/// end is the line through the two inside, or with `mirrored_ends` the slice as far inside
/// (`v_{-1} = v_1`, `v_N = v_{N-2}`): the axis uniform in the azimuth
/// ([`ScatteringAxes::nu_axis_uniform_in_azimuth`]) ends where the light, even in the
/// azimuth, is flat, and a mirrored cubic is exact there for a quadratic in it. Slices are
/// clamped to the table.
pub fn nu_slice_weights(size: ScatteringTableSize, u_nu: f64, cubic: bool, mirrored_ends: bool) -> [(u32, f64); 4] {
    let (slice, t) = nu_slice(size, u_nu);
    if !cubic || size.nu < 3 {
        return [(slice, 1.0 - t), (slice + 1, t), (slice, 0.0), (slice, 0.0)];
    }
    let (first_missing, last_missing) = (slice == 0, slice + 2 >= size.nu);
    let w = if mirrored_ends {
        let mut w = catmull_rom_weights(t, false, false);
        if first_missing {
            w = [0.0, w[1], w[2] + w[0], w[3]]; // v_{-1} = v_1
        }
        if last_missing {
            w = [w[0], w[1] + w[3], w[2], 0.0]; // v_N = v_{N-2}
        }
        w
    } else {
        catmull_rom_weights(t, first_missing, last_missing)
    };
    [(slice.saturating_sub(1), w[0]), (slice, w[1]), (slice + 1, w[2]), ((slice + 2).min(size.nu - 1), w[3])]
}

/// Whether a ray from `r` along `mu` hits the ground: re-exported here so that table users
/// pick the same `mu` half as the table was built with.
pub fn hits_ground(radii: &Radii, r: f64, mu: f64) -> bool {
    ray_intersects_ground(radii, r, mu)
}

/// Size of a sky-view table: the sky and ground seen from one camera position, rebuilt
/// every frame (Hillaire 2020's sky-view LUT): `width` texels of azimuth from the sun's
/// vertical plane over `[0, π]` (the sky is symmetric about it), `height` (even) texels of
/// zenith angle, the upper half above the horizon and the lower half below it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SkyViewTableSize {
    /// Texels of azimuth. Default 192.
    pub width: u32,
    /// Texels of zenith angle (even). Default 128.
    pub height: u32,
}

impl Default for SkyViewTableSize {
    fn default() -> Self {
        Self { width: 192, height: 128 }
    }
}

/// The zenith angles `(θ_min, θ_h)` the sky-view table spans above the horizon for a camera
/// at radius `r`: from the zenith (inside the atmosphere) or from the direction grazing the
/// top boundary (above it: nothing is seen higher up), down to the horizon
/// `cos θ_h = -sqrt(1 - (r_bottom / r)²)`.
pub fn sky_view_zenith_range(radii: &Radii, r: f64) -> (f64, f64) {
    let r = r.max(radii.bottom_m);
    let theta_h = (-(1.0 - (radii.bottom_m / r).powi(2)).max(0.0).sqrt()).acos();
    let theta_min = if r > radii.top_m { (-(1.0 - (radii.top_m / r).powi(2)).max(0.0).sqrt()).acos() } else { 0.0 };
    (theta_min, theta_h)
}

/// Sky-view table coordinates of the direction at zenith angle `theta` and azimuth `phi`
/// from the sun's vertical plane (radians, `phi` in `[0, π]`) for a camera whose table spans
/// `range = (θ_min, θ_h)` above the horizon ([`sky_view_zenith_range`]):
///
/// ```text
/// u = texcoord(sqrt(φ / π), W)
/// v = 1/2 - texcoord(sqrt((θ_h - θ) / (θ_h - θ_min)), H/2) / 2     above the horizon
/// v = 1/2 + texcoord(sqrt((θ - θ_h) / (π - θ_h)), H/2) / 2         below it
/// ```
///
/// The square roots put texels close together where the sky changes fastest: towards the
/// sun's side and on both sides of the horizon. The horizon falls between the two halves,
/// which a lookup never mixes (each half's coordinates stay within its texel centres), so
/// the sky's edge stays sharp; seen from space the upper half spans the thin limb alone.
pub fn sky_view_uv(size: SkyViewTableSize, range: (f64, f64), theta: f64, phi: f64) -> [f64; 2] {
    let (theta_min, theta_h) = range;
    let half = (size.height / 2).max(1);
    let u = texcoord_from_unit((phi / PI).clamp(0.0, 1.0).sqrt(), size.width);
    let v = if theta < theta_h {
        let x = ((theta_h - theta) / (theta_h - theta_min).max(1e-12)).clamp(0.0, 1.0).sqrt();
        0.5 - 0.5 * texcoord_from_unit(x, half)
    } else {
        0.5 + 0.5 * texcoord_from_unit(((theta - theta_h) / (PI - theta_h).max(1e-12)).clamp(0.0, 1.0).sqrt(), half)
    };
    [u, v]
}

/// The coordinates at which texel `(x, y)` of a sky-view table is evaluated: its centre,
/// except for the two rows along the horizon, taken 1/10 texel inside their half (their
/// centres map to the horizon itself, where a ray grazes the ground and is neither sky nor
/// ground; they hold the limits from their sides).
pub fn sky_view_texel_uv(size: SkyViewTableSize, x: u32, y: u32) -> [f64; 2] {
    let half = (size.height / 2).max(1);
    let row = if y + 1 == half {
        y as f64 + 0.4
    } else if y == half {
        y as f64 + 0.6
    } else {
        y as f64 + 0.5
    };
    [(x as f64 + 0.5) / size.width as f64, row / size.height as f64]
}

/// The inverse of [`sky_view_uv`]: `(theta, phi)` of table coordinates `uv` (`v < 1/2`:
/// above the horizon).
pub fn sky_view_angles(size: SkyViewTableSize, range: (f64, f64), uv: [f64; 2]) -> (f64, f64) {
    let (theta_min, theta_h) = range;
    let half = (size.height / 2).max(1);
    let x_phi = unit_from_texcoord(uv[0], size.width).clamp(0.0, 1.0);
    let theta = if uv[1] < 0.5 {
        // θ_h - (θ_h - θ_min) x² with x = unit_from_texcoord(1 - 2v), as
        // θ_min + (θ_h - θ_min)(1 - x)(1 + x) with 1 - x = (2v - a) / (1 - 2a), a = 1/(2 half):
        // no cancellation near the zenith (the GPU twin's f32 needs it).
        let a = 0.5 / half as f64;
        let one_minus_x = ((2.0 * uv[1] - a) / (1.0 - 2.0 * a)).clamp(0.0, 1.0);
        theta_min + (theta_h - theta_min) * one_minus_x * (2.0 - one_minus_x)
    } else {
        let x = unit_from_texcoord(2.0 * uv[1] - 1.0, half).clamp(0.0, 1.0);
        theta_h + (PI - theta_h) * x * x
    };
    (theta, PI * x_phi * x_phi)
}

mod along_ray;
pub use along_ray::{TexelRay, scattering_texel_ray, scattering_uvwz_along_ray};

#[cfg(test)]
mod tests;
