//! The whole precompute: every table of the Bruneton method for one atmosphere, orders of
//! scattering added until they converge, with the time of every pass and the size of every
//! table.

use crate::context::{GpuContext, GpuError};
use crate::precompute::{self, GpuTable, PreviousOrder};
use crate::uniforms::AtmosphereUniform;
use atmo_core::AtmosphereModel;
use atmo_core::parameterisation::{
    IrradianceTableSize, ScatteringTableSize, TransmittanceTableSize, scattering_texel_params,
};
use atmo_core::phase::{cornette_shanks_phase, rayleigh_phase};
use std::time::Instant;

/// Table sizes, sample counts and the convergence test of the GPU precompute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrecomputeSettings {
    /// Transmittance table. Default 256 x 64.
    pub transmittance_size: TransmittanceTableSize,
    /// Irradiance tables. Default 64 x 16.
    pub irradiance_size: IrradianceTableSize,
    /// Single-scattering tables. Default 32 x 128 x 32 x 8.
    pub scattering_size: ScatteringTableSize,
    /// Tables of orders 2 and up (density, multiple scattering): smoother than single
    /// scattering, they need fewer texels. Default 32 x 64 x 16 x 8.
    pub multiple_scattering_size: ScatteringTableSize,
    /// Directions `[theta, phi]` of the scattering density's sphere integral. Default 16 x 32.
    pub density_directions: [u32; 2],
    /// Directions `[theta, phi]` of the irradiance's hemisphere integral. Default 16 x 32.
    pub irradiance_directions: [u32; 2],
    /// Least steps of a single-scattering ray. Default 50.
    pub single_scattering_steps: u32,
    /// Largest optical depth of a single-scattering step. Default 0.05.
    pub single_scattering_max_step_optical_depth: f32,
    /// Least steps of a multiple-scattering ray. Default 50.
    pub multiple_scattering_steps: u32,
    /// Largest optical depth of a multiple-scattering step. Default 0.05.
    pub max_step_optical_depth: f32,
    /// Stop when an order adds less than this fraction of the total. Default 1e-2 (orders
    /// then left out add about half of that: the fractions fall by about 3x an order).
    pub epsilon: f64,
    /// Most orders (single scattering is order 1). Default 32.
    pub max_orders: usize,
}

impl Default for PrecomputeSettings {
    fn default() -> Self {
        Self {
            transmittance_size: TransmittanceTableSize::default(),
            irradiance_size: IrradianceTableSize::default(),
            scattering_size: ScatteringTableSize::default(),
            multiple_scattering_size: ScatteringTableSize { r: 32, mu: 64, mu_s: 16, nu: 8 },
            density_directions: [16, 32],
            irradiance_directions: [16, 32],
            single_scattering_steps: 50,
            single_scattering_max_step_optical_depth: 0.05,
            multiple_scattering_steps: 50,
            max_step_optical_depth: 0.05,
            epsilon: 1e-2,
            max_orders: 32,
        }
    }
}

/// Named speed/accuracy trade-offs of [`PrecomputeSettings`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quality {
    /// Small tables (single 32 x 64 x 16 x 8, orders 2+ 16 x 64 x 16 x 4, 8 x 16 directions,
    /// epsilon 1e-2): for interactive parameter changes.
    Fast,
    /// [`PrecomputeSettings::default`].
    Default,
    /// Finer marches (200 steps, 0.02 optically) and orders 2+ (32 x 128 x 32 x 8 with 32 x 64
    /// directions), epsilon 1e-4.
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

    /// The settings of this preset.
    pub fn settings(self) -> PrecomputeSettings {
        let d = PrecomputeSettings::default();
        match self {
            Quality::Fast => PrecomputeSettings {
                scattering_size: ScatteringTableSize { r: 32, mu: 64, mu_s: 16, nu: 8 },
                multiple_scattering_size: ScatteringTableSize { r: 16, mu: 64, mu_s: 16, nu: 4 },
                density_directions: [8, 16],
                irradiance_directions: [8, 16],
                epsilon: 1e-2,
                ..d
            },
            Quality::Default => d,
            Quality::Accurate => PrecomputeSettings {
                multiple_scattering_size: ScatteringTableSize::default(),
                density_directions: [32, 64],
                irradiance_directions: [32, 64],
                single_scattering_steps: precompute::SINGLE_SCATTERING_STEPS,
                single_scattering_max_step_optical_depth: precompute::SINGLE_SCATTERING_MAX_STEP_OPTICAL_DEPTH,
                epsilon: 1e-4,
                ..d
            },
        }
    }
}

