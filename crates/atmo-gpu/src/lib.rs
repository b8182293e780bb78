//! # atmo-gpu
//!
//! The wgpu precompute and render passes of atmo (issue: atmo-gpu). Not written yet: this
//! crate holds no code so far. The CPU reference in `atmo-core` is the ground truth the
//! GPU tables will be tested against.
