//! Every BVH query answers exactly as the brute-force f64 loop over all triangles, on
//! more than 100 000 random rays per scene (terrain alone; terrain with obstacles), and
//! rays aimed at the terrain's shared vertices and edges never leak through.

use glam::{DAffine3, DQuat, DVec3, Vec3};
use rand_pcg::Pcg64;
use rand_pcg::rand_core::{Rng, SeedableRng};
use rayon::prelude::*;
use terrain::generate::fractal;
use terrain::heightmap::EARTH_RADIUS_M;
use terrain::intersect::Ray;
use terrain::mesh::{TerrainMesh, TriangleMesh};
use terrain::scene::{Occluder, OcclusionScene, QuerySettings};
use terrain::triangulate::TriangulationSettings;

const RAYS: usize = 100_000;

fn uniform(rng: &mut Pcg64) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

fn unit(rng: &mut Pcg64) -> DVec3 {
    let z = 2.0 * uniform(rng) - 1.0;
    let phi = std::f64::consts::TAU * uniform(rng);
    let s = (1.0 - z * z).sqrt();
    DVec3::new(s * phi.cos(), s * phi.sin(), z)
}

/// A 3 km fractal tile triangulated to 12 m (a few thousand triangles, so the brute force
/// stays affordable).
fn terrain_scene() -> (OcclusionScene, TerrainMesh) {
    let map = fractal(101, 101, 30.0, 600.0, 42);
    // The top octaves are rough: 12 m leaves ~4400 triangles.
    let max_error_m = 12.0;
    let mesh = TerrainMesh::build(&map, &TriangulationSettings::within(max_error_m), EARTH_RADIUS_M, None).unwrap();
    (OcclusionScene::new(mesh.triangle_mesh()), mesh)
}

fn with_obstacles(mut scene: OcclusionScene, mesh: &TerrainMesh, rng: &mut Pcg64) -> OcclusionScene {
    for k in 0..25 {
        let p = mesh.positions_m[(rng.next_u64() % mesh.positions_m.len() as u64) as usize].as_dvec3();
        let half = Vec3::new(
            5.0 + 40.0 * uniform(rng) as f32,
            5.0 + 40.0 * uniform(rng) as f32,
            10.0 + 80.0 * uniform(rng) as f32,
        );
        let t = DAffine3::from_scale_rotation_translation(
            DVec3::splat(0.5 + uniform(rng)),
            DQuat::from_axis_angle(unit(rng), uniform(rng) * 3.0),
            p + DVec3::new(0.0, 0.0, half.z as f64 * 0.5),
        );
        scene.add_obstacle(format!("box {k}"), TriangleMesh::cuboid(half), t);
    }
    scene
}

/// Random rays: half with uniform directions from anywhere in and around the scene, half
/// aimed at random terrain vertices (with a `t_max` short of, near, or beyond them).
fn random_rays(scene: &OcclusionScene, mesh: &TerrainMesh, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let (lo, hi) = scene.bounds();
    let size = hi - lo;
    (0..n)
        .map(|k| {
            let o = lo - 0.2 * size + 1.4 * size * DVec3::new(uniform(&mut rng), uniform(&mut rng), uniform(&mut rng));
            let origin = DVec3::new(o.x, o.y, lo.z + (hi.z - lo.z + 500.0) * uniform(&mut rng));
            if k % 2 == 0 {
                let t_max = if k % 4 == 0 { f64::INFINITY } else { size.length() * uniform(&mut rng) };
                Ray::new(origin, unit(&mut rng), t_max)
            } else {
                let target = mesh.positions_m[(rng.next_u64() % mesh.positions_m.len() as u64) as usize].as_dvec3();
                let d = target - origin;
                let len = d.length();
                Ray::new(origin, d / len, len * (0.9 + 0.2 * uniform(&mut rng)))
            }
        })
        .collect()
}

fn check_exact(scene: &OcclusionScene, rays: &[Ray]) -> (usize, usize) {
    let brute = scene.brute_force();
    let results: Vec<(bool, bool)> = rays
        .par_iter()
        .map(|r| {
            let (a, b) = (scene.occluded(r), brute.occluded(r));
            assert_eq!(a, b, "occluded differs on {r:?}");
            let (h, g) = (scene.closest_hit(r), brute.closest_hit(r));
            assert_eq!(h, g, "closest hit differs on {r:?}");
            assert_eq!(a, h.is_some());
            (a, matches!(h.map(|h| h.target), Some(terrain::scene::HitTarget::Obstacle { .. })))
        })
        .collect();
    (results.iter().filter(|r| r.0).count(), results.iter().filter(|r| r.1).count())
}

