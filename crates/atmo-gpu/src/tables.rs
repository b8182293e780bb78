//! The whole precompute: every table of the Bruneton method for one atmosphere, orders of
//! scattering added until they converge, with the time of every pass and the size of every
//! table.

use crate::context::{GpuContext, GpuError};
use crate::precompute::{self, GpuTable, Precision, PreviousOrder};
use crate::uniforms::{AtmosphereUniform, CHANNELS};
use atmo_core::AtmosphereModel;
use atmo_core::colour::{SpectralShape, SpectralToColour};
use atmo_core::parameterisation::{
    IrradianceTableSize, ScatteringTableSize, TransmittanceTableSize, scattering_texel_params,
};
use atmo_core::phase::{cornette_shanks_phase, rayleigh_phase};
use atmo_core::reference::table::SunAxisRead;
use atmo_core::spectrum::RGB_WAVELENGTHS_NM;
use std::time::Instant;

/// Table sizes, sample counts and the convergence test of the GPU precompute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrecomputeSettings {
    /// Transmittance table. Default 256 x 64.
    pub transmittance_size: TransmittanceTableSize,
    /// Irradiance tables. Default 64 x 16.
    pub irradiance_size: IrradianceTableSize,
    /// Single-scattering tables (also the size of the combined table the renderer reads).
    /// Default 16 x 128 x 64 x 8: twilight needs the sun's texels more than the altitude's.
    /// Against Bruneton's 32 x 128 x 32 x 8 (the same texel count, memory and time), single
    /// scattering read from the table at -6 deg went from 10.4% to 2.4% RMS off the ray
    /// integrated on the spot (from the ground), by day within 0.1..0.6% either way;
    /// 64 `mu` texels lost the limb from 1000 km (1.4% at a 2 km tangent, 0.5% with 128).
    pub scattering_size: ScatteringTableSize,
    /// Tables of orders 2 and up (density, multiple scattering): smoother than single
    /// scattering, they need fewer texels. Default 16 x 64 x 64 x 4: twilight needs the
    /// `mu_s` texels (with 32 of them, single scattering marched per ray, the sky was 4.6% off
    /// the reference at -6 deg; 16 x 64 x 64 x 4, the same texel count and time, within 2.6%
    /// in the combined table), and Earth's orders 2+ vary little with `nu`. A fog's do (they
    /// keep an aureole round the sun): [`PrecomputeSettings::for_model`] gives an atmosphere
    /// with a thin aerosol layer as many `nu` texels as single scattering (when this default
    /// went from 8 `nu` texels to 4, with other layout changes, the fog preset went from 12%
    /// to 63% RMS off the reference, sun 30 deg; the `nu` texels the likely cause, not
    /// measured apart: README). Before: 32 x 64 x 16 x 8 (-6 deg 27.5%),
    /// 16 x 64 x 32 x 8 (11.8%); 32 x 32 x 32 x 8 was 1.2..1.4% off from 1000 km, where the
    /// view's `mu` matters.
    pub multiple_scattering_size: ScatteringTableSize,
    /// Directions `[theta, phi]` of the scattering density's sphere integral, split at the
    /// horizon and graded towards it (the CPU reference's
    /// `quadrature::sphere_directions_horizon_graded`). Default 16 x 32. The light reaching a
    /// point peaks within a few degrees of its horizon: uniform rows of 11 deg smeared it (the
    /// sky 1% dark at 10 km against the reference); graded, 16 x 32 is within 0.13% of
    /// 64 x 128 there (measured on the CPU reference's density, Earth).
    pub density_directions: [u32; 2],
    /// Directions `[theta, phi]` of the irradiance's hemisphere integral. Default 16 x 32.
    pub irradiance_directions: [u32; 2],
    /// Least steps of a single-scattering ray. Default 50, summed by Simpson's rule
    /// (`atmo_core::reference::march::SimpsonSums`): with the trapezoid rule, Mie's 1.2 km
    /// scale height in 50 steps of 1.2 km left single scattering towards the zenith at noon
    /// 1.7% bright (0.4% with 100 steps); with Simpson's 0.1% (measured on the CPU
    /// reference's table against the ray integrated on the spot).
    pub single_scattering_steps: u32,
    /// Largest optical depth of a single-scattering step. Default 0.05.
    pub single_scattering_max_step_optical_depth: f32,
    /// Least steps of a multiple-scattering ray. Default 30 (the light of orders 2+ varies
    /// smoothly along a ray: against 50 steps and 0.05 the sky moved by 0.05% RMS, measured,
    /// and the pass takes ~40% less time).
    pub multiple_scattering_steps: u32,
    /// Largest optical depth of a multiple-scattering step. Default 0.1.
    pub max_step_optical_depth: f32,
    /// Stop when an order adds less than this fraction of the total. Default 8e-2: with the
    /// geometric tail ([`PrecomputeSettings::extrapolate_tail`]) the orders left out are
    /// extrapolated; in clear air the fractions fall by about 3x an order (Earth: orders 2,
    /// 3, 4 add 23%, 7.3%, 2.5%), so Earth stops after 3 orders and the tail stands for the
    /// rest. Against 3e-2 (4 orders), measured by `lut_vs_reference` against the CPU
    /// reference: its 87 normalised RMS figures 0.03 points worse on average, at most 0.25
    /// (0.41 -> 0.66% from the ground at sun -3 deg, single scattering marched), every one
    /// within the bounds; the precompute 0.84x the time (lavapipe). Hazier air
    /// (hazy, polluted, whose 3rd order adds 8..10%) gets a 4th. Without the tail the orders
    /// left out add about half of `epsilon` in clear air and 4 times `epsilon` in fog
    /// (fractions falling by 1.25x): use 1e-2 or less.
    pub epsilon: f64,
    /// Most orders (single scattering is order 1). Default 32.
    pub max_orders: usize,
    /// When the orders converge, add the rest of the series as a geometric tail of the last
    /// order (the CPU reference's rule, `reference::solver::geometric_tail_weights`: the
    /// ratio `q` of the last two orders' sums per wavelength, the last order then counting
    /// `1 + q / (1 - q)` times in the multiple scattering and the indirect irradiance).
    /// Default true.
    pub extrapolate_tail: bool,
    /// How the scattering tables the renderer reads are laid out. Default
    /// [`ScatteringLayout::Combined`].
    pub layout: ScatteringLayout,
    /// Precision of the combined table. Default [`Precision::F16`]: its values stay within
    /// f16's normal range once scaled (see [`AtmosphereTables::combined_scale`]) and its
    /// rounding (<= 4.9e-4) is below the tables' 1e-3 accuracy; a renderer filters it in
    /// hardware on any adapter. The other tables are always f32: transmittance spans
    /// exp(-30)..1 and is divided by itself (`T(a) / T(b)` between two points), where f16's
    /// rounding and range give visible artefacts; the irradiance tables take 16 KB; the
    /// precompute's own tables (single scattering, density, orders) feed later orders.
    pub combined_precision: Precision,
    /// The combined layout's Mie colour table: single Mie scattering resampled at this size
    /// (Mie's colour is smooth). Default 16 x 64 x 32 x 4 (1 MB in f16).
    pub mie_colour_size: ScatteringTableSize,
    /// Keep the single-scattering tables after a combined precompute, so that a later
    /// change of only the albedo or the Mie phase skips the single-scattering pass
    /// ([`update`]), for 16 MB (8 MB without aerosols) more GPU memory. Default false.
    pub keep_single_scattering: bool,
    /// What the tables' channels hold. Default [`WavelengthMode::Rgb`].
    pub wavelength_mode: WavelengthMode,
}

