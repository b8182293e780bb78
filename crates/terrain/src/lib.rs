//! # terrain
//!
//! Heightmaps triangulated with spade and an obvhs BVH for light-occlusion queries
//! (issue: terrain). Not written yet: this crate holds no code so far.