#[test]
fn terrain_alone_matches_brute_force() {
    let (scene, mesh) = terrain_scene();
    assert!(scene.triangle_count() > 1000, "{}", scene.triangle_count());
    let rays = random_rays(&scene, &mesh, RAYS, 1);
    let (hits, _) = check_exact(&scene, &rays);
    // Both outcomes are well represented.
    assert!(hits > RAYS / 5 && hits < RAYS * 4 / 5, "{hits} hits");
}

#[test]
fn terrain_with_obstacles_matches_brute_force() {
    let (scene, mesh) = terrain_scene();
    let mut rng = Pcg64::seed_from_u64(7);
    let mut scene = with_obstacles(scene, &mesh, &mut rng);
    let rays = random_rays(&scene, &mesh, RAYS, 2);
    let (hits, obstacle_hits) = check_exact(&scene, &rays);
    assert!(hits > RAYS / 5 && obstacle_hits > 1000, "{hits} hits, {obstacle_hits} on obstacles");
    // Move every obstacle: still exact.
    for id in 0..scene.obstacles().len() {
        let t = scene.obstacles()[id].transform();
        scene.set_obstacle_transform(id, DAffine3::from_translation(DVec3::new(120.0, -80.0, 5.0)) * t);
    }
    check_exact(&scene, &rays[..RAYS / 4]);
}

#[test]
fn sampled_queries_match_brute_force() {
    let (scene, mesh) = terrain_scene();
    let mut rng = Pcg64::seed_from_u64(9);
    let scene = with_obstacles(scene, &mesh, &mut rng);
    let brute = scene.brute_force();
    let s = QuerySettings::default();
    // A low sun from the south-west: long shadows.
    let sun = DVec3::new(-0.6, -0.7, 0.12).normalize();
    let points: Vec<DVec3> = (0..4000)
        .map(|k| {
            let v = k * 7919 % mesh.positions_m.len();
            mesh.positions_m[v].as_dvec3() + 0.05 * mesh.normals[v].as_dvec3()
        })
        .collect();
    // 4000 points x 16 disc rays = 64 000 rays.
    let batch = scene.sun_visibility_batch(&points, sun, &s);
    let expected: Vec<f32> = points.par_iter().map(|p| brute.sun_visibility(*p, sun, &s)).collect();
    assert_eq!(batch, expected);
    let shadowed = batch.iter().filter(|v| **v == 0.0).count();
    let penumbra = batch.iter().filter(|v| **v > 0.0 && **v < 1.0).count();
    assert!(shadowed > 200 && shadowed < 3800, "{shadowed} in shadow");
    assert!(penumbra > 0, "no penumbra at all");
    // 600 points x 64 sky rays = 38 400 rays.
    let sky: Vec<(f32, f32)> = (0..600)
        .into_par_iter()
        .map(|k| {
            let v = k * 104_729 % mesh.positions_m.len();
            let (p, n) =
                (mesh.positions_m[v].as_dvec3() + 0.05 * mesh.normals[v].as_dvec3(), mesh.normals[v].as_dvec3());
            (scene.sky_visibility(p, n, &s), brute.sky_visibility(p, n, &s))
        })
        .collect();
    assert!(sky.iter().all(|(a, b)| a == b));
    let (pts, normals): (Vec<DVec3>, Vec<DVec3>) = (0..600)
        .map(|k| {
            let v = k * 104_729 % mesh.positions_m.len();
            (mesh.positions_m[v].as_dvec3() + 0.05 * mesh.normals[v].as_dvec3(), mesh.normals[v].as_dvec3())
        })
        .unzip();
    assert_eq!(scene.sky_visibility_batch(&pts, &normals, &s), sky.iter().map(|v| v.0).collect::<Vec<_>>());
    assert!(sky.iter().any(|(a, _)| *a < 0.9));
    // 300 view rays (each ~33 + 16 per boundary shadow rays): shadow lengths identical.
    let (lo, hi) = scene.bounds();
    let lengths: Vec<(f64, f64)> = (0..300)
        .into_par_iter()
        .map(|k| {
            let mut rng = Pcg64::seed_from_u64(k);
            let o = DVec3::new(
                lo.x + (hi.x - lo.x) * uniform(&mut rng),
                lo.y + (hi.y - lo.y) * uniform(&mut rng),
                hi.z + 50.0,
            );
            let d = DVec3::new(2.0 * uniform(&mut rng) - 1.0, 2.0 * uniform(&mut rng) - 1.0, -0.3).normalize();
            let view = Ray::new(o, d, 2000.0);
            (scene.shadow_length_m(&view, sun, &s), brute.shadow_length_m(&view, sun, &s))
        })
        .collect();
    assert!(lengths.iter().all(|(a, b)| a == b));
    assert!(lengths.iter().any(|(a, _)| *a > 10.0));
}