/// What the tables' channels hold: radiance at a few wavelengths (fast), or colour summed over
/// many (accurate).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WavelengthMode {
    /// Spectral radiance (W/(m^2 sr nm)) at the model's first wavelengths, at most 4, one a
    /// channel: one precompute. Colour comes after rendering, from 3 wavelengths by
    /// [`TableColour`]'s approximation (the spectrum between them taken as the sun's times
    /// `λ^-4`), which misses narrow features such as ozone's Chappuis band (twilight skies
    /// come out too violet).
    Rgb,
    /// Every wavelength of the model (e.g. 15 over 360..830 nm,
    /// `atmo_core::spectrum::spectral_wavelengths`), precomputed in groups of 4 and summed
    /// into linear sRGB through the CIE 1931 colour matching functions (Bruneton 2017's
    /// precomputed luminance): the scattering and irradiance tables hold linear sRGB
    /// (cd/m^2; lux for irradiance), exact for the sampled spectrum. One precompute per group
    /// (15 wavelengths: 4), the same GPU memory. The transmittance table and the render
    /// module's marches use the 3 wavelengths 680, 550 and 440 nm for the red, green and
    /// blue channels, and the sun's irradiance in linear sRGB: the direct sun, the
    /// transmittance to a point and marched single scattering are that approximation
    /// (Bruneton's); the sky's scattered light is not.
    Spectral,
}

/// How the renderer's scattering tables are laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScatteringLayout {
    /// Three f32 tables as the precompute makes them: Rayleigh and Mie single scattering
    /// (without phase) and orders 2+ (phase included, at `multiple_scattering_size`).
    /// Exact Mie colour; 38 MB at the default sizes; three 4D reads a sample.
    Separate,
    /// One table at the single-scattering size ([`atmo_core::reference::combined`]): Rayleigh
    /// plus orders 2+ divided by the Rayleigh phase, and Mie's first channel, its other
    /// channels rebuilt from a small Mie colour table (Bruneton 2017's combined textures,
    /// without their Mie colour approximation). 9.7 MB at the default sizes in f16; two 4D
    /// reads a sample. Needs at most 3 channels (with 4 the precompute keeps the separate
    /// layout).
    Combined,
}

impl Default for PrecomputeSettings {
    fn default() -> Self {
        Self {
            transmittance_size: TransmittanceTableSize::default(),
            irradiance_size: IrradianceTableSize::default(),
            scattering_size: ScatteringTableSize { r: 16, mu: 128, mu_s: 64, nu: 8 },
            multiple_scattering_size: ScatteringTableSize { r: 16, mu: 64, mu_s: 64, nu: 4 },
            density_directions: [16, 32],
            irradiance_directions: [16, 32],
            single_scattering_steps: 50,
            single_scattering_max_step_optical_depth: 0.05,
            multiple_scattering_steps: 30,
            max_step_optical_depth: 0.1,
            epsilon: 8e-2,
            max_orders: 32,
            extrapolate_tail: true,
            layout: ScatteringLayout::Combined,
            combined_precision: Precision::F16,
            mie_colour_size: ScatteringTableSize { r: 16, mu: 64, mu_s: 32, nu: 4 },
            keep_single_scattering: false,
            wavelength_mode: WavelengthMode::Rgb,
        }
    }
}

impl PrecomputeSettings {
    /// These settings adapted to what `model` needs. With an aerosol layer under 1 km thick
    /// (a ground fog, `Atmosphere::has_thin_layer`), at least [`THIN_LAYER_ALTITUDE_ROWS`]
    /// altitude rows in both scattering tables, [`THIN_LAYER_DENSITY_DIRECTIONS`] for the
    /// scattering density, an `epsilon` of at most [`THIN_LAYER_EPSILON`], and
    /// [`PrecomputeSettings::with_thin_layer_nu`]. Unchanged for any other atmosphere.
    ///
    /// Measured on the fog preset at 550 nm (`--example fog_vs_reference`, 81 directions from
    /// 0, 50 and 1000 m, suns 5 / 30 / 60 deg, against the CPU reference `fast()` to 33
    /// orders), normalised RMS: the default preset as it is, 16 rows, 16 x 32 directions and
    /// 3e-2 (10 orders), 3.7..7.8%, its errors partly cancelling (to 1e-2 alone, 17 orders:
    /// 3.2..10.2%, 6..9% dark); adapted, 0.4..1.8% (25 orders, 502 s on lavapipe; with an
    /// epsilon of 1e-2, 17 orders, 342 s, 0.9..3.0%). The CPU reference against the path
    /// tracer (all orders, README "Fog"): with 16 rows and 16 x 32 directions 2.7..4.9% dark from the ground, with 32 rows and
    /// 16 x 32 directions 2.7..4.8% bright, with both raised within 1%.
    pub fn for_model(self, model: &AtmosphereModel) -> Self {
        let mut s = self.with_thin_layer_nu(model);
        if model.atmosphere.has_thin_layer() {
            s.scattering_size.r = s.scattering_size.r.max(THIN_LAYER_ALTITUDE_ROWS);
            s.multiple_scattering_size.r = s.multiple_scattering_size.r.max(THIN_LAYER_ALTITUDE_ROWS);
            for (n, least) in s.density_directions.iter_mut().zip(THIN_LAYER_DENSITY_DIRECTIONS) {
                *n = (*n).max(least);
            }
            s.epsilon = s.epsilon.min(THIN_LAYER_EPSILON);
        }
        s
    }

    /// The part of [`PrecomputeSettings::for_model`] that costs little: with a thin aerosol
    /// layer, orders 2+ get as many `nu` texels as single scattering (a fog's multiple
    /// scattering keeps a bright aureole round the sun, which Earth's does not). What
    /// [`Quality::Fast`] applies, to stay fast.
    pub fn with_thin_layer_nu(self, model: &AtmosphereModel) -> Self {
        let mut s = self;
        if model.atmosphere.has_thin_layer() {
            s.multiple_scattering_size.nu = s.multiple_scattering_size.nu.max(s.scattering_size.nu);
        }
        s
    }
}

/// Least altitude rows of the scattering tables for a thin aerosol layer
/// ([`PrecomputeSettings::for_model`]): with 16 (and 16 x 32 density directions) the CPU
/// reference's fog sky was 2.7..4.9% dark from the ground against the path tracer.
pub const THIN_LAYER_ALTITUDE_ROWS: u32 = 32;

/// Least directions `[theta, phi]` of the scattering density for a thin aerosol layer: with
/// 16 x 32 (and 32 rows) the CPU reference's fog sky was 2.7..4.8% bright from the ground
/// against the path tracer.
pub const THIN_LAYER_DENSITY_DIRECTIONS: [u32; 2] = [32, 64];

