//! The orders-of-scattering solver (Bruneton & Neyret 2008, Bruneton 2017), in f64.
//!
//! Radiance leaving the atmosphere towards an observer at `x` along `v` with the sun along `s`
//! is split by the number of interactions (scattering events or ground reflections) the light
//! has had:
//!
//! - single scattering `L_1(x, v) = E_sun ∫_0^D T(x, y) T_sun(y) Σ_i β_i^s(y) P_i(v·s) dy`,
//!   kept without its phase function per constituent (Rayleigh, Mie) as the GPU tables keep it;
//! - ground irradiance `E_0(y) = E_sun T_sun(y) max(mu_s, 0)` (direct) and
//!   `E_n(y) = ∫_{2π} L_n(y, w) (w·n) dw` (indirect, from the light of order `n`);
//! - scattering density of order `n >= 2`:
//!   `J_n(y, v) = Σ_i β_i^s(y) ∫_{4π} P_i(v·w) L^in_{n-1}(y, w) dw`, with the incident
//!   light `L^in_{n-1}(y, w) = L_{n-1}(y, w) + [w hits the ground] T(y, y_g) (α/π) E_{n-2}(y_g)`;
//! - order `n`: `L_n(x, v) = ∫_0^D T(x, y) J_n(y, v) dy`.
//!
//! The tables store, instead of `J_n`, the phase-convolved incident light
//! `I_i,n(y, v) = ∫ P_i(v·w) L^in_{n-1}(y, w) dw / ∫ P_i(v·w) dw` (the denominator, 1 exactly,
//! corrects the quadrature's normalisation), so that `J = Σ_i β_i^s(y) I_i` is formed with the
//! exact local density where it is read: thin layers such as a 100 m fog are then not smeared
//! over the table's altitude texels.
//!
//! The incident light at one point depends on `(r, mu_s)` only, not on the view direction:
//! it is gathered once per `(r, mu_s)` texel pair and convolved for every `(mu, nu)` texel,
//! which does `n_mu × n_nu` times fewer table reads than gathering per texel.
//!
//! Orders are added until the last one adds less than `epsilon` of the total (summed over
//! the table), up to `max_orders`.

use super::march::{MarchSettings, SimpsonSums, StepRule, TRANSMITTANCE_CUTOFF, exponential_step_weights, march_all};
use super::medium::Medium;
use super::quadrature::{WeightedDirection, hemisphere_directions, sphere_directions_horizon_graded};
use super::table::{SunAxisRead, Table2, Table4};
use super::transmittance::{DirectTransmittance, Transmittance, TransmittanceTable};
use crate::atmosphere::AtmosphereModel;
use crate::geometry::{
    Radii, distance_to_bottom_boundary, distance_to_nearest_boundary, move_to_atmosphere_entry, mu_along_ray,
    mu_s_along_ray, planet_shadow_interval, radius_along_ray, ray_intersects_ground, sun_vector, view_vector,
};
use crate::parameterisation::{
    IrradianceTableSize, ScatteringAxes, ScatteringParams, ScatteringTableSize, TexelRay, TransmittanceTableSize,
    irradiance_r_mu_s, irradiance_uv, nu_range, scattering_texel_params, scattering_texel_ray,
    scattering_uvwz_along_ray,
};
use crate::phase::{cornette_shanks_phase, rayleigh_phase};
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Resolutions, sample counts and the convergence test of the solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceSettings {
    /// Transmittance table size. Default 256 x 64.
    pub transmittance_size: TransmittanceTableSize,
    /// Irradiance table size. Default 64 x 16.
    pub irradiance_size: IrradianceTableSize,
    /// Single-scattering table size. Default 32 x 128 x 32 x 8.
    pub scattering_size: ScatteringTableSize,
    /// Size of the tables of orders 2 and up (incident light, multiple scattering): smoother
    /// than single scattering, they need fewer texels. Default 32 x 128 x 32 x 8.
    pub multiple_scattering_size: ScatteringTableSize,
    /// Rays of the transmittance table. Default 500 steps.
    pub transmittance_march: MarchSettings,
    /// Rays of the single-scattering table. Default 50 steps.
    pub single_scattering_march: MarchSettings,
    /// Rays of the multiple-scattering tables. Default 50 steps.
    pub multiple_scattering_march: MarchSettings,
    /// Directions `[theta, phi]` of the scattering-density integral over the sphere, split at
    /// the horizon and graded towards it ([`super::quadrature::sphere_directions_horizon_graded`]).
    /// Default 16 x 32.
    pub density_directions: [usize; 2],
    /// Directions `[theta, phi]` of the irradiance integral over the hemisphere. Default 16 x 64.
    pub irradiance_directions: [usize; 2],
    /// Rays of direct evaluations (single scattering and transmittance). Default 400 steps, 0.02 per step.
    pub direct_march: MarchSettings,
    /// Stop when an order adds less than this fraction of the total. Default 1e-3.
    pub epsilon: f64,
    /// Most orders computed (single scattering is order 1). Default 100.
    pub max_orders: usize,
    /// When the orders converge, add the rest of the series as a geometric tail: each
    /// further order taken as the last one times `q`, the ratio of the last two orders' sums
    /// (per wavelength, at most 0.95), so the last order counts `1 + q / (1 - q)` times
    /// ([`geometric_tail_weights`]). In a thick, bright medium (fog: `q` about 0.8) the
    /// orders left out at a given `epsilon` add several times `epsilon`. Default true.
    pub extrapolate_tail: bool,
    /// The suns to solve for, as a range of zenith angles `[a, b]` in degrees, or `None` for
    /// every sun the tables cover. With a range, the scattering tables (single scattering,
    /// and each order's incident light and multiple scattering) are computed only on the
    /// `mu_s` columns around those suns, one more either side, widened to the irradiance
    /// table's texels around them ([`SunTexels::of_settings`]); the columns outside hold a
    /// copy of the band's edge, and the solution is to be read for suns in the band only
    /// ([`ReferenceSolution::solves_sun`]).
    /// A solve's cost is about proportional to the columns computed: the fog preset at
    /// `fast()` with the band 27..33°, 13 of 64 columns, took 284 s for all orders against
    /// 35..46 min, the same radiances to 0.1% (README, "A band of suns"). Default `None`.
    pub sun_zenith_band_deg: Option<[f64; 2]>,
    /// The `mu_s` columns a band of suns computes either side of the columns around its suns
    /// ([`SunTexels::of_band`]), for the march of each order's light along rays whose sun
    /// drifts off the band (`d / r_bottom` radians over `d` metres); a read past them takes a
    /// copy of the band's edge. Default 1. [`ReferenceSettings::thin_layer`] takes 0: in a
    /// fog the light a point receives has come a few hundred metres at most, and the fog
    /// preset's six views with the band of one sun moved by 0.01 points at most with 3
    /// columns rather than 5, in 0.65x the time an order. An observer's band
    /// ([`observer_sun_band_deg`]) holds the drift of its view rays in degrees already.
    pub sun_band_extra_columns: u32,
    /// Whether the solver reads its scattering tables cubically between `nu` slices
    /// ([`ScatteringAxes::nu_interpolation_cubic`]) rather than linearly, as the GPU does:
    /// in a fog 63..78% of what twice the `nu` texels do, for 1.16x the time (the
    /// fog preset, all orders, band 27..33°: 330 s against 284 s at `fast()`; README,
    /// "Fog"). Default false: the solver's tables and reads are then the twins of the GPU's.
    pub cubic_nu_reads: bool,
    /// Whether the solver reads its scattering tables cubically between `mu` rows, within
    /// each half of the axis ([`ScatteringAxes::mu_interpolation_cubic`]), rather than
    /// linearly, as the GPU does: in a fog's aureole what twice the `mu` texels do (the fog
    /// preset's zenith from the ground, 30° from the sun, +1.3 points cubically, +1.2 on
    /// 128 texels, all orders with 64 rows; README, "Fog"). Default false.
    pub cubic_mu_reads: bool,
    /// How the marches of multiple scattering (each order's table, and the direct
    /// evaluations along a view ray) weigh a step: [`StepRule::Trapezoid`] (the default, the
    /// GPU's twin) or [`StepRule::Exponential`], the transmittance exact within each step.
    /// In a fog each order passes the trapezoid's brightness on (`Δτ² / 12` a step: at
    /// `fast()`'s 0.1, about 1% in the sum of all orders, README "Fog").
    pub multiple_scattering_step_rule: StepRule,
    /// Whether the tables' `nu` axis, where it spans each `(mu, mu_s)`'s range (a fog's,
    /// [`ScatteringAxes::nu_axis_in_range`]), is uniform in the view's azimuth from the sun's
    /// rather than in its cosine, as the GPU's is ([`ScatteringAxes::nu_axis_uniform_in_azimuth`]):
    /// the density integrates the light over the azimuth, and a linear read uniform in it
    /// makes that integral the trapezoid rule of a periodic function, without the bias of a
    /// linear read of the aureole between texels 44° apart. Default false.
    pub nu_axis_uniform_in_azimuth: bool,
    /// Whether the solver reads its scattering tables cubically between altitude planes
    /// ([`ScatteringAxes::altitude_interpolation_cubic`]) rather than between the two around
    /// a read, as the GPU does: in a fog, read between two planes, 64 → 96 rows moved the
    /// views by 0.5..1.2 points; read cubically by 0.3 at most (README, "Fog"). Default false.
    pub cubic_altitude_reads: bool,
    /// Whether the scattering density on the tables' lowest altitude plane (the ground,
    /// gathered 1/100 texel up, where the ground rays' axis is degenerate) takes the rays into
    /// the ground as of zero length, as they are from the ground: no light scattered on them
    /// and the ground's reflection unattenuated. Otherwise (the GPU's twin) they read the
    /// previous order's ground rows there, which hold the light 1/100 texel up, where the
    /// rays grazing the ground are metres long in a fog and their light is spread by the
    /// read over the rows below the horizon. Default false.
    pub ground_plane_on_the_ground: bool,
    /// Orders from some order on solved on smaller tables ([`CoarseOrders`]), or `None`
    /// (every order on `multiple_scattering_size`). Default `None`.
    pub coarse_orders: Option<CoarseOrders>,
}

