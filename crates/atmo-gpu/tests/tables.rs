//! Tables computed on the GPU against the CPU reference's tables of the same layout, texel
//! by texel: relative error <= 1e-3 in f32 (transmittance, direct irradiance, single
//! scattering off the rows of rays tangent to the ground, the passes of the orders), and
//! where the tests say so, the measured exceptions.

// Channel loops index the GPU texel and the CPU table alike.
#![allow(clippy::needless_range_loop)]

use atmo_core::parameterisation::{IrradianceTableSize, TransmittanceTableSize};
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::medium::Medium;
use atmo_core::reference::solver::direct_irradiance_table;
use atmo_core::reference::table::Table2;
use atmo_core::reference::transmittance::{DirectTransmittance, TransmittanceTable};
use atmo_core::{Atmosphere, AtmosphereModel, Preset};
use atmo_gpu::GpuContext;
use atmo_gpu::precompute::{GpuTable, direct_irradiance, transmittance};
use atmo_gpu::uniforms::AtmosphereUniform;

mod common;
use common::{CONVERGED_MARCH, converged_transmittance_table, ulp};

fn gpu() -> Option<GpuContext> {
    GpuContext::for_tests()
}

/// The CPU march gives up below 1e-12 (and returns 0): texels the CPU holds as 0 must be
/// under that on the GPU too; the others within 1e-3 relative.
const CPU_CUTOFF: f64 = 1e-12;

/// The largest relative error of a GPU table against a CPU table of the same layout;
/// texels the CPU holds as 0 (its march's cutoff, or no light) must be below the cutoff.
fn compare(name: &str, ctx: &GpuContext, gpu: &GpuTable, cpu: &Table2) -> f64 {
    let texels = gpu.read(ctx).unwrap();
    assert_eq!(texels.len(), (cpu.width * cpu.height) as usize);
    let mut worst = (0.0f64, 0, 0);
    for y in 0..cpu.height {
        for x in 0..cpu.width {
            let g = texels[(y * cpu.width + x) as usize];
            for c in 0..cpu.channels {
                let (gv, cv) = (g[c] as f64, cpu.get(x, y, c));
                if cv == 0.0 {
                    assert!(gv.abs() < CPU_CUTOFF * 1.001, "{name} texel {x} {y} channel {c}: GPU {gv}, CPU 0");
                    continue;
                }
                let e = (gv - cv).abs() / cv.abs();
                if e > worst.0 {
                    worst = (e, x, y);
                }
            }
        }
    }
    eprintln!("{name}: largest relative error {:.2e} at texel {} {}", worst.0, worst.1, worst.2);
    worst.0
}

#[test]
fn transmittance_and_direct_irradiance_match_the_cpu_reference_texel_by_texel() {
    let Some(ctx) = gpu() else { return };
    for (name, atmosphere) in
        [("earth", Atmosphere::earth()), ("hazy", Preset::Hazy.atmosphere()), ("fog", Preset::Fog.atmosphere())]
    {
        let model = AtmosphereModel::new(&atmosphere).unwrap();
        let media = Medium::from_model(&model);
        let size = TransmittanceTableSize::default();
        let cpu = converged_transmittance_table(&model);
        let u = AtmosphereUniform::from_model(&model, 0);
        let table = transmittance(&ctx, &u, size).unwrap();
        assert_eq!(table.byte_size(), 256 * 64 * 16);
        let e = compare(&format!("{name} transmittance"), &ctx, &table, &cpu.table);
        assert!(e <= 1e-3, "{name} transmittance: {e:.2e}");
        let irradiance_size = IrradianceTableSize::default();
        let cpu_irradiance = direct_irradiance_table(&media, &cpu, irradiance_size);
        let gpu_irradiance = direct_irradiance(&ctx, &u, &table, irradiance_size).unwrap();
        let e = compare(&format!("{name} direct irradiance"), &ctx, &gpu_irradiance, &cpu_irradiance);
        assert!(e <= 1e-3, "{name} direct irradiance: {e:.2e}");
        if model.transmittance_in_optical_depth {
            // Why the fog reads its table in the optical depth: against the sun's
            // transmittance integrated on the spot, the direct irradiance read that way is
            // several times closer than read in T (largest relative error over texels above
            // 1e-6, measured on the default 256 x 64 table: 2.8e-2 against 2.3e-1).
            let direct = DirectTransmittance { media: media.clone(), settings: CONVERGED_MARCH };
            let exact = direct_irradiance_table(&media, &direct, irradiance_size);
            let linear =
                direct_irradiance_table(&media, &cpu.clone().interpolated_in_optical_depth(false), irradiance_size);
            let worst = |t: &Table2| {
                t.data
                    .iter()
                    .zip(&exact.data)
                    .filter(|(_, e)| **e > 1e-6)
                    .fold(0.0f64, |w, (v, e)| w.max((v / e - 1.0).abs()))
            };
            let (in_depth, in_t) = (worst(&cpu_irradiance), worst(&linear));
            eprintln!(
                "{name} direct irradiance against the sun's transmittance on the spot: read in the optical depth {in_depth:.2e}, in T {in_t:.2e}"
            );
            assert!(in_depth < 0.25 * in_t, "{in_depth:e} {in_t:e}");
        }
    }
}

/// Texels at least this fraction of their channel's peak count as bright in [`compare4`].
const BRIGHT: f64 = 1e-4;

/// Texels dimmer than this fraction of their channel's peak are below the marches' cutoff:
/// the transmittance march returns 0 below `MIN_LOG_SAMPLE` = 1e-12 on the CPU and the GPU
/// alike, and twilight light that reaches a point only through such a transmittance is cut
/// on one side and not on the other as a rounding moves it across (the fog's deepest
/// twilight: 1e-20 on the CPU, 0 on the GPU).
const CUTOFF_FLOOR: f64 = atmo_core::reference::table::MIN_LOG_SAMPLE;

/// Brightness bands of [`compare4`]: texels brighter than these fractions of their
/// channel's peak.
const BANDS: [f64; 5] = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6];

/// What [`compare4`] measures of a 4D table against its CPU twin.
struct TableErrors {
    /// The fraction of texels within 1e-3 relative.
    within: f64,
    /// Per band of [`BANDS`], the largest relative error among texels brighter than the
    /// band, the tangent rows included.
    all_rows: [f64; 5],
    /// The largest relative error among texels brighter than [`CUTOFF_FLOOR`] of the
    /// channel's peak: every texel above the marches' cutoff.
    above_cutoff: f64,
    /// The texels (`[x, y, z, channel]`) brighter than [`CUTOFF_MARGIN_FLOOR`] of their
    /// channel's peak and off by more than 1e-3, with their relative errors.
    off: Vec<([u32; 4], f64)>,
}

/// Texels dimmer than this fraction of their channel's peak can lose 1e-3 of their light to
/// the marches' cutoff, which drops what lies beyond a transmittance of 1e-12 (at most about
/// 1e-12 of the peak) on one side and not on the other as a rounding moves the node across.
const CUTOFF_MARGIN_FLOOR: f64 = 1e3 * CUTOFF_FLOOR;

/// Compares a 4D table texel by texel (CPU layout: x fastest, then y, z) and prints the
/// largest relative error, its 99.9th percentile, the largest among texels above the marches'
/// cutoff ([`CUTOFF_FLOOR`]; with `ATMO_DEBUG_TABLES` set, a map of each texel's error and
/// a line for each texel off by more than 1e-3), the largest among texels brighter than
/// [`BRIGHT`] of the channel's brightest, and per band of [`BANDS`] the largest off the
/// `mu` axis's two ends (`y = 0` and the last row: rays tangent to the ground, ending there
/// or going on to the top, whose length and shadow one rounding moves; the sun grazes there
/// too where it is on the horizon at the tangent point).
fn compare4(name: &str, ctx: &GpuContext, gpu: &GpuTable, cpu: &atmo_core::reference::table::Table4) -> TableErrors {
    let texels = gpu.read(ctx).unwrap();
    let [w, h, d] = cpu.size.extent_3d();
    assert_eq!(texels.len(), (w * h * d) as usize);
    let mut errors = vec![];
    let mut bright_worst = (0.0f64, [0u32; 4]);
    let mut off_tangent = [0.0f64; 5];
    let mut all_rows = [0.0f64; 5];
    let mut above_cutoff = 0.0f64;
    let mut off = vec![];
    let peaks: Vec<f64> = (0..cpu.channels)
        .map(|c| (0..cpu.data.len() / cpu.channels).map(|k| cpu.data[k * cpu.channels + c]).fold(0.0f64, f64::max))
        .collect();
    for (c, &peak) in peaks.iter().enumerate() {
        for z in 0..d {
            for y in 0..h {
                for x in 0..w {
                    let (gv, cv) = (texels[((z * h + y) * w + x) as usize][c] as f64, cpu.get(x, y, z, c));
                    if cv == 0.0 {
                        assert!(gv.abs() < 1e-6 * peak, "{name} texel {x} {y} {z}: GPU {gv}, CPU 0");
                        continue;
                    }
                    let e = (gv - cv).abs() / cv.abs();
                    errors.push(e);
                    if cv > BRIGHT * peak && e > bright_worst.0 {
                        bright_worst = (e, [x, y, z, c as u32]);
                    }
                    if cv > CUTOFF_FLOOR * peak {
                        above_cutoff = above_cutoff.max(e);
                    }
                    if cv > CUTOFF_MARGIN_FLOOR * peak && e > 1e-3 {
                        off.push(([x, y, z, c as u32], e));
                    }
                    for (k, band) in BANDS.into_iter().enumerate() {
                        if cv > band * peak {
                            all_rows[k] = all_rows[k].max(e);
                            if y > 0 && y + 1 < h {
                                off_tangent[k] = off_tangent[k].max(e);
                            }
                        }
                    }
                }
            }
        }
    }
    if std::env::var("ATMO_DEBUG_TABLES").is_ok() {
        for z in 0..d {
            for y in 0..h {
                let mut row = String::new();
                for x in 0..w {
                    let e = (0..cpu.channels)
                        .map(|c| {
                            let (gv, cv) = (texels[((z * h + y) * w + x) as usize][c] as f64, cpu.get(x, y, z, c));
                            if cv == 0.0 { 0.0 } else { (gv - cv).abs() / cv.abs() }
                        })
                        .fold(0.0, f64::max);
                    row.push_str(&format!(" {:5.1}", (e * 1e4).min(999.0)));
                }
                eprintln!("z {z} y {y:2}:{row}");
                for x in 0..w {
                    for c in 0..cpu.channels {
                        let (gv, cv) = (texels[((z * h + y) * w + x) as usize][c] as f64, cpu.get(x, y, z, c));
                        if cv != 0.0 && (gv - cv).abs() > 1e-3 * cv.abs() {
                            eprintln!(
                                "  {name}: texel {x} {y} {z} channel {c} off by more than 1e-3: gpu {gv:e} cpu {cv:e} ({:.1e} of the peak)",
                                cv / peaks[c]
                            );
                        }
                    }
                }
            }
        }
    }
    errors.sort_by(f64::total_cmp);
    let worst = *errors.last().unwrap_or(&0.0);
    let p999 = errors[(errors.len() as f64 * 0.999) as usize];
    let within = errors.partition_point(|e| *e <= 1e-3) as f64 / errors.len() as f64;
    let [x, y, z, c] = bright_worst.1;
    eprintln!(
        "{name}: largest relative error {worst:.2e}, 99.9% {p999:.2e}, {:.3}% within 1e-3; above the cutoff ({CUTOFF_FLOOR:e} of the peak) {above_cutoff:.2e}; brighter than {BRIGHT:e} of the peak: {:.2e} at {:?} (gpu {:e} cpu {:e}); brighter than {BANDS:?} of the peak: {:?}, off the tangent rows: {:?}",
        100.0 * within,
        bright_worst.0,
        bright_worst.1,
        texels[((z * h + y) * w + x) as usize][c as usize],
        cpu.get(x, y, z, c as usize),
        all_rows.map(|e| format!("{e:.2e}")),
        off_tangent.map(|e| format!("{e:.2e}"))
    );
    TableErrors { within, all_rows, above_cutoff, off }
}

