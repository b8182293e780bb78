//! The CPU reference: f64 solvers written from the light-transport equations, the ground
//! truth every other path of atmo is judged against.
//!
//! - [`medium`]: an atmosphere at one wavelength, flattened for the inner loops;
//! - [`march`]: integration along rays, nodes placed by optical depth;
//! - [`transmittance`]: direct transmittance and the transmittance table;
//! - [`table`]: CPU tables in the GPU textures' layout, sampled like a GPU sampler;
//! - [`aerial`]: aerial perspective (camera to a point, light shafts) and surface irradiance;
//! - [`combined`]: the renderer's one-table layout (Rayleigh + orders 2+, Mie's first channel);
//! - [`quadrature`]: direction sets for sphere and hemisphere integrals;
//! - [`solver`]: single scattering, irradiance, scattering density and multiple scattering
//!   by orders until convergence, and the radiance at any `(r, mu, mu_s, nu)`.

pub mod aerial;
pub mod combined;
pub mod march;
pub mod medium;
pub mod quadrature;
pub mod solver;
pub mod table;
pub mod transmittance;

pub use march::{MarchSettings, StepRule};
pub use medium::Medium;
pub use solver::{CoarseOrders, OrdersSolver, ReferenceSettings, ReferenceSolution, solve};
