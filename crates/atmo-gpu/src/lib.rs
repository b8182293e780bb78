//! # atmo-gpu
//!
//! atmo's wgpu passes: the Bruneton tables precomputed with WGSL compute shaders, and the
//! WGSL functions that read them. Every WGSL physics function has an f64 twin in
//! `atmo-core`, and the tests run the WGSL on the GPU (lavapipe in CI) against it.
//!
//! - [`GpuContext`]: the device (Vulkan by default; a clear error naming the driver to
//!   install when there is none).
//! - [`precompute()`] / [`update()`]: every table of the Bruneton method ([`AtmosphereTables`]),
//!   one WGSL file a pass (`shaders/`), orders of scattering until they converge, pass
//!   timings and table sizes; [`PrecomputeSettings`] and the [`Quality`] presets; an update
//!   re-runs only the passes a change invalidates ([`Invalidation`]).
//! - [`sky`]: the render side for renderers (`sky_module_wgsl`: sky radiance, the sun's
//!   disc, aerial perspective with light shafts, surface irradiance), the full-screen HDR
//!   [`sky::SkyPass`] (per pixel, or from a sky-view table rebuilt each frame), headless
//!   renders, per-direction radiance and per-point aerial perspective.
//!
//! [`PrecomputeJob`] runs the same a pass at a time, within a time budget a frame.
//!
//! The renderer reads one combined f16 scattering table by default ([`ScatteringLayout`]):
//! 9.7 MB of tables at the default preset.
//!
//! Not yet: more than 4 wavelengths on the GPU.
//!
//! ```no_run
//! use atmo_core::{Atmosphere, AtmosphereModel};
//! use atmo_gpu::{GpuContext, Quality, precompute};
//!
//! let ctx = GpuContext::new()?;
//! let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
//! let tables = precompute(&ctx, &model, &Quality::Default.settings(), |_, _| {})?;
//! let texels = tables.transmittance.read(&ctx)?; // 256 x 64 rgba32float, one channel a wavelength
//! println!("{} orders, {} bytes, {} texels", tables.orders_used, tables.byte_size(), texels.len());
//! # Ok::<(), atmo_gpu::GpuError>(())
//! ```

pub mod context;
pub mod kernel;
pub mod precompute;
pub mod sky;
pub mod tables;
pub mod uniforms;

pub use context::{GpuContext, GpuError};
pub use precompute::Precision;
pub use tables::{
    AtmosphereTables, Invalidation, PrecomputeJob, PrecomputeSettings, Quality, ScatteringLayout, Stage, TableColour,
    WavelengthMode, invalidation, precompute, update,
};