/// High orders of scattering solved on smaller tables: from order `from_order` on, each
/// order's incident light and multiple scattering are computed on tables of `size` (read
/// from the previous order's tables, whatever their size) and resampled onto
/// [`ReferenceSettings::multiple_scattering_size`] to be summed
/// ([`OrdersSolver::add_order`]). A thick medium such as a fog needs tens of orders, and
/// each coarse order costs what its texels do; but a forward phase turns the light little an
/// order, so a fog's high orders keep much of their dependence on the azimuth: the fog
/// preset at [`ReferenceSettings::thin_layer`] with orders 8+ on 4 `nu` texels took 0.56x
/// the time and its horizons came out 0.5..0.6 points brighter against the path tracer
/// (README, "Fog"). A trade for whoever wants it; no preset takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoarseOrders {
    /// The first order solved coarsely (2 or more; single scattering is order 1).
    pub from_order: usize,
    /// The size of the coarse orders' tables.
    pub size: ScatteringTableSize,
}

impl Default for ReferenceSettings {
    fn default() -> Self {
        Self {
            transmittance_size: TransmittanceTableSize::default(),
            irradiance_size: IrradianceTableSize::default(),
            scattering_size: ScatteringTableSize::default(),
            multiple_scattering_size: ScatteringTableSize::default(),
            transmittance_march: MarchSettings::steps(500),
            single_scattering_march: MarchSettings::steps(50),
            multiple_scattering_march: MarchSettings::steps(50),
            density_directions: [16, 32],
            irradiance_directions: [16, 64],
            direct_march: MarchSettings { min_steps: 400, max_step_optical_depth: 0.02 },
            epsilon: 1e-3,
            max_orders: 100,
            extrapolate_tail: true,
            sun_zenith_band_deg: None,
            sun_band_extra_columns: 1,
            cubic_nu_reads: false,
            cubic_mu_reads: false,
            multiple_scattering_step_rule: StepRule::Trapezoid,
            nu_axis_uniform_in_azimuth: false,
            cubic_altitude_reads: false,
            ground_plane_on_the_ground: false,
            coarse_orders: None,
        }
    }
}

impl ReferenceSettings {
    /// The smallest tables that still resolve the geometry (scattering 8 x 16 x 8 x 4,
    /// orders 2+ 8 x 16 x 4 x 4, 8 x 16 directions, 3 orders at most): for stability and
    /// smoke tests, not for answers.
    pub fn coarse() -> Self {
        Self {
            transmittance_size: TransmittanceTableSize { width: 32, height: 16 },
            irradiance_size: IrradianceTableSize { width: 16, height: 8 },
            scattering_size: ScatteringTableSize { r: 8, mu: 16, mu_s: 8, nu: 4 },
            multiple_scattering_size: ScatteringTableSize { r: 8, mu: 16, mu_s: 4, nu: 4 },
            density_directions: [8, 16],
            irradiance_directions: [8, 16],
            transmittance_march: MarchSettings::steps(40),
            single_scattering_march: MarchSettings::steps(20),
            multiple_scattering_march: MarchSettings::steps(20),
            direct_march: MarchSettings::steps(40),
            max_orders: 3,
            ..Self::default()
        }
    }

    /// Smaller tables for quick answers and tests: single scattering 32 x 64 x 64 x 8,
    /// orders 2 and up 32 x 64 x 64 x 8 marched in 30 steps of at most 0.1 optically, 32 x 64
    /// density directions (graded towards the horizon), transmittance 128 x 32, irradiance
    /// 32 x 16. The `mu_s` texels matter most: Bruneton's `mu_s` axis puts most of them near
    /// the horizon, and with 8 or 16 a noon sun is interpolated across a third of the sky
    /// (1..2% errors against the path tracer); with 32, twilight from 10 km (sun 6 deg down)
    /// was 7..10% brighter than with 128, and 64 agrees with the path tracer there. 32 `mu`
    /// texels for orders 2+ were 1.7% low at 440 nm looking 30 deg down from 10 km (0.9% with
    /// 64), 16 altitude texels 2.0% high 1 deg above the horizon (1.6% with 32). For the
    /// fog preset (whose axes are refined: `AtmosphereModel::scattering_axes`, and whose
    /// transmittance and scattering tables are read in their logarithm along the altitude)
    /// all orders are -0.8 / +2.3 / -0.2% from the path tracer from the ground (zenith,
    /// horizon, 30 deg up away from the sun), -0.9 / -0.5 / +0.6% from 50 m (30 deg down)
    /// (README, "Fog", and `--example fog_all_orders -- 1000`).
    pub fn fast() -> Self {
        Self {
            transmittance_size: TransmittanceTableSize { width: 128, height: 32 },
            irradiance_size: IrradianceTableSize { width: 32, height: 16 },
            scattering_size: ScatteringTableSize { r: 32, mu: 64, mu_s: 64, nu: 8 },
            multiple_scattering_size: ScatteringTableSize { r: 32, mu: 64, mu_s: 64, nu: 8 },
            density_directions: [32, 64],
            multiple_scattering_march: MarchSettings { min_steps: 30, max_step_optical_depth: 0.1 },
            transmittance_march: MarchSettings::steps(200),
            ..Self::default()
        }
    }

    /// [`ReferenceSettings::fast`] with what a layer under 1 km thick (a ground fog,
    /// `Atmosphere::has_thin_layer`) needs to converge, each measured on the fog preset
    /// against the path tracer (README, "Fog"):
    ///
    /// - 64 altitude rows read cubically between planes, in their logarithm
    ///   ([`ReferenceSettings::cubic_altitude_reads`]; read between two planes the light
    ///   that saturates up the fog's top was read low and the fog's net flux fell 2.2% across
    ///   it), and 128 transmittance rows;
    /// - the `nu` axis uniform in the azimuth ([`ReferenceSettings::nu_axis_uniform_in_azimuth`])
    ///   and read cubically between its slices and between `mu` rows;
    /// - the multiple-scattering march's steps with their transmittance exact
    ///   ([`StepRule::Exponential`]: the trapezoid's brightness is about 1% in the fog's sum);
    /// - the rays into the ground from the lowest plane of zero length
    ///   ([`ReferenceSettings::ground_plane_on_the_ground`]: the ground's horizon was 1.3%
    ///   bright, 1 m up 0.3%);
    /// - 128 irradiance texels along `mu_s`, so that a band of suns spans fewer scattering
    ///   columns (one sun: 5 of 64, against 8 with 32);
    /// - with a band of suns, no extra `mu_s` columns beyond those around its suns
    ///   ([`ReferenceSettings::sun_band_extra_columns`]: the light in a fog has come a few
    ///   hundred metres at most; the band of one sun is then 3 columns where it was 5, the
    ///   views the same to 0.01 points);
    /// - `epsilon` 5e-3 (the geometric tail stands for the rest): 23 orders, 164 s here with
    ///   the band of one sun on 5 columns (on 3, since: 88 s), where 1e-3 took 34 orders and
    ///   about 225 s, the views within 0.11 points of them.
    ///
    /// Sun 30° from the zenith, against 10 M paths a view: from the ground zenith / horizon
    /// / 30° up away from the sun +0.03 / +0.01 / +0.30%, from 50 m zenith / horizon / 30°
    /// down +0.04 / +0.22 / +0.33% (to `epsilon` 1e-3: +0.04 / -0.05 / +0.38%, +0.04 / +0.11
    /// / +0.31%; `fast()`: -0.8 / +2.3 / -0.2%, -0.9 / -0.5 / +0.6%, errors that cancel). On
    /// an atmosphere without an in-range `nu` axis (clear air) the axis is Bruneton's either
    /// way.
    pub fn thin_layer() -> Self {
        let fast = Self::fast();
        Self {
            transmittance_size: TransmittanceTableSize { height: 128, ..fast.transmittance_size },
            irradiance_size: IrradianceTableSize { width: 128, ..fast.irradiance_size },
            scattering_size: ScatteringTableSize { r: 64, ..fast.scattering_size },
            multiple_scattering_size: ScatteringTableSize { r: 64, ..fast.multiple_scattering_size },
            nu_axis_uniform_in_azimuth: true,
            cubic_nu_reads: true,
            cubic_mu_reads: true,
            cubic_altitude_reads: true,
            multiple_scattering_step_rule: StepRule::Exponential,
            ground_plane_on_the_ground: true,
            sun_band_extra_columns: 0,
            epsilon: 5e-3,
            ..fast
        }
    }
}

/// The parts of the view ray of `p` over `0..=d_end`, in order, as `(start, end, lit)`:
/// split where it enters and leaves the planet's shadow
/// ([`crate::geometry::planet_shadow_interval`]), so that the light the sun gives each part
/// is continuous and a march resolves it (a march across the shadow's edge would smear a
/// jump over a whole step).
pub fn lit_segments(radii: &Radii, p: &ScatteringParams, d_end: f64) -> Vec<(f64, f64, bool)> {
    match planet_shadow_interval(p.r, p.mu, p.mu_s, p.nu, radii.bottom_m, d_end) {
        None => vec![(0.0, d_end, true)],
        Some((a, b)) => [(0.0, a, true), (a, b, false), (b, d_end, true)].into_iter().filter(|s| s.1 > s.0).collect(),
    }
}

/// Marches the given consecutive parts `(start, end, lit)` of the view ray of `p` (from 0, in
/// order; [`lit_segments`]) for all channels of `media` (channels `first..` of `sun`), each
/// part on its own: `visit` gets each node of a lit part with its distance from the ray's
/// origin, the transmittance from the origin per channel and the transmittance towards the
/// sun (unoccluded); the transmittance over the whole ray is written to `t_end`.
#[allow(clippy::too_many_arguments)]
pub(super) fn march_segments(
    media: &[Medium],
    sun: &dyn Transmittance,
    first: usize,
    p: &ScatteringParams,
    segments: &[(f64, f64, bool)],
    settings: &MarchSettings,
    t_end: &mut [f64],
    mut visit: impl FnMut(&super::march::MultiNode, f64, &[f64], &[f64]),
) {
    let n = media.len();
    let (mut prefix, mut segment, mut from_origin, mut to_sun) =
        (vec![1.0; n], vec![1.0; n], vec![0.0; n], vec![0.0; n]);
    for &(t0, t1, lit) in segments {
        let (r0, mu0) = (radius_along_ray(p.r, p.mu, t0), mu_along_ray(p.r, p.mu, t0));
        march_all(media, r0, mu0, t1 - t0, settings, TRANSMITTANCE_CUTOFF, &mut segment, |node| {
            if lit {
                let t = t0 + node.distance_m;
                sun.to_sun_unoccluded_all(first, node.r, mu_s_along_ray(p.r, p.mu, p.mu_s, p.nu, t), &mut to_sun);
                for c in 0..n {
                    from_origin[c] = prefix[c] * node.transmittance[c];
                }
                visit(node, t, &from_origin, &to_sun);
            }
        });
        for c in 0..n {
            prefix[c] *= segment[c];
        }
    }
    t_end.copy_from_slice(&prefix);
}

