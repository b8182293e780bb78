//! # terrain
//!
//! The CPU half of atmo's hybrid shadow path: heightmaps placed on the planet's sphere,
//! adaptive meshes (greedy insertion over spade's Delaunay triangulation), obstacles, and an
//! obvhs BVH that answers light-occlusion queries (shadow rays, closest hits, sun visibility
//! with penumbra, sky visibility, shadow length along view rays, sun-space shadow maps).
//!
//! Depends only on atmo-core's geometry. Geometry is f64 planet-centred on input and f32
//! relative to a [`heightmap::TileFrame`] (east, north, up at the tile's centre) once stored.

pub mod error;
pub mod generate;
pub mod heightmap;
pub mod intersect;
pub mod mesh;
pub mod picture;
pub mod scene;
pub mod shadow_map;
pub mod surface;
pub mod triangulate;

pub use error::TerrainError;