/// Single scattering (Rayleigh and Mie apart) against the CPU reference's tables at a
/// reduced size (16 x 64 x 16 x 4), with the GPU's march (the `accurate` preset's, 200 steps
/// a ray, none thicker than 0.02).
///
/// Against a converged march on the CPU (500 steps, 0.005; measured once, not repeated
/// here: it asserted nothing and took most of the test's time), texels brighter than 1e-4
/// of their peak were at worst 3.5e-4 / 6.3e-4 off (Rayleigh / Mie) for Earth and
/// 5.6e-4 / 1.2e-3 for the hazy preset and 8.8e-4 / 1.4e-3 for the fog, as against the
/// same march 3.5e-4 / 6.2e-4, 2.2e-4 / 2.2e-4 and 4.2e-4 / 4.7e-4: the march, not the
/// shader, is what separates the GPU from the converged integral.
///
/// Measured on lavapipe against the CPU with the same march: every texel brighter than 1e-6
/// of its channel's peak within 1e-3, the two rows of rays tangent to the ground included
/// (Earth 3.5e-4 / 6.2e-4 Rayleigh / Mie, hazy 2.2e-4 / 2.2e-4, fog 4.7e-4 / 4.7e-4);
/// 99.99% of Earth's texels within 1e-3, 99.7..99.9% of the hazy's and the fog's, the rest
/// dimmer. Earth's five twilight texels at 8e-9..3e-7 of the peak are 1.2e-3..4.0e-3 off,
/// where one f32 step of the observer's radius (0.5 m) moves the CPU's own value by
/// 1.9e-3..3.3e-3 (asserted: every texel brighter than 1e-9 of the peak within 1e-3 plus
/// its conditioning, [`within_its_conditioning`]). Below 1e-9 of the peak the march's
/// cutoff (1e-12) and the tables' floors part the two (the hazy's blue at the ground with
/// the sun just below the horizon, 0.137 off at 1.1e-12 of the peak; not asserted).
///
/// Each `mu` half's shortest ray (the zenith, the nadir) is straight up or down exactly,
/// and the sky half's shortest length is taken from the altitude
/// ([`atmo_core::parameterisation::scattering_params`]): from the formulas, f32 left the
/// zenith's `mu` 1e-7 short of 1, a `nu` range 4.5e-4 wide (twilight zenith texels 1.5e-3
/// off), and `r_top - r` with `r` held to 0.5 m cost the top row's zenith ray (130 m)
/// 1.3e-3: Earth's texels within 1e-3 99.86% -> 99.99%, and the texels asserted within 1e-3
/// those brighter than 1e-6 of the peak (1e-5 before). The planet's shadow on the ray is
/// found with its quadratic's constant as `h (r + r_bottom) - (r mu_s)^2`
/// ([`atmo_core::geometry::planet_shadow_interval`]): from `r sqrt(1 - mu_s^2) - r_bottom`,
/// 0.4 m off in f32, rays that graze the shadow's edge were up to 2.2e-3 off (Earth's Mie on
/// the tangent rows; 1.38e-3 off them, a sun 5 deg down seen towards it from 27 km, where
/// one f32 rounding of the radius moves the CPU's own value by 8.6e-4). Until the media read
/// the top's density at a march's last node rounded a hair past the top boundary
/// ([`atmo_core::geometry::Radii::empty_above_altitude_m`]), a twilight texel's integrand,
/// largest at the top, lost its last node on one side and not the other: 99.1% / 99.7%
/// within 1e-3, bright texels up to 8.8e-3 off.
#[test]
fn single_scattering_matches_the_cpu_reference_texel_by_texel() {
    use atmo_core::parameterisation::ScatteringTableSize;
    use atmo_core::reference::solver::single_scattering_tables;
    use atmo_gpu::precompute::{SINGLE_SCATTERING_MAX_STEP_OPTICAL_DEPTH, SINGLE_SCATTERING_STEPS, single_scattering};
    let Some(ctx) = gpu() else { return };
    let size = ScatteringTableSize { r: 16, mu: 64, mu_s: 16, nu: 4 };
    for (name, atmosphere) in
        [("earth", Atmosphere::earth()), ("hazy", Preset::Hazy.atmosphere()), ("fog", Preset::Fog.atmosphere())]
    {
        let model = AtmosphereModel::new(&atmosphere).unwrap();
        let media = Medium::from_model(&model);
        let cpu_t = converged_transmittance_table(&model);
        let u = AtmosphereUniform::from_model(&model, 0);
        let gpu_t = transmittance(&ctx, &u, TransmittanceTableSize::default()).unwrap();
        let (gpu_r, gpu_m) = single_scattering(
            &ctx,
            &u,
            &gpu_t,
            size,
            SINGLE_SCATTERING_STEPS,
            SINGLE_SCATTERING_MAX_STEP_OPTICAL_DEPTH,
        )
        .unwrap();
        assert_eq!(gpu_m.is_some(), media[0].has_mie());
        // The same march as the GPU's: the implementation.
        let same = MarchSettings {
            min_steps: SINGLE_SCATTERING_STEPS as usize,
            max_step_optical_depth: SINGLE_SCATTERING_MAX_STEP_OPTICAL_DEPTH as f64,
        };
        let (cpu_r, cpu_m) = single_scattering_tables(&media, &cpu_t, size, model.scattering_axes(), &same);
        let (least_r, least_m) = match name {
            "earth" => (0.9995, 0.9995),
            "hazy" => (0.997, 0.996),
            _ => (0.998, 0.998),
        };
        // Every texel brighter than 1e-6 of its channel's peak (BANDS[4]) within 1e-3, the
        // tangent rows included; down to 1e-9 of the peak within 1e-3 plus its conditioning.
        let conditioned = |label: &str, e: &TableErrors, mie: bool| {
            within_its_conditioning(&format!("{name} {label}"), e, &media, &cpu_t, &model, size, &same, mie)
        };
        let e = compare4(&format!("{name} single rayleigh (same march)"), &ctx, &gpu_r, &cpu_r);
        assert!(e.within >= least_r, "{name}: {}", e.within);
        assert!(e.all_rows[4] <= 1e-3, "{name} rayleigh: {:.2e}", e.all_rows[4]);
        conditioned("rayleigh", &e, false);
        if let (Some(g), Some(c)) = (&gpu_m, &cpu_m) {
            let e = compare4(&format!("{name} single mie (same march)"), &ctx, g, c);
            assert!(e.within >= least_m, "{name}: {}", e.within);
            assert!(e.all_rows[4] <= 1e-3, "{name} mie: {:.2e}", e.all_rows[4]);
            conditioned("mie", &e, true);
        }
    }
}

/// Asserts that each texel of `e.off` (brighter than [`CUTOFF_MARGIN_FLOOR`] of its peak, off
/// by more than 1e-3) is within 1e-3 plus its conditioning κ: the sum over its parameters
/// `r`, `mu`, `mu_s` and `nu` of the relative change of the CPU's own single scattering
/// when the parameter moves by one f32 step (each kept in its range), the criterion of the
/// twin tests. Earth's twilight texels at the planet shadow's edge are the ones: one f32
/// step of the radius (0.5 m) moves them by 2e-3..3e-3.
#[allow(clippy::too_many_arguments)]
fn within_its_conditioning(
    name: &str,
    e: &TableErrors,
    media: &[Medium],
    transmittance: &TransmittanceTable,
    model: &AtmosphereModel,
    size: atmo_core::parameterisation::ScatteringTableSize,
    march: &MarchSettings,
    mie: bool,
) {
    use atmo_core::parameterisation::{ScatteringParams, nu_range, scattering_texel_params};
    use atmo_core::reference::solver::single_scattering;
    for &([x, y, z, c], error) in &e.off {
        let c = c as usize;
        let p = scattering_texel_params(
            &model.radii,
            size,
            model.scattering_axes(),
            [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5],
        );
        let value = |q: &ScatteringParams| {
            let (rayleigh, mie_value) = single_scattering(&media[c], transmittance, c, q, march);
            if mie { mie_value } else { rayleigh }
        };
        let base = value(&p);
        let kappa: f64 = (0..4)
            .map(|k| {
                let mut q = p;
                match k {
                    0 => q.r += ulp(p.r),
                    1 => q.mu = (p.mu + ulp(p.mu)).min(1.0),
                    2 => q.mu_s = (p.mu_s + ulp(p.mu_s)).min(1.0),
                    _ => q.nu += ulp(p.nu),
                }
                let (lo, hi) = nu_range(q.mu, q.mu_s);
                q.nu = q.nu.clamp(lo, hi);
                (value(&q) - base).abs() / base
            })
            .sum();
        eprintln!("{name}: texel {x} {y} {z} channel {c} off by {error:.2e}, its conditioning {kappa:.2e}");
        assert!(error <= 1e-3 + kappa, "{name}: texel {x} {y} {z} channel {c} off by {error:.2e}, κ {kappa:.2e}");
    }
}