/// Single scattering at `p` for channel `c`, without the phase functions:
/// `(E ∫ T T_sun β_R dy, E ∫ T T_sun β_M^s dy)`, the lit and shadowed parts of the ray
/// marched apart ([`lit_segments`]).
pub fn single_scattering(
    medium: &Medium,
    sun: &dyn Transmittance,
    c: usize,
    p: &ScatteringParams,
    settings: &MarchSettings,
) -> (f64, f64) {
    let d = distance_to_nearest_boundary(&medium.radii, p.r, p.mu, p.hits_ground);
    let segments = lit_segments(&medium.radii, p, d);
    let (sums, _) = single_scattering_sums(std::slice::from_ref(medium), sun, c, p, &segments, settings);
    (medium.solar_irradiance * sums[0], medium.solar_irradiance * sums[1])
}

/// `(∫ T T_sun β_R dy, ∫ T T_sun β_M^s dy)` per channel of `media` (channels `first..` of
/// `sun`), Rayleigh's `n` then Mie's `n`, by Simpson's rule on the lit parts of `segments`
/// of the ray of `p` ([`march_segments`]); and the transmittance over all of them. The one
/// integration behind [`single_scattering`], the single-scattering tables and the direct
/// evaluations.
fn single_scattering_sums(
    media: &[Medium],
    sun: &dyn Transmittance,
    first: usize,
    p: &ScatteringParams,
    segments: &[(f64, f64, bool)],
    march: &MarchSettings,
) -> (Vec<f64>, Vec<f64>) {
    let n = media.len();
    let mut t_end = vec![0.0; n];
    // Rayleigh and Mie integrated apart, as the tables and the GPU keep them.
    let (mut sums, mut values) = (SimpsonSums::new(2 * n), vec![0.0; 2 * n]);
    march_segments(media, sun, first, p, segments, march, &mut t_end, |node, t_ray, t, to_sun| {
        for c in 0..n {
            let k = &node.coefficients[c];
            values[c] = t[c] * to_sun[c] * k.rayleigh_scattering;
            values[n + c] = t[c] * to_sun[c] * k.mie_scattering;
        }
        sums.add(node.distance_m == 0.0, t_ray, &values);
    });
    (sums.finish(), t_end)
}

/// Direct irradiance of a horizontal surface at radius `r` from a point sun at cosine
/// `mu_s`: `E_0 = E_sun T_sun max(mu_s, 0)`, W/(m^2 nm).
pub fn direct_irradiance(medium: &Medium, transmittance: &dyn Transmittance, c: usize, r: f64, mu_s: f64) -> f64 {
    medium.solar_irradiance * transmittance.to_sun(c, r, mu_s) * mu_s.max(0.0)
}

/// The light of the previous order, as the scattering density reads it.
pub enum PreviousOrder<'a> {
    /// Single scattering tables (Rayleigh, and Mie when there are aerosols).
    SingleTables {
        /// Rayleigh single scattering without phase.
        rayleigh: &'a Table4,
        /// Mie single scattering without phase.
        mie: Option<&'a Table4>,
    },
    /// Single scattering integrated on the spot (for direct evaluations).
    SingleDirect(&'a DirectTransmittance),
    /// A multiple-scattering table of order >= 2.
    Multiple(&'a Table4),
}

/// Ground irradiance of the order before the previous one.
pub enum GroundIrradiance<'a> {
    /// Read from an irradiance table.
    Table(&'a Table2),
    /// The direct sun, integrated on the spot.
    DirectSun(&'a DirectTransmittance),
}

/// Context shared by the per-texel computations.
pub(super) struct Context<'a> {
    pub(super) media: &'a [Medium],
    pub(super) radii: Radii,
    pub(super) axes: ScatteringAxes,
    /// How the marches of multiple scattering weigh a step ([`ReferenceSettings::multiple_scattering_step_rule`]).
    pub(super) step_rule: StepRule,
}

impl Context<'_> {
    /// Single scattering with its phase functions and `E_sun`, per channel, on the lit parts
    /// of `segments` of the ray of `p` (consecutive from 0, [`march_segments`]), the sun's
    /// transmittance from `sun`; and the transmittance over all of them.
    pub(super) fn single_scattering_on(
        &self,
        p: &ScatteringParams,
        segments: &[(f64, f64, bool)],
        sun: &dyn Transmittance,
        march: &MarchSettings,
    ) -> (Vec<f64>, Vec<f64>) {
        let n = self.media.len();
        let (sums, t_end) = single_scattering_sums(self.media, sun, 0, p, segments, march);
        let single = (0..n)
            .map(|c| {
                let (pr, pm) = self.phases(c, p.nu);
                self.media[c].solar_irradiance * (sums[c] * pr + sums[n + c] * pm)
            })
            .collect();
        (single, t_end)
    }

    /// `(P_R(nu), P_M(nu))` of channel `c`, 0 for Mie without aerosols.
    pub(super) fn phases(&self, c: usize, nu: f64) -> (f64, f64) {
        (rayleigh_phase(nu), if self.media[c].has_mie() { cornette_shanks_phase(self.media[c].mie_g, nu) } else { 0.0 })
    }

    /// Radiance of `previous` at `p` for every channel into `out` (phase functions applied
    /// for single scattering), its tables' `mu_s` axis read as `sun` says (the precompute's
    /// reads [`SunAxisRead::SteepInLog`], the render's linear); `scratch` holds `n` values.
    pub(super) fn previous_radiance_all(
        &self,
        previous: &PreviousOrder,
        p: &ScatteringParams,
        direct: &MarchSettings,
        sun: SunAxisRead,
        out: &mut [f64],
        scratch: &mut [f64],
    ) {
        let n = self.media.len();
        match previous {
            PreviousOrder::SingleTables { rayleigh, mie } => {
                let (pr, pm) = self.phases(0, p.nu);
                rayleigh.lookup_all_with(&self.radii, self.axes, p, sun, out);
                out[..n].iter_mut().for_each(|o| *o *= pr);
                if let Some(m) = mie {
                    m.lookup_all_with(&self.radii, self.axes, p, sun, scratch);
                    for c in 0..n {
                        out[c] += pm * scratch[c];
                    }
                }
            }
            PreviousOrder::SingleDirect(t) => {
                for (c, o) in out[..n].iter_mut().enumerate() {
                    let (lr, lm) = single_scattering(&self.media[c], *t, c, p, direct);
                    let (pr, pm) = self.phases(c, p.nu);
                    *o = lr * pr + lm * pm;
                }
            }
            PreviousOrder::Multiple(t) => t.lookup_all_with(&self.radii, self.axes, p, sun, out),
        }
    }

    fn ground_irradiance(
        &self,
        ground: &GroundIrradiance,
        irradiance_size: IrradianceTableSize,
        c: usize,
        mu_s: f64,
    ) -> f64 {
        match ground {
            GroundIrradiance::Table(t) => {
                t.sample(irradiance_uv(&self.radii, irradiance_size, self.radii.bottom_m, mu_s), c)
            }
            GroundIrradiance::DirectSun(t) => direct_irradiance(&self.media[c], *t, c, self.radii.bottom_m, mu_s),
        }
    }

    /// The incident light `L^in(r, w)` for every direction of `set` and channel, at radius
    /// `r` with the sun at cosine `mu_s` (sun in the x-z plane). Laid out `[direction][channel]`.
    #[allow(clippy::too_many_arguments)]
    fn incident_field(
        &self,
        r: f64,
        mu_s: f64,
        set: &DensityDirections,
        previous: &PreviousOrder,
        ground: &GroundIrradiance,
        irradiance_size: IrradianceTableSize,
        direct: &MarchSettings,
    ) -> Vec<f64> {
        let dirs = &set.dirs;
        let n = self.media.len();
        let s = sun_vector(mu_s);
        let mut field = vec![0.0; dirs.len() * n];
        let mut scratch = vec![0.0; n];
        for (k, d) in dirs.iter().enumerate() {
            let w = d.direction;
            let hits_ground = ray_intersects_ground(&self.radii, r, w.z);
            let p = ScatteringParams { r, mu: w.z, mu_s, nu: w.dot(s), hits_ground };
            let out = &mut field[k * n..(k + 1) * n];
            if hits_ground && set.on_the_ground {
                // A ray into the ground from the ground is of zero length: no light scattered
                // on it (the tables' ground rows there hold the light 1/100 texel up).
                out.iter_mut().for_each(|o| *o = 0.0);
            } else {
                self.previous_radiance_all(previous, &p, direct, SunAxisRead::SteepInLog, out, &mut scratch);
            }
            if hits_ground {
                let d_ground = distance_to_bottom_boundary(&self.radii, r, w.z);
                let normal = (DVec3::Z * r + w * d_ground) / self.radii.bottom_m;
                let mu_s_ground = normal.dot(s).clamp(-1.0, 1.0);
                for (c, o) in out.iter_mut().enumerate() {
                    let t = set.ground_transmittance[k * n + c];
                    *o += t * self.media[c].ground_albedo / PI
                        * self.ground_irradiance(ground, irradiance_size, c, mu_s_ground);
                }
            }
        }
        field
    }
}

/// The march of the transmittance `T(y, y_g)` of the ground's reflection in the incident
/// light (the GPU's incident-field pass marches the same): integrated, not read as Bruneton's
/// quotient of two table values, which grazing rays make ill-conditioned (both values near
/// `e^-30` in a hazy blue from the ground, where 0.1% of either optical depth is 3% of the
/// quotient; measured, the GPU chain's ground row 3.4% off the CPU's).
pub const GROUND_RAY_MARCH: MarchSettings = MarchSettings { min_steps: 16, max_step_optical_depth: 0.05 };

/// The optical depth past which the march of [`GROUND_RAY_MARCH`] stops: the ground's
/// reflection is then attenuated by more than `e^-30`, nothing a table could hold.
pub const GROUND_RAY_TAU_STOP: f64 = 30.0;

/// The directions of the scattering-density integral at one radius, with the transmittance
/// to the ground along those that hit it (they depend on the radius only, not on the sun or
/// the order).
#[derive(Debug, Clone)]
pub(super) struct DensityDirections {
    dirs: Vec<WeightedDirection>,
    /// The directions' `x`, `y`, `z` and solid angles, each in one array: the Mie
    /// convolution's loop over them reads them contiguously (and vectorises).
    components: [Vec<f64>; 4],
    /// `[direction][channel]`: `T(y, y_g)` marched ([`GROUND_RAY_MARCH`]), 0 for sky directions.
    ground_transmittance: Vec<f64>,
    /// Whether the set stands for a point on the ground (the tables' lowest altitude plane,
    /// gathered 1/100 texel up): its rays into the ground then carry no scattered light.
    on_the_ground: bool,
}