/// Wall-clock time of one pass (the GPU waited for after each: a precompute measured this
/// way is slower than one submitted at once by the waits, a few ms a pass).
#[derive(Debug, Clone, PartialEq)]
pub struct PassTiming {
    /// The pass, e.g. `"multiple scattering (order 3)"`.
    pub pass: String,
    /// Seconds.
    pub seconds: f64,
}

/// Every table of one atmosphere, on the GPU.
#[derive(Debug)]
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
    /// Rayleigh single scattering, without phase.
    pub single_rayleigh: GpuTable,
    /// Mie single scattering, without phase (`None` without aerosols).
    pub single_mie: Option<GpuTable>,
    /// Multiple scattering, orders 2 and up summed, phase included.
    pub multiple_scattering: GpuTable,
    /// Orders computed, single scattering counted as 1.
    pub orders_used: usize,
    /// For each order from 2, the fraction it added to the total.
    pub order_fractions: Vec<f64>,
    /// Whether the last order added less than epsilon.
    pub converged: bool,
    /// Time of every pass, in order.
    pub timings: Vec<PassTiming>,
}

impl AtmosphereTables {
    /// The tables that stay on the GPU for rendering, with their names.
    pub fn tables(&self) -> Vec<(&'static str, &GpuTable)> {
        let mut v = vec![
            ("transmittance", &self.transmittance),
            ("direct irradiance", &self.direct_irradiance),
            ("indirect irradiance", &self.indirect_irradiance),
            ("single scattering rayleigh", &self.single_rayleigh),
        ];
        if let Some(m) = &self.single_mie {
            v.push(("single scattering mie", m));
        }
        v.push(("multiple scattering", &self.multiple_scattering));
        v
    }

    /// Bytes of GPU memory the tables take.
    pub fn byte_size(&self) -> u64 {
        self.tables().iter().map(|(_, t)| t.byte_size()).sum()
    }

    /// Seconds of all passes.
    pub fn precompute_seconds(&self) -> f64 {
        self.timings.iter().map(|t| t.seconds).sum()
    }
}