/// Each pass of the orders of scattering (scattering density, indirect irradiance, multiple
/// scattering; orders 2 and 3) against its CPU twin fed the same input tables (the GPU's,
/// read back), texel by texel: what the pass itself adds. Earth, the hazy preset and the fog
/// (whose tables are read in the log along the altitude and on a `nu` axis over each
/// `(mu, mu_s)`'s range): the densities within 1e-4 in every texel, the irradiances within
/// 1e-3, the multiple scattering within 1e-3 with the sun above -10 deg and, at any sun, in
/// every texel above the marches' cutoff.
#[test]
fn orders_of_scattering_passes_match_their_cpu_twins_texel_by_texel() {
    use atmo_core::parameterisation::ScatteringTableSize;
    use atmo_core::reference::solver::{
        GroundIrradiance, PreviousOrder as CpuPrevious, incident_light_tables, indirect_irradiance_table,
        multiple_scattering_table,
    };
    use atmo_gpu::precompute::{PreviousOrder, indirect_irradiance, multiple_scattering, scattering_density};
    let Some(ctx) = gpu() else { return };
    let size = ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 };
    let irradiance_size = IrradianceTableSize { width: 32, height: 8 };
    let settings = twin_settings(size, irradiance_size, [16, 32]);
    for (name, atmosphere) in
        [("earth", Atmosphere::earth()), ("hazy", Preset::Hazy.atmosphere()), ("fog", Preset::Fog.atmosphere())]
    {
        let model = AtmosphereModel::new(&atmosphere).unwrap();
        let media = Medium::from_model(&model);
        let n = media.len();
        let u = AtmosphereUniform::from_model(&model, 0);
        let FirstOrder { e0_gpu, sr_gpu, sm_gpu, e0_cpu, sr_cpu, sm_cpu } =
            first_order(&ctx, &u, n, size, irradiance_size);
        let single = PreviousOrder::Single { rayleigh: &sr_gpu, mie: sm_gpu.as_ref(), size };
        let cpu_single = CpuPrevious::SingleTables { rayleigh: &sr_cpu, mie: sm_cpu.as_ref() };

        // Order 2: density from single scattering and the direct irradiance.
        let (ir, im) =
            scattering_density(&ctx, &model, &u, &e0_gpu, single, size, settings.density_directions.map(|d| d as u32))
                .unwrap();
        assert_eq!(im.is_some(), media[0].has_mie());
        let cpu_incident = incident_light_tables(
            &media,
            model.scattering_axes(),
            size,
            &cpu_single,
            &GroundIrradiance::Table(&e0_cpu),
            irradiance_size,
            &settings,
        );
        let (cpu_ir, cpu_im) = split(&cpu_incident, n);
        // Every texel, every sun, within 1e-4 (measured: at most 8.8e-6 / 1.0e-5 (earth
        // Rayleigh / Mie), 2.8e-5 / 3.0e-5 (hazy), 1.2e-5 / 1.6e-5 (fog)). The pass takes its
        // directions, suns and views from the CPU (f64, rounded once to f32): made in the
        // shader, the horizon-graded rows' acos / sin / cos on lavapipe were 5e-5 rad off
        // and sqrt(1 - mu^2) near the zenith tilted a sun or a view by 3.5e-4 rad, which
        // left the density up to 2.9e-3 (earth Mie), 4.8e-3 (hazy Mie) and 9.7e-3 (fog Mie)
        // off its twin, and the deep-twilight column 1.2%.
        check_density(&format!("{name} order 2 density rayleigh"), &ctx, &ir, &cpu_ir);
        if let Some(im) = &im {
            check_density(&format!("{name} order 2 density mie"), &ctx, im, &cpu_im);
        }
        let e1_gpu =
            indirect_irradiance(&ctx, &u, single, irradiance_size, settings.irradiance_directions.map(|d| d as u32))
                .unwrap();
        let e1_cpu = indirect_irradiance_table(
            &media,
            model.scattering_axes(),
            &cpu_single,
            irradiance_size,
            settings.irradiance_directions,
            &settings.direct_march,
        );
        let e = compare(&format!("{name} order 1 indirect irradiance"), &ctx, &e1_gpu, &e1_cpu);
        assert!(e <= 1e-3, "{name} indirect irradiance: {e:.2e}");
        let march = settings.multiple_scattering_march;
        let l2_gpu = multiple_scattering(
            &ctx,
            &u,
            (&ir, im.as_ref()),
            size,
            march.min_steps as u32,
            march.max_step_optical_depth as f32,
        )
        .unwrap();
        // The CPU twin reads the GPU's density tables.
        let mut incident_from_gpu = atmo_core::reference::table::Table4::zeros(size, 2 * n);
        let gpu_ir = ir.to_table4(&ctx, size, n).unwrap();
        let gpu_im = im.as_ref().map(|m| m.to_table4(&ctx, size, n).unwrap());
        for k in 0..gpu_ir.data.len() / n {
            for c in 0..n {
                incident_from_gpu.data[k * 2 * n + c] = gpu_ir.data[k * n + c];
                incident_from_gpu.data[k * 2 * n + n + c] = gpu_im.as_ref().map_or(0.0, |m| m.data[k * n + c]);
            }
        }
        let l2_cpu = multiple_scattering_table(&media, model.scattering_axes(), size, &incident_from_gpu, &march);
        // Measured: with the sun above -10 deg earth 4.6e-5, hazy 4.6e-5, the fog 1.75e-4; at
        // any sun, the texels above the marches' cutoff (1e-12 of the peak), earth 9.1e-4 (a
        // ground ray 0.1 m up, the sun at mu_s_min, 2.2e-12 of the peak), hazy 1.9e-4, the
        // fog 3.1e-4; of all texels 99.97 / 99.97 / 99.78% within 1e-3 (the rest below the
        // cutoff). The fog's twilight light grows up to 1e4-fold over one mu_s texel (the sun
        // a few degrees below the horizon seen from the ground), so 1e-7 of a texel there is
        // 1e-3 of the value: its mu_s coordinate comes from mu_s - mu_s_min along the ray
        // (TexelRay::mu_s_past_min; through an f32 mu_s, x -> mu_s -> x moved it 3e-7, and
        // the chord axis's 1 - sqrt(q) near mu_s_min is 6e-8 absolute: 1.35e-3) and the read
        // takes the mu_s texel within its nu slice (through the 3D texture's x coordinate,
        // (slice + u) / n, 2e-6 of a texel: 1.2e-3 more): fog 2.59e-3 -> 4.7e-4. Deeper in
        // twilight neighbouring mu_s texels differ up to 2e6-fold (the hazy blue at the
        // ground, the sun 10.7 deg down), where a linear read moved 25% with 1.2e-7 of a
        // texel: the precompute reads mu_s geometrically between texels more than 1e4-fold
        // apart (table::SunAxisRead::SteepInLog): hazy above the cutoff 1.77e-2 -> 1.9e-4,
        // the fog with the sun above -10 deg 4.7e-4 -> 1.75e-4 (its bright texels 8.1e-5 ->
        // 1.8e-5). The pass reads the table along each texel's ray through its impact
        // parameter and half chords (scattering_uvwz_along_ray): from (r_d, mu_d, mu_s_d) in
        // f32 the views near the zenith and the nadir lost their mu row and nu coordinate
        // (earth 4.9e-4, hazy 5.0e-4, the fog 1.52e-2). A march whose f32 steps fell a
        // rounding short of its length took one more node than its twin, a few micrometres
        // before the end (fog 2.1e-3; march::SLIVER_OF_LENGTH). (Rows of rays from the top to
        // the ground were 6.6% off until the f32 altitude of their end node, rounded below the
        // ground, no longer flipped the lookup's mu coordinate.)
        check4_within(&format!("{name} order 2 multiple scattering"), &ctx, &l2_gpu, &l2_cpu, &model, 1e-3);

        // Order 3: density from the order-2 table and the order-1 indirect irradiance.
        let l2_read = l2_gpu.to_table4(&ctx, size, n).unwrap();
        let e1_read = e1_gpu.to_table2(&ctx, n).unwrap();
        let (ir3, _) = scattering_density(
            &ctx,
            &model,
            &u,
            &e1_gpu,
            PreviousOrder::Multiple { table: &l2_gpu, size },
            size,
            settings.density_directions.map(|d| d as u32),
        )
        .unwrap();
        let cpu3 = incident_light_tables(
            &media,
            model.scattering_axes(),
            size,
            &CpuPrevious::Multiple(&l2_read),
            &GroundIrradiance::Table(&e1_read),
            irradiance_size,
            &settings,
        );
        check_density(&format!("{name} order 3 density rayleigh"), &ctx, &ir3, &split(&cpu3, n).0);
        let e2_gpu = indirect_irradiance(
            &ctx,
            &u,
            PreviousOrder::Multiple { table: &l2_gpu, size },
            irradiance_size,
            settings.irradiance_directions.map(|d| d as u32),
        )
        .unwrap();
        let e2_cpu = indirect_irradiance_table(
            &media,
            model.scattering_axes(),
            &CpuPrevious::Multiple(&l2_read),
            irradiance_size,
            settings.irradiance_directions,
            &settings.direct_march,
        );
        let e = compare(&format!("{name} order 2 indirect irradiance"), &ctx, &e2_gpu, &e2_cpu);
        assert!(e <= 1e-3, "{name} order 2 indirect irradiance: {e:.2e}");
    }
}