impl DensityDirections {
    /// The horizon-graded set of `counts` at radius `r` and its ground rays' transmittance
    /// (1 with `on_the_ground`: the set stands for a point on the ground).
    fn new(media: &[Medium], r: f64, counts: [usize; 2], on_the_ground: bool) -> Self {
        let radii = media[0].radii;
        let dirs = density_directions(&radii, r, counts);
        let n = media.len();
        let mut ground_transmittance = vec![0.0; dirs.len() * n];
        for (k, d) in dirs.iter().enumerate() {
            let mu = d.direction.z;
            if on_the_ground && mu < 0.0 {
                ground_transmittance[k * n..(k + 1) * n].iter_mut().for_each(|t| *t = 1.0);
            } else if ray_intersects_ground(&radii, r, mu) {
                let length = distance_to_bottom_boundary(&radii, r, mu);
                let tau = super::transmittance::optical_depth_march(
                    media,
                    r,
                    mu,
                    length,
                    &GROUND_RAY_MARCH,
                    GROUND_RAY_TAU_STOP,
                );
                for (t, tau) in ground_transmittance[k * n..(k + 1) * n].iter_mut().zip(tau) {
                    *t = (-tau).exp();
                }
            }
        }
        let components = [
            dirs.iter().map(|d| d.direction.x).collect(),
            dirs.iter().map(|d| d.direction.y).collect(),
            dirs.iter().map(|d| d.direction.z).collect(),
            dirs.iter().map(|d| d.solid_angle_sr).collect(),
        ];
        Self { dirs, components, ground_transmittance, on_the_ground }
    }
}

/// The incident light at one `(r, mu_s)`, ready to be convolved for any view direction.
struct GatheredField<'a> {
    set: &'a DensityDirections,
    /// `[channel][direction]`: each channel's field contiguous, for the Mie convolution.
    by_channel: Vec<f64>,
    moments: ConvolutionMoments,
}

impl Context<'_> {
    /// Gathers the incident light at radius `r`, sun at `mu_s`, on the direction set `set` of
    /// that radius.
    #[allow(clippy::too_many_arguments)]
    fn gather<'a>(
        &self,
        r: f64,
        mu_s: f64,
        set: &'a DensityDirections,
        previous: &PreviousOrder,
        ground: &GroundIrradiance,
        irradiance_size: IrradianceTableSize,
        settings: &ReferenceSettings,
    ) -> GatheredField<'a> {
        let field = self.incident_field(r, mu_s, set, previous, ground, irradiance_size, &settings.direct_march);
        let n = self.media.len();
        let moments = ConvolutionMoments::new(&field, &set.dirs, n);
        let by_channel = (0..n).flat_map(|c| field.iter().skip(c).step_by(n).copied()).collect();
        GatheredField { set, by_channel, moments }
    }
}

/// The incident field reduced for convolution: Rayleigh's phase function is the quadratic
/// `3/(16π) (1 + (v·w)²)`, so `Σ_w P_R(v·w) L(w) dω` needs only the moments
/// `Σ L dω` and `Σ L w wᵀ dω` (exact for the quadrature, and independent of the number of
/// view directions); Mie's is convolved direction by direction.
struct ConvolutionMoments {
    /// Per channel: `[Σ L dω, Σ L w_i w_j dω (xx, yy, zz, xy, xz, yz)]`.
    rayleigh: Vec<[f64; 7]>,
    /// The same for `L = 1`: the quadrature's own normalisation.
    norm: [f64; 7],
}

impl ConvolutionMoments {
    fn new(field: &[f64], dirs: &[WeightedDirection], n: usize) -> Self {
        let mut rayleigh = vec![[0.0; 7]; n];
        let mut norm = [0.0; 7];
        for (k, d) in dirs.iter().enumerate() {
            let w = d.direction;
            let basis = [1.0, w.x * w.x, w.y * w.y, w.z * w.z, w.x * w.y, w.x * w.z, w.y * w.z];
            for (b, x) in norm.iter_mut().zip(basis) {
                *b += x * d.solid_angle_sr;
            }
            for (c, m) in rayleigh.iter_mut().enumerate() {
                let l = field[k * n + c] * d.solid_angle_sr;
                for (b, x) in m.iter_mut().zip(basis) {
                    *b += x * l;
                }
            }
        }
        Self { rayleigh, norm }
    }

    /// `Σ (1 + (v·w)²) f(w) dω` from the moments `m` of `f`.
    fn quadratic_form(m: &[f64; 7], v: DVec3) -> f64 {
        m[0] + v.x * v.x * m[1]
            + v.y * v.y * m[2]
            + v.z * v.z * m[3]
            + 2.0 * (v.x * v.y * m[4] + v.x * v.z * m[5] + v.y * v.z * m[6])
    }
}

impl Context<'_> {
    /// `(I_R, I_M)` per channel for view `v`: the incident field convolved with each phase
    /// function, normalised by the quadrature's own `∫ P dω`. `weights` is scratch space
    /// for the Mie phase function's weight of each direction.
    fn convolve(
        &self,
        gathered: &GatheredField,
        v: DVec3,
        out_r: &mut [f64],
        out_m: &mut [f64],
        weights: &mut Vec<f64>,
    ) {
        let GatheredField { set, by_channel, moments } = gathered;
        let n = self.media.len();
        let norm_r = ConvolutionMoments::quadratic_form(&moments.norm, v);
        for c in 0..n {
            out_r[c] = ConvolutionMoments::quadratic_form(&moments.rayleigh[c], v) / norm_r;
        }
        out_m.iter_mut().for_each(|x| *x = 0.0);
        if !self.media[0].has_mie() {
            return;
        }
        // The solver's hottest loop (2048 directions for each of 512 views per (r, mu_s) texel
        // pair at `fast()`): the phase weights first, in one pass over the direction arrays,
        // then one dot product per channel. With the channels summed inside one loop over the
        // directions an order of the Earth at `fast()` took 29..34 s here, now 17..22 s.
        let g = self.media[0].mie_g;
        let [x, y, z, solid_angle] = &set.components;
        weights.clear();
        weights.extend(
            x.iter()
                .zip(y)
                .zip(z)
                .zip(solid_angle)
                .map(|(((x, y), z), sa)| cornette_shanks_shape(g, v.x * x + v.y * y + v.z * z) * sa),
        );
        let norm_m: f64 = weights.iter().sum();
        let count = weights.len();
        for (c, o) in out_m.iter_mut().enumerate() {
            *o = sum_of_products(weights, &by_channel[c * count..(c + 1) * count]) / norm_m;
        }
    }
}

/// `Σ a_k b_k`, summed in four interleaved partial sums so that the additions pipeline.
fn sum_of_products(a: &[f64], b: &[f64]) -> f64 {
    let mut partial = [0.0; 4];
    for (ca, cb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for i in 0..4 {
            partial[i] += ca[i] * cb[i];
        }
    }
    let whole = 4 * (a.len().min(b.len()) / 4);
    let rest: f64 = a[whole..].iter().zip(&b[whole..]).map(|(x, y)| x * y).sum();
    (partial[0] + partial[1]) + (partial[2] + partial[3]) + rest
}

/// The Cornette-Shanks phase function up to its constant factor, `(1 + c²) / x^(3/2)` with
/// `x = 1 + g² - 2 g c`: what a normalised convolution needs.
fn cornette_shanks_shape(g: f64, cos: f64) -> f64 {
    let x = (1.0 + g * g - 2.0 * g * cos).max(f64::MIN_POSITIVE);
    (1.0 + cos * cos) / (x * x.sqrt())
}

/// The phase-convolved incident light `(I_R, I_M)` at `p` for every channel, evaluated
/// directly (no table of this order): the density of order `n` is `β_R I_R + β_M I_M`.
#[allow(clippy::too_many_arguments)]
pub fn phase_convolved_incident_light(
    media: &[Medium],
    axes: ScatteringAxes,
    p: &ScatteringParams,
    previous: &PreviousOrder,
    ground: &GroundIrradiance,
    irradiance_size: IrradianceTableSize,
    settings: &ReferenceSettings,
) -> (Vec<f64>, Vec<f64>) {
    let ctx = Context { media, radii: media[0].radii, axes, step_rule: StepRule::Trapezoid };
    let on_the_ground = settings.ground_plane_on_the_ground && p.r <= media[0].radii.bottom_m;
    let set = DensityDirections::new(media, p.r, settings.density_directions, on_the_ground);
    let gathered = ctx.gather(p.r, p.mu_s, &set, previous, ground, irradiance_size, settings);
    let n = media.len();
    let (mut ir, mut im) = (vec![0.0; n], vec![0.0; n]);
    ctx.convolve(&gathered, view_vector(p.mu, p.mu_s, p.nu), &mut ir, &mut im, &mut Vec::new());
    (ir, im)
}

/// The directions of the scattering-density integral at radius `r` (`counts` = `[theta,
/// phi]`), split at the horizon and graded towards it
/// ([`sphere_directions_horizon_graded`]). The GPU's density pass takes the same set, made
/// here: its rows lie within a few degrees of the horizon, where the incident light changes
/// by ~1% per 1e-4 rad, and the shader's `acos` / `sin` / `cos` (f32, on lavapipe a few
/// 1e-5 rad off) moved them enough to part the two by 7e-3 in single directions.
pub fn density_directions(radii: &Radii, r: f64, counts: [usize; 2]) -> Vec<WeightedDirection> {
    sphere_directions_horizon_graded(counts[0], counts[1], crate::geometry::horizon_mu(radii, r).acos())
}

/// Scattering density `J = β_R(r) I_R + β_M^s(r) I_M` of channel `c` at radius `r`.
pub fn scattering_density(medium: &Medium, r: f64, incident_rayleigh: f64, incident_mie: f64) -> f64 {
    let k = medium.at_radius(r);
    k.rayleigh_scattering * incident_rayleigh + k.mie_scattering * incident_mie
}

/// Every texel of a scattering table with its parameters, in table order.
pub(crate) fn texel_params(radii: &Radii, size: ScatteringTableSize, axes: ScatteringAxes) -> Vec<ScatteringParams> {
    at_texel_centres(size, |centre| scattering_texel_params(radii, size, axes, centre))
}

/// Each texel's view ray ([`scattering_texel_ray`]), in the table's order.
fn texel_rays(radii: &Radii, size: ScatteringTableSize, axes: ScatteringAxes) -> Vec<TexelRay> {
    at_texel_centres(size, |centre| scattering_texel_ray(radii, size, axes, centre))
}