/// Largest convergence `epsilon` for a thin aerosol layer: a fog's orders fall by only
/// about 1.15x each, so the geometric tail (the last order's shape weighted by r / (1 - r),
/// about 6 here) stands for much of the light. At 3e-2 it stood for the orders after the
/// 10th with 5.7..12.6% RMS error from the ground (against a run to 1e-3); at 1e-2 (17
/// orders, the tail about 6% of the light) the fog was 0.9..3.0% RMS from the reference,
/// 3.0% from the ground with the sun 5 deg up, and 2.1% where the stop fell one order
/// later; at 3e-3 (25 orders, the tail 1.7%, 1.5x the time) 0.4..1.8%.
pub const THIN_LAYER_EPSILON: f64 = 3e-3;

/// Named speed/accuracy trade-offs of [`PrecomputeSettings`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quality {
    /// Small tables (single 32 x 64 x 16 x 8, orders 2+ 16 x 32 x 32 x 4, 12 x 24 directions,
    /// epsilon 1e-2): for interactive parameter changes. (With 8 x 16 graded directions the
    /// sky band has 4 rows, the top one standing for the 35 deg around the zenith: the
    /// spectral twilight's colour was 0.11 off the path tracer at -2 deg, 0.09 with 12 x 24.)
    Fast,
    /// [`PrecomputeSettings::default`].
    Default,
    /// Finer marches (single scattering 200 steps of at most 0.02 optically, on the default's
    /// 16 x 128 x 64 x 8; orders 2+ 50 of 0.05) and orders 2+ (32 x 128 x 32 x 8 with
    /// 32 x 64 directions), epsilon 1e-4, the separate f32 layout (exact Mie colour).
    Accurate,
}

impl Quality {
    /// Parses `fast`, `default` or `accurate`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "fast" => Some(Self::Fast),
            "default" => Some(Self::Default),
            "accurate" => Some(Self::Accurate),
            _ => None,
        }
    }

    /// The settings of this preset for `model` ([`PrecomputeSettings::for_model`]; for
    /// [`Quality::Fast`] only [`PrecomputeSettings::with_thin_layer_nu`]: a fog at its small
    /// tables took 96 s on lavapipe at three wavelengths, the default's adapted 913 s at one):
    /// what a renderer should use.
    pub fn settings_for(self, model: &AtmosphereModel) -> PrecomputeSettings {
        match self {
            Quality::Fast => self.settings().with_thin_layer_nu(model),
            Quality::Default | Quality::Accurate => self.settings().for_model(model),
        }
    }

    /// The settings of this preset, for any atmosphere.
    pub fn settings(self) -> PrecomputeSettings {
        let d = PrecomputeSettings::default();
        match self {
            Quality::Fast => PrecomputeSettings {
                scattering_size: ScatteringTableSize { r: 32, mu: 64, mu_s: 16, nu: 8 },
                multiple_scattering_size: ScatteringTableSize { r: 16, mu: 32, mu_s: 32, nu: 4 },
                density_directions: [12, 24],
                irradiance_directions: [8, 16],
                epsilon: 1e-2,
                ..d
            },
            Quality::Default => d,
            Quality::Accurate => PrecomputeSettings {
                multiple_scattering_size: ScatteringTableSize::default(),
                multiple_scattering_steps: 50,
                max_step_optical_depth: 0.05,
                density_directions: [32, 64],
                irradiance_directions: [32, 64],
                single_scattering_steps: precompute::SINGLE_SCATTERING_STEPS,
                single_scattering_max_step_optical_depth: precompute::SINGLE_SCATTERING_MAX_STEP_OPTICAL_DEPTH,
                epsilon: 1e-4,
                layout: ScatteringLayout::Separate,
                ..d
            },
        }
    }
}

/// Time of one pass: wall clock, and the GPU's own time from timestamp queries where the
/// adapter has them.
#[derive(Debug, Clone, PartialEq)]
pub struct PassTiming {
    /// The pass, e.g. `"multiple scattering (order 3)"`.
    pub pass: String,
    /// Wall-clock seconds from recording the pass to the GPU having finished it (the GPU is
    /// waited for after each pass: a precompute measured this way is slower than one
    /// submitted at once by the waits, a few ms a pass).
    pub seconds: f64,
    /// Seconds the GPU spent in the pass's compute passes, from timestamp queries written at
    /// their beginning and end (`None` where the adapter has no timestamp queries, and on
    /// CPU adapters, whose compute-pass timestamps are wrong:
    /// [`GpuContext::compute_timestamp_writes`]). Less than `seconds` by the pipeline's
    /// compilation, the submission and the wait.
    pub gpu_seconds: Option<f64>,
}

/// Every table of one atmosphere, on the GPU. Cloning shares the textures.
#[derive(Debug, Clone)]
pub struct AtmosphereTables {
    /// The settings they were computed with.
    pub settings: PrecomputeSettings,
    /// The atmosphere as the shaders read it.
    pub atmosphere: AtmosphereUniform,
    /// Transmittance to the top boundary.
    pub transmittance: GpuTable,
    /// Direct ground irradiance (a point sun).
    pub direct_irradiance: GpuTable,
    /// Indirect ground irradiance, all orders summed.
    pub indirect_irradiance: GpuTable,
    /// Rayleigh single scattering, without phase: kept in the separate layout or with
    /// [`PrecomputeSettings::keep_single_scattering`].
    pub single_rayleigh: Option<GpuTable>,
    /// Mie single scattering, without phase (`None` without aerosols, or when Rayleigh's
    /// is not kept).
    pub single_mie: Option<GpuTable>,
    /// Multiple scattering, orders 2 and up summed, phase included (separate layout only).
    pub multiple_scattering: Option<GpuTable>,
    /// The combined table (combined layout only), values times `combined_scale`.
    pub combined_scattering: Option<GpuTable>,
    /// The combined table holds radiance (W/(m^2 sr nm)) times this power of two, chosen so
    /// that the largest possible value (about 6 E_sun, orders 2+ divided by the smallest
    /// Rayleigh phase) stays below f16's largest and twilight's radiance above its smallest
    /// normal value. 1 for f32.
    pub combined_scale: f32,
    /// The combined layout's Mie colour table (with aerosols): single Mie scattering at
    /// [`PrecomputeSettings::mie_colour_size`], times `combined_scale`.
    pub mie_colour: Option<GpuTable>,
    /// Orders computed, single scattering counted as 1.
    pub orders_used: usize,
    /// For each order from 2, the fraction it added to the total.
    pub order_fractions: Vec<f64>,
    /// Whether the last order added less than epsilon.
    pub converged: bool,
    /// The weight per wavelength of the geometric tail added after the last order (empty
    /// when none: not converged, or `extrapolate_tail` off).
    pub tail_weights: Vec<f64>,
    /// Time of every pass, in order.
    pub timings: Vec<PassTiming>,
    /// Wall-clock seconds of the whole computation: the passes, and the CPU's part (the
    /// convergence test's sums over the tables read back).
    pub wall_seconds: f64,
    /// The wavelengths the tables were computed at, nm: one a channel
    /// ([`WavelengthMode::Rgb`]), or all of those summed into colour
    /// ([`WavelengthMode::Spectral`]).
    pub wavelengths_nm: Vec<f64>,
    /// The spectral mode's groups of 4 wavelengths as the precompute read them (what an
    /// [`update`] compares); empty in the RGB mode.
    pub spectral_groups: Vec<AtmosphereUniform>,
}

