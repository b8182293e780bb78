//! # atmo-gpu
//!
//! atmo's wgpu passes: the Bruneton tables precomputed with WGSL compute shaders, and the
//! WGSL functions that read them. Every WGSL physics function has an f64 twin in
//! `atmo-core`, and the tests run the WGSL on the GPU (lavapipe in CI) against it.

pub mod context;
pub mod kernel;
pub mod precompute;
pub mod uniforms;

pub use context::{GpuContext, GpuError};