/// `f` of every texel centre of a scattering table, in table order (x fastest, then y, z).
pub(crate) fn at_texel_centres<T>(size: ScatteringTableSize, f: impl Fn([f64; 3]) -> T) -> Vec<T> {
    let [w, h, d] = size.extent_3d();
    let mut out = Vec::with_capacity((w * h * d) as usize);
    for z in 0..d {
        for y in 0..h {
            for x in 0..w {
                out.push(f([x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5]));
            }
        }
    }
    out
}

/// Fills a table in parallel from a per-texel function returning every channel, on the
/// `mu_s` columns `suns` (the others then copy the band's edges, [`SunTexels::extend_edges`]).
fn fill_table4<P: Sync>(
    size: ScatteringTableSize,
    params: &[P],
    channels: usize,
    suns: SunTexels,
    f: impl Fn(&P, &mut [f64]) + Sync,
) -> Table4 {
    let mut t = Table4::zeros(size, channels);
    let width = size.extent_3d()[0] as usize;
    t.data.par_chunks_mut(channels).zip(params.par_iter()).enumerate().for_each(|(k, (out, p))| {
        if suns.contains_texel_column(size, (k % width) as u32) {
            f(p, out)
        }
    });
    suns.extend_edges(&mut t);
    t
}

/// `table` read at the texels of a table of `size` on the `mu_s` columns `suns`, in
/// parallel (the others copy the band's edges): [`super::combined::resampled_table`]'s read.
pub fn resampled_table_for_suns(
    radii: &Radii,
    axes: ScatteringAxes,
    table: &Table4,
    size: ScatteringTableSize,
    suns: SunTexels,
) -> Table4 {
    let texels = super::combined::texel_params_and_uvwz(radii, size, axes);
    fill_table4(size, &texels, table.channels, suns, |(p, uvwz), out| {
        let uvwz = super::combined::read_in(axes, size, table.size, p, *uvwz);
        table.lookup_all_at_with(axes, uvwz, SunAxisRead::SteepInLog, out);
    })
}

/// The single-scattering tables `(Rayleigh, Mie)` (Mie `None` without aerosols), all
/// channels marched together.
pub fn single_scattering_tables(
    media: &[Medium],
    transmittance: &TransmittanceTable,
    size: ScatteringTableSize,
    axes: ScatteringAxes,
    settings: &MarchSettings,
) -> (Table4, Option<Table4>) {
    single_scattering_tables_for_suns(media, transmittance, size, axes, settings, SunTexels::all(size))
}

/// [`single_scattering_tables`] on the `mu_s` columns `suns` alone (the others copy the
/// band's edges).
pub fn single_scattering_tables_for_suns(
    media: &[Medium],
    transmittance: &TransmittanceTable,
    size: ScatteringTableSize,
    axes: ScatteringAxes,
    settings: &MarchSettings,
    suns: SunTexels,
) -> (Table4, Option<Table4>) {
    let params = texel_params(&media[0].radii, size, axes);
    let n = media.len();
    let both = fill_table4(size, &params, 2 * n, suns, |p, out| {
        let d = distance_to_nearest_boundary(&media[0].radii, p.r, p.mu, p.hits_ground);
        let segments = lit_segments(&media[0].radii, p, d);
        let (sums, _) = single_scattering_sums(media, transmittance, 0, p, &segments, settings);
        for (c, m) in media.iter().enumerate() {
            out[c] = m.solar_irradiance * sums[c];
            out[n + c] = m.solar_irradiance * sums[n + c];
        }
    });
    split_channels(both, n, media[0].has_mie())
}

/// Splits a `2n`-channel table into two `n`-channel ones.
fn split_channels(both: Table4, n: usize, keep_second: bool) -> (Table4, Option<Table4>) {
    let mut a = Table4::zeros(both.size, n);
    let mut b = Table4::zeros(both.size, n);
    for (k, texel) in both.data.chunks(2 * n).enumerate() {
        a.data[k * n..(k + 1) * n].copy_from_slice(&texel[..n]);
        b.data[k * n..(k + 1) * n].copy_from_slice(&texel[n..]);
    }
    (a, keep_second.then_some(b))
}

/// The direct ground irradiance table `E_0(r, mu_s) = E_sun T_sun max(mu_s, 0)`.
pub fn direct_irradiance_table(
    media: &[Medium],
    transmittance: &dyn Transmittance,
    size: IrradianceTableSize,
) -> Table2 {
    let radii = media[0].radii;
    let mut t = Table2::zeros(size.width, size.height, media.len());
    for y in 0..size.height {
        for x in 0..size.width {
            let uv = [(x as f64 + 0.5) / size.width as f64, (y as f64 + 0.5) / size.height as f64];
            let (r, mu_s) = irradiance_r_mu_s(&radii, size, uv);
            let i = t.index(x, y);
            for (c, m) in media.iter().enumerate() {
                t.data[i + c] = direct_irradiance(m, transmittance, c, r, mu_s);
            }
        }
    }
    t
}

/// The indirect ground irradiance table `E_n(r, mu_s) = ∫_{2π} L_n(r, w) w_z dw` from the
/// light of one order.
pub fn indirect_irradiance_table(
    media: &[Medium],
    axes: ScatteringAxes,
    previous: &PreviousOrder,
    size: IrradianceTableSize,
    directions: [usize; 2],
    direct: &MarchSettings,
) -> Table2 {
    let every = (0, size.width.saturating_sub(1));
    indirect_irradiance_table_for_columns(media, axes, previous, size, directions, direct, every)
}

/// [`indirect_irradiance_table`] on the `mu_s` texel columns `first..=last` alone
/// ([`SunTexels::irradiance_columns`]); each row's other texels copy its nearest computed one.
pub fn indirect_irradiance_table_for_columns(
    media: &[Medium],
    axes: ScatteringAxes,
    previous: &PreviousOrder,
    size: IrradianceTableSize,
    directions: [usize; 2],
    direct: &MarchSettings,
    (first, last): (u32, u32),
) -> Table2 {
    let ctx = Context { media, radii: media[0].radii, axes, step_rule: StepRule::Trapezoid };
    let dirs = hemisphere_directions(directions[0], directions[1]);
    let n = media.len();
    let mut t = Table2::zeros(size.width, size.height, n);
    let width = size.width as usize;
    let (first, last) = (first as usize, (last as usize).min(width.saturating_sub(1)));
    t.data.par_chunks_mut(n).enumerate().for_each(|(k, out)| {
        if !(first..=last).contains(&(k % width)) {
            return;
        }
        let (x, y) = ((k % width) as f64, (k / width) as f64);
        let (r, mu_s) =
            irradiance_r_mu_s(&ctx.radii, size, [(x + 0.5) / size.width as f64, (y + 0.5) / size.height as f64]);
        let s = sun_vector(mu_s);
        let (mut l, mut scratch) = (vec![0.0; n], vec![0.0; n]);
        for d in &dirs {
            let w = d.direction;
            let p = ScatteringParams { r, mu: w.z, mu_s, nu: w.dot(s), hits_ground: false };
            ctx.previous_radiance_all(previous, &p, direct, SunAxisRead::SteepInLog, &mut l, &mut scratch);
            for (o, v) in out.iter_mut().zip(&l) {
                *o += v * w.z * d.solid_angle_sr;
            }
        }
    });
    for row in t.data.chunks_mut((width * n).max(1)) {
        for x in (0..first).chain(last + 1..width) {
            let from = if x < first { first } else { last };
            row.copy_within(from * n..(from + 1) * n, x * n);
        }
    }
    t
}

/// The phase-convolved incident light of the next order: one table of `2n` channels,
/// `I_R` of every wavelength then `I_M` of every wavelength (zero without aerosols), read
/// together with one mapping per sample.
#[allow(clippy::too_many_arguments)]
pub fn incident_light_tables(
    media: &[Medium],
    axes: ScatteringAxes,
    size: ScatteringTableSize,
    previous: &PreviousOrder,
    ground: &GroundIrradiance,
    irradiance_size: IrradianceTableSize,
    settings: &ReferenceSettings,
) -> Table4 {
    let sets = density_direction_sets(media, axes, size, settings);
    incident_light_tables_with(media, axes, size, previous, ground, irradiance_size, settings, &sets)
}

/// The scattering density's direction sets of each altitude plane of a table of `size` (as
/// gathered: at the first `mu` row's radius), with their ground rays' transmittance: the
/// same for every order.
pub(super) fn density_direction_sets(
    media: &[Medium],
    axes: ScatteringAxes,
    size: ScatteringTableSize,
    settings: &ReferenceSettings,
) -> Vec<DensityDirections> {
    let radii = media[0].radii;
    (0..size.r)
        .into_par_iter()
        .map(|z| {
            let p0 = scattering_texel_params(&radii, size, axes, [0.5, 0.5, z as f64 + 0.5]);
            let on_the_ground = z == 0 && settings.ground_plane_on_the_ground;
            DensityDirections::new(media, p0.r, settings.density_directions, on_the_ground)
        })
        .collect()
}

/// [`incident_light_tables`] with the direction sets of its altitude planes
/// ([`density_direction_sets`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn incident_light_tables_with(
    media: &[Medium],
    axes: ScatteringAxes,
    size: ScatteringTableSize,
    previous: &PreviousOrder,
    ground: &GroundIrradiance,
    irradiance_size: IrradianceTableSize,
    settings: &ReferenceSettings,
    sets: &[DensityDirections],
) -> Table4 {
    let ctx = Context { media, radii: media[0].radii, axes, step_rule: StepRule::Trapezoid };
    let n = media.len();
    let [w, h, _] = size.extent_3d();
    let d = size.r;
    let centre = |x: u32, y: u32, z: u32| [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5];
    // One job per (r, mu_s) texel pair: gather the incident field, convolve for each (mu, nu).
    let suns = SunTexels::of_settings(&ctx.radii, axes, size, settings);
    let jobs: Vec<(u32, u32)> = (0..d).flat_map(|z| (suns.first..=suns.last).map(move |m| (z, m))).collect();
    let results: Vec<Vec<(usize, Vec<f64>)>> = jobs
        .par_iter()
        .map(|&(z, m)| {
            let p0 = scattering_texel_params(&ctx.radii, size, axes, centre(m, 0, z));
            let set = &sets[z as usize];
            let gathered = ctx.gather(p0.r, p0.mu_s, set, previous, ground, irradiance_size, settings);
            let mut out = Vec::with_capacity((size.nu * h) as usize);
            let (mut ir, mut im) = (vec![0.0; n], vec![0.0; n]);
            let mut weights = Vec::with_capacity(set.dirs.len());
            for y in 0..h {
                for j in 0..size.nu {
                    let x = j * size.mu_s + m;
                    let p = scattering_texel_params(&ctx.radii, size, axes, centre(x, y, z));
                    ctx.convolve(&gathered, view_vector(p.mu, p.mu_s, p.nu), &mut ir, &mut im, &mut weights);
                    let index = ((z * h + y) * w + x) as usize;
                    out.push((index, ir.iter().chain(im.iter()).copied().collect()));
                }
            }
            out
        })
        .collect();
    let mut both = Table4::zeros(size, 2 * n);
    for (index, values) in results.into_iter().flatten() {
        both.data[index * 2 * n..(index + 1) * 2 * n].copy_from_slice(&values);
    }
    suns.extend_edges(&mut both);
    both
}