/// The scattering-density pass convolves its `mu` rows in blocks (8 rows an invocation):
/// a table whose row count is not a multiple of the block (10 rows) still gets every row,
/// each within 1e-4 of its CPU twin.
#[test]
fn the_scattering_density_fills_a_table_whose_rows_do_not_fill_its_blocks() {
    use atmo_core::parameterisation::ScatteringTableSize;
    use atmo_core::reference::solver::{GroundIrradiance, PreviousOrder as CpuPrevious, incident_light_tables};
    use atmo_gpu::precompute::{PreviousOrder, scattering_density};
    let Some(ctx) = gpu() else { return };
    let size = ScatteringTableSize { r: 3, mu: 10, mu_s: 4, nu: 2 };
    let irradiance_size = IrradianceTableSize { width: 16, height: 4 };
    let settings = twin_settings(size, irradiance_size, [8, 16]);
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let media = Medium::from_model(&model);
    let n = media.len();
    let u = AtmosphereUniform::from_model(&model, 0);
    let FirstOrder { e0_gpu, sr_gpu, sm_gpu, e0_cpu, sr_cpu, sm_cpu } = first_order(&ctx, &u, n, size, irradiance_size);
    let single = PreviousOrder::Single { rayleigh: &sr_gpu, mie: sm_gpu.as_ref(), size };
    let (ir, im) = scattering_density(&ctx, &model, &u, &e0_gpu, single, size, [8, 16]).unwrap();
    let cpu_incident = incident_light_tables(
        &media,
        model.scattering_axes(),
        size,
        &CpuPrevious::SingleTables { rayleigh: &sr_cpu, mie: sm_cpu.as_ref() },
        &GroundIrradiance::Table(&e0_cpu),
        irradiance_size,
        &settings,
    );
    let (cpu_ir, cpu_im) = split(&cpu_incident, n);
    check_density("earth density rayleigh, 10 rows", &ctx, &ir, &cpu_ir);
    check_density("earth density mie, 10 rows", &ctx, &im.unwrap(), &cpu_im);
}

/// The CPU twins' settings: tables of `size` (orders 2+ too) and `irradiance_size`,
/// `directions` for the density and the indirect irradiance.
fn twin_settings(
    size: atmo_core::parameterisation::ScatteringTableSize,
    irradiance_size: IrradianceTableSize,
    directions: [usize; 2],
) -> atmo_core::reference::solver::ReferenceSettings {
    atmo_core::reference::solver::ReferenceSettings {
        scattering_size: size,
        multiple_scattering_size: size,
        irradiance_size,
        density_directions: directions,
        irradiance_directions: directions,
        ..Default::default()
    }
}

/// The first order on the GPU (direct irradiance, single scattering: 50 steps of at most 0.05
/// optically, on the default transmittance table) and its tables read back for the CPU twins.
struct FirstOrder {
    e0_gpu: GpuTable,
    sr_gpu: GpuTable,
    sm_gpu: Option<GpuTable>,
    e0_cpu: Table2,
    sr_cpu: atmo_core::reference::table::Table4,
    sm_cpu: Option<atmo_core::reference::table::Table4>,
}

fn first_order(
    ctx: &GpuContext,
    u: &AtmosphereUniform,
    channels: usize,
    size: atmo_core::parameterisation::ScatteringTableSize,
    irradiance_size: IrradianceTableSize,
) -> FirstOrder {
    let t_gpu = transmittance(ctx, u, TransmittanceTableSize::default()).unwrap();
    let e0_gpu = direct_irradiance(ctx, u, &t_gpu, irradiance_size).unwrap();
    let (sr_gpu, sm_gpu) = atmo_gpu::precompute::single_scattering(ctx, u, &t_gpu, size, 50, 0.05).unwrap();
    FirstOrder {
        e0_cpu: e0_gpu.to_table2(ctx, channels).unwrap(),
        sr_cpu: sr_gpu.to_table4(ctx, size, channels).unwrap(),
        sm_cpu: sm_gpu.as_ref().map(|m| m.to_table4(ctx, size, channels).unwrap()),
        e0_gpu,
        sr_gpu,
        sm_gpu,
    }
}

/// Splits a `2n`-channel incident-light table into its `I_R` and `I_M` halves.
fn split(
    both: &atmo_core::reference::table::Table4,
    n: usize,
) -> (atmo_core::reference::table::Table4, atmo_core::reference::table::Table4) {
    let mut a = atmo_core::reference::table::Table4::zeros(both.size, n);
    let mut b = atmo_core::reference::table::Table4::zeros(both.size, n);
    for k in 0..both.data.len() / (2 * n) {
        a.data[k * n..(k + 1) * n].copy_from_slice(&both.data[k * 2 * n..k * 2 * n + n]);
        b.data[k * n..(k + 1) * n].copy_from_slice(&both.data[k * 2 * n + n..(k + 1) * 2 * n]);
    }
    (a, b)
}

/// Every texel of a scattering-density table within 1e-4 relative of the CPU twin's (texels
/// the twin holds as 0 not counted), the sun at any elevation.
fn check_density(name: &str, ctx: &GpuContext, gpu: &GpuTable, cpu: &atmo_core::reference::table::Table4) {
    let within = compare4(name, ctx, gpu, cpu).within;
    assert!(within == 1.0, "{name}: {:.3}% within 1e-3", 100.0 * within);
    let texels = gpu.read(ctx).unwrap();
    let [w, h, _] = cpu.size.extent_3d();
    let mut worst: f64 = 0.0;
    for (k, texel) in texels.iter().enumerate() {
        let (x, y, z) = (k as u32 % w, k as u32 / w % h, k as u32 / (w * h));
        for c in 0..cpu.channels {
            let cv = cpu.get(x, y, z, c);
            if cv != 0.0 {
                worst = worst.max((texel[c] as f64 - cv).abs() / cv.abs());
            }
        }
    }
    eprintln!("{name}: largest relative error of any texel {worst:.2e}");
    assert!(worst <= 1e-4, "{name}: largest relative error {worst:.2e}");
}

/// Every texel above the marches' cutoff ([`CUTOFF_FLOOR`] of its channel's peak) at any sun,
/// and every texel with the sun above -10 deg (mu_s > -0.17) however dim, within `bound`
/// relative of the CPU twin; at least 99.5% of all texels within 1e-3; texels the CPU holds
/// as 0 below 1e-6 of the peak on the GPU.
fn check4_within(
    name: &str,
    ctx: &GpuContext,
    gpu: &GpuTable,
    cpu: &atmo_core::reference::table::Table4,
    model: &AtmosphereModel,
    bound: f64,
) {
    use atmo_core::parameterisation::scattering_texel_params;
    let e = compare4(name, ctx, gpu, cpu);
    assert!(e.within >= 0.995, "{name}: {:.3}% within 1e-3", 100.0 * e.within);
    assert!(e.above_cutoff <= bound, "{name}: largest relative error above the cutoff {:.2e}", e.above_cutoff);
    let texels = gpu.read(ctx).unwrap();
    let [w, h, d] = cpu.size.extent_3d();
    let (mut worst, mut at) = (0.0f64, [0u32; 4]);
    for z in 0..d {
        for y in 0..h {
            for x in 0..w {
                let p = scattering_texel_params(
                    &model.radii,
                    cpu.size,
                    model.scattering_axes(),
                    [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5],
                );
                if p.mu_s <= -0.17 {
                    continue;
                }
                for c in 0..cpu.channels {
                    let (gv, cv) = (texels[((z * h + y) * w + x) as usize][c] as f64, cpu.get(x, y, z, c));
                    let error = if cv != 0.0 { (gv - cv).abs() / cv.abs() } else { 0.0 };
                    if error > worst {
                        (worst, at) = (error, [x, y, z, c as u32]);
                    }
                }
            }
        }
    }
    eprintln!("{name}: largest relative error with the sun above -10 deg {worst:.2e} at {at:?}");
    assert!(worst <= bound, "{name}: largest relative error {worst:.2e} with the sun above -10 deg");
}

