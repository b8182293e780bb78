//! # atmo-gpu
//!
//! atmo's wgpu passes: the Bruneton tables precomputed with WGSL compute shaders, and the
//! WGSL functions that read them. Every WGSL physics function has an f64 twin in
//! `atmo-core`, and the tests run the WGSL on the GPU (lavapipe in CI) against it.
//!
//! Written so far (the atmo-gpu issue is open): the device ([`GpuContext`], Vulkan by
//! default, a clear error naming the driver to install when there is none), the shared WGSL
//! module (`shaders/common.wgsl`: ray geometry, density profiles, table mappings, table
//! sampling, the optical-depth march, the planet's shadow on a ray), and three precompute
//! passes, one WGSL file each: transmittance, direct irradiance and single scattering
//! (Rayleigh and Mie apart) in [`precompute`]. Not yet: scattering density, indirect
//! irradiance, multiple scattering, the render-side module, the sky pass, `atmo sky
//! --method lut`, `atmo render`, `atmo precompute`.
//!
//! ```no_run
//! use atmo_core::{Atmosphere, AtmosphereModel};
//! use atmo_gpu::{GpuContext, precompute, uniforms::AtmosphereUniform};
//!
//! let ctx = GpuContext::new()?;
//! let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
//! let atmosphere = AtmosphereUniform::from_model(&model, 0);
//! let transmittance = precompute::transmittance(&ctx, &atmosphere, Default::default())?;
//! let texels = transmittance.read(&ctx)?; // 256 x 64 rgba32float, one channel a wavelength
//! # Ok::<(), atmo_gpu::GpuError>(())
//! ```

pub mod context;
pub mod kernel;
pub mod precompute;
pub mod sky;
pub mod tables;
pub mod uniforms;

pub use context::{GpuContext, GpuError};
pub use tables::{AtmosphereTables, PrecomputeSettings, Quality, precompute};
