//! Tables computed on the GPU against the CPU reference's tables of the same layout, texel
//! by texel: relative error <= 1e-3 in f32 (transmittance, direct irradiance); single
//! scattering's current accuracy, which does not meet that yet.

// Channel loops index the GPU texel and the CPU table alike.
#![allow(clippy::needless_range_loop)]

use atmo_core::parameterisation::{IrradianceTableSize, TransmittanceTableSize};
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::medium::Medium;
use atmo_core::reference::solver::direct_irradiance_table;
use atmo_core::reference::table::Table2;
use atmo_core::reference::transmittance::TransmittanceTable;
use atmo_core::{Atmosphere, AtmosphereModel, Preset};
use atmo_gpu::GpuContext;
use atmo_gpu::precompute::{GpuTable, direct_irradiance, transmittance};
use atmo_gpu::uniforms::AtmosphereUniform;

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
        // The reference converged: at least 2000 steps, none thicker than 0.01 optically.
        let settings = MarchSettings { min_steps: 2000, max_step_optical_depth: 0.01 };
        let cpu = TransmittanceTable::compute(&media, size, &settings);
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
    }
}

/// Compares a 4D table texel by texel (CPU layout: x fastest, then y, z): returns the
/// largest relative error, the largest among texels brighter than 1e-6 of the channel's
/// brightest, and the fraction of texels within 1e-3.
fn compare4(
    name: &str,
    ctx: &GpuContext,
    gpu: &GpuTable,
    cpu: &atmo_core::reference::table::Table4,
) -> (f64, f64, f64) {
    let texels = gpu.read(ctx).unwrap();
    let [w, h, d] = cpu.size.extent_3d();
    assert_eq!(texels.len(), (w * h * d) as usize);
    let mut errors = vec![];
    let mut bright_worst = (0.0f64, [0u32; 4]);
    for c in 0..cpu.channels {
        let peak = (0..cpu.data.len() / cpu.channels).map(|k| cpu.data[k * cpu.channels + c]).fold(0.0f64, f64::max);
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
                    if cv > 1e-6 * peak && e > bright_worst.0 {
                        bright_worst = (e, [x, y, z, c as u32]);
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
        "{name}: largest relative error {worst:.2e}, 99.9% {p999:.2e}, {:.3}% within 1e-3; brighter than 1e-6 of the peak: {:.2e} at {:?} (gpu {:e} cpu {:e})",
        100.0 * within,
        bright_worst.0,
        bright_worst.1,
        texels[((z * h + y) * w + x) as usize][c as usize],
        cpu.get(x, y, z, c as usize)
    );
    (worst, bright_worst.0, within)
}

/// Single scattering (Rayleigh and Mie apart) against the CPU reference's tables at a
/// reduced size (16 x 64 x 16 x 4), with the GPU's march and with a converged one.
///
/// Measured on lavapipe: 99.1% (Rayleigh) and 99.7% (Mie) of the texels within 1e-3 of the
/// CPU with the same march, 99.4% / 90% of the converged CPU table; the worst texels are
/// twilight texels 1e-6 of the table's peak and dimmer (up to 2% off, far more for texels
/// at 1e-20 of the peak, where the CPU's march cutoff and f32 meet). The 1e-3 for
/// every texel is NOT met yet: this test guards the fractions above so they cannot get
/// worse, and prints the figures.
#[test]
fn single_scattering_matches_the_cpu_reference_in_most_texels() {
    use atmo_core::parameterisation::ScatteringTableSize;
    use atmo_core::reference::solver::single_scattering_tables;
    use atmo_gpu::precompute::{SINGLE_SCATTERING_MAX_STEP_OPTICAL_DEPTH, SINGLE_SCATTERING_STEPS, single_scattering};
    let Some(ctx) = gpu() else { return };
    let size = ScatteringTableSize { r: 16, mu: 64, mu_s: 16, nu: 4 };
    for (name, atmosphere) in [("earth", Atmosphere::earth()), ("hazy", Preset::Hazy.atmosphere())] {
        let model = AtmosphereModel::new(&atmosphere).unwrap();
        let media = Medium::from_model(&model);
        let t_settings = MarchSettings { min_steps: 2000, max_step_optical_depth: 0.01 };
        let cpu_t = TransmittanceTable::compute(&media, TransmittanceTableSize::default(), &t_settings);
        let u = AtmosphereUniform::from_model(&model, 0);
        let gpu_t = transmittance(&ctx, &u, TransmittanceTableSize::default()).unwrap();
        let (gpu_r, gpu_m) = single_scattering(&ctx, &u, &gpu_t, size).unwrap();
        assert_eq!(gpu_m.is_some(), media[0].has_mie());
        // The same march as the GPU's: the implementation.
        let same = MarchSettings {
            min_steps: SINGLE_SCATTERING_STEPS as usize,
            max_step_optical_depth: SINGLE_SCATTERING_MAX_STEP_OPTICAL_DEPTH as f64,
        };
        let (cpu_r, cpu_m) = single_scattering_tables(&media, &cpu_t, size, model.mu_s_min, &same);
        let (_, _, within) = compare4(&format!("{name} single rayleigh (same march)"), &ctx, &gpu_r, &cpu_r);
        assert!(within >= 0.985, "{name}: {within}");
        if let (Some(g), Some(c)) = (&gpu_m, &cpu_m) {
            let (_, _, within) = compare4(&format!("{name} single mie (same march)"), &ctx, g, c);
            assert!(within >= 0.99, "{name}: {within}");
        }
        // A converged march: the accuracy.
        let fine = MarchSettings { min_steps: 500, max_step_optical_depth: 0.005 };
        let (cpu_r, cpu_m) = single_scattering_tables(&media, &cpu_t, size, model.mu_s_min, &fine);
        compare4(&format!("{name} single rayleigh (converged)"), &ctx, &gpu_r, &cpu_r);
        if let (Some(g), Some(c)) = (&gpu_m, &cpu_m) {
            compare4(&format!("{name} single mie (converged)"), &ctx, g, c);
        }
    }
}