/// Only the tables a change invalidates are recomputed: a new ground albedo runs no
/// transmittance, direct irradiance or single-scattering pass (and gives the tables a fresh
/// computation would); a new aerosol density or wavelength mode runs every pass. The old
/// tables stay valid meanwhile. In the combined layout, whose single-scattering tables are
/// not kept by default, an albedo change still runs no transmittance or direct irradiance.
#[test]
fn a_parameter_change_recomputes_only_the_tables_it_invalidates() {
    use atmo_gpu::{Invalidation, PrecomputeSettings, ScatteringLayout, invalidation, precompute, update};
    let Some(ctx) = gpu() else { return };
    let settings = PrecomputeSettings { layout: ScatteringLayout::Separate, ..small_settings() };
    let base = Atmosphere::earth();
    let model = AtmosphereModel::new(&base).unwrap();
    let old = precompute(&ctx, &model, &settings, |_, _| {}).unwrap();
    let ran = |t: &atmo_gpu::AtmosphereTables, pass: &str| t.timings.iter().any(|p| p.pass.starts_with(pass));
    assert!(ran(&old, "transmittance") && ran(&old, "single scattering") && ran(&old, "multiple scattering"));

    let same = update(&ctx, &old, &model, &settings, |_, _| {}).unwrap();
    assert!(same.timings.is_empty(), "nothing changed, nothing ran: {:?}", same.timings);

    let mut bright_ground = base.clone();
    bright_ground.ground_albedo = 0.8;
    let model_albedo = AtmosphereModel::new(&bright_ground).unwrap();
    let u = |m: &AtmosphereModel| AtmosphereUniform::from_model(m, 0);
    assert_eq!(invalidation(&old.atmosphere, &settings, &u(&model_albedo), &settings), Invalidation::OrdersTwoAndUp);
    let albedo = update(&ctx, &old, &model_albedo, &settings, |_, _| {}).unwrap();
    for pass in ["transmittance", "direct irradiance", "single scattering"] {
        assert!(!ran(&albedo, pass), "{pass} ran for an albedo change: {:?}", albedo.timings);
    }
    assert!(ran(&albedo, "scattering density") && ran(&albedo, "multiple scattering"));
    // The same tables as a fresh precompute, and brighter ones than before.
    let fresh = precompute(&ctx, &model_albedo, &settings, |_, _| {}).unwrap();
    let multiple = |t: &atmo_gpu::AtmosphereTables| t.multiple_scattering.as_ref().unwrap().read(&ctx).unwrap();
    let (a, f, o) = (multiple(&albedo), multiple(&fresh), multiple(&old));
    assert_eq!(a, f);
    let sum = |t: &[[f32; 4]]| t.iter().map(|x| x[1] as f64).sum::<f64>();
    assert!(sum(&a) > 1.2 * sum(&o), "a brighter ground lights the sky more");

    let mut hazy = base.clone();
    hazy.mie.as_mut().expect("earth has aerosols").layers[0].extinction_per_m_at_550nm *= 2.0;
    let model_hazy = AtmosphereModel::new(&hazy).unwrap();
    assert_eq!(invalidation(&old.atmosphere, &settings, &u(&model_hazy), &settings), Invalidation::Everything);
    let t = update(&ctx, &old, &model_hazy, &settings, |_, _| {}).unwrap();
    assert!(ran(&t, "transmittance") && ran(&t, "single scattering"));

    let mut four = base.clone();
    four.wavelengths_nm = vec![440.0, 510.0, 580.0, 650.0];
    let model_four = AtmosphereModel::new(&four).unwrap();
    assert_eq!(invalidation(&old.atmosphere, &settings, &u(&model_four), &settings), Invalidation::Everything);
    // The old tables are still readable: double buffering.
    assert_eq!(multiple(&old), o);

    // The combined layout: single scattering is recomputed unless kept, transmittance never.
    for keep in [false, true] {
        let combined =
            PrecomputeSettings { layout: ScatteringLayout::Combined, keep_single_scattering: keep, ..settings };
        let old = precompute(&ctx, &model, &combined, |_, _| {}).unwrap();
        assert_eq!(old.single_rayleigh.is_some(), keep);
        assert!(old.multiple_scattering.is_none() && old.combined_scattering.is_some());
        let albedo = update(&ctx, &old, &model_albedo, &combined, |_, _| {}).unwrap();
        for pass in ["transmittance", "direct irradiance"] {
            assert!(!ran(&albedo, pass), "{pass} ran for an albedo change: {:?}", albedo.timings);
        }
        assert_eq!(ran(&albedo, "single scattering"), !keep, "{:?}", albedo.timings);
        assert!(ran(&albedo, "combine scattering"));
        let fresh = precompute(&ctx, &model_albedo, &combined, |_, _| {}).unwrap();
        let read = |t: &atmo_gpu::AtmosphereTables| t.combined_scattering.as_ref().unwrap().read(&ctx).unwrap();
        assert_eq!(read(&albedo), read(&fresh));
    }
}

/// Small tables and few directions: a whole precompute in about a second on lavapipe.
fn small_settings() -> atmo_gpu::PrecomputeSettings {
    let size = atmo_core::parameterisation::ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 };
    atmo_gpu::PrecomputeSettings {
        scattering_size: size,
        multiple_scattering_size: size,
        density_directions: [8, 16],
        irradiance_directions: [8, 16],
        ..Default::default()
    }
}

/// A precompute spread over frames: with a zero budget each `advance` runs one pass and
/// returns nothing until the tables are ready; they equal those computed at once.
#[test]
fn a_precompute_job_runs_one_pass_a_frame_within_a_zero_budget() {
    use atmo_gpu::{PrecomputeJob, Stage, precompute};
    let Some(ctx) = gpu() else { return };
    let settings = small_settings();
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let mut job = PrecomputeJob::new(&model, &settings);
    assert_eq!(job.stage(), Stage::Transmittance);
    let mut frames = 0;
    let tables = loop {
        frames += 1;
        let before = job.timings().len();
        if let Some(t) = job.advance(&ctx, std::time::Duration::ZERO, &mut |_, _| {}).unwrap() {
            break t;
        }
        // One pass a frame (the CPU's total counts as a step without a pass).
        assert!(job.timings().len() - before <= 1, "frame {frames} ran {} passes", job.timings().len() - before);
        assert!(frames < 1000);
    };
    assert!(job.is_done() && tables.converged);
    assert!(frames > 3 * tables.orders_used, "{frames} frames for {} orders", tables.orders_used);
    let at_once = precompute(&ctx, &model, &settings, |_, _| {}).unwrap();
    assert_eq!(tables.orders_used, at_once.orders_used);
    let read = |t: &atmo_gpu::AtmosphereTables| t.combined_scattering.as_ref().unwrap().read(&ctx).unwrap();
    assert_eq!(read(&tables), read(&at_once));
    assert_eq!(tables.indirect_irradiance.read(&ctx).unwrap(), at_once.indirect_irradiance.read(&ctx).unwrap());
}

/// The combined table (f16 and f32) against its CPU twin `combined_scattering_table` fed the
/// GPU's own f32 single-scattering and multiple-scattering tables: texel by texel within
/// 3e-3 relative (f16's rounding is 4.9e-4) wherever the stored value is a normal f16, and
/// within f16's subnormal spacing (2^-24 of the stored unit) below; f32 within 2.5e-3. Then
/// against the CPU reference's own tables combined: the accuracy of the whole chain, which
/// carries the single and multiple scattering errors measured above (guarded at that level).
#[test]
fn the_combined_table_matches_its_cpu_twin_in_f16_and_f32() {
    use atmo_core::parameterisation::ScatteringTableSize;
    use atmo_core::reference::combined::combined_scattering_table;
    use atmo_core::reference::solver::{ReferenceSettings, solve};
    use atmo_gpu::{Precision, PrecomputeSettings, ScatteringLayout, precompute};
    let Some(ctx) = gpu() else { return };
    let size = ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 };
    let irradiance_size = IrradianceTableSize { width: 32, height: 8 };
    let settings = PrecomputeSettings {
        scattering_size: size,
        multiple_scattering_size: size,
        irradiance_size,
        density_directions: [16, 32],
        irradiance_directions: [16, 32],
        mie_colour_size: ScatteringTableSize { r: 4, mu: 16, mu_s: 8, nu: 2 },
        layout: ScatteringLayout::Separate,
        ..PrecomputeSettings::default()
    };
    for (name, atmosphere) in [("earth", Atmosphere::earth()), ("hazy", Preset::Hazy.atmosphere())] {
        let model = AtmosphereModel::new(&atmosphere).unwrap();
        let n = model.channels.len();
        let separate = precompute(&ctx, &model, &settings, |_, _| {}).unwrap();
        let read4 = |t: &GpuTable| t.to_table4(&ctx, size, n).unwrap();
        let sr = read4(separate.single_rayleigh.as_ref().unwrap());
        let sm = separate.single_mie.as_ref().map(read4);
        let ms = read4(separate.multiple_scattering.as_ref().unwrap());
        let twin = combined_scattering_table(&model.radii, model.scattering_axes(), &sr, sm.as_ref(), &ms);
        let channels = if sm.is_some() { 4 } else { 3 };
        for precision in [Precision::F16, Precision::F32] {
            let s =
                PrecomputeSettings { layout: ScatteringLayout::Combined, combined_precision: precision, ..settings };
            let tables = precompute(&ctx, &model, &s, |_, _| {}).unwrap();
            let combined = tables.combined_scattering.as_ref().expect("combined layout");
            assert_eq!(combined.bytes_per_texel(), if precision == Precision::F16 { 8 } else { 16 });
            let scale = tables.combined_scale as f64;
            let texels = combined.read(&ctx).unwrap();
            let (mut worst, mut subnormal, mut normal_count) = (0.0f64, 0usize, 0usize);
            for (k, t) in texels.iter().enumerate() {
                for c in 0..channels {
                    let (stored, cpu) = (t[c] as f64, twin.data[k * 4 + c]);
                    let expected = cpu * scale;
                    if precision == Precision::F16 && expected.abs() < 6.1e-5 {
                        subnormal += 1;
                        // One subnormal spacing (Vulkan lets the f32 -> f16 store round toward
                        // zero; lavapipe does), plus the f32 pass's own error.
                        let spacing = 2f64.powi(-24);
                        assert!(
                            (stored - expected).abs() <= spacing + 2.5e-3 * expected.abs(),
                            "{name} texel {k} channel {c}: stored {stored:e}, expected {expected:e}"
                        );
                        continue;
                    }
                    normal_count += 1;
                    let e = if expected == 0.0 { stored.abs() } else { (stored - expected).abs() / expected.abs() };
                    if e > worst && std::env::var("ATMO_DEBUG_TABLES").is_ok() {
                        let p = atmo_core::parameterisation::scattering_texel_params(
                            &model.radii,
                            size,
                            model.scattering_axes(),
                            texel_centre(k, size),
                        );
                        eprintln!(
                            "texel {k} c {c}: stored {stored:e} expected {expected:e} sr {:e} ms {:e} p {p:?}",
                            sr.data[k * n + c.min(n - 1)],
                            ms.data[k * n + c.min(n - 1)]
                        );
                    }
                    worst = worst.max(e);
                }
            }
            // The 3e-3 in f16, 1e-3 in f32. Measured: f32 combined 1.67e-5 / 1.66e-5
            // (earth / hazy), Mie colour 7.0e-6 / 2.5e-6; f16 9.6e-4 / 9.7e-4 and 9.5e-4 /
            // 9.4e-4. Each texel reads the other table at its own coordinates moved there
            // (scattering_uvw_in_table): read at its f32 parameters, ground rays from the top
            // boundary, where the mu axis is steep, were 2.04e-3 off (Mie colour 1.45e-3).
            let bound = if precision == Precision::F16 { 3e-3 } else { 1e-3 };
            // The Mie colour table: single Mie resampled at its own size (twin resampled_table).
            if let Some(m) = &sm {
                let colour_size = s.mie_colour_size;
                let cpu = atmo_core::reference::combined::resampled_table(
                    &model.radii,
                    model.scattering_axes(),
                    m,
                    colour_size,
                );
                let gpu = tables.mie_colour.as_ref().expect("aerosols: a Mie colour table").read(&ctx).unwrap();
                // Resampling reads the table at f32 parameters: where the light is steep (the
                // shadow's edge) and dim, the value moves with them; texels dimmer than BRIGHT
                // of the peak are held to an absolute BRIGHT x 2.5e-3 of it.
                let peak = cpu.data.iter().fold(0.0f64, |a, &b| a.max(b)) * scale;
                let mut colour_worst = 0.0f64;
                for (k, t) in gpu.iter().enumerate() {
                    for c in 0..n {
                        let expected = cpu.data[k * n + c] * scale;
                        let stored = t[c] as f64;
                        if expected < (BRIGHT * peak).max(6.1e-5) {
                            assert!(
                                (stored - expected).abs() <= 2f64.powi(-24) + 2.5e-3 * BRIGHT * peak,
                                "{name} Mie colour texel {k} channel {c}: stored {stored:e}, expected {expected:e}"
                            );
                        } else {
                            colour_worst = colour_worst.max((stored - expected).abs() / expected.abs());
                        }
                    }
                }
                eprintln!("{name} Mie colour {precision:?}: largest relative error {colour_worst:.2e}");
                assert!(colour_worst <= bound, "{name} Mie colour {precision:?}: {colour_worst:.2e}");
            }
            eprintln!(
                "{name} combined {precision:?} (scale {scale}): largest relative error {worst:.2e} over {normal_count} \
                 values, {subnormal} subnormal"
            );
            assert!(worst <= bound, "{name} combined {precision:?}: {worst:.2e} > {bound:e}");
        }

        // The whole chain: the CPU reference's tables of the same layout, combined.
        let reference = solve(
            &model,
            &ReferenceSettings {
                scattering_size: size,
                multiple_scattering_size: size,
                irradiance_size,
                density_directions: [16, 32],
                irradiance_directions: [16, 32],
                epsilon: settings.epsilon,
                // The GPU's march of orders 2+.
                multiple_scattering_march: atmo_core::reference::march::MarchSettings {
                    min_steps: settings.multiple_scattering_steps as usize,
                    max_step_optical_depth: settings.max_step_optical_depth as f64,
                },
                ..ReferenceSettings::default()
            },
            |_, _| {},
        );
        let cpu = combined_scattering_table(
            &model.radii,
            model.scattering_axes(),
            &reference.single_rayleigh,
            reference.single_mie.as_ref(),
            &reference.multiple_scattering,
        );
        let tables =
            precompute(&ctx, &model, &PrecomputeSettings { layout: ScatteringLayout::Combined, ..settings }, |_, _| {})
                .unwrap();
        let scale = tables.combined_scale as f64;
        let texels = tables.combined_scattering.as_ref().unwrap().read(&ctx).unwrap();
        let mut errors = vec![];
        for (k, t) in texels.iter().enumerate() {
            let p = atmo_core::parameterisation::scattering_texel_params(
                &model.radii,
                size,
                model.scattering_axes(),
                texel_centre(k, size),
            );
            for c in 0..channels {
                let v = cpu.data[k * 4 + c];
                // The bright part of the table, the sun above -10 deg (as the order tests).
                if p.mu_s > -0.17 && v * scale > 6.1e-5 {
                    errors.push((t[c] as f64 / scale - v).abs() / v);
                }
            }
        }
        errors.sort_by(f64::total_cmp);
        let within = |b: f64| errors.partition_point(|e| *e <= b) as f64 / errors.len() as f64;
        eprintln!(
            "{name} combined f16 vs the CPU reference's tables: {:.2}% within 1e-3, {:.2}% within 3e-3, largest {:.2e}",
            100.0 * within(1e-3),
            100.0 * within(3e-3),
            errors.last().unwrap()
        );
        assert!(within(3e-3) >= 0.995, "{name}: {}", within(3e-3));
    }
}

