//! Light-occlusion queries over obvhs BVHs of the terrain and the obstacles.
//!
//! The terrain gets one compressed wide BVH (CWBVH), built once. Each obstacle gets its own
//! BVH in its own space and a transform into the scene: moving an obstacle changes only
//! its transform (no rebuild of anything). A ray is transformed into an obstacle's space
//! in f64 (the parameter `t` is unchanged by an affine map).
//!
//! Exactness: the BVH traverses in f32 over boxes padded to cover the f32 rounding of the
//! ray, and every candidate triangle is tested by the f64 watertight test of
//! [`crate::intersect`]. The brute-force queries ([`BruteForce`]) loop over every triangle
//! with the same test, so both give the same answers; the BVH only saves work.

use crate::intersect::{Ray, ShearedRay, ray_box};
use crate::mesh::TriangleMesh;
use glam::{DAffine3, DVec3, Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::{Boundable, BvhBuildParams};
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Sun disc angular radius seen from Earth, radians (0.2666 deg).
pub const SUN_ANGULAR_RADIUS_RAD: f64 = 0.004_653;

/// A triangle set with its BVH: triangles are stored in BVH order.
#[derive(Debug, Clone)]
struct Blas {
    bvh: CwBvh,
    /// Corners in BVH order, f32 in the set's own space.
    triangles: Vec<[Vec3; 3]>,
    /// The input index of each BVH-order triangle.
    original: Vec<u32>,
    /// Half the padding added to every primitive box, m.
    min: DVec3,
    max: DVec3,
}

struct PaddedBox(Aabb);
impl Boundable for PaddedBox {
    fn aabb(&self) -> Aabb {
        self.0
    }
}

impl Blas {
    fn build(mesh: &TriangleMesh) -> Self {
        let tris: Vec<[Vec3; 3]> = (0..mesh.indices.len()).map(|k| mesh.triangle(k)).collect();
        let (mut min, mut max) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for t in &tris {
            for p in t {
                min = min.min(*p);
                max = max.max(*p);
            }
        }
        if tris.is_empty() {
            return Blas {
                bvh: CwBvh::default(),
                triangles: vec![],
                original: vec![],
                min: DVec3::ZERO,
                max: DVec3::ZERO,
            };
        }
        // Cover the f32 rounding of ray origins and directions over the set's extent.
        let extent = (max - min).max_element().max(max.abs().max_element()).max(min.abs().max_element());
        let pad = 1e-3 + 4e-6 * extent;
        let boxes: Vec<PaddedBox> = tris
            .iter()
            .map(|t| {
                let lo = t[0].min(t[1]).min(t[2]) - pad;
                let hi = t[0].max(t[1]).max(t[2]) + pad;
                PaddedBox(Aabb::new(Vec3A::from(lo), Vec3A::from(hi)))
            })
            .collect();
        let mut core_time = Duration::ZERO;
        let bvh = obvhs::cwbvh::builder::build_cwbvh(&boxes, BvhBuildParams::medium_build(), &mut core_time);
        let triangles = bvh.primitive_indices.iter().map(|&i| tris[i as usize]).collect();
        Blas {
            original: bvh.primitive_indices.clone(),
            bvh,
            triangles,
            min: (min - pad).as_dvec3(),
            max: (max + pad).as_dvec3(),
        }
    }

    fn corners(&self, k: usize) -> [DVec3; 3] {
        self.triangles[k].map(|p| p.as_dvec3())
    }

    fn f32_ray(ray: &Ray) -> Option<obvhs::ray::Ray> {
        let o = ray.origin_m.as_vec3();
        // obvhs picks slab sides by `direction < 0` but inverts -0.0 to -1/ε: a -0.0
        // component makes every box miss. Adding +0.0 turns -0.0 into +0.0.
        let d = ray.direction.as_vec3() + Vec3::ZERO;
        if !o.is_finite() || !d.is_finite() || d == Vec3::ZERO {
            return None;
        }
        let t_max = if ray.t_max_m.is_finite() { (ray.t_max_m as f32).next_up() } else { f32::INFINITY };
        Some(obvhs::ray::Ray::new(Vec3A::from(o), Vec3A::from(d), 0.0, t_max))
    }

    /// Any hit in the ray's range.
    fn occluded(&self, ray: &Ray) -> bool {
        if self.triangles.is_empty() || ray_box(ray, self.min, self.max).is_none() {
            return false;
        }
        let Some(r32) = Self::f32_ray(ray) else { return false };
        let sheared = ShearedRay::new(ray);
        !self.bvh.ray_traverse_miss(r32, |_, id| {
            let [a, b, c] = self.corners(id);
            if sheared.intersect(a, b, c).is_some() { 0.0 } else { f32::INFINITY }
        })
    }

    /// The closest hit: (t, input triangle index, corners).
    fn closest(&self, ray: &Ray) -> Option<(f64, usize)> {
        if self.triangles.is_empty() || ray_box(ray, self.min, self.max).is_none() {
            return None;
        }
        let r32 = Self::f32_ray(ray)?;
        let sheared = ShearedRay::new(ray);
        let mut best: Option<(f64, usize)> = None;
        let mut hit = obvhs::ray::RayHit::none();
        self.bvh.ray_traverse(r32, &mut hit, |_, id| {
            let [a, b, c] = self.corners(id);
            match sheared.intersect(a, b, c) {
                Some(t) => {
                    if best.is_none_or(|(bt, bid)| t < bt || (t == bt && (self.original[id] as usize) < bid)) {
                        best = Some((t, self.original[id] as usize));
                    }
                    // Prune only beyond the f64 hit: round the f32 bound up.
                    (t as f32).next_up()
                }
                None => f32::INFINITY,
            }
        });
        best
    }
}

/// An obstacle: a mesh in its own space, its BVH, and where it stands in the scene.
#[derive(Debug, Clone)]
pub struct Obstacle {
    /// A name for messages (its file, or what generated it).
    pub name: String,
    blas: Blas,
    mesh: TriangleMesh,
    transform: DAffine3,
    inverse: DAffine3,
    world_min: DVec3,
    world_max: DVec3,
}

impl Obstacle {
    /// The obstacle's transform (its space to the scene frame).
    pub fn transform(&self) -> DAffine3 {
        self.transform
    }

    /// The obstacle's mesh in its own space.
    pub fn mesh(&self) -> &TriangleMesh {
        &self.mesh
    }

    fn place(&mut self, transform: DAffine3) {
        self.transform = transform;
        self.inverse = transform.inverse();
        let (mut lo, mut hi) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
        for k in 0..8 {
            let c = DVec3::new(
                if k & 1 == 0 { self.blas.min.x } else { self.blas.max.x },
                if k & 2 == 0 { self.blas.min.y } else { self.blas.max.y },
                if k & 4 == 0 { self.blas.min.z } else { self.blas.max.z },
            );
            let p = transform.transform_point3(c);
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let pad = 1e-3 + 1e-9 * hi.abs().max(lo.abs()).max_element();
        self.world_min = lo - pad;
        self.world_max = hi + pad;
    }

    fn local_ray(&self, ray: &Ray) -> Ray {
        Ray {
            origin_m: self.inverse.transform_point3(ray.origin_m),
            direction: self.inverse.transform_vector3(ray.direction),
            ..*ray
        }
    }
}

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HitTarget {
    /// Triangle `triangle` of the terrain mesh.
    Terrain {
        /// Index into the terrain mesh's triangles.
        triangle: usize,
    },
    /// Triangle `triangle` of obstacle `obstacle`.
    Obstacle {
        /// The obstacle's id (its index in the order added).
        obstacle: usize,
        /// Index into the obstacle mesh's triangles.
        triangle: usize,
    },
}

/// A closest hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit (m along a unit direction).
    pub t_m: f64,
    /// What was hit.
    pub target: HitTarget,
}

/// Settings of the sampled queries. Defaults: 16 sun-disc samples with the sun's angular
/// radius, 64 sky samples, 32 steps along a view ray refined by 16 bisections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuerySettings {
    /// Rays per point across the sun's disc (penumbra).
    pub sun_samples: usize,
    /// Angular radius of the sun's disc, radians (0: a point sun).
    pub sun_angular_radius_rad: f64,
    /// Rays per point over the hemisphere (sky visibility).
    pub sky_samples: usize,
    /// Evenly spaced shadow tests along a view ray.
    pub shadow_steps: usize,
    /// Bisections locating each lit/shadowed boundary between two steps.
    pub shadow_bisections: usize,
}

