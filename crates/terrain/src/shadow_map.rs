//! Sun-space shadow maps, traced with the BVH and refined progressively within a time
//! budget, so a viewer can call them every frame while the sun moves.
//!
//! The map is an orthographic grid on a plane perpendicular to the sun, fitted tightly to
//! the scene's bounding box seen from the sun. Texel `(x, y)` holds the distance along the
//! sun's rays (towards the ground) from the plane to the first occluder, or infinity. A
//! point is in shadow when its own distance from the plane exceeds its texel's by more
//! than a bias.
//!
//! Progressive refinement: texels are traced level by level, coarse to fine, on grids of
//! stride `2^L, ..., 2, 1`; until a level is complete every texel reads its nearest traced
//! ancestor, so the map is usable (blocky) after the first few milliseconds.

use crate::intersect::Ray;
use crate::scene::{Occluder, OcclusionScene};
use glam::DVec3;
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// A sun-space shadow map.
#[derive(Debug, Clone, PartialEq)]
pub struct SunShadowMap {
    /// Texels per side.
    pub resolution: usize,
    /// Unit vector towards the sun, scene frame.
    pub sun: DVec3,
    /// The plane's axes: `right` (texel x) and `up` (texel y), both perpendicular to `sun`.
    pub right: DVec3,
    /// See `right`.
    pub up: DVec3,
    /// The plane's corner at texel (0, 0)'s outer corner, scene frame, m.
    pub corner_m: DVec3,
    /// Texel size along `right` and `up`, m.
    pub texel_m: [f64; 2],
    /// Distance from the plane to the scene's far side along the rays, m.
    pub depth_range_m: f64,
    /// Distance to the first occluder per texel, m (`f32::INFINITY`: nothing), row-major.
    pub depth_m: Vec<f32>,
    /// Stride of the finest complete level (1 when the map is complete).
    pub complete_stride: usize,
}

impl SunShadowMap {
    /// An empty map fitted to `bounds` (min, max) for the sun direction `sun`.
    pub fn fitted(bounds: (DVec3, DVec3), sun: DVec3, resolution: usize) -> Self {
        let sun = sun.normalize();
        let (right, up) = plane_axes(sun);
        let (lo, hi) = bounds;
        let (mut min, mut max) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
        for k in 0..8 {
            let c = DVec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            let p = DVec3::new(c.dot(right), c.dot(up), c.dot(sun));
            min = min.min(p);
            max = max.max(p);
        }
        let margin = 1e-3 * (max - min).max_element().max(1.0);
        let (min, max) = (min - margin, max + margin);
        let resolution = resolution.max(1);
        SunShadowMap {
            resolution,
            sun,
            right,
            up,
            corner_m: min.x * right + min.y * up + max.z * sun,
            texel_m: [(max.x - min.x) / resolution as f64, (max.y - min.y) / resolution as f64],
            depth_range_m: max.z - min.z,
            depth_m: vec![f32::INFINITY; resolution * resolution],
            complete_stride: usize::MAX,
        }
    }

    /// The ray of texel `(x, y)`: from the plane, away from the sun.
    pub fn texel_ray(&self, x: usize, y: usize) -> Ray {
        let o = self.corner_m
            + (x as f64 + 0.5) * self.texel_m[0] * self.right
            + (y as f64 + 0.5) * self.texel_m[1] * self.up;
        Ray::new(o, -self.sun, self.depth_range_m)
    }

    /// Where `point` falls: texel coordinates (continuous) and its distance from the plane.
    pub fn project(&self, point: DVec3) -> (f64, f64, f64) {
        let d = point - self.corner_m;
        (d.dot(self.right) / self.texel_m[0], d.dot(self.up) / self.texel_m[1], -d.dot(self.sun))
    }

    /// The depth stored for texel `(x, y)`, read from its nearest traced ancestor while the
    /// map is not complete (infinity before the first level).
    pub fn depth(&self, x: usize, y: usize) -> f32 {
        let s = self.complete_stride;
        if s == usize::MAX {
            return f32::INFINITY;
        }
        self.depth_m[(y / s * s) * self.resolution + x / s * s]
    }