/// The centre of texel `k` (x fastest) of a table of `size`.
fn texel_centre(k: usize, size: atmo_core::parameterisation::ScatteringTableSize) -> [f64; 3] {
    let [w, h, _] = size.extent_3d();
    let (w, h) = (w as usize, h as usize);
    [(k % w) as f64 + 0.5, ((k / w) % h) as f64 + 0.5, (k / (w * h)) as f64 + 0.5]
}

/// The render module's sky in the combined layout (`sky_radiance`, tables filtered by hand
/// and by the adapter) against its CPU twin `radiance_from_combined_table` reading the same
/// tables (the GPU's, read back), for sky directions from the ground and from 10 km: what
/// the render path itself adds: within the 1e-5 relative for both filterings
/// (measured up to 9.6e-6, in twilight). lavapipe filters with f32 weights; GPUs that
/// quantise them (to 1/256 of a texel, as Vulkan allows) would differ by more.
#[test]
fn the_combined_sky_matches_its_cpu_twin_filtered_by_hand_and_by_the_adapter() {
    use atmo_core::parameterisation::ScatteringTableSize;
    use atmo_core::place::direction_from_zenith_azimuth;
    use atmo_core::reference::solver::{ReferenceSettings, solve};
    use atmo_gpu::sky::{RenderSettings, sky_radiance_directions};
    use atmo_gpu::{Precision, PrecomputeSettings, precompute};
    let Some(ctx) = gpu() else { return };
    let size = ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 };
    let irradiance_size = IrradianceTableSize { width: 32, height: 8 };
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let n = model.channels.len();
    // A CPU solution of the same sizes, its tables then replaced by the GPU's.
    let mut twin = solve(
        &model,
        &ReferenceSettings {
            scattering_size: size,
            multiple_scattering_size: size,
            irradiance_size,
            density_directions: [8, 16],
            irradiance_directions: [8, 16],
            max_orders: 2,
            ..ReferenceSettings::default()
        },
        |_, _| {},
    );
    let mut directions = vec![];
    for i in 0..9 {
        for j in 0..8 {
            directions.push(direction_from_zenith_azimuth(2.0 + 10.0 * i as f64, 45.0 * j as f64));
        }
    }
    for precision in [Precision::F32, Precision::F16] {
        let settings = PrecomputeSettings {
            scattering_size: size,
            multiple_scattering_size: size,
            mie_colour_size: ScatteringTableSize { r: 4, mu: 16, mu_s: 8, nu: 2 },
            irradiance_size,
            density_directions: [8, 16],
            irradiance_directions: [8, 16],
            combined_precision: precision,
            ..PrecomputeSettings::default()
        };
        let tables = precompute(&ctx, &model, &settings, |_, _| {}).unwrap();
        let scale = tables.combined_scale as f64;
        let unscaled = |t: &GpuTable, s: ScatteringTableSize, channels: usize| {
            let mut cpu = t.to_table4(&ctx, s, channels).unwrap();
            cpu.data.iter_mut().for_each(|v| *v /= scale);
            cpu
        };
        let combined = unscaled(tables.combined_scattering.as_ref().unwrap(), size, 4);
        let colour = unscaled(tables.mie_colour.as_ref().unwrap(), settings.mie_colour_size, n);
        twin.transmittance.table = tables.transmittance.to_table2(&ctx, n).unwrap();
        twin.direct_irradiance = tables.direct_irradiance.to_table2(&ctx, n).unwrap();
        twin.indirect_irradiance = tables.indirect_irradiance.to_table2(&ctx, n).unwrap();
        let filterings: &[bool] = if precision == Precision::F16 { &[false, true] } else { &[false] };
        for &hardware_filtering in filterings {
            let render = RenderSettings { hardware_filtering, ..Default::default() };
            for altitude_m in [0.0, 10_000.0] {
                for sun_elevation in [-4.0f64, 3.0, 40.0] {
                    let sun = direction_from_zenith_azimuth(90.0 - sun_elevation, 130.0);
                    let gpu = sky_radiance_directions(&ctx, &tables, altitude_m, sun, &directions, &render).unwrap();
                    let r = model.radii.bottom_m + altitude_m;
                    let mut worst = 0.0f64;
                    for (k, v) in directions.iter().enumerate() {
                        let cpu = twin.radiance_from_combined_table(&combined, &colour, r, v.z, sun.z, v.dot(sun));
                        for c in 0..n {
                            if cpu[c] > 0.0 {
                                worst = worst.max((gpu[k][c] as f64 - cpu[c]).abs() / cpu[c]);
                            }
                        }
                    }
                    let bound = 1e-5;
                    eprintln!(
                        "{precision:?} filtered by {}: {altitude_m} m, sun {sun_elevation:+} deg: largest relative error {worst:.2e}",
                        if hardware_filtering { "the adapter" } else { "hand" }
                    );
                    assert!(worst <= bound, "{worst:.2e} > {bound:e}");
                }
            }
        }
    }
}

/// Fog's orders fall slowly: at epsilon 1e-2 the GPU's orders stop short of the series by
/// several percent, which the geometric tail restores (the CPU rule,
/// `geometric_tail_weights`; the CPU side is tested in atmo-core's `tests/reference/extremes.rs`): the
/// multiple-scattering and indirect-irradiance tables' sums against a run to epsilon 1e-4
/// (measured: 15 orders against 38, 4.6..6.3% short, 0.2..0.4% with the tail; irradiance
/// 1.8..3.4% and 0.1..0.5%).
#[test]
fn the_geometric_tail_stands_for_the_orders_left_out_in_fog() {
    use atmo_core::parameterisation::ScatteringTableSize;
    use atmo_gpu::{PrecomputeSettings, ScatteringLayout, precompute};
    let Some(ctx) = gpu() else { return };
    let model = AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap();
    let n = model.channels.len();
    let size = ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 };
    let base = PrecomputeSettings {
        scattering_size: size,
        multiple_scattering_size: size,
        irradiance_size: IrradianceTableSize { width: 32, height: 8 },
        density_directions: [8, 16],
        irradiance_directions: [8, 16],
        layout: ScatteringLayout::Separate,
        max_orders: 200,
        epsilon: 1e-2,
        ..PrecomputeSettings::default()
    };
    let sums = |settings: &PrecomputeSettings| {
        let t = precompute(&ctx, &model, settings, |_, _| {}).unwrap();
        let sum = |table: &GpuTable| {
            let texels = table.read(&ctx).unwrap();
            (0..n).map(|c| texels.iter().map(|v| v[c] as f64).sum::<f64>()).collect::<Vec<f64>>()
        };
        (
            t.orders_used,
            t.tail_weights.clone(),
            sum(t.multiple_scattering.as_ref().unwrap()),
            sum(&t.indirect_irradiance),
        )
    };
    let (full_orders, _, full_l, full_e) = sums(&PrecomputeSettings { epsilon: 1e-4, extrapolate_tail: false, ..base });
    let (cut_orders, _, cut_l, cut_e) = sums(&PrecomputeSettings { extrapolate_tail: false, ..base });
    let (_, weights, tail_l, tail_e) = sums(&base);
    assert!(weights.len() == n && weights.iter().all(|&w| w > 1.0), "{weights:?}");
    for c in 0..n {
        let e = |a: f64, b: f64| (a / b - 1.0).abs();
        eprintln!(
            "fog, channel {c}: {cut_orders} / {full_orders} orders: multiple scattering {:.2}% short, {:.2}% with the tail; irradiance {:.2}%, {:.2}%",
            100.0 * e(cut_l[c], full_l[c]),
            100.0 * e(tail_l[c], full_l[c]),
            100.0 * e(cut_e[c], full_e[c]),
            100.0 * e(tail_e[c], full_e[c])
        );
        assert!(e(tail_l[c], full_l[c]) < 0.3 * e(cut_l[c], full_l[c]));
        assert!(e(tail_e[c], full_e[c]) < 0.3 * e(cut_e[c], full_e[c]));
    }
}