impl Default for QuerySettings {
    fn default() -> Self {
        QuerySettings {
            sun_samples: 16,
            sun_angular_radius_rad: SUN_ANGULAR_RADIUS_RAD,
            sky_samples: 64,
            shadow_steps: 32,
            shadow_bisections: 16,
        }
    }
}

/// The directions to the sun's disc: `n` points of equal area on the disc (a Fibonacci
/// spiral, radius `tan(angular radius) √((k + ½)/n)`), one direction when the radius is 0.
pub fn sun_disc_directions(sun: DVec3, angular_radius_rad: f64, n: usize) -> Vec<DVec3> {
    let sun = sun.normalize();
    if angular_radius_rad <= 0.0 || n <= 1 {
        return vec![sun];
    }
    let (u, v) = sun.any_orthonormal_pair();
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let tan = angular_radius_rad.tan();
    (0..n)
        .map(|k| {
            let r = tan * ((k as f64 + 0.5) / n as f64).sqrt();
            let (s, c) = (k as f64 * golden).sin_cos();
            (sun + r * (c * u + s * v)).normalize()
        })
        .collect()
}

/// Cosine-distributed directions about `normal`: `n` points of equal area on the unit
/// disc (Fibonacci spiral) lifted to the hemisphere (Malley's method), so the fraction of
/// unblocked rays estimates the cosine-weighted sky visibility.
pub fn cosine_directions(normal: DVec3, n: usize) -> Vec<DVec3> {
    let normal = normal.normalize();
    let (u, v) = normal.any_orthonormal_pair();
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|k| {
            let r2 = (k as f64 + 0.5) / n as f64;
            let r = r2.sqrt();
            let (s, c) = (k as f64 * golden).sin_cos();
            (r * c * u + r * s * v + (1.0 - r2).sqrt() * normal).normalize()
        })
        .collect()
}

