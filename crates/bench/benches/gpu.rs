//! GPU precompute passes on whatever adapter `GpuContext::new` finds (lavapipe here):
//! the transmittance table per preset, with the wait for the GPU included.
//!
//! `cargo bench -p bench --bench gpu`

use atmo_core::parameterisation::TransmittanceTableSize;
use atmo_core::{Atmosphere, AtmosphereModel, Preset};
use atmo_gpu::GpuContext;
use atmo_gpu::precompute::transmittance;
use atmo_gpu::uniforms::AtmosphereUniform;
use criterion::{Criterion, criterion_group, criterion_main};

fn passes(c: &mut Criterion) {
    let ctx = match GpuContext::new() {
        Ok(ctx) => ctx,
        Err(e) => {
            eprintln!("no GPU, GPU benchmarks skipped: {e}");
            return;
        }
    };
    eprintln!("adapter: {} ({:?})", ctx.adapter_info.name, ctx.adapter_info.backend);
    let mut g = c.benchmark_group("gpu_transmittance_256x64");
    g.sample_size(10);
    for (name, atmosphere) in
        [("earth", Atmosphere::earth()), ("hazy", Preset::Hazy.atmosphere()), ("fog", Preset::Fog.atmosphere())]
    {
        let u = AtmosphereUniform::from_model(&AtmosphereModel::new(&atmosphere).unwrap(), 0);
        g.bench_function(name, |b| {
            b.iter(|| {
                let table = transmittance(&ctx, &u, TransmittanceTableSize::default()).unwrap();
                ctx.wait().unwrap();
                table
            })
        });
    }
    g.finish();
}

criterion_group!(benches, passes);
criterion_main!(benches);