/// The spectral mode: each group of 4 wavelengths precomputed as the RGB mode would on its
/// own, and summed into linear sRGB through the colour matching functions (twin: the CPU sum
/// of the groups' tables read back, with `SpectralToColour::weights_srgb_linear`); the
/// transmittance is the 680 / 550 / 440 nm table, the render uniform's sun the sun's linear
/// sRGB.
#[test]
fn the_spectral_mode_sums_its_groups_into_linear_srgb() {
    use atmo_core::colour::{SpectralShape, SpectralToColour};
    use atmo_core::parameterisation::ScatteringTableSize;
    use atmo_core::spectrum::{rgb_wavelengths, spectral_wavelengths};
    use atmo_gpu::{PrecomputeSettings, ScatteringLayout, TableColour, WavelengthMode, precompute};
    let Some(ctx) = gpu() else { return };
    let wavelengths = spectral_wavelengths(8);
    let with =
        |w: &[f64]| AtmosphereModel::new(&Atmosphere { wavelengths_nm: w.to_vec(), ..Atmosphere::earth() }).unwrap();
    let size = ScatteringTableSize { r: 8, mu: 32, mu_s: 8, nu: 4 };
    let settings = PrecomputeSettings {
        scattering_size: size,
        multiple_scattering_size: size,
        irradiance_size: IrradianceTableSize { width: 32, height: 8 },
        transmittance_size: TransmittanceTableSize { width: 64, height: 16 },
        density_directions: [8, 16],
        irradiance_directions: [8, 16],
        layout: ScatteringLayout::Separate,
        ..PrecomputeSettings::default()
    };
    let spectral = precompute(
        &ctx,
        &with(&wavelengths),
        &PrecomputeSettings { wavelength_mode: WavelengthMode::Spectral, ..settings },
        |_, _| {},
    )
    .unwrap();
    let groups =
        [with(&wavelengths[..4]), with(&wavelengths[4..])].map(|m| precompute(&ctx, &m, &settings, |_, _| {}).unwrap());
    let weights = SpectralToColour::new(&wavelengths, SpectralShape::Linear).weights_srgb_linear();
    assert_eq!(spectral.colour(), TableColour::LinearSrgb);
    assert_eq!(spectral.wavelengths_nm, wavelengths);
    assert_eq!(spectral.orders_used, groups.iter().map(|g| g.orders_used).max().unwrap());
    assert_eq!(spectral.tail_weights.len(), 8);
    let tables = |t: &atmo_gpu::AtmosphereTables| {
        vec![
            ("direct irradiance", t.direct_irradiance.clone()),
            ("indirect irradiance", t.indirect_irradiance.clone()),
            ("single rayleigh", t.single_rayleigh.clone().unwrap()),
            ("single mie", t.single_mie.clone().unwrap()),
            ("multiple scattering", t.multiple_scattering.clone().unwrap()),
        ]
    };
    let group_tables: Vec<_> = groups.iter().map(tables).collect();
    for (k, (name, table)) in tables(&spectral).into_iter().enumerate() {
        let got = table.read(&ctx).unwrap();
        let parts: Vec<Vec<[f32; 4]>> = group_tables.iter().map(|g| g[k].1.read(&ctx).unwrap()).collect();
        let mut worst = 0.0f64;
        for (i, texel) in got.iter().enumerate() {
            for c in 0..3 {
                // The sum and the sum of the terms' magnitudes (f32 rounding scales with it).
                let (mut expected, mut scale) = (0.0f64, 0.0f64);
                for (g, part) in parts.iter().enumerate() {
                    for ch in 0..4 {
                        let term = weights[4 * g + ch][c] * part[i][ch] as f64;
                        expected += term;
                        scale += term.abs();
                    }
                }
                if scale > 0.0 {
                    worst = worst.max((texel[c] as f64 - expected).abs() / scale);
                }
            }
            assert_eq!(texel[3], 0.0, "{name}: the fourth channel stays empty");
        }
        eprintln!("spectral mode, {name}: within {worst:.1e} of the groups' sum");
        assert!(worst < 1e-5, "{name}: {worst:e}");
    }
    // The transmittance at 680, 550, 440 nm, and the sun in linear sRGB.
    let rgb = precompute(&ctx, &with(&rgb_wavelengths()), &settings, |_, _| {}).unwrap();
    assert_eq!(spectral.transmittance.read(&ctx).unwrap(), rgb.transmittance.read(&ctx).unwrap());
    let model = with(&wavelengths);
    let sun: Vec<f64> = model.channels.iter().map(|c| c.solar_irradiance_w_m2_nm).collect();
    let sun_srgb = SpectralToColour::new(&wavelengths, SpectralShape::Linear).srgb_linear(&sun);
    for c in 0..3 {
        let e = (spectral.atmosphere.solar_irradiance[c] as f64 / sun_srgb[c] - 1.0).abs();
        assert!(e < 1e-6, "sun channel {c}: {} against {}", spectral.atmosphere.solar_irradiance[c], sun_srgb[c]);
    }
    assert_eq!(spectral.atmosphere.rayleigh_scattering, rgb.atmosphere.rayleigh_scattering);
}

/// Ozone's colour in twilight: the zenith and a view 45 deg up away from the sun, sun 0, 2
/// and 4 deg below the horizon, from 2 m, in linear sRGB, against the path tracer at 48
/// wavelengths (360..830 nm every 10 nm; 3 10^5 paths each, ~1.6% per wavelength, ~0.005 on
/// the colour). Colour is compared as each channel over the luminance (the tables' own
/// twilight error in brightness is checked elsewhere). Measured at the fast preset: the
/// spectral mode (15 wavelengths) within 0.04 (sun on the horizon), 0.06 (-2 deg), 0.19
/// (-4 deg, where these small tables are 43..63% too bright), the 3-wavelength mode 0.25,
/// 0.36, 0.58: its reconstruction misses ozone's Chappuis band and turns the twilight sky
/// violet (red over green), the defect of Bruneton's 3-wavelength path. Asserted: the
/// spectral mode within 0.1 down to -2 deg, and within half the 3-wavelength error
/// everywhere.
#[test]
fn the_spectral_mode_gives_the_twilight_sky_its_colour() {
    use atmo_core::colour::{SpectralShape, SpectralToColour};
    use atmo_core::pathtracer::{PathTracerSettings, radiance_at, view_cosines};
    use atmo_core::place::direction_from_zenith_azimuth;
    use atmo_core::spectrum::spectral_wavelengths;
    use atmo_gpu::sky::{RenderSettings, sky_radiance_directions};
    use atmo_gpu::{Quality, WavelengthMode, precompute};
    let Some(ctx) = gpu() else { return };
    let fast = Quality::Fast.settings();
    let rgb = precompute(&ctx, &AtmosphereModel::new(&Atmosphere::earth()).unwrap(), &fast, |_, _| {}).unwrap();
    let spectral_model =
        AtmosphereModel::new(&Atmosphere { wavelengths_nm: spectral_wavelengths(15), ..Atmosphere::earth() }).unwrap();
    let spectral = precompute(
        &ctx,
        &spectral_model,
        &atmo_gpu::PrecomputeSettings { wavelength_mode: WavelengthMode::Spectral, ..fast },
        |_, _| {},
    )
    .unwrap();
    let fine = spectral_wavelengths(48);
    let fine_model = AtmosphereModel::new(&Atmosphere { wavelengths_nm: fine.clone(), ..Atmosphere::earth() }).unwrap();
    let media = Medium::from_model(&fine_model);
    let fine_colour = SpectralToColour::new(&fine, SpectralShape::Linear);
    let paths = PathTracerSettings { samples: 300_000, ..PathTracerSettings::default() };
    let normalised = |c: [f64; 3]| {
        let y = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        (c.map(|v| v / y), y)
    };
    let (mut worst_spectral, mut worst_rgb) = (0.0f64, 0.0f64);
    for sun_zenith in [90.0, 92.0, 94.0] {
        let sun = direction_from_zenith_azimuth(sun_zenith, 0.0);
        for (view_zenith, azimuth) in [(0.0, 0.0), (45.0, 180.0)] {
            let view = direction_from_zenith_azimuth(view_zenith, azimuth);
            let (mu, mu_s, nu) = view_cosines(view_zenith, sun_zenith, azimuth);
            let r = fine_model.radii.bottom_m + 2.0;
            let spectrum: Vec<f64> = media.iter().map(|m| radiance_at(m, r, mu, mu_s, nu, &paths).mean).collect();
            let (truth, y_truth) = normalised(fine_colour.srgb_linear(&spectrum));
            let mut errors = [0.0; 2];
            for (k, tables) in [&spectral, &rgb].into_iter().enumerate() {
                let v =
                    sky_radiance_directions(&ctx, tables, 2.0, sun, &[view], &RenderSettings::default()).unwrap()[0];
                let (c, y) = normalised(tables.colour().srgb_linear(&v));
                errors[k] = (0..3).map(|i| (c[i] - truth[i]).abs()).fold(0.0, f64::max);
                eprintln!(
                    "sun {sun_zenith} deg, view {view_zenith} / {azimuth}: {} rgb/Y {:.3} {:.3} {:.3} (path tracer {:.3} {:.3} {:.3}), Y {:.3} / {:.3} cd/m^2",
                    ["spectral", "3 wavelengths"][k],
                    c[0],
                    c[1],
                    c[2],
                    truth[0],
                    truth[1],
                    truth[2],
                    y,
                    y_truth
                );
            }
            worst_spectral = worst_spectral.max(errors[0]);
            worst_rgb = worst_rgb.max(errors[1]);
            assert!(errors[0] < 0.5 * errors[1], "sun {sun_zenith}, view {view_zenith}: {errors:?}");
            if sun_zenith <= 92.0 {
                assert!(errors[0] < 0.1, "sun {sun_zenith}, view {view_zenith}: {errors:?}");
            }
        }
    }
    eprintln!("largest colour error (channel / Y): spectral {worst_spectral:.3}, 3 wavelengths {worst_rgb:.3}");
}