/// The scene: terrain and obstacles, and the queries the renderer asks.
#[derive(Debug, Clone, Default)]
pub struct OcclusionScene {
    terrain: Option<Blas>,
    terrain_mesh: TriangleMesh,
    obstacles: Vec<Obstacle>,
    /// Time the terrain's BVH took to build.
    pub terrain_build_time: Duration,
}

/// The answers every query is built from; implemented by the BVH scene and by the
/// brute-force loop, so the sampled queries are written once.
pub trait Occluder: Sync {
    /// Whether anything lies on the ray within `(t_min, t_max)`.
    fn occluded(&self, ray: &Ray) -> bool;
    /// The closest hit within `(t_min, t_max)`.
    fn closest_hit(&self, ray: &Ray) -> Option<Hit>;

    /// The visible fraction of the sun's disc from `point` (0: umbra, 1: fully lit).
    fn sun_visibility(&self, point: DVec3, sun: DVec3, settings: &QuerySettings) -> f32 {
        let dirs = sun_disc_directions(sun, settings.sun_angular_radius_rad, settings.sun_samples);
        let lit = dirs.iter().filter(|d| !self.occluded(&Ray::new(point, **d, f64::INFINITY))).count();
        lit as f32 / dirs.len() as f32
    }

    /// The cosine-weighted fraction of the sky `point` sees about `normal`.
    fn sky_visibility(&self, point: DVec3, normal: DVec3, settings: &QuerySettings) -> f32 {
        let dirs = cosine_directions(normal, settings.sky_samples.max(1));
        let open = dirs.iter().filter(|d| !self.occluded(&Ray::new(point, **d, f64::INFINITY))).count();
        open as f32 / dirs.len() as f32
    }