/// The transmittance below which the march of an order's multiple scattering stops: 1e-9,
/// where [`TRANSMITTANCE_CUTOFF`] (1e-12) stops the others; its transmittance is not kept.
/// What lies beyond is weighted by less than this, but the light of an order can grow a
/// thousandfold along a ray (from the dark bottom of a fog up into the aureole above it), so
/// the cutoff is not larger: at 1e-6 a fog's texels moved by up to 2.5e-3 (3% of them by more
/// than 1e-4), at 1e-9 by 4e-6 at most (`fast()`, 550 nm, orders 2 and 3, every texel above
/// 1e-9 of the peak). A fog's order took 0.73..0.84x the time it took with 1e-12 (two
/// rounds, alternating); clear air never reaches it. Its twin is the optical depth
/// `-ln(1e-9)` at which `atmo-gpu`'s multiple-scattering pass stops a ray, given by
/// `precompute::multiple_scattering`.
pub const MULTIPLE_SCATTERING_CUTOFF: f64 = 1e-9;

/// `∫_0^D T(x, y) J(y, v) dy` along `ray` for every channel into `out`, with `J` formed
/// from the incident-light table (`2n` channels) and the exact local coefficients.
fn gather_multiple(ctx: &Context, ray: &TexelRay, incident: &Table4, settings: &MarchSettings, out: &mut [f64]) {
    gather_multiple_over(ctx, ray, ray.length_m, incident, settings, out);
}

/// [`gather_multiple`] over the first `d` metres of the ray. The table is read at each node
/// through [`scattering_uvwz_along_ray`]: a view near the zenith or the nadir keeps its `mu`
/// row and `nu` coordinate there, which `(r_d, mu_d, mu_s_d)` would lose to roundings
/// (near the ground of a fog, whose ground half is `x = a^0.25`, 1e-9 m of `r_d - r_bottom`
/// moved a nadir view's node by 2% of a texel).
pub(super) fn gather_multiple_over(
    ctx: &Context,
    ray: &TexelRay,
    d: f64,
    incident: &Table4,
    settings: &MarchSettings,
    out: &mut [f64],
) {
    let p = &ray.params;
    let n = ctx.media.len();
    let mut light = vec![0.0; 2 * n];
    let mut t_end = vec![0.0; n];
    out[..n].iter_mut().for_each(|o| *o = 0.0);
    // The previous node's distance, transmittances and sources (the exponential rule's).
    let mut previous: Option<f64> = None;
    let mut previous_t = vec![0.0; n];
    let mut previous_j = vec![0.0; n];
    march_all(ctx.media, p.r, p.mu, d, settings, MULTIPLE_SCATTERING_CUTOFF, &mut t_end, |node| {
        let scatters = node.coefficients.iter().any(|k| k.rayleigh_scattering != 0.0 || k.mie_scattering != 0.0);
        if scatters {
            let uvwz = scattering_uvwz_along_ray(&ctx.radii, incident.size, ctx.axes, ray, node.distance_m);
            incident.lookup_all_at_with(ctx.axes, uvwz, SunAxisRead::SteepInLog, &mut light);
        }
        for c in 0..n {
            let k = &node.coefficients[c];
            let j = if scatters { k.rayleigh_scattering * light[c] + k.mie_scattering * light[n + c] } else { 0.0 };
            match ctx.step_rule {
                StepRule::Trapezoid => out[c] += node.weight_m * node.transmittance[c] * j,
                StepRule::Exponential => {
                    if let Some(d0) = previous {
                        out[c] += exponential_step(
                            node.distance_m - d0,
                            previous_t[c],
                            node.transmittance[c],
                            previous_j[c],
                            j,
                        );
                    }
                    previous_t[c] = node.transmittance[c];
                    previous_j[c] = j;
                }
            }
        }
        previous = Some(node.distance_m);
    });
}

/// `∫ T J` over one step of `h` metres between nodes of transmittances `t0`, `t1` and sources
/// `j0`, `j1` by [`StepRule::Exponential`]: `h T_0 (A(Δτ) J_0 + B(Δτ) J_1)`, `Δτ = ln(T_0 / T_1)`
/// (0 past a transmittance of 0, where the march has stopped counting).
fn exponential_step(h: f64, t0: f64, t1: f64, j0: f64, j1: f64) -> f64 {
    if t0 <= 0.0 || h <= 0.0 {
        return 0.0;
    }
    let depth = if t1 > 0.0 { (t0 / t1).ln().max(0.0) } else { f64::INFINITY };
    let (a, b) = if depth.is_finite() { exponential_step_weights(depth) } else { (0.0, 0.0) };
    h * t0 * (a * j0 + b * j1)
}

/// One order's multiple scattering `L_n = ∫_0^D T(x, y) J_n(y, v) dy` at any `(r, mu, mu_s,
/// nu)` of `p`, per channel, from that order's incident-light table (`2n` channels): what a
/// texel of [`multiple_scattering_table`] holds, evaluated off the texels (to measure the
/// table's interpolation).
pub fn multiple_scattering_at(
    media: &[Medium],
    axes: ScatteringAxes,
    p: &ScatteringParams,
    incident: &Table4,
    settings: &MarchSettings,
) -> Vec<f64> {
    let ctx = Context { media, radii: media[0].radii, axes, step_rule: StepRule::Trapezoid };
    let mut out = vec![0.0; media.len()];
    gather_multiple(&ctx, &TexelRay::from_params(&ctx.radii, axes, *p), incident, settings, &mut out);
    out
}

/// The multiple-scattering table `L_n` of one order from its incident-light tables.
pub fn multiple_scattering_table(
    media: &[Medium],
    axes: ScatteringAxes,
    size: ScatteringTableSize,
    incident: &Table4,
    settings: &MarchSettings,
) -> Table4 {
    multiple_scattering_table_for_suns(media, axes, size, incident, settings, StepRule::Trapezoid, SunTexels::all(size))
}

/// [`multiple_scattering_table`] on the `mu_s` columns `suns` alone (the others copy the
/// band's edges), its rays' steps weighed by `step_rule`.
pub fn multiple_scattering_table_for_suns(
    media: &[Medium],
    axes: ScatteringAxes,
    size: ScatteringTableSize,
    incident: &Table4,
    settings: &MarchSettings,
    step_rule: StepRule,
    suns: SunTexels,
) -> Table4 {
    let ctx = Context { media, radii: media[0].radii, axes, step_rule };
    fill_table4(size, &texel_rays(&ctx.radii, size, axes), media.len(), suns, |ray, out| {
        gather_multiple(&ctx, ray, incident, settings, out)
    })
}

/// The tables of one order `n >= 2` ([`next_order`]).
#[derive(Debug, Clone)]
pub struct OrderTables {
    /// Its phase-convolved incident light (`2n` channels, as
    /// [`ReferenceSolution::incident_light`]).
    pub incident_light: Table4,
    /// Its multiple scattering `L_n`.
    pub multiple_scattering: Table4,
    /// The ground irradiance from the previous order's light, `E_{n-1}` (what the order
    /// after this one reflects).
    pub indirect_irradiance: Table2,
}

/// One order of scattering from the previous order's light (`previous`) and the ground
/// irradiance of the order before it (`ground_irradiance`: the direct irradiance for order
/// 2), at the sizes and sample counts of `settings`: the step [`solve`] repeats.
pub fn next_order(
    media: &[Medium],
    axes: ScatteringAxes,
    previous: &PreviousOrder,
    ground_irradiance: &Table2,
    settings: &ReferenceSettings,
) -> OrderTables {
    let sets = density_direction_sets(media, axes, settings.multiple_scattering_size, settings);
    next_order_with(media, axes, previous, ground_irradiance, settings, &sets)
}

/// [`next_order`] with the direction sets of the tables' altitude planes
/// ([`density_direction_sets`], the same for every order).
fn next_order_with(
    media: &[Medium],
    axes: ScatteringAxes,
    previous: &PreviousOrder,
    ground_irradiance: &Table2,
    settings: &ReferenceSettings,
    sets: &[DensityDirections],
) -> OrderTables {
    let size = settings.multiple_scattering_size;
    let incident_light = incident_light_tables_with(
        media,
        axes,
        size,
        previous,
        &GroundIrradiance::Table(ground_irradiance),
        settings.irradiance_size,
        settings,
        sets,
    );
    let indirect_irradiance = indirect_irradiance_table_for_columns(
        media,
        axes,
        previous,
        settings.irradiance_size,
        settings.irradiance_directions,
        &settings.direct_march,
        SunTexels::irradiance_columns(settings),
    );
    let suns = SunTexels::of_settings(&media[0].radii, axes, size, settings);
    let multiple_scattering = multiple_scattering_table_for_suns(
        media,
        axes,
        size,
        &incident_light,
        &settings.multiple_scattering_march,
        settings.multiple_scattering_step_rule,
        suns,
    );
    OrderTables { incident_light, multiple_scattering, indirect_irradiance }
}

/// What the solver produced: every table, and how many orders it took.
#[derive(Debug, Clone)]
pub struct ReferenceSolution {
    /// The settings used.
    pub settings: ReferenceSettings,
    /// One medium per wavelength.
    pub media: Vec<Medium>,
    /// The atmosphere's parameters of the scattering tables' axes (`mu_s_min`, the altitude
    /// axis's ground refinement).
    pub axes: ScatteringAxes,
    /// Transmittance to the top boundary.
    pub transmittance: TransmittanceTable,
    /// Direct ground irradiance `E_0`.
    pub direct_irradiance: Table2,
    /// Indirect ground irradiance, all computed orders summed.
    pub indirect_irradiance: Table2,
    /// Rayleigh single scattering, without phase.
    pub single_rayleigh: Table4,
    /// Mie single scattering, without phase (`None` without aerosols).
    pub single_mie: Option<Table4>,
    /// Multiple scattering, orders 2 and up summed (phase included).
    pub multiple_scattering: Table4,
    /// Phase-convolved incident light, orders 2 and up summed: `2n` channels, `I_R` of each
    /// wavelength then `I_M` of each (zero without aerosols).
    pub incident_light: Table4,
    /// Orders computed, single scattering counted as 1.
    pub orders_used: usize,
    /// For each order from 2, the fraction it added to the total (the convergence test).
    pub order_fractions: Vec<f64>,
    /// Whether the last order added less than `epsilon`.
    pub converged: bool,
    /// The weight per wavelength of the geometric tail added after the last order (0 when
    /// none: not converged, or `extrapolate_tail` off).
    pub tail_weights: Vec<f64>,
}