#[test]
fn rays_at_shared_vertices_and_edges_never_leak() {
    let (scene, mesh) = terrain_scene();
    let brute = scene.brute_force();
    let mut rng = Pcg64::seed_from_u64(3);
    let corners = |t: usize| mesh.indices[t].map(|i| mesh.positions_m[i as usize].as_dvec3());
    let normal = |t: usize| {
        let [a, b, c] = corners(t);
        (b - a).cross(c - a).normalize()
    };
    let mut around = vec![Vec::new(); mesh.positions_m.len()];
    for (t, tri) in mesh.indices.iter().enumerate() {
        for &v in tri {
            around[v as usize].push(t);
        }
    }
    // Vertices and edges inside the tile (a point of the tile's outer edge, rounded, may
    // fall just outside the mesh: a miss there is not a leak), with the triangles that
    // share them.
    let inner = |v: u32| {
        let [c, r] = mesh.grid_vertices[v as usize];
        c > 0 && r > 0 && c < 100 && r < 100
    };
    let mut targets: Vec<(DVec3, Vec<usize>)> = (0..mesh.positions_m.len() as u32)
        .filter(|&v| inner(v))
        .map(|v| (mesh.positions_m[v as usize].as_dvec3(), around[v as usize].clone()))
        .collect();
    for (t, tri) in mesh.indices.iter().enumerate().step_by(2) {
        let [a, b, c] = corners(t);
        for ((p, q), (i, j)) in
            [(a, b), (b, c), (c, a)].into_iter().zip([(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])])
        {
            if !(inner(i) || inner(j)) {
                continue;
            }
            let shared: Vec<usize> =
                around[i as usize].iter().copied().filter(|k| around[j as usize].contains(k)).collect();
            targets.push((p.lerp(q, 0.5), shared.clone()));
            targets.push((p.lerp(q, uniform(&mut rng)), shared));
        }
    }
    let (lo, hi) = scene.bounds();
    let leaks: usize = targets
        .par_iter()
        .enumerate()
        .map(|(k, (target, sharing))| {
            let mut rng = Pcg64::seed_from_u64(k as u64 + 1000);
            // From high above, down onto the target, from a direction that crosses the
            // surface there (every triangle sharing the target faces the ray); a ray that
            // only grazes a silhouette vertex or edge touches the surface without crossing
            // it, and may rightly miss by a rounding error.
            let mut d = DVec3::NEG_Z;
            for _ in 0..20 {
                let o = DVec3::new(
                    lo.x + (hi.x - lo.x) * uniform(&mut rng),
                    lo.y + (hi.y - lo.y) * uniform(&mut rng),
                    hi.z + 100.0 + 3000.0 * uniform(&mut rng),
                );
                let c = (*target - o).normalize();
                if sharing.iter().all(|&t| normal(t).dot(c) < -1e-3) {
                    d = c;
                    break;
                }
            }
            let o = *target - 2000.0 * d;
            let r = Ray::new(o, d, 2001.0);
            let hit = scene.closest_hit(&r);
            assert_eq!(hit, brute.closest_hit(&r));
            usize::from(!scene.occluded(&r) || hit.is_none())
        })
        .sum();
    assert!(targets.len() > 10_000);
    assert_eq!(leaks, 0, "{leaks} of {} rays leaked through the mesh", targets.len());
}