    /// Metres of the view ray (unit direction) in the shadow of the sun (a point sun):
    /// `shadow_steps + 1` evenly spaced tests, each lit/shadowed change located by
    /// bisection.
    fn shadow_length_m(&self, view: &Ray, sun: DVec3, settings: &QuerySettings) -> f64 {
        let sun = sun.normalize();
        let (t0, t1) = (view.t_min_m, view.t_max_m);
        if t1.partial_cmp(&t0) != Some(std::cmp::Ordering::Greater) || !t1.is_finite() {
            return 0.0;
        }
        let shadowed = |t: f64| self.occluded(&Ray::new(view.at(t), sun, f64::INFINITY));
        let n = settings.shadow_steps.max(1);
        let dt = (t1 - t0) / n as f64;
        let mut total = 0.0;
        let mut prev = shadowed(t0);
        for k in 1..=n {
            let (a, b) = (t0 + (k - 1) as f64 * dt, if k == n { t1 } else { t0 + k as f64 * dt });
            let next = shadowed(b);
            if prev == next {
                if prev {
                    total += b - a;
                }
            } else {
                let (mut lo, mut hi) = (a, b);
                for _ in 0..settings.shadow_bisections {
                    let mid = 0.5 * (lo + hi);
                    if shadowed(mid) == prev { lo = mid } else { hi = mid }
                }
                let edge = 0.5 * (lo + hi);
                total += if prev { edge - a } else { b - edge };
            }
            prev = next;
        }
        total
    }
}

impl OcclusionScene {
    /// A scene with terrain triangles (in the tile frame; may be empty).
    pub fn new(terrain: TriangleMesh) -> Self {
        let start = Instant::now();
        let blas = (!terrain.indices.is_empty()).then(|| Blas::build(&terrain));
        OcclusionScene { terrain: blas, terrain_mesh: terrain, obstacles: vec![], terrain_build_time: start.elapsed() }
    }

    /// Adds an obstacle (its BVH is built here, in its own space) and returns its id.
    pub fn add_obstacle(&mut self, name: impl Into<String>, mesh: TriangleMesh, transform: DAffine3) -> usize {
        let blas = Blas::build(&mesh);
        let mut o = Obstacle {
            name: name.into(),
            blas,
            mesh,
            transform,
            inverse: DAffine3::IDENTITY,
            world_min: DVec3::ZERO,
            world_max: DVec3::ZERO,
        };
        o.place(transform);
        self.obstacles.push(o);
        self.obstacles.len() - 1
    }

    /// Moves obstacle `id`: only its transform changes, no BVH is rebuilt.
    pub fn set_obstacle_transform(&mut self, id: usize, transform: DAffine3) {
        self.obstacles[id].place(transform);
    }

    /// The obstacles, in the order added.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The terrain's triangles.
    pub fn terrain(&self) -> &TriangleMesh {
        &self.terrain_mesh
    }

    /// Total triangles (terrain and obstacles).
    pub fn triangle_count(&self) -> usize {
        self.terrain_mesh.indices.len() + self.obstacles.iter().map(|o| o.mesh.indices.len()).sum::<usize>()
    }