/// How the values the tables give (and what the render module computes from them) become
/// colour: [`AtmosphereTables::colour`].
#[derive(Debug, Clone, PartialEq)]
pub enum TableColour {
    /// The channels hold spectral radiance at the map's wavelengths; with 3 wavelengths the
    /// spectrum between them is taken as the sun's times `λ^-4` (a Rayleigh sky), otherwise
    /// piecewise linear.
    Radiance(SpectralToColour),
    /// The channels hold linear sRGB already, cd/m^2 ([`WavelengthMode::Spectral`]).
    LinearSrgb,
}

impl TableColour {
    /// The map for spectral radiance at `wavelengths_nm`.
    pub fn for_wavelengths(wavelengths_nm: &[f64]) -> Self {
        Self::Radiance(SpectralToColour::for_sky(wavelengths_nm))
    }

    /// Linear sRGB (cd/m^2 scale) of a value's channels.
    pub fn srgb_linear(&self, value: &[f32]) -> [f64; 3] {
        match self {
            Self::Radiance(map) => {
                let n = map.wavelengths_nm.len().min(value.len());
                map.srgb_linear(&value[..n].iter().map(|&v| v as f64).collect::<Vec<_>>())
            }
            Self::LinearSrgb => std::array::from_fn(|c| value.get(c).map_or(0.0, |&v| v as f64)),
        }
    }

    /// Luminance in cd/m^2 of a value's channels.
    pub fn luminance_cd_m2(&self, value: &[f32]) -> f64 {
        let [r, g, b] = self.srgb_linear(value);
        0.2126 * r + 0.7152 * g + 0.0722 * b
    }
}

impl AtmosphereTables {
    /// The tables that stay on the GPU for rendering, with their names.
    pub fn tables(&self) -> Vec<(&'static str, &GpuTable)> {
        let mut v = vec![
            ("transmittance", &self.transmittance),
            ("direct irradiance", &self.direct_irradiance),
            ("indirect irradiance", &self.indirect_irradiance),
        ];
        let optional = [
            ("single scattering rayleigh", &self.single_rayleigh),
            ("single scattering mie", &self.single_mie),
            ("multiple scattering", &self.multiple_scattering),
            ("combined scattering", &self.combined_scattering),
            ("mie colour", &self.mie_colour),
        ];
        v.extend(optional.into_iter().filter_map(|(name, t)| t.as_ref().map(|t| (name, t))));
        v
    }

    /// The layout the renderer reads.
    pub fn layout(&self) -> ScatteringLayout {
        if self.combined_scattering.is_some() { ScatteringLayout::Combined } else { ScatteringLayout::Separate }
    }

    /// Bytes of GPU memory the tables take.
    pub fn byte_size(&self) -> u64 {
        self.tables().iter().map(|(_, t)| t.byte_size()).sum()
    }

    /// Seconds of all passes.
    pub fn precompute_seconds(&self) -> f64 {
        self.timings.iter().map(|t| t.seconds).sum()
    }

    /// GPU seconds of all passes from timestamp queries (`None` when a pass has none).
    pub fn gpu_seconds(&self) -> Option<f64> {
        self.timings.iter().map(|t| t.gpu_seconds).sum()
    }

    /// How the channels become colour.
    pub fn colour(&self) -> TableColour {
        match self.settings.wavelength_mode {
            WavelengthMode::Rgb => TableColour::for_wavelengths(&self.wavelengths_nm),
            WavelengthMode::Spectral => TableColour::LinearSrgb,
        }
    }
}

/// Runs `f` as one timed pass (waiting for the GPU), recording it in `timings`: its wall
/// clock, and the GPU time of the compute passes it dispatched.
fn timed<T>(
    ctx: &GpuContext,
    timings: &mut Vec<PassTiming>,
    pass: String,
    f: impl FnOnce() -> Result<T, GpuError>,
) -> Result<T, GpuError> {
    let start = Instant::now();
    ctx.start_gpu_timing();
    let value = f();
    let waited = ctx.wait();
    let seconds = start.elapsed().as_secs_f64();
    // The scope is closed whatever happened, so that no later pass is counted in it.
    let gpu_seconds = ctx.gpu_seconds()?;
    let value = value?;
    waited?;
    timings.push(PassTiming { pass, seconds, gpu_seconds });
    Ok(value)
}

/// Sums a 3D table per channel (read back).
fn channel_sums(ctx: &GpuContext, table: &GpuTable) -> Result<[f64; 4], GpuError> {
    let mut s = [0.0; 4];
    for texel in table.read(ctx)? {
        for c in 0..4 {
            s[c] += texel[c] as f64;
        }
    }
    Ok(s)
}

/// Which tables a change of the atmosphere or the settings makes stale.
///
/// | change | transmittance | direct irradiance | single scattering | orders 2+, indirect irradiance |
/// |---|---|---|---|---|
/// | nothing | kept | kept | kept | kept |
/// | ground albedo, Mie phase `g`, density directions, orders, epsilon, the geometric tail | kept | kept | kept | recomputed |
/// | anything else: wavelengths (mode), densities, aerosols, ozone, radii, the sun's irradiance, table sizes, marches | recomputed | recomputed | recomputed | recomputed |
///
/// (Single scattering is stored without its phase functions, and neither it nor the direct
/// irradiance sees the ground: only the orders that reflect off the ground or scatter the
/// light a second time depend on the albedo and the phase.) In the spectral mode
/// ([`WavelengthMode::Spectral`]) each group's own tables are summed into colour and not
/// kept: any change recomputes everything.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Invalidation {
    /// Nothing changed: no pass runs.
    Nothing,
    /// Orders 2 and up and the indirect irradiance are recomputed; the rest is kept.
    OrdersTwoAndUp,
    /// Every table is recomputed.
    Everything,
}

/// What changing from `(old, old_settings)` to `(new, new_settings)` invalidates.
pub fn invalidation(
    old: &AtmosphereUniform,
    old_settings: &PrecomputeSettings,
    new: &AtmosphereUniform,
    new_settings: &PrecomputeSettings,
) -> Invalidation {
    if old == new && old_settings == new_settings {
        return Invalidation::Nothing;
    }
    // The same first order: equal once the fields only orders 2+ read are set alike.
    let mut a = *old;
    a.ground_albedo = new.ground_albedo;
    a.radii[3] = new.radii[3];
    let first_order_settings = |s: &PrecomputeSettings| {
        (
            s.transmittance_size,
            s.irradiance_size,
            s.scattering_size,
            s.single_scattering_steps,
            s.single_scattering_max_step_optical_depth.to_bits(),
        )
    };
    if a == *new && first_order_settings(old_settings) == first_order_settings(new_settings) {
        Invalidation::OrdersTwoAndUp
    } else {
        Invalidation::Everything
    }
}

/// Computes every table for `model`'s first four wavelengths at once, calling
/// `progress(order, fraction_added)` after each order (order 1: single scattering).
/// [`PrecomputeJob`] does the same a pass at a time, for a per-frame budget.
pub fn precompute(
    ctx: &GpuContext,
    model: &AtmosphereModel,
    settings: &PrecomputeSettings,
    mut progress: impl FnMut(usize, f64),
) -> Result<AtmosphereTables, GpuError> {
    PrecomputeJob::new(model, settings).run(ctx, &mut progress)
}