/// The weights `q / (1 - q)` that stand for the orders after the last, per channel, from the
/// sums of the last two orders (`q = last / previous`, clamped to `[0, 0.95]`; 0 where the
/// previous order's sum is 0).
pub fn geometric_tail_weights(last: &[f64], previous: &[f64]) -> Vec<f64> {
    last.iter()
        .zip(previous)
        .map(|(&l, &p)| {
            let q = if p > 0.0 { (l / p).clamp(0.0, 0.95) } else { 0.0 };
            q / (1.0 - q)
        })
        .collect()
}

/// Runs the solver for `model`, calling `progress(order, fraction_added)` after each order:
/// orders are added until one adds less than `settings.epsilon` of the total, or
/// `settings.max_orders` are computed ([`OrdersSolver`] one order at a time).
pub fn solve(
    model: &AtmosphereModel,
    settings: &ReferenceSettings,
    mut progress: impl FnMut(usize, f64),
) -> ReferenceSolution {
    let mut solver = OrdersSolver::new(model, settings);
    progress(1, 1.0);
    solver.run(&mut progress);
    solver.solution()
}

/// The orders-of-scattering solver one order at a time: single scattering when made, then
/// an order per [`OrdersSolver::add_order`]. [`solve`] runs it to convergence; stepping it
/// gives the solutions at several stopping points of one series for the cost of the longest
/// (the orders of a solve to a smaller `epsilon` begin with those of a larger one, value for
/// value).
#[derive(Debug, Clone)]
pub struct OrdersSolver {
    settings: ReferenceSettings,
    media: Vec<Medium>,
    axes: ScatteringAxes,
    transmittance: TransmittanceTable,
    direct_irradiance: Table2,
    single_rayleigh: Table4,
    single_mie: Option<Table4>,
    /// The total per channel (single scattering with its phases, read on the texels of the
    /// orders' tables, then every order added): the convergence test's denominator.
    total: Vec<f64>,
    /// The `mu_s` columns of the orders' tables that are solved (and summed in `total`).
    suns: SunTexels,
    /// Orders 2 and up summed so far.
    indirect_irradiance: Table2,
    multiple_scattering: Table4,
    incident_light: Table4,
    /// The last order's tables: their `indirect_irradiance` (`E_{n-1}`) is what the next
    /// order reflects. `None`: only single scattering so far, the direct irradiance next.
    last: Option<OrderTables>,
    /// The scattering density's direction sets of the orders' altitude planes, and the table
    /// size they were made for ([`density_direction_sets`]).
    density_sets: Option<(ScatteringTableSize, Vec<DensityDirections>)>,
    /// A coarse last order's multiple scattering and incident light resampled onto the
    /// summed tables' texels ([`CoarseOrders`]); `None` when it was solved on them.
    last_resampled: Option<[Table4; 2]>,
    order_fractions: Vec<f64>,
    /// The last two orders' sums per channel, for the geometric tail.
    last_added: Option<Vec<f64>>,
    previous_added: Option<Vec<f64>>,
}

impl OrdersSolver {
    /// Transmittance, direct irradiance and single scattering of `model` at the sizes and
    /// sample counts of `settings` (whose `epsilon`, `max_orders` and `extrapolate_tail` are
    /// the stopping rule of [`OrdersSolver::run`] and [`OrdersSolver::solution`]).
    pub fn new(model: &AtmosphereModel, settings: &ReferenceSettings) -> Self {
        let media = Medium::from_model(model);
        let n = media.len();
        let axes = ScatteringAxes {
            nu_interpolation_cubic: settings.cubic_nu_reads,
            mu_interpolation_cubic: settings.cubic_mu_reads,
            nu_axis_uniform_in_azimuth: settings.nu_axis_uniform_in_azimuth,
            altitude_interpolation_cubic: settings.cubic_altitude_reads,
            ..model.scattering_axes()
        };
        let size = settings.multiple_scattering_size;
        let transmittance = TransmittanceTable::compute(
            &media,
            settings.transmittance_size,
            model.altitude_ground_refinement,
            &settings.transmittance_march,
        )
        .interpolated_in_optical_depth(model.transmittance_in_optical_depth);
        let direct_irradiance = direct_irradiance_table(&media, &transmittance, settings.irradiance_size);
        let single_suns = SunTexels::of_settings(&model.radii, axes, settings.scattering_size, settings);
        let (single_rayleigh, single_mie) = single_scattering_tables_for_suns(
            &media,
            &transmittance,
            settings.scattering_size,
            axes,
            &settings.single_scattering_march,
            single_suns,
        );
        let suns = SunTexels::of_settings(&model.radii, axes, size, settings);
        // The total, for the convergence test: single scattering with its phase functions,
        // read on the texels of the tables the orders are summed on.
        let mut total = vec![0.0; n];
        {
            let ctx = Context { media: &media, radii: model.radii, axes, step_rule: StepRule::Trapezoid };
            let single = PreviousOrder::SingleTables { rayleigh: &single_rayleigh, mie: single_mie.as_ref() };
            let (mut l, mut scratch) = (vec![0.0; n], vec![0.0; n]);
            let width = size.extent_3d()[0] as usize;
            for (k, p) in texel_params(&model.radii, size, axes).iter().enumerate() {
                if !suns.contains_texel_column(size, (k % width) as u32) {
                    continue;
                }
                ctx.previous_radiance_all(
                    &single,
                    p,
                    &settings.direct_march,
                    SunAxisRead::SteepInLog,
                    &mut l,
                    &mut scratch,
                );
                for (t, v) in total.iter_mut().zip(&l) {
                    *t += v;
                }
            }
        }
        OrdersSolver {
            settings: *settings,
            indirect_irradiance: Table2::zeros(settings.irradiance_size.width, settings.irradiance_size.height, n),
            multiple_scattering: Table4::zeros(size, n),
            incident_light: Table4::zeros(size, 2 * n),
            last: None,
            last_resampled: None,
            density_sets: None,
            order_fractions: Vec::new(),
            last_added: None,
            previous_added: None,
            media,
            axes,
            transmittance,
            direct_irradiance,
            single_rayleigh,
            single_mie,
            total,
            suns,
        }
    }

    /// Orders computed so far, single scattering counted as 1.
    pub fn orders_used(&self) -> usize {
        1 + self.order_fractions.len()
    }

    /// Whether the last order added less than `epsilon` of the total (false before order 2).
    pub fn converged(&self) -> bool {
        self.order_fractions.last().is_some_and(|&f| f < self.settings.epsilon)
    }

    /// A new stopping rule for what follows: [`OrdersSolver::run`] goes on to `epsilon` or
    /// `max_orders`, [`OrdersSolver::solution`] adds the geometric tail or not. The tables'
    /// sizes and sample counts stay those the solver was made with.
    pub fn set_stopping_rule(&mut self, epsilon: f64, max_orders: usize, extrapolate_tail: bool) {
        self.settings = ReferenceSettings { epsilon, max_orders, extrapolate_tail, ..self.settings };
    }

    /// Computes the next order and adds it to the sums; returns the fraction it added to the
    /// total (its largest over the channels).
    pub fn add_order(&mut self) -> f64 {
        let n = self.media.len();
        let previous = match &self.last {
            None => PreviousOrder::SingleTables { rayleigh: &self.single_rayleigh, mie: self.single_mie.as_ref() },
            Some(t) => PreviousOrder::Multiple(&t.multiple_scattering),
        };
        let ground_irradiance = self.last.as_ref().map_or(&self.direct_irradiance, |t| &t.indirect_irradiance);
        let settings = match self.settings.coarse_orders {
            Some(coarse) if self.orders_used() + 1 >= coarse.from_order.max(2) => {
                ReferenceSettings { multiple_scattering_size: coarse.size, ..self.settings }
            }
            _ => self.settings,
        };
        // The direction sets depend on the table size alone (the radius of each plane's first
        // texel, nudged off the ground by the `mu` axis's halves): made once a size.
        let size = settings.multiple_scattering_size;
        if self.density_sets.as_ref().is_none_or(|(made_for, _)| *made_for != size) {
            self.density_sets = Some((size, density_direction_sets(&self.media, self.axes, size, &settings)));
        }
        let sets = &self.density_sets.as_ref().expect("made above").1;
        let order = next_order_with(&self.media, self.axes, &previous, ground_irradiance, &settings, sets);
        // A coarse order's tables on the summed tables' texels.
        self.last_resampled = (order.multiple_scattering.size != self.multiple_scattering.size).then(|| {
            let radii = self.media[0].radii;
            let size = self.multiple_scattering.size;
            [&order.multiple_scattering, &order.incident_light]
                .map(|t| resampled_table_for_suns(&radii, self.axes, t, size, self.suns))
        });
        let [multiple, incident] = match &self.last_resampled {
            Some([m, i]) => [m, i],
            None => [&order.multiple_scattering, &order.incident_light],
        };
        self.indirect_irradiance.add(&order.indirect_irradiance);
        self.multiple_scattering.add(multiple);
        self.incident_light.add(incident);
        let added = self.suns.channel_sums(multiple);
        let mut fraction: f64 = 0.0;
        for c in 0..n {
            self.total[c] += added[c];
            if self.total[c] > 0.0 {
                fraction = fraction.max(added[c] / self.total[c]);
            }
        }
        self.previous_added = self.last_added.replace(added);
        self.order_fractions.push(fraction);
        self.last = Some(order);
        fraction
    }

    /// Adds orders until one adds less than `epsilon` (already so: none) or `max_orders`
    /// are computed, calling `progress(order, fraction_added)` after each; returns
    /// [`OrdersSolver::converged`].
    pub fn run(&mut self, mut progress: impl FnMut(usize, f64)) -> bool {
        while !self.converged() && self.orders_used() < self.settings.max_orders.max(1) {
            let fraction = self.add_order();
            progress(self.orders_used(), fraction);
        }
        self.converged()
    }