    /// The scene's bounding box, m (empty scene: a point at the origin).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let mut lo = DVec3::splat(f64::MAX);
        let mut hi = DVec3::splat(f64::MIN);
        if let Some(t) = &self.terrain {
            lo = lo.min(t.min);
            hi = hi.max(t.max);
        }
        for o in &self.obstacles {
            lo = lo.min(o.world_min);
            hi = hi.max(o.world_max);
        }
        if lo.x > hi.x { (DVec3::ZERO, DVec3::ZERO) } else { (lo, hi) }
    }

    /// The brute-force twin of this scene: the same triangles and transforms, no BVH.
    pub fn brute_force(&self) -> BruteForce<'_> {
        BruteForce { scene: self }
    }

    /// Sun visibility for many points, in parallel, in coherent order: points are sorted by
    /// the Morton code of their position across the sun's direction, so neighbouring rays
    /// walk the same BVH nodes.
    pub fn sun_visibility_batch(&self, points: &[DVec3], sun: DVec3, settings: &QuerySettings) -> Vec<f32> {
        let order = coherent_order(points, sun);
        let mut out = vec![0.0; points.len()];
        let values: Vec<(usize, f32)> = order
            .par_chunks(256)
            .flat_map_iter(|chunk| chunk.iter().map(|&k| (k, self.sun_visibility(points[k], sun, settings))))
            .collect();
        for (k, v) in values {
            out[k] = v;
        }
        out
    }

    /// Sky visibility for many points with their normals (per-vertex data for the GPU's
    /// sky irradiance), in parallel and in coherent order like
    /// [`Self::sun_visibility_batch`].
    pub fn sky_visibility_batch(&self, points: &[DVec3], normals: &[DVec3], settings: &QuerySettings) -> Vec<f32> {
        let order = coherent_order(points, DVec3::Z);
        let mut out = vec![0.0; points.len()];
        let values: Vec<(usize, f32)> = order
            .par_chunks(64)
            .flat_map_iter(|chunk| chunk.iter().map(|&k| (k, self.sky_visibility(points[k], normals[k], settings))))
            .collect();
        for (k, v) in values {
            out[k] = v;
        }
        out
    }

    /// Shadow-ray answers (`true`: blocked) for many rays, in parallel, in the given order.
    pub fn occluded_batch(&self, rays: &[Ray]) -> Vec<bool> {
        rays.par_iter().map(|r| self.occluded(r)).collect()
    }
}

/// The order of `points` along a Z-curve over the plane perpendicular to `direction`.
pub fn coherent_order(points: &[DVec3], direction: DVec3) -> Vec<usize> {
    let (u, v) = direction.normalize_or(DVec3::Z).any_orthonormal_pair();
    let (mut lo, mut hi) = (glam::DVec2::splat(f64::MAX), glam::DVec2::splat(f64::MIN));
    let proj: Vec<glam::DVec2> = points.iter().map(|p| glam::DVec2::new(p.dot(u), p.dot(v))).collect();
    for p in &proj {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let scale = (hi - lo).max(glam::DVec2::splat(1e-9));
    let spread = |x: u32| {
        let mut x = x as u64 & 0xFFFF;
        x = (x | (x << 8)) & 0x00FF_00FF;
        x = (x | (x << 4)) & 0x0F0F_0F0F;
        x = (x | (x << 2)) & 0x3333_3333;
        (x | (x << 1)) & 0x5555_5555
    };
    let mut keyed: Vec<(u64, usize)> = proj
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let q = ((*p - lo) / scale * 65535.0).as_uvec2();
            (spread(q.x) | (spread(q.y) << 1), k)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, k)| k).collect()
}

impl Occluder for OcclusionScene {
    fn occluded(&self, ray: &Ray) -> bool {
        if let Some(t) = &self.terrain
            && t.occluded(ray)
        {
            return true;
        }
        self.obstacles
            .iter()
            .any(|o| ray_box(ray, o.world_min, o.world_max).is_some() && o.blas.occluded(&o.local_ray(ray)))
    }

    fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        let mut best = self
            .terrain
            .as_ref()
            .and_then(|t| t.closest(ray))
            .map(|(t, k)| Hit { t_m: t, target: HitTarget::Terrain { triangle: k } });
        for (id, o) in self.obstacles.iter().enumerate() {
            let limit = best.map_or(ray.t_max_m, |b| b.t_m.next_up());
            let bounded = Ray { t_max_m: limit, ..*ray };
            if ray_box(&bounded, o.world_min, o.world_max).is_none() {
                continue;
            }
            if let Some((t, k)) = o.blas.closest(&o.local_ray(&bounded))
                && best.is_none_or(|b| t < b.t_m)
            {
                best = Some(Hit { t_m: t, target: HitTarget::Obstacle { obstacle: id, triangle: k } });
            }
        }
        best
    }
}