    /// The lit fraction at `point` with outward `normal`: 2 x 2 percentage-closer filtering
    /// of the depth test against a slope-scaled bias of `2 texels x tan(angle to the sun)`
    /// (clamped to 1..50 texels), which keeps grazing-sun ground free of self-shadowing. The
    /// point is not offset along its normal: under a sun `e` above the horizon a lift `h`
    /// would shorten every shadow by `h / tan e` (17 m for 1.5 m at 5 deg). A surface facing
    /// away from the sun is unlit; outside the map everything is lit.
    pub fn lit_fraction(&self, point: DVec3, normal: DVec3) -> f32 {
        let texel = self.texel_m[0].max(self.texel_m[1]);
        let cos = normal.dot(self.sun).clamp(-1.0, 1.0);
        if cos <= 0.0 {
            return 0.0; // facing away from the sun
        }
        let tan = (1.0 - cos * cos).sqrt() / cos;
        let bias = (2.0 * texel * tan).clamp(texel, 50.0 * texel);
        let (u, v, depth) = self.project(point);
        let (u, v) = (u - 0.5, v - 0.5);
        let (x0, y0) = (u.floor(), v.floor());
        let (fx, fy) = ((u - x0) as f32, (v - y0) as f32);
        let n = self.resolution as i64;
        let lit = |x: i64, y: i64| -> f32 {
            if x < 0 || y < 0 || x >= n || y >= n {
                return 1.0;
            }
            if (depth - bias) > self.depth(x as usize, y as usize) as f64 { 0.0 } else { 1.0 }
        };
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = lit(x0, y0) * (1.0 - fx) + lit(x0 + 1, y0) * fx;
        let bottom = lit(x0, y0 + 1) * (1.0 - fx) + lit(x0 + 1, y0 + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// Bytes of the depth texture (f32 per texel).
    pub fn byte_size(&self) -> usize {
        self.depth_m.len() * 4
    }
}

/// Axes of the plane perpendicular to `sun`: `right` horizontal (perpendicular to the
/// scene's up axis `z`), `up` completing the frame; any pair when the sun is at the zenith.
fn plane_axes(sun: DVec3) -> (DVec3, DVec3) {
    let right = DVec3::Z.cross(sun);
    let right = if right.length() < 1e-9 { DVec3::X } else { right.normalize() };
    (right, sun.cross(right).normalize())
}

/// Builds a [`SunShadowMap`] progressively.
#[derive(Debug, Clone)]
pub struct ShadowMapBuilder {
    /// The map so far.
    pub map: SunShadowMap,
    stride: usize,
    next_row: usize,
    /// Texels traced so far.
    pub texels_traced: usize,
}

impl ShadowMapBuilder {
    /// Starts a map of `resolution` texels per side for `scene` and the sun direction.
    pub fn new(scene: &OcclusionScene, sun: DVec3, resolution: usize) -> Self {
        let map = SunShadowMap::fitted(scene.bounds(), sun, resolution);
        let coarsest = (map.resolution / 16).max(1).next_power_of_two();
        ShadowMapBuilder { map, stride: coarsest, next_row: 0, texels_traced: 0 }
    }

    /// Whether every texel is traced.
    pub fn is_complete(&self) -> bool {
        self.map.complete_stride == 1
    }

    /// Traces texels, coarse level first, until `budget` is spent or the map is complete;
    /// returns whether it is complete. Rows of a level are traced in parallel, 8 rows of the
    /// level at a time, and the clock is read between those groups.
    pub fn refine(&mut self, scene: &impl Occluder, budget: Duration) -> bool {
        let start = Instant::now();
        while !self.is_complete() {
            let s = self.stride;
            let n = self.map.resolution;
            let rows: Vec<usize> = (self.next_row..n).step_by(s).take(8).collect();
            let coarser = 2 * s;
            let first_level = self.map.complete_stride == usize::MAX;
            let traced: Vec<(usize, f32)> = rows
                .par_iter()
                .flat_map_iter(|&y| {
                    (0..n)
                        .step_by(s)
                        .filter(move |&x| first_level || x % coarser != 0 || y % coarser != 0)
                        .map(move |x| (y * n + x, (x, y)))
                })
                .map(|(k, (x, y))| {
                    (k, scene.closest_hit(&self.map.texel_ray(x, y)).map_or(f32::INFINITY, |h| h.t_m as f32))
                })
                .collect();
            self.texels_traced += traced.len();
            for (k, d) in traced {
                self.map.depth_m[k] = d;
            }
            self.next_row = rows.last().map_or(n, |r| r + s);
            if self.next_row >= n {
                self.map.complete_stride = s;
                self.stride = (s / 2).max(1);
                self.next_row = 0;
                if s == 1 {
                    break;
                }
            }
            if start.elapsed() >= budget {
                break;
            }
        }
        self.is_complete()
    }

    /// Traces the whole map now.
    pub fn complete(mut self, scene: &impl Occluder) -> SunShadowMap {
        while !self.refine(scene, Duration::from_secs(3600)) {}
        self.map
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::TriangleMesh;
    use glam::{DAffine3, Vec3};

    fn ground_with_box() -> OcclusionScene {
        let g = 100.0;
        let ground = TriangleMesh {
            positions: vec![Vec3::new(-g, -g, 0.0), Vec3::new(g, -g, 0.0), Vec3::new(g, g, 0.0), Vec3::new(-g, g, 0.0)],
            indices: vec![[0, 1, 2], [0, 2, 3]],
        };
        let mut scene = OcclusionScene::new(ground);
        scene.add_obstacle(
            "tower",
            TriangleMesh::cuboid(Vec3::new(5.0, 5.0, 10.0)),
            DAffine3::from_translation(DVec3::new(0.0, 0.0, 10.0)),
        );
        scene
    }

    #[test]
    fn texel_depths_match_direct_rays_and_shadows_fall_behind_the_tower() {
        let scene = ground_with_box();
        let sun = DVec3::new(1.0, 0.0, 1.0).normalize(); // from the east, 45 deg up
        let map = ShadowMapBuilder::new(&scene, sun, 128).complete(&scene);
        for (x, y) in [(0, 0), (64, 64), (127, 3), (40, 90)] {
            let expected = scene.closest_hit(&map.texel_ray(x, y)).map_or(f32::INFINITY, |h| h.t_m as f32);
            assert_eq!(map.depth(x, y), expected);
        }
        // The tower is 20 m high: its shadow reaches 20 m west of its west face (x = -5).
        let up = DVec3::Z;
        assert_eq!(map.lit_fraction(DVec3::new(-15.0, 0.0, 0.0), up), 0.0);
        assert_eq!(map.lit_fraction(DVec3::new(-35.0, 0.0, 0.0), up), 1.0);
        assert_eq!(map.lit_fraction(DVec3::new(20.0, 0.0, 0.0), up), 1.0);
        assert_eq!(map.lit_fraction(DVec3::new(-15.0, 20.0, 0.0), up), 1.0);
    }

    #[test]
    fn refinement_is_progressive_and_ends_with_the_full_map() {
        let scene = ground_with_box();
        let sun = DVec3::new(0.3, -0.5, 0.8).normalize();
        let mut b = ShadowMapBuilder::new(&scene, sun, 64);
        assert!(!b.refine(&scene, Duration::ZERO));
        assert!(b.texels_traced > 0 && b.texels_traced < 64 * 64);
        let mut steps = 1;
        while !b.refine(&scene, Duration::ZERO) {
            steps += 1;
        }
        assert!(steps > 3);
        // Every texel traced exactly once.
        assert_eq!(b.texels_traced, 64 * 64);
        let full = ShadowMapBuilder::new(&scene, sun, 64).complete(&scene);
        assert_eq!(b.map, full);
    }
}