/// Recomputes the tables of `previous` for a new `model` or `settings`, running only the
/// passes the change invalidates ([`invalidation`]); `previous` is left as it was, so a
/// renderer keeps drawing with it until the new tables are returned (double buffering).
pub fn update(
    ctx: &GpuContext,
    previous: &AtmosphereTables,
    model: &AtmosphereModel,
    settings: &PrecomputeSettings,
    mut progress: impl FnMut(usize, f64),
) -> Result<AtmosphereTables, GpuError> {
    PrecomputeJob::update(previous, model, settings).run(ctx, &mut progress)
}

/// Where a [`PrecomputeJob`] is: the pass its next step runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The transmittance table.
    Transmittance,
    /// The direct ground irradiance.
    DirectIrradiance,
    /// Single scattering.
    SingleScattering,
    /// The convergence test's total (on the CPU, from the single-scattering tables).
    Total,
    /// The scattering density of the current order.
    ScatteringDensity,
    /// The ground irradiance of the order before.
    IndirectIrradiance,
    /// The multiple scattering of the current order.
    MultipleScattering,
    /// Adding the order to the sums; the convergence test.
    Accumulate,
    /// The ground irradiance of the last order.
    LastIrradiance,
    /// The combined table (combined layout).
    Combine,
    /// Finished.
    Done,
}

/// The precompute as a sequence of passes, run one [`PrecomputeJob::step`] at a time or
/// within a time budget a frame ([`PrecomputeJob::advance`]), so that a renderer can spread
/// a recompute over frames and keep drawing its old tables until [`PrecomputeJob::advance`]
/// returns the new ones. A step is one pass (lavapipe: up to 3 s at the default preset; a
/// GPU: milliseconds), so a budget is met to within one pass.
#[derive(Debug)]
pub struct PrecomputeJob {
    model: AtmosphereModel,
    settings: PrecomputeSettings,
    u: AtmosphereUniform,
    stage: Stage,
    order: usize,
    timings: Vec<PassTiming>,
    busy_seconds: f64,
    transmittance: Option<GpuTable>,
    direct_irradiance: Option<GpuTable>,
    single: Option<(GpuTable, Option<GpuTable>)>,
    total: [f64; 4],
    density: Option<(GpuTable, Option<GpuTable>)>,
    /// The density pass's directions, suns and views, made at its first order.
    density_geometry: Option<precompute::DensityGeometry>,
    order_irradiance: Option<GpuTable>,
    order_multiple: Option<GpuTable>,
    previous_multiple: Option<GpuTable>,
    previous_irradiance: Option<GpuTable>,
    multiple_sum: Option<GpuTable>,
    irradiance_sum: Option<GpuTable>,
    order_fractions: Vec<f64>,
    converged: bool,
    orders_used: usize,
    /// The last two orders' sums per channel (for the geometric tail).
    last_added: Option<Vec<f64>>,
    previous_added: Option<Vec<f64>>,
    tail_weights: Vec<f64>,
    result: Option<AtmosphereTables>,
    /// The groups of wavelengths, one uniform each (one group in the RGB mode).
    groups: Vec<AtmosphereUniform>,
    /// The group being computed.
    group: usize,
    /// The spectral mode's colour sums.
    spectral: Option<Box<SpectralSums>>,
}

/// The spectral mode's state across its groups: every finished group's tables summed into
/// linear sRGB, and what the groups reported.
#[derive(Debug)]
struct SpectralSums {
    /// The uniform the render module reads: the coefficients at 680, 550 and 440 nm, the
    /// sun's irradiance in linear sRGB (lux).
    render: AtmosphereUniform,
    /// The linear sRGB weights of each of the model's wavelengths.
    weights: Vec<[f64; 3]>,
    /// Direct and indirect irradiance, Rayleigh and Mie single scattering, orders 2+.
    tables: Option<[Option<GpuTable>; 5]>,
    orders_used: usize,
    order_fractions: Vec<f64>,
    converged: bool,
    tail_weights: Vec<f64>,
}

impl SpectralSums {
    fn new(model: &AtmosphereModel) -> Self {
        let colour = SpectralToColour::new(&model.atmosphere.wavelengths_nm, SpectralShape::Linear);
        let mut render = AtmosphereUniform::from_model(&model.at_wavelengths(&RGB_WAVELENGTHS_NM), 0);
        let sun: Vec<f64> = model.channels.iter().map(|c| c.solar_irradiance_w_m2_nm).collect();
        let [r, g, b] = colour.srgb_linear(&sun);
        render.solar_irradiance = [r as f32, g as f32, b as f32, 0.0];
        let weights = colour.weights_srgb_linear();
        Self {
            render,
            weights,
            tables: None,
            orders_used: 1,
            order_fractions: Vec::new(),
            converged: true,
            tail_weights: Vec::new(),
        }
    }

    /// The matrix (by columns) taking the channels of group `group` to linear sRGB.
    fn columns(&self, group: usize) -> [[f32; 4]; 4] {
        let mut m = [[0.0f32; 4]; 4];
        for (c, w) in self.weights.iter().skip(group * CHANNELS).take(CHANNELS).enumerate() {
            m[c] = [w[0] as f32, w[1] as f32, w[2] as f32, 0.0];
        }
        m
    }
}

/// The uniforms of the groups of 4 wavelengths the precompute runs: the first 4 in the RGB
/// mode, all of them in the spectral mode.
fn wavelength_groups(model: &AtmosphereModel, mode: WavelengthMode) -> Vec<AtmosphereUniform> {
    let groups = match mode {
        WavelengthMode::Rgb => 1,
        WavelengthMode::Spectral => model.channels.len().div_ceil(CHANNELS).max(1),
    };
    (0..groups).map(|g| AtmosphereUniform::from_model(model, g * CHANNELS)).collect()
}

impl PrecomputeJob {
    /// A job computing every table of `model`: its first four wavelengths in the RGB mode,
    /// all of them in the spectral mode ([`PrecomputeSettings::wavelength_mode`]).
    pub fn new(model: &AtmosphereModel, settings: &PrecomputeSettings) -> Self {
        let groups = wavelength_groups(model, settings.wavelength_mode);
        let spectral =
            (settings.wavelength_mode == WavelengthMode::Spectral).then(|| Box::new(SpectralSums::new(model)));
        Self::for_group(model, settings, groups, 0, spectral)
    }

    /// A job at the start of group `group` of `groups`.
    fn for_group(
        model: &AtmosphereModel,
        settings: &PrecomputeSettings,
        groups: Vec<AtmosphereUniform>,
        group: usize,
        spectral: Option<Box<SpectralSums>>,
    ) -> Self {
        Self {
            model: model.clone(),
            settings: *settings,
            u: groups[group],
            groups,
            group,
            spectral,
            stage: Stage::Transmittance,
            order: 1,
            timings: Vec::new(),
            busy_seconds: 0.0,
            transmittance: None,
            direct_irradiance: None,
            single: None,
            total: [0.0; 4],
            density: None,
            density_geometry: None,
            order_irradiance: None,
            order_multiple: None,
            previous_multiple: None,
            previous_irradiance: None,
            multiple_sum: None,
            irradiance_sum: None,
            order_fractions: Vec::new(),
            converged: false,
            orders_used: 1,
            last_added: None,
            previous_added: None,
            tail_weights: Vec::new(),
            result: None,
        }
    }

