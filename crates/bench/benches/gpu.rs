//! GPU work on whatever adapter `GpuContext::new` finds (lavapipe here), the wait for the
//! GPU included: the transmittance table per atmosphere, the full precompute per quality
//! preset (standard Earth), and a 1280 x 720 sky frame per preset (from a sky-view table,
//! per pixel from the combined f16 tables and from the separate f32 tables, and with single
//! scattering marched).
//!
//! `cargo bench -p bench --bench gpu`

use atmo_core::parameterisation::TransmittanceTableSize;
use atmo_core::{Atmosphere, AtmosphereModel, Preset};
use atmo_gpu::precompute::transmittance;
use atmo_gpu::sky::{RenderSettings, SkyCamera, SkyPass, draw_and_wait, hdr_target, hdr_target_of};
use atmo_gpu::uniforms::AtmosphereUniform;
use atmo_gpu::{GpuContext, PrecomputeSettings, Quality, ScatteringLayout, precompute};
use criterion::{Criterion, criterion_group, criterion_main};

fn passes(c: &mut Criterion) {
    // Without a GPU: a message and nothing timed, or a failure with CI=true.
    let Some(ctx) = GpuContext::for_tests() else { return };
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

    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let mut g = c.benchmark_group("gpu_precompute_earth");
    g.sample_size(10);
    for quality in [Quality::Fast, Quality::Default] {
        let settings = quality.settings();
        g.bench_function(format!("{quality:?}").to_lowercase(), |b| {
            b.iter(|| precompute(&ctx, &model, &settings, |_, _| {}).unwrap())
        });
    }
    g.finish();

    let mut g = c.benchmark_group("gpu_sky_frame_1280x720");
    g.sample_size(10);
    for quality in [Quality::Fast, Quality::Default] {
        let combined = precompute(&ctx, &model, &quality.settings(), |_, _| {}).unwrap();
        let separate_settings = PrecomputeSettings { layout: ScatteringLayout::Separate, ..quality.settings() };
        let separate = precompute(&ctx, &model, &separate_settings, |_, _| {}).unwrap();
        // The preset's combined f16 tables drawn from a sky-view table (the default) and per
        // pixel, the separate f32 tables per pixel, and single scattering marched per pixel.
        let per_pixel = RenderSettings { sky_view: None, ..Default::default() };
        let marched = RenderSettings { march_single_scattering: true, ..per_pixel };
        for (variant, tables, render) in [
            ("sky_view", &combined, RenderSettings::default()),
            ("per_pixel", &combined, per_pixel),
            ("separate_per_pixel", &separate, per_pixel),
            ("marched", &separate, marched),
        ] {
            let name = format!("{}_{variant}", format!("{quality:?}").to_lowercase());
            // The pass built once, as a renderer does; each frame: draw and wait (no read-back).
            let pass = SkyPass::new(&ctx, tables, &render, wgpu::TextureFormat::Rgba32Float).unwrap();
            let camera = SkyCamera::default();
            let target = hdr_target(&ctx, camera.width, camera.height);
            g.bench_function(name, |b| b.iter(|| draw_and_wait(&ctx, &pass, &target, &camera).unwrap()));
        }
        // A renderer's HDR buffer is usually Rgba16Float (half the bytes a pixel to write).
        let pass = SkyPass::new(&ctx, &combined, &RenderSettings::default(), wgpu::TextureFormat::Rgba16Float).unwrap();
        let camera = SkyCamera::default();
        let target = hdr_target_of(&ctx, camera.width, camera.height, wgpu::TextureFormat::Rgba16Float);
        let name = format!("{}_sky_view_rgba16float", format!("{quality:?}").to_lowercase());
        g.bench_function(name, |b| b.iter(|| draw_and_wait(&ctx, &pass, &target, &camera).unwrap()));
    }
    g.finish();
}

criterion_group!(benches, passes);
criterion_main!(benches);