/// The scene's brute-force twin: every query tests every triangle with the same f64
/// watertight test. For tests and for checking answers, not for speed.
pub struct BruteForce<'a> {
    scene: &'a OcclusionScene,
}

impl BruteForce<'_> {
    fn sets(&self) -> impl Iterator<Item = (Option<usize>, &TriangleMesh, Option<&Obstacle>)> {
        std::iter::once((None, &self.scene.terrain_mesh, None))
            .chain(self.scene.obstacles.iter().enumerate().map(|(k, o)| (Some(k), &o.mesh, Some(o))))
    }
}

impl Occluder for BruteForce<'_> {
    fn occluded(&self, ray: &Ray) -> bool {
        self.sets().any(|(_, mesh, obstacle)| {
            let r = obstacle.map_or(*ray, |o| o.local_ray(ray));
            let s = ShearedRay::new(&r);
            (0..mesh.indices.len()).any(|k| {
                let [a, b, c] = mesh.triangle(k).map(|p| p.as_dvec3());
                s.intersect(a, b, c).is_some()
            })
        })
    }

    fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        for (id, mesh, obstacle) in self.sets() {
            let r = obstacle.map_or(*ray, |o| o.local_ray(ray));
            let s = ShearedRay::new(&r);
            for k in 0..mesh.indices.len() {
                let [a, b, c] = mesh.triangle(k).map(|p| p.as_dvec3());
                if let Some(t) = s.intersect(a, b, c)
                    && best.is_none_or(|h| t < h.t_m)
                {
                    let target = match id {
                        None => HitTarget::Terrain { triangle: k },
                        Some(obstacle) => HitTarget::Obstacle { obstacle, triangle: k },
                    };
                    best = Some(Hit { t_m: t, target });
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_quad() -> TriangleMesh {
        TriangleMesh {
            positions: vec![
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(-1.0, 1.0, 0.0),
            ],
            indices: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    #[test]
    fn a_quad_blocks_what_crosses_it() {
        let scene = OcclusionScene::new(unit_quad());
        assert!(scene.occluded(&Ray::new(DVec3::new(0.3, 0.2, 1.0), DVec3::NEG_Z, 2.0)));
        assert!(!scene.occluded(&Ray::new(DVec3::new(0.3, 0.2, 1.0), DVec3::NEG_Z, 0.5)));
        assert!(!scene.occluded(&Ray::new(DVec3::new(1.3, 0.2, 1.0), DVec3::NEG_Z, 2.0)));
        // Exactly through the shared diagonal and the shared corner.
        assert!(scene.occluded(&Ray::new(DVec3::new(0.5, 0.5, 1.0), DVec3::NEG_Z, 2.0)));
        assert!(scene.occluded(&Ray::new(DVec3::new(0.0, 0.0, 3.0), DVec3::NEG_Z, 4.0)));
        let hit = scene.closest_hit(&Ray::new(DVec3::new(-0.5, 0.5, 2.0), DVec3::NEG_Z, 10.0)).unwrap();
        assert!((hit.t_m - 2.0).abs() < 1e-9);
        assert_eq!(hit.target, HitTarget::Terrain { triangle: 1 });
    }

    #[test]
    fn moving_an_obstacle_moves_its_shadow_only() {
        let mut scene = OcclusionScene::new(unit_quad());
        let id = scene.add_obstacle(
            "box",
            TriangleMesh::cuboid(Vec3::splat(0.5)),
            DAffine3::from_translation(DVec3::new(0.0, 0.0, 5.0)),
        );
        let up = Ray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, 100.0);
        assert!(scene.occluded(&up));
        let hit = scene.closest_hit(&up).unwrap();
        assert!((hit.t_m - 3.5).abs() < 1e-9);
        assert!(matches!(hit.target, HitTarget::Obstacle { obstacle: 0, .. }));
        let before = scene.terrain_build_time;
        scene.set_obstacle_transform(id, DAffine3::from_translation(DVec3::new(10.0, 0.0, 5.0)));
        assert!(!scene.occluded(&up));
        assert_eq!(scene.terrain_build_time, before);
        // A scaled and rotated obstacle keeps t in scene metres.
        scene.set_obstacle_transform(
            id,
            DAffine3::from_scale_rotation_translation(
                DVec3::splat(2.0),
                glam::DQuat::from_rotation_z(0.3),
                DVec3::new(0.0, 0.0, 5.0),
            ),
        );
        assert!((scene.closest_hit(&up).unwrap().t_m - 3.0).abs() < 1e-9);
    }

    #[test]
    fn sampled_directions_have_their_distributions() {
        let sun = DVec3::new(0.3, 0.1, 0.9).normalize();
        for d in sun_disc_directions(sun, 0.01, 32) {
            assert!(d.angle_between(sun) <= 0.01 + 1e-12);
        }
        let n = DVec3::Z;
        let dirs = cosine_directions(n, 4096);
        // Mean cosine of a cosine-weighted hemisphere is 2/3.
        let mean = dirs.iter().map(|d| d.z).sum::<f64>() / dirs.len() as f64;
        assert!((mean - 2.0 / 3.0).abs() < 1e-3, "{mean}");
    }

    #[test]
    fn sampled_queries_on_a_wall() {
        // An infinite-looking wall x = 0 between z = 0 and z = 10: a point at x = 1 on the
        // ground sees half the sky from the wall side blocked (about atan(10)/...).
        let wall = TriangleMesh {
            positions: vec![
                Vec3::new(0.0, -1e4, 0.0),
                Vec3::new(0.0, 1e4, 0.0),
                Vec3::new(0.0, 1e4, 10.0),
                Vec3::new(0.0, -1e4, 10.0),
            ],
            indices: vec![[0, 1, 2], [0, 2, 3]],
        };
        let scene = OcclusionScene::new(wall);
        let s = QuerySettings::default();
        // Sun in the west (-x) at 45 deg: the ground at x < 10 is in shadow.
        let sun = DVec3::new(-1.0, 0.0, 1.0).normalize();
        assert_eq!(scene.sun_visibility(DVec3::new(5.0, 0.0, 0.01), sun, &s), 0.0);
        assert_eq!(scene.sun_visibility(DVec3::new(15.0, 0.0, 0.01), sun, &s), 1.0);
        let edge = scene.sun_visibility(DVec3::new(10.0, 0.0, 0.0), sun, &s);
        assert!(edge > 0.2 && edge < 0.8, "penumbra {edge}");
        // A horizontal view ray along x at 1 m: shadowed from x = 1 to x = 9 (z = 1: the
        // shadow edge is where x = 10 - z).
        let view = Ray::new(DVec3::new(0.5, 0.0, 1.0), DVec3::X, 20.0);
        let len = scene.shadow_length_m(&view, sun, &s);
        assert!((len - 8.5).abs() < 1e-3, "shadow length {len}");
        // Sky visibility next to the wall: less than 1, more than 1/2.
        let v = scene.sky_visibility(DVec3::new(1.0, 0.0, 0.01), DVec3::Z, &s);
        assert!(v > 0.5 && v < 0.95, "{v}");
    }

    #[test]
    fn coherent_order_is_a_permutation() {
        let pts: Vec<DVec3> = (0..1000).map(|k| DVec3::new((k * 37 % 101) as f64, (k * 11 % 97) as f64, 0.0)).collect();
        let mut o = coherent_order(&pts, DVec3::Z);
        o.sort_unstable();
        assert_eq!(o, (0..1000).collect::<Vec<_>>());
    }
}