    /// Starts group `group` of the spectral mode afresh, keeping the timings and the sums.
    fn start_group(&mut self, group: usize) {
        let groups = std::mem::take(&mut self.groups);
        let mut next = Self::for_group(&self.model, &self.settings, groups, group, self.spectral.take());
        next.timings = std::mem::take(&mut self.timings);
        next.busy_seconds = self.busy_seconds;
        *self = next;
    }

    /// The wavelengths of the current group, as a suffix for pass names (spectral mode).
    fn group_label(&self) -> Option<String> {
        self.spectral.as_ref()?;
        let w = &self.model.atmosphere.wavelengths_nm;
        let first = self.group * CHANNELS;
        let last = (first + CHANNELS).min(w.len()) - 1;
        Some(format!(" [{:.0}..{:.0} nm]", w[first], w[last]))
    }

    /// A job recomputing `previous` for `model` and `settings`: only the passes the change
    /// invalidates ([`invalidation`]); none when nothing changed.
    pub fn update(previous: &AtmosphereTables, model: &AtmosphereModel, settings: &PrecomputeSettings) -> Self {
        let mut job = Self::new(model, settings);
        let change = if previous.settings.wavelength_mode == WavelengthMode::Spectral || job.spectral.is_some() {
            // The groups' own tables were not kept.
            if previous.settings == *settings && previous.spectral_groups == job.groups {
                Invalidation::Nothing
            } else {
                Invalidation::Everything
            }
        } else {
            invalidation(&previous.atmosphere, &previous.settings, &job.u, settings)
        };
        match change {
            Invalidation::Nothing => {
                job.stage = Stage::Done;
                job.result = Some(AtmosphereTables { timings: Vec::new(), wall_seconds: 0.0, ..previous.clone() });
            }
            Invalidation::OrdersTwoAndUp => {
                job.transmittance = Some(previous.transmittance.clone());
                job.direct_irradiance = Some(previous.direct_irradiance.clone());
                // Single scattering again when its tables were not kept.
                job.stage = Stage::SingleScattering;
                if let Some(r) = &previous.single_rayleigh {
                    job.single = Some((r.clone(), previous.single_mie.as_ref().cloned()));
                    job.stage = Stage::Total;
                }
            }
            Invalidation::Everything => {}
        }
        job
    }

    /// The pass the next step runs.
    pub fn stage(&self) -> Stage {
        self.stage
    }

    /// The passes run so far, with their times.
    pub fn timings(&self) -> &[PassTiming] {
        &self.timings
    }

    /// Whether the tables are ready.
    pub fn is_done(&self) -> bool {
        self.stage == Stage::Done
    }

    /// Runs steps until the tables are ready.
    pub fn run(mut self, ctx: &GpuContext, progress: &mut dyn FnMut(usize, f64)) -> Result<AtmosphereTables, GpuError> {
        while !self.is_done() {
            self.step(ctx, progress)?;
        }
        Ok(self.result.take().expect("a finished job holds its tables"))
    }

    /// Runs steps until `budget` is spent (at least one step) or the tables are ready;
    /// returns them once, when ready.
    pub fn advance(
        &mut self,
        ctx: &GpuContext,
        budget: std::time::Duration,
        progress: &mut dyn FnMut(usize, f64),
    ) -> Result<Option<AtmosphereTables>, GpuError> {
        let start = Instant::now();
        loop {
            if self.is_done() {
                return Ok(self.result.take());
            }
            self.step(ctx, progress)?;
            if start.elapsed() >= budget && !self.is_done() {
                return Ok(None);
            }
        }
    }

    /// Runs the next pass (nothing once done).
    pub fn step(&mut self, ctx: &GpuContext, progress: &mut dyn FnMut(usize, f64)) -> Result<(), GpuError> {
        let start = Instant::now();
        let (before, label, stage) = (self.timings.len(), self.group_label(), self.stage);
        let result = self.run_stage(ctx, progress);
        if let (Some(label), false) = (label, stage == Stage::Combine) {
            for t in self.timings.iter_mut().skip(before) {
                t.pass.push_str(&label);
            }
        }
        self.busy_seconds += start.elapsed().as_secs_f64();
        if let (Ok(()), true, Some(r)) = (&result, self.stage == Stage::Done, &mut self.result) {
            r.wall_seconds = self.busy_seconds;
        }
        result
    }

