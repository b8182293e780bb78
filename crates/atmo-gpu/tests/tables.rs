//! Tables computed on the GPU against the CPU reference's tables of the same layout, texel
//! by texel: relative error <= 1e-3 in f32.

use atmo_core::parameterisation::TransmittanceTableSize;
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::medium::Medium;
use atmo_core::reference::transmittance::TransmittanceTable;
use atmo_core::{Atmosphere, AtmosphereModel, Preset};
use atmo_gpu::GpuContext;
use atmo_gpu::precompute::transmittance;
use atmo_gpu::uniforms::AtmosphereUniform;

fn gpu() -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(ctx) => Some(ctx),
        Err(e) if std::env::var("CI").is_ok_and(|v| v == "true") => panic!("CI=true and no GPU: {e}"),
        Err(e) => {
            eprintln!("skipped, no GPU: {e}");
            None
        }
    }
}

/// The CPU march gives up below 1e-12 (and returns 0): texels the CPU holds as 0 must be
/// under that on the GPU too; the others within 1e-3 relative.
const CPU_CUTOFF: f64 = 1e-12;

#[test]
fn transmittance_table_matches_the_cpu_reference_texel_by_texel() {
    let Some(ctx) = gpu() else { return };
    for (name, atmosphere) in
        [("earth", Atmosphere::earth()), ("hazy", Preset::Hazy.atmosphere()), ("fog", Preset::Fog.atmosphere())]
    {
        let model = AtmosphereModel::new(&atmosphere).unwrap();
        let size = TransmittanceTableSize::default();
        // The reference converged: at least 2000 steps, none thicker than 0.01 optically.
        let settings = MarchSettings { min_steps: 2000, max_step_optical_depth: 0.01 };
        let cpu = TransmittanceTable::compute(&Medium::from_model(&model), size, &settings);
        let table = transmittance(&ctx, &AtmosphereUniform::from_model(&model, 0), size).unwrap();
        let texels = table.read(&ctx).unwrap();
        assert_eq!(texels.len(), (size.width * size.height) as usize);
        let mut worst = (0.0f64, 0usize, 0usize);
        for y in 0..size.height {
            for x in 0..size.width {
                let g = texels[(y * size.width + x) as usize];
                for c in 0..model.channels.len() {
                    let (gv, cv) = (g[c] as f64, cpu.table.get(x, y, c));
                    if cv == 0.0 {
                        assert!(
                            gv < CPU_CUTOFF * 1.001,
                            "{name} texel {x} {y} channel {c}: GPU {gv}, CPU below its cutoff"
                        );
                        continue;
                    }
                    let e = (gv - cv).abs() / cv;
                    if e > worst.0 {
                        worst = (e, x as usize, y as usize);
                    }
                }
            }
        }
        eprintln!("{name}: transmittance largest relative error {:.2e} at texel {} {}", worst.0, worst.1, worst.2);
        assert!(worst.0 <= 1e-3, "{name}: {:.2e}", worst.0);
        assert_eq!(table.byte_size(), 256 * 64 * 16);
    }
}