    /// The solution so far: the sums of the orders computed, the ground irradiance of the
    /// last order's light added, and, when converged with `extrapolate_tail`, the geometric
    /// tail of the orders left out.
    pub fn solution(&self) -> ReferenceSolution {
        let n = self.media.len();
        let converged = self.converged();
        let (mut multiple_scattering, mut incident_light, mut indirect_irradiance) =
            (self.multiple_scattering.clone(), self.incident_light.clone(), self.indirect_irradiance.clone());
        let mut tail_weights = vec![0.0; n];
        if let Some(last) = &self.last {
            // The ground irradiance from the last order's light.
            let e = indirect_irradiance_table_for_columns(
                &self.media,
                self.axes,
                &PreviousOrder::Multiple(&last.multiple_scattering),
                self.settings.irradiance_size,
                self.settings.irradiance_directions,
                &self.settings.direct_march,
                SunTexels::irradiance_columns(&self.settings),
            );
            // The orders after the last, as a geometric series of it: the last order's
            // light counts 1 + w times.
            if let (true, true, Some(a), Some(b)) =
                (self.settings.extrapolate_tail, converged, &self.last_added, &self.previous_added)
            {
                tail_weights = geometric_tail_weights(a, b);
                let [multiple, incident] = match &self.last_resampled {
                    Some([m, i]) => [m, i],
                    None => [&last.multiple_scattering, &last.incident_light],
                };
                multiple_scattering.add_weighted(multiple, &tail_weights);
                incident_light.add_weighted(incident, &tail_weights);
            }
            indirect_irradiance.add_weighted(&e, &tail_weights.iter().map(|w| 1.0 + w).collect::<Vec<_>>());
        }
        ReferenceSolution {
            settings: self.settings,
            media: self.media.clone(),
            axes: self.axes,
            transmittance: self.transmittance.clone(),
            direct_irradiance: self.direct_irradiance.clone(),
            indirect_irradiance,
            single_rayleigh: self.single_rayleigh.clone(),
            single_mie: self.single_mie.clone(),
            multiple_scattering,
            incident_light,
            orders_used: self.orders_used(),
            order_fractions: self.order_fractions.clone(),
            converged,
            tail_weights,
        }
    }
}

impl ReferenceSolution {
    /// Whether the solution holds the sun at cosine `mu_s`: always without a band of suns,
    /// else whether its zenith angle lies in the band
    /// ([`ReferenceSettings::sun_zenith_band_deg`]; outside it the tables hold copies of the
    /// band's edge).
    pub fn solves_sun(&self, mu_s: f64) -> bool {
        match self.settings.sun_zenith_band_deg {
            None => true,
            Some([a, b]) if a.is_finite() && b.is_finite() => {
                let zenith = mu_s.clamp(-1.0, 1.0).acos().to_degrees();
                (a.min(b)..=a.max(b)).contains(&zenith)
            }
            Some(_) => true,
        }
    }

    /// The radii of the planet.
    pub fn radii(&self) -> Radii {
        self.media[0].radii
    }

    /// A direct-evaluation transmittance source with this solution's settings.
    pub fn direct_transmittance(&self) -> DirectTransmittance {
        DirectTransmittance { media: self.media.clone(), settings: self.settings.direct_march }
    }

    /// The same radiance as [`ReferenceSolution::radiance`], read from the tables alone, as
    /// a renderer does per pixel (Bruneton 2017's `GetSkyRadiance`): single scattering from
    /// its tables with the phase functions applied, orders 2+ from the multiple-scattering
    /// table, and for rays that hit the ground its reflection of the sun and sky
    /// (transmittance and irradiance from their tables). Fast, and as accurate as the tables.
    pub fn radiance_from_tables(&self, r: f64, mu: f64, mu_s: f64, nu: f64) -> Vec<f64> {
        self.radiance_from_tables_with(r, mu, mu_s, nu, |ctx, p, l, scratch| {
            self.scattered_from_tables(ctx, p, l, scratch)
        })
    }

    /// Scattered light at `p` from the separate tables (single scattering with its phase
    /// functions, orders 2+) into `l`; `scratch` holds `n` values.
    pub(super) fn scattered_from_tables(
        &self,
        ctx: &Context,
        p: &ScatteringParams,
        l: &mut [f64],
        scratch: &mut [f64],
    ) {
        let single = PreviousOrder::SingleTables { rayleigh: &self.single_rayleigh, mie: self.single_mie.as_ref() };
        ctx.previous_radiance_all(&single, p, &self.settings.direct_march, SunAxisRead::Linear, l, scratch);
        self.multiple_scattering.lookup_all(&ctx.radii, self.axes, p, scratch);
        for (v, m) in l.iter_mut().zip(scratch.iter()) {
            *v += m;
        }
    }

    /// Scattered light at `p` from a combined table and its Mie colour table
    /// ([`super::combined`]): `P_R(nu) C_c + P_M(nu) S_M,c`, Mie rebuilt from `C_3`.
    pub(super) fn scattered_from_combined(
        &self,
        combined: &Table4,
        mie_colour: &Table4,
        ctx: &Context,
        p: &ScatteringParams,
        l: &mut [f64],
        scratch: &mut [f64],
    ) {
        let mut c = [0.0; super::combined::COMBINED_CHANNELS];
        combined.lookup_all(&ctx.radii, self.axes, p, &mut c);
        mie_colour.lookup_all(&ctx.radii, self.axes, p, scratch);
        let mut mie = vec![0.0; l.len()];
        super::combined::mie_from_combined(&c, scratch, &mut mie);
        let (pr, pm) = ctx.phases(0, p.nu);
        for (i, v) in l.iter_mut().enumerate().take(3) {
            *v = pr * c[i] + pm * mie[i];
        }
    }

    /// [`ReferenceSolution::radiance_from_tables`] with the scattered light read from a
    /// combined table and its Mie colour table ([`super::combined`]):
    /// `P_R(nu) C_c + P_M(nu) S_M,c` with Mie rebuilt from `C_3`. The twin of the GPU
    /// renderer's combined layout.
    pub fn radiance_from_combined_table(
        &self,
        combined: &Table4,
        mie_colour: &Table4,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
    ) -> Vec<f64> {
        self.radiance_from_tables_with(r, mu, mu_s, nu, |ctx, p, l, scratch| {
            self.scattered_from_combined(combined, mie_colour, ctx, p, l, scratch)
        })
    }

    /// The radiance from tables with the scattered light of `scattered(ctx, p, out, scratch)`
    /// (`n` values each) and the ground's reflection added for rays that hit it.
    fn radiance_from_tables_with(
        &self,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
        scattered: impl Fn(&Context, &ScatteringParams, &mut [f64], &mut [f64]),
    ) -> Vec<f64> {
        let n = self.media.len();
        let radii = self.radii();
        let Some((r, mu, mu_s, _)) = move_to_atmosphere_entry(&radii, r.max(radii.bottom_m), mu, mu_s, nu) else {
            return vec![0.0; n];
        };
        let (lo, hi) = nu_range(mu, mu_s);
        let nu = nu.clamp(lo, hi);
        let hits_ground = ray_intersects_ground(&radii, r, mu);
        let p = ScatteringParams { r, mu, mu_s, nu, hits_ground };
        let ctx = Context {
            media: &self.media,
            radii,
            axes: self.axes,
            step_rule: self.settings.multiple_scattering_step_rule,
        };
        let (mut l, mut scratch) = (vec![0.0; n], vec![0.0; n]);
        scattered(&ctx, &p, &mut l, &mut scratch);
        if hits_ground {
            let d = distance_to_bottom_boundary(&radii, r, mu);
            let normal = (DVec3::new(0.0, 0.0, r) + view_vector(mu, mu_s, nu) * d).normalize();
            let mu_s_ground = normal.dot(sun_vector(mu_s)).clamp(-1.0, 1.0);
            let uv = irradiance_uv(&radii, self.settings.irradiance_size, radii.bottom_m, mu_s_ground);
            for (c, v) in l.iter_mut().enumerate() {
                let t = self.transmittance.between(c, r, mu, d, true);
                let e = self.direct_irradiance.sample(uv, c) + self.indirect_irradiance.sample(uv, c);
                *v += t * self.media[c].ground_albedo / PI * e;
            }
        }
        l
    }

    /// Scattered radiance reaching an observer at radius `r` (anywhere, space included)
    /// looking along `mu` with the sun at `mu_s` and `nu`, W/(m^2 sr nm), one value per
    /// wavelength: all orders of scattering and ground reflection, without the unscattered sun.
    ///
    /// Single scattering and transmittance are integrated directly on the view ray; orders
    /// 2 and up come from the incident-light tables; the ground seen along the ray reflects
    /// the direct sun (integrated directly) and the sky (from the irradiance table).
    pub fn radiance(&self, r: f64, mu: f64, mu_s: f64, nu: f64) -> Vec<f64> {
        let n = self.media.len();
        let radii = self.radii();
        let r = r.max(radii.bottom_m);
        let Some((r, mu, mu_s, _)) = move_to_atmosphere_entry(&radii, r, mu, mu_s, nu) else {
            return vec![0.0; n];
        };
        let (lo, hi) = nu_range(mu, mu_s);
        let nu = nu.clamp(lo, hi);
        let hits_ground = ray_intersects_ground(&radii, r, mu);
        let p = ScatteringParams { r, mu, mu_s, nu, hits_ground };
        let ctx = Context {
            media: &self.media,
            radii,
            axes: self.axes,
            step_rule: self.settings.multiple_scattering_step_rule,
        };
        let direct = self.direct_transmittance();
        let d = distance_to_nearest_boundary(&radii, r, mu, hits_ground);
        let mut multiple = vec![0.0; n];
        gather_multiple(
            &ctx,
            &TexelRay::from_params(&radii, self.axes, p),
            &self.incident_light,
            &self.settings.direct_march,
            &mut multiple,
        );
        // Single scattering, the lit and shadowed parts of the ray marched apart.
        let segments = lit_segments(&radii, &p, d);
        let (single, t_ends) = ctx.single_scattering_on(&p, &segments, &direct, &self.settings.direct_march);
        (0..n)
            .map(|c| {
                let medium = &self.media[c];
                let t_end = t_ends[c];
                let mut l = single[c] + multiple[c];
                if hits_ground {
                    let normal = (DVec3::new(0.0, 0.0, r) + view_vector(mu, mu_s, nu) * d).normalize();
                    let mu_s_ground = normal.dot(sun_vector(mu_s)).clamp(-1.0, 1.0);
                    let e_sun = direct_irradiance(medium, &direct, c, radii.bottom_m, mu_s_ground);
                    let uv = irradiance_uv(&radii, self.settings.irradiance_size, radii.bottom_m, mu_s_ground);
                    let e_sky = self.indirect_irradiance.sample(uv, c);
                    l += t_end * medium.ground_albedo / PI * (e_sun + e_sky);
                }
                l
            })
            .collect()
    }
}

mod sun_texels;
pub use sun_texels::{OBSERVER_SUN_BAND_MARGIN_DEG, SunTexels, observer_sun_band_deg};

#[cfg(test)]
mod tests;