    fn run_stage(&mut self, ctx: &GpuContext, progress: &mut dyn FnMut(usize, f64)) -> Result<(), GpuError> {
        let u = self.u;
        let settings = self.settings;
        let size = settings.multiple_scattering_size;
        let timings = &mut self.timings;
        match self.stage {
            Stage::Transmittance => {
                self.transmittance = Some(timed(ctx, timings, "transmittance".into(), || {
                    precompute::transmittance(ctx, &u, settings.transmittance_size)
                })?);
                self.stage = Stage::DirectIrradiance;
            }
            Stage::DirectIrradiance => {
                let t = self.transmittance.as_ref().expect("transmittance first");
                self.direct_irradiance = Some(timed(ctx, timings, "direct irradiance".into(), || {
                    precompute::direct_irradiance(ctx, &u, t, settings.irradiance_size)
                })?);
                self.stage = Stage::SingleScattering;
            }
            Stage::SingleScattering => {
                let t = self.transmittance.as_ref().expect("transmittance first");
                self.single = Some(timed(ctx, timings, "single scattering".into(), || {
                    precompute::single_scattering(
                        ctx,
                        &u,
                        t,
                        settings.scattering_size,
                        settings.single_scattering_steps,
                        settings.single_scattering_max_step_optical_depth,
                    )
                })?);
                progress(1, 1.0);
                self.stage = Stage::Total;
            }
            Stage::Total => {
                let (r, m) = self.single.as_ref().expect("single scattering first");
                self.total = single_scattering_total(ctx, &self.model, &settings, u.counts[3] as usize, r, m.as_ref())?;
                self.order = 2;
                self.stage = if settings.max_orders >= 2 { Stage::ScatteringDensity } else { Stage::LastIrradiance };
            }
            Stage::ScatteringDensity => {
                let order = self.order;
                let ground = self.previous_irradiance.as_ref().or(self.direct_irradiance.as_ref()).expect("irradiance");
                let previous = previous_order(&self.previous_multiple, &self.single, &settings);
                let model = &self.model;
                let geometry = self.density_geometry.get_or_insert_with(|| {
                    precompute::DensityGeometry::new(ctx, model, size, settings.density_directions)
                });
                self.density = Some(timed(ctx, timings, format!("scattering density (order {order})"), || {
                    precompute::scattering_density_with(ctx, geometry, &u, ground, previous)
                })?);
                self.stage = Stage::IndirectIrradiance;
            }
            Stage::IndirectIrradiance => {
                let order = self.order;
                let previous = previous_order(&self.previous_multiple, &self.single, &settings);
                self.order_irradiance =
                    Some(timed(ctx, timings, format!("indirect irradiance (order {})", order - 1), || {
                        precompute::indirect_irradiance(
                            ctx,
                            &u,
                            previous,
                            settings.irradiance_size,
                            settings.irradiance_directions,
                        )
                    })?);
                self.stage = Stage::MultipleScattering;
            }
            Stage::MultipleScattering => {
                let order = self.order;
                let (r, m) = self.density.as_ref().expect("density first");
                self.order_multiple =
                    Some(timed(ctx, timings, format!("multiple scattering (order {order})"), || {
                        precompute::multiple_scattering(
                            ctx,
                            &u,
                            (r, m.as_ref()),
                            size,
                            settings.multiple_scattering_steps,
                            settings.max_step_optical_depth,
                        )
                    })?);
                self.stage = Stage::Accumulate;
            }
            Stage::Accumulate => {
                let order = self.order;
                let l = self.order_multiple.take().expect("multiple scattering first");
                let e = self.order_irradiance.take().expect("irradiance first");
                let (sum_l, sum_e) = (&self.multiple_sum, &self.irradiance_sum);
                let (sum_l, sum_e) = timed(ctx, timings, format!("accumulate (order {order})"), || {
                    let sum_l = match sum_l {
                        None => l.clone(),
                        Some(s) => precompute::accumulate(ctx, &u, s, &l)?,
                    };
                    let sum_e = match sum_e {
                        None => e.clone(),
                        Some(s) => precompute::accumulate(ctx, &u, s, &e)?,
                    };
                    Ok((sum_l, sum_e))
                })?;
                let added = channel_sums(ctx, &l)?;
                let n = u.counts[3] as usize;
                self.previous_added = self.last_added.replace(added[..n].to_vec());
                let mut fraction: f64 = 0.0;
                for (c, a) in added.iter().enumerate().take(n) {
                    self.total[c] += a;
                    if self.total[c] > 0.0 {
                        fraction = fraction.max(a / self.total[c]);
                    }
                }
                self.order_fractions.push(fraction);
                self.orders_used = order;
                progress(order, fraction);
                self.multiple_sum = Some(sum_l);
                self.irradiance_sum = Some(sum_e);
                self.previous_multiple = Some(l);
                self.previous_irradiance = Some(e);
                self.density = None;
                if fraction < settings.epsilon {
                    self.converged = true;
                    self.stage = Stage::LastIrradiance;
                } else if order >= settings.max_orders {
                    self.stage = Stage::LastIrradiance;
                } else {
                    self.order += 1;
                    self.stage = Stage::ScatteringDensity;
                }
            }
            Stage::LastIrradiance => {
                if let Some(last) = &self.previous_multiple {
                    let orders_used = self.orders_used;
                    // The orders after the last, as a geometric series of it.
                    let tail = match (&self.last_added, &self.previous_added) {
                        (Some(a), Some(b)) if settings.extrapolate_tail && self.converged => {
                            atmo_core::reference::solver::geometric_tail_weights(a, b)
                        }
                        _ => Vec::new(),
                    };
                    let mut weight = [0.0f32; 4];
                    for (w, t) in weight.iter_mut().zip(&tail) {
                        *w = *t as f32;
                    }
                    let (sum_e, sum_l) = (&self.irradiance_sum, &self.multiple_sum);
                    let (total_e, total_l) =
                        timed(ctx, timings, format!("indirect irradiance (order {orders_used})"), || {
                            let e = precompute::indirect_irradiance(
                                ctx,
                                &u,
                                PreviousOrder::Multiple { table: last, size },
                                settings.irradiance_size,
                                settings.irradiance_directions,
                            )?;
                            // The last order's irradiance counts 1 + w times (w = 0 without a
                            // tail): one pass.
                            let total_e = match sum_e {
                                Some(s) => precompute::accumulate_weighted(ctx, &u, s, &e, weight.map(|w| 1.0 + w))?,
                                None if tail.is_empty() => e.clone(),
                                None => precompute::accumulate_weighted(ctx, &u, &e, &e, weight)?,
                            };
                            let total_l = match (tail.is_empty(), sum_l) {
                                (false, Some(s)) => Some(precompute::accumulate_weighted(ctx, &u, s, last, weight)?),
                                _ => None,
                            };
                            Ok((total_e, total_l))
                        })?;
                    self.irradiance_sum = Some(total_e);
                    if let Some(l) = total_l {
                        self.multiple_sum = Some(l);
                    }
                    self.tail_weights = tail;
                }
                self.stage = Stage::Combine;
            }
            Stage::Combine => {
                let mut multiple = match self.multiple_sum.take() {
                    Some(t) => t,
                    None => precompute::zeros(ctx, size.extent_3d())?,
                };
                let (mut rayleigh, mut mie) = self.single.take().expect("single scattering first");
                if self.spectral.is_some() {
                    match self.add_group_to_colour(ctx, rayleigh, mie, multiple)? {
                        None => return Ok(()),
                        Some((r, m, l)) => (rayleigh, mie, multiple) = (r, m, l),
                    }
                }
                let u = self.u;
                let timings = &mut self.timings;
                let n = u.counts[3] as usize;
                let combine = settings.layout == ScatteringLayout::Combined && n <= 3;
                let scale = combined_scale(settings.combined_precision, &u);
                let (single, multiple, combined, mie_colour) = if combine {
                    let (combined, mie_colour) = timed(ctx, timings, "combine scattering".into(), || {
                        let combined = precompute::combine_scattering(
                            ctx,
                            &u,
                            (&rayleigh, mie.as_ref()),
                            settings.scattering_size,
                            &multiple,
                            size,
                            settings.combined_precision,
                            scale,
                        )?;
                        let colour = mie
                            .as_ref()
                            .map(|m| {
                                precompute::resample_scattering(
                                    ctx,
                                    &u,
                                    m,
                                    settings.scattering_size,
                                    settings.mie_colour_size,
                                    settings.combined_precision,
                                    scale,
                                )
                            })
                            .transpose()?;
                        Ok((combined, colour))
                    })?;
                    let single = settings.keep_single_scattering.then_some((rayleigh, mie));
                    (single, None, Some(combined), mie_colour)
                } else {
                    (Some((rayleigh, mie)), Some(multiple), None, None)
                };
                let scale = if combine { scale } else { 1.0 };
                self.result = Some(self.tables(ctx, single, multiple, combined, scale, mie_colour)?);
                self.stage = Stage::Done;
            }
            Stage::Done => {}
        }
        Ok(())
    }