/// Runs `f` as one timed pass (waiting for the GPU), recording it in `timings`.
fn timed<T>(
    ctx: &GpuContext,
    timings: &mut Vec<PassTiming>,
    pass: String,
    f: impl FnOnce() -> Result<T, GpuError>,
) -> Result<T, GpuError> {
    let start = Instant::now();
    let value = f()?;
    ctx.wait()?;
    timings.push(PassTiming { pass, seconds: start.elapsed().as_secs_f64() });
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

/// Computes every table for `model`'s first four wavelengths, calling
/// `progress(order, fraction_added)` after each order (order 1: single scattering).
pub fn precompute(
    ctx: &GpuContext,
    model: &AtmosphereModel,
    settings: &PrecomputeSettings,
    mut progress: impl FnMut(usize, f64),
) -> Result<AtmosphereTables, GpuError> {
    let u = AtmosphereUniform::from_model(model, 0);
    let mut timings = Vec::new();
    let transmittance = timed(ctx, &mut timings, "transmittance".into(), || {
        precompute::transmittance(ctx, &u, settings.transmittance_size)
    })?;
    let direct_irradiance = timed(ctx, &mut timings, "direct irradiance".into(), || {
        precompute::direct_irradiance(ctx, &u, &transmittance, settings.irradiance_size)
    })?;
    let (single_rayleigh, single_mie) = timed(ctx, &mut timings, "single scattering".into(), || {
        precompute::single_scattering(
            ctx,
            &u,
            &transmittance,
            settings.scattering_size,
            settings.single_scattering_steps,
            settings.single_scattering_max_step_optical_depth,
        )
    })?;
    progress(1, 1.0);

    // The total for the convergence test: single scattering with its phase functions on the
    // texels of the tables the orders are summed on (the CPU reference's test).
    let size = settings.multiple_scattering_size;
    let n = u.counts[3] as usize;
    let rayleigh_cpu = single_rayleigh.to_table4(ctx, settings.scattering_size, n)?;
    let mie_cpu = single_mie.as_ref().map(|m| m.to_table4(ctx, settings.scattering_size, n)).transpose()?;
    let mut total = [0.0f64; 4];
    let [w, h, d] = size.extent_3d();
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    for z in 0..d {
        for y in 0..h {
            for x in 0..w {
                let p = scattering_texel_params(
                    &model.radii,
                    size,
                    model.mu_s_min,
                    [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5],
                );
                rayleigh_cpu.lookup_all(&model.radii, model.mu_s_min, &p, &mut a);
                let pr = rayleigh_phase(p.nu);
                let pm = cornette_shanks_phase(model.mie_phase_g, p.nu);
                if let Some(m) = &mie_cpu {
                    m.lookup_all(&model.radii, model.mu_s_min, &p, &mut b);
                }
                for c in 0..n {
                    total[c] += pr * a[c] + if mie_cpu.is_some() { pm * b[c] } else { 0.0 };
                }
            }
        }
    }

    let mut indirect_irradiance: Option<GpuTable> = None;
    let mut multiple_scattering: Option<GpuTable> = None;
    let mut previous_multiple: Option<GpuTable> = None;
    let mut previous_irradiance: Option<GpuTable> = None;
    let (mut orders_used, mut converged, mut order_fractions) = (1, false, Vec::new());
    for order in 2..=settings.max_orders.max(1) {
        let previous = match &previous_multiple {
            None => PreviousOrder::Single {
                rayleigh: &single_rayleigh,
                mie: single_mie.as_ref(),
                size: settings.scattering_size,
            },
            Some(t) => PreviousOrder::Multiple { table: t, size },
        };
        let ground = previous_irradiance.as_ref().unwrap_or(&direct_irradiance);
        let density = timed(ctx, &mut timings, format!("scattering density (order {order})"), || {
            precompute::scattering_density(ctx, &u, &transmittance, ground, previous, size, settings.density_directions)
        })?;
        let e = timed(ctx, &mut timings, format!("indirect irradiance (order {})", order - 1), || {
            precompute::indirect_irradiance(ctx, &u, previous, settings.irradiance_size, settings.irradiance_directions)
        })?;
        let l = timed(ctx, &mut timings, format!("multiple scattering (order {order})"), || {
            precompute::multiple_scattering(
                ctx,
                &u,
                (&density.0, density.1.as_ref()),
                size,
                settings.multiple_scattering_steps,
                settings.max_step_optical_depth,
            )
        })?;
        let (sum_l, sum_e) = timed(ctx, &mut timings, format!("accumulate (order {order})"), || {
            let sum_l = match &multiple_scattering {
                None => None,
                Some(s) => Some(precompute::accumulate(ctx, &u, s, &l)?),
            };
            let sum_e = match &indirect_irradiance {
                None => None,
                Some(s) => Some(precompute::accumulate(ctx, &u, s, &e)?),
            };
            Ok((sum_l, sum_e))
        })?;
        let added = channel_sums(ctx, &l)?;
        let mut fraction: f64 = 0.0;
        for c in 0..n {
            total[c] += added[c];
            if total[c] > 0.0 {
                fraction = fraction.max(added[c] / total[c]);
            }
        }
        order_fractions.push(fraction);
        orders_used = order;
        progress(order, fraction);
        multiple_scattering = Some(sum_l.unwrap_or_else(|| l.clone_handle()));
        indirect_irradiance = Some(sum_e.unwrap_or_else(|| e.clone_handle()));
        previous_multiple = Some(l);
        previous_irradiance = Some(e);
        if fraction < settings.epsilon {
            converged = true;
            break;
        }
    }
    // The ground irradiance from the last order's light.
    if let Some(last) = &previous_multiple {
        let e = timed(ctx, &mut timings, format!("indirect irradiance (order {orders_used})"), || {
            precompute::indirect_irradiance(
                ctx,
                &u,
                PreviousOrder::Multiple { table: last, size },
                settings.irradiance_size,
                settings.irradiance_directions,
            )
        })?;
        let sum = match &indirect_irradiance {
            Some(s) => precompute::accumulate(ctx, &u, s, &e)?,
            None => e,
        };
        indirect_irradiance = Some(sum);
    }
    let zero3 = || precompute::zeros(ctx, size.extent_3d());
    let zero2 = || precompute::zeros(ctx, [settings.irradiance_size.width, settings.irradiance_size.height, 1]);
    Ok(AtmosphereTables {
        settings: *settings,
        atmosphere: u,
        transmittance,
        direct_irradiance,
        indirect_irradiance: match indirect_irradiance {
            Some(t) => t,
            None => zero2()?,
        },
        single_rayleigh,
        single_mie,
        multiple_scattering: match multiple_scattering {
            Some(t) => t,
            None => zero3()?,
        },
        orders_used,
        order_fractions,
        converged,
        timings,
    })
}