/// Pass timings from timestamp queries where the adapter's are right: every precompute pass
/// has a GPU time within its wall clock on a GPU with timestamp queries, none on a CPU
/// adapter (lavapipe writes compute-pass timestamps at its next flush:
/// `GpuContext::compute_timestamp_writes`) or without them. A sky frame's render pass is
/// timed wherever there are timestamp queries, between 1% and 100% of the frame's wall clock
/// (lavapipe, 640 x 360 per-pixel frame: 0.99); a frame with the sky-view table's compute
/// pass is not timed on a CPU adapter rather than timed in part.
#[test]
fn pass_timings_come_from_timestamp_queries_where_the_adapter_has_right_ones() {
    use atmo_gpu::precompute;
    use atmo_gpu::sky::{RenderSettings, SkyCamera, SkyPass, draw_and_time, hdr_target};
    let Some(ctx) = gpu() else { return };
    let settings = atmo_gpu::PrecomputeSettings { max_orders: 3, ..small_settings() };
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let tables = precompute(&ctx, &model, &settings, |_, _| {}).unwrap();
    let compute_timed = ctx.times_compute_passes();
    eprintln!("{} ({:?}), timestamps: {}", ctx.adapter_info.name, ctx.adapter_info.device_type, ctx.has_timestamps());
    for t in &tables.timings {
        // The accumulate step of order 2 dispatches nothing (the first sum is the table).
        match t.gpu_seconds {
            Some(g) => assert!(compute_timed && (0.0..=t.seconds).contains(&g), "{t:?}"),
            None => assert!(!compute_timed || t.pass == "accumulate (order 2)", "{t:?}"),
        }
    }
    assert_eq!(tables.gpu_seconds().is_some(), compute_timed && tables.timings.iter().all(|t| t.gpu_seconds.is_some()));

    let camera = SkyCamera { width: 640, height: 360, ..Default::default() };
    let target = hdr_target(&ctx, camera.width, camera.height);
    for (name, sky_view) in [("per pixel", None), ("sky-view table", RenderSettings::default().sky_view)] {
        let render = RenderSettings { sky_view, ..Default::default() };
        let pass = SkyPass::new(&ctx, &tables, &render, wgpu::TextureFormat::Rgba32Float).unwrap();
        let frame = draw_and_time(&ctx, &pass, &target, &camera).unwrap();
        eprintln!("{name}: {frame:?}");
        let expect_timed = ctx.has_timestamps() && (sky_view.is_none() || compute_timed);
        assert_eq!(frame.gpu_seconds.is_some(), expect_timed, "{name}: {frame:?}");
        if let Some(g) = frame.gpu_seconds {
            assert!(g >= 0.01 * frame.seconds && g <= frame.seconds, "{name}: {frame:?}");
        }
    }
}

/// A thin aerosol layer gets the table sizes, density directions and epsilon its sky was
/// measured to need (`PrecomputeSettings::for_model`, `--example fog_vs_reference`); other
/// atmospheres keep the preset's settings, and the fast preset only gains the `nu` texels.
#[test]
fn a_thin_layer_gets_the_sizes_and_orders_a_fog_needs() {
    use atmo_gpu::tables::{THIN_LAYER_ALTITUDE_ROWS, THIN_LAYER_DENSITY_DIRECTIONS, THIN_LAYER_EPSILON};
    use atmo_gpu::{PrecomputeSettings, Quality};
    let earth = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let fog = AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap();
    for quality in [Quality::Fast, Quality::Default, Quality::Accurate] {
        assert_eq!(quality.settings_for(&earth), quality.settings(), "{quality:?}");
    }
    let preset = Quality::Default.settings();
    let adapted = Quality::Default.settings_for(&fog);
    assert_eq!(adapted.scattering_size.r, THIN_LAYER_ALTITUDE_ROWS.max(preset.scattering_size.r));
    assert_eq!(adapted.multiple_scattering_size.r, THIN_LAYER_ALTITUDE_ROWS);
    assert_eq!(adapted.multiple_scattering_size.nu, preset.scattering_size.nu);
    assert_eq!(adapted.density_directions, THIN_LAYER_DENSITY_DIRECTIONS);
    assert_eq!(adapted.epsilon, THIN_LAYER_EPSILON);
    assert!(preset.epsilon > THIN_LAYER_EPSILON && preset.multiple_scattering_size.r < THIN_LAYER_ALTITUDE_ROWS);
    // Finer settings stay as they are.
    let accurate = Quality::Accurate.settings_for(&fog);
    assert_eq!(accurate.epsilon, Quality::Accurate.settings().epsilon);
    // The fast preset stays fast: the `nu` texels only.
    let fast = Quality::Fast.settings();
    let fast_fog = Quality::Fast.settings_for(&fog);
    assert_eq!(
        fast_fog,
        PrecomputeSettings {
            multiple_scattering_size: atmo_core::parameterisation::ScatteringTableSize {
                nu: fast.scattering_size.nu,
                ..fast.multiple_scattering_size
            },
            ..fast
        }
    );
}

#[test]
fn filtered_precompute_reads_give_the_loaded_reads_values() {
    use atmo_core::parameterisation::ScatteringTableSize;
    use atmo_gpu::precompute::{PreviousOrder, indirect_irradiance, multiple_scattering, scattering_density};
    let Some(mut ctx) = gpu() else { return };
    if !ctx.filtered_precompute_reads {
        // Nothing to compare: on this adapter the precompute reads by textureLoad alone.
        assert!(std::env::var("CI").as_deref() != Ok("true"), "CI's adapter (lavapipe) filters f32 textures");
        return;
    }
    let size = ScatteringTableSize { r: 8, mu: 32, mu_s: 16, nu: 4 };
    let irradiance_size = IrradianceTableSize { width: 32, height: 8 };
    // The passes whose reads are filtered: single scattering (the sun's transmittance), the
    // density's incident field, the indirect irradiance and multiple scattering (4D tables).
    let run = |ctx: &GpuContext, model: &AtmosphereModel| -> Vec<(&str, Vec<[f32; 4]>)> {
        let u = AtmosphereUniform::from_model(model, 0);
        let t = transmittance(ctx, &u, TransmittanceTableSize::default()).unwrap();
        let e0 = direct_irradiance(ctx, &u, &t, irradiance_size).unwrap();
        let (sr, sm) = atmo_gpu::precompute::single_scattering(ctx, &u, &t, size, 50, 0.05).unwrap();
        let single = PreviousOrder::Single { rayleigh: &sr, mie: sm.as_ref(), size };
        let (dr, dm) = scattering_density(ctx, model, &u, &e0, single, size, [16, 32]).unwrap();
        let e1 = indirect_irradiance(ctx, &u, single, irradiance_size, [16, 32]).unwrap();
        let ms = multiple_scattering(ctx, &u, (&dr, dm.as_ref()), size, 30, 0.1).unwrap();
        let read = |d: &GpuTable| d.read(ctx).unwrap();
        let mut tables = vec![
            ("single rayleigh", read(&sr)),
            ("density rayleigh", read(&dr)),
            ("indirect irradiance", read(&e1)),
            ("multiple scattering", read(&ms)),
        ];
        tables.extend(sm.iter().map(|m| ("single mie", read(m))));
        tables.extend(dm.iter().map(|m| ("density mie", read(m))));
        tables
    };
    for (name, atmosphere) in [("earth", Atmosphere::earth()), ("hazy", Preset::Hazy.atmosphere())] {
        let model = AtmosphereModel::new(&atmosphere).unwrap();
        ctx.filtered_precompute_reads = true;
        let filtered = run(&ctx, &model);
        ctx.filtered_precompute_reads = false;
        let loaded = run(&ctx, &model);
        ctx.filtered_precompute_reads = true;
        for ((table, f), (_, l)) in filtered.iter().zip(&loaded) {
            let peak = l.iter().flat_map(|t| t[..3].iter()).fold(0.0f32, |a, &b| a.max(b.abs()));
            assert!(peak > 0.0, "{name} {table}: no light");
            // Every texel above 1e-9 of the peak, every channel, within 1e-5 relative
            // (measured at the default preset's sizes: at most 4.6e-7 single, 4.7e-7 density,
            // 1.4e-6 multiple scattering). Below, within 1e-9 of the peak.
            let mut worst = 0.0f64;
            for (a, b) in f.iter().zip(l) {
                for c in 0..3 {
                    let (a, b) = (a[c] as f64, b[c] as f64);
                    assert!(a.is_finite() && a >= 0.0, "{name} {table}: filtered texel {a}");
                    if b.abs() > 1e-9 * peak as f64 {
                        worst = worst.max((a - b).abs() / b.abs());
                    } else {
                        assert!(a.abs() <= 2e-9 * peak as f64, "{name} {table}: {a} where the loaded read gives {b}");
                    }
                }
            }
            println!("{name} {table}: filtered against loaded reads, max relative difference {worst:.2e}");
            assert!(worst <= 1e-5, "{name} {table}: filtered reads {worst:.2e} off the loaded ones");
        }
    }
}