    /// Spectral mode: adds the finished group's tables to the colour sums. Starts the next
    /// group and returns `None`, or after the last group makes the sums the job's tables (the
    /// transmittance at 680, 550, 440 nm, the render uniform) and returns the scattering sums.
    #[allow(clippy::type_complexity)]
    fn add_group_to_colour(
        &mut self,
        ctx: &GpuContext,
        rayleigh: GpuTable,
        mie: Option<GpuTable>,
        multiple: GpuTable,
    ) -> Result<Option<(GpuTable, Option<GpuTable>, GpuTable)>, GpuError> {
        let irradiance = self.take_irradiance_sum(ctx)?;
        let direct = self.direct_irradiance.take().expect("irradiance first");
        let label = self.group_label().unwrap_or_default();
        let group = self.group;
        let n = self.u.counts[3] as usize;
        let sp = self.spectral.as_mut().expect("spectral mode");
        let columns = sp.columns(group);
        let render = sp.render;
        let parts = [Some(direct), Some(irradiance), Some(rayleigh), mie, Some(multiple)];
        let previous = sp.tables.take();
        let sums = timed(ctx, &mut self.timings, format!("to colour{label}"), || {
            let mut sums: [Option<GpuTable>; 5] = Default::default();
            for (k, part) in parts.iter().enumerate() {
                let Some(part) = part else { continue };
                let sum = match previous.as_ref().and_then(|p| p[k].as_ref()) {
                    Some(s) => s.clone(),
                    None => precompute::zeros(ctx, part.extent)?,
                };
                sums[k] = Some(precompute::accumulate_mixed(ctx, &render, &sum, part, columns)?);
            }
            Ok(sums)
        })?;
        sp.tables = Some(sums);
        sp.orders_used = sp.orders_used.max(self.orders_used);
        for (k, &f) in self.order_fractions.iter().enumerate() {
            match sp.order_fractions.get_mut(k) {
                Some(g) => *g = g.max(f),
                None => sp.order_fractions.push(f),
            }
        }
        sp.converged &= self.converged;
        let mut tail = std::mem::take(&mut self.tail_weights);
        tail.resize(n, 0.0);
        sp.tail_weights.extend(tail);
        if group + 1 < self.groups.len() {
            self.start_group(group + 1);
            return Ok(None);
        }
        // The sums become the job's tables.
        let [direct, irradiance, rayleigh, mie, multiple] = sp.tables.take().expect("summed above");
        if sp.tail_weights.iter().all(|&w| w == 0.0) {
            sp.tail_weights.clear();
        }
        (self.orders_used, self.converged) = (sp.orders_used, sp.converged);
        self.order_fractions = std::mem::take(&mut sp.order_fractions);
        self.tail_weights = std::mem::take(&mut sp.tail_weights);
        self.u = render;
        let size = self.settings.transmittance_size;
        self.transmittance = Some(timed(ctx, &mut self.timings, "transmittance (680, 550, 440 nm)".into(), || {
            precompute::transmittance(ctx, &render, size)
        })?);
        self.direct_irradiance = direct;
        self.irradiance_sum = irradiance;
        Ok(Some((rayleigh.expect("summed"), mie, multiple.expect("summed"))))
    }

    /// The indirect irradiance summed over the orders (zeros when no order past the first ran).
    fn take_irradiance_sum(&mut self, ctx: &GpuContext) -> Result<GpuTable, GpuError> {
        match self.irradiance_sum.take() {
            Some(t) => Ok(t),
            None => {
                precompute::zeros(ctx, [self.settings.irradiance_size.width, self.settings.irradiance_size.height, 1])
            }
        }
    }

    /// The finished tables (zeros for the irradiance sum when no order past the first ran).
    fn tables(
        &mut self,
        ctx: &GpuContext,
        single: Option<(GpuTable, Option<GpuTable>)>,
        multiple_scattering: Option<GpuTable>,
        combined_scattering: Option<GpuTable>,
        combined_scale: f32,
        mie_colour: Option<GpuTable>,
    ) -> Result<AtmosphereTables, GpuError> {
        let s = self.settings;
        let (single_rayleigh, single_mie) = match single {
            Some((r, m)) => (Some(r), m),
            None => (None, None),
        };
        Ok(AtmosphereTables {
            settings: s,
            atmosphere: self.u,
            transmittance: self.transmittance.take().expect("transmittance first"),
            direct_irradiance: self.direct_irradiance.take().expect("irradiance first"),
            indirect_irradiance: self.take_irradiance_sum(ctx)?,
            single_rayleigh,
            single_mie,
            multiple_scattering,
            combined_scattering,
            combined_scale,
            mie_colour,
            orders_used: self.orders_used,
            order_fractions: std::mem::take(&mut self.order_fractions),
            converged: self.converged,
            tail_weights: std::mem::take(&mut self.tail_weights),
            timings: self.timings.clone(),
            wall_seconds: 0.0,
            wavelengths_nm: match s.wavelength_mode {
                WavelengthMode::Rgb => self.model.atmosphere.wavelengths_nm.iter().copied().take(CHANNELS).collect(),
                WavelengthMode::Spectral => self.model.atmosphere.wavelengths_nm.clone(),
            },
            spectral_groups: if self.spectral.is_some() { self.groups.clone() } else { Vec::new() },
        })
    }
}

/// The combined table's scale for `precision`: 1 for f32, [`f16_scale`] for f16.
fn combined_scale(precision: Precision, u: &AtmosphereUniform) -> f32 {
    match precision {
        Precision::F32 => 1.0,
        Precision::F16 => f16_scale(u),
    }
}

/// The scale of radiance stored in f16 (the combined table, the sky-view table): the power
/// of two nearest to 1024 / E_sun (largest channel), so that values up to ~6 E_sun stay below
/// 65504 and radiance down to ~1e-7 E_sun stays normal; 1 without sunlight.
pub(crate) fn f16_scale(u: &AtmosphereUniform) -> f32 {
    let e_max = u.solar_irradiance.iter().fold(0.0f32, |a, &b| a.max(b));
    if e_max > 0.0 { 2f32.powi((1024.0 / e_max).log2().round() as i32) } else { 1.0 }
}

/// The light of the order before the current one: the last multiple-scattering order, or
/// single scattering.
fn previous_order<'a>(
    previous_multiple: &'a Option<GpuTable>,
    single: &'a Option<(GpuTable, Option<GpuTable>)>,
    settings: &PrecomputeSettings,
) -> PreviousOrder<'a> {
    match previous_multiple {
        Some(t) => PreviousOrder::Multiple { table: t, size: settings.multiple_scattering_size },
        None => {
            let (r, m) = single.as_ref().expect("single scattering first");
            PreviousOrder::Single { rayleigh: r, mie: m.as_ref(), size: settings.scattering_size }
        }
    }
}

/// The total for the convergence test: single scattering with its phase functions on the
/// texels of the tables the orders are summed on (the CPU reference's test), per channel.
fn single_scattering_total(
    ctx: &GpuContext,
    model: &AtmosphereModel,
    settings: &PrecomputeSettings,
    n: usize,
    rayleigh: &GpuTable,
    mie: Option<&GpuTable>,
) -> Result<[f64; 4], GpuError> {
    let size = settings.multiple_scattering_size;
    let rayleigh_cpu = rayleigh.to_table4(ctx, settings.scattering_size, n)?;
    let mie_cpu = mie.map(|m| m.to_table4(ctx, settings.scattering_size, n)).transpose()?;
    let mut total = [0.0f64; 4];
    let [w, h, d] = size.extent_3d();
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    for z in 0..d {
        for y in 0..h {
            for x in 0..w {
                let p = scattering_texel_params(
                    &model.radii,
                    size,
                    model.scattering_axes(),
                    [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5],
                );
                rayleigh_cpu.lookup_all_with(
                    &model.radii,
                    model.scattering_axes(),
                    &p,
                    SunAxisRead::SteepInLog,
                    &mut a,
                );
                let pr = rayleigh_phase(p.nu);
                let pm = cornette_shanks_phase(model.mie_phase_g, p.nu);
                if let Some(m) = &mie_cpu {
                    m.lookup_all_with(&model.radii, model.scattering_axes(), &p, SunAxisRead::SteepInLog, &mut b);
                }
                for c in 0..n {
                    total[c] += pr * a[c] + if mie_cpu.is_some() { pm * b[c] } else { 0.0 };
                }
            }
        }
    }
    Ok(total)
}
