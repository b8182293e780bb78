//! Terrain benchmarks on a 1025 x 1025 fractal heightmap (30 m spacing, 1500 m relief):
//! triangulation at 1 m error by terrain and by the `delatin` crate (a peer running the same
//! greedy-insertion algorithm, on the same heights), the BVH build, shadow rays towards a
//! low sun from terrain points per core (batched in coherent order, and one at a time in
//! random order), and a 512 x 512 sun-space shadow map.
//!
//! `cargo bench -p bench --bench terrain`; the triangle counts are printed first.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use std::hint::black_box;
use terrain::generate::fractal;
use terrain::heightmap::EARTH_RADIUS_M;
use terrain::intersect::Ray;
use terrain::mesh::TerrainMesh;
use terrain::scene::{Occluder, OcclusionScene, coherent_order};
use terrain::shadow_map::ShadowMapBuilder;
use terrain::triangulate::{TriangulationSettings, triangulate};

const SIDE: usize = 1025;

fn heights() -> Vec<f64> {
    fractal(SIDE, SIDE, 30.0, 1500.0, 7).heights_m.iter().map(|&h| h as f64).collect()
}

fn triangulation(c: &mut Criterion) {
    let values = heights();
    let settings = TriangulationSettings::within(1.0);
    let greedy = TriangulationSettings { decimation_passes: 0, ..settings };
    let ours = triangulate(SIDE, SIDE, &values, &settings).unwrap();
    let ours_greedy = triangulate(SIDE, SIDE, &values, &greedy).unwrap();
    let (_, peer) = delatin::triangulate(&values, (SIDE, SIDE), delatin::Error(1.0)).unwrap();
    eprintln!(
        "1025x1025 fractal at 1 m: terrain {} triangles (measured error {:.3} m), terrain without decimation {}, \
         delatin {} triangles, regular grid {}",
        ours.triangles.len(),
        ours.max_error_m,
        ours_greedy.triangles.len(),
        peer.len(),
        2 * (SIDE - 1) * (SIDE - 1)
    );
    let mut g = c.benchmark_group("triangulate_1025_1m");
    g.sample_size(10);
    g.bench_function("terrain", |b| b.iter(|| triangulate(SIDE, SIDE, black_box(&values), &settings).unwrap()));
    g.bench_function("terrain_greedy_only", |b| {
        b.iter(|| triangulate(SIDE, SIDE, black_box(&values), &greedy).unwrap())
    });
    g.bench_function("delatin", |b| {
        b.iter(|| delatin::triangulate(black_box(&values), (SIDE, SIDE), delatin::Error(1.0)).unwrap())
    });
    g.finish();
}

fn scene_and_points() -> (OcclusionScene, TerrainMesh, Vec<DVec3>) {
    let map = fractal(SIDE, SIDE, 30.0, 1500.0, 7);
    let mesh = TerrainMesh::build(&map, &TriangulationSettings::within(1.0), EARTH_RADIUS_M, None).unwrap();
    let scene = OcclusionScene::new(mesh.triangle_mesh());
    // 100 000 terrain points, 5 cm above the surface, in scattered order.
    let n = mesh.positions_m.len();
    let points =
        (0..100_000).map(|k| k * 7919 % n).map(|v| (mesh.positions_m[v] + 0.05 * mesh.normals[v]).as_dvec3()).collect();
    (scene, mesh, points)
}

fn bvh_and_shadows(c: &mut Criterion) {
    let (scene, mesh, points) = scene_and_points();
    let mut g = c.benchmark_group("terrain_bvh");
    g.sample_size(10);
    g.bench_function(BenchmarkId::new("build", mesh.indices.len()), |b| {
        b.iter(|| OcclusionScene::new(black_box(mesh.triangle_mesh())))
    });
    g.finish();

    // A low sun: 5 deg above the horizon, from the west-south-west.
    let sun = atmo_core::place::direction_from_zenith_azimuth(85.0, 250.0);
    let one_core = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let order = coherent_order(&points, sun);
    let coherent: Vec<Ray> = order.iter().map(|&k| Ray::new(points[k], sun, f64::INFINITY)).collect();
    let scattered: Vec<Ray> = points.iter().map(|&p| Ray::new(p, sun, f64::INFINITY)).collect();
    let blocked = scene.occluded_batch(&coherent).iter().filter(|b| **b).count();
    eprintln!("low-sun shadow rays: {blocked} of {} blocked", coherent.len());
    let mut g = c.benchmark_group("shadow_rays_low_sun_one_core");
    g.sample_size(10);
    g.throughput(Throughput::Elements(coherent.len() as u64));
    g.bench_function("batched_coherent", |b| {
        b.iter(|| one_core.install(|| scene.occluded_batch(black_box(&coherent))))
    });
    g.bench_function("single_scattered", |b| {
        b.iter(|| scattered.iter().filter(|r| scene.occluded(black_box(r))).count())
    });
    g.bench_function("single_coherent", |b| {
        b.iter(|| coherent.iter().filter(|r| scene.occluded(black_box(r))).count())
    });
    // obvhs as shipped: its f32 triangles and intersection, same triangles and rays.
    let tris: Vec<obvhs::triangle::Triangle> = (0..mesh.indices.len())
        .map(|k| {
            let [v0, v1, v2] = mesh.indices[k].map(|i| glam::Vec3A::from(mesh.positions_m[i as usize]));
            obvhs::triangle::Triangle { v0, v1, v2 }
        })
        .collect();
    let bvh = obvhs::cwbvh::builder::build_cwbvh_from_tris(
        &tris,
        obvhs::BvhBuildParams::medium_build(),
        &mut std::time::Duration::ZERO.clone(),
    );
    let shipped = |rays: &[Ray]| {
        rays.iter()
            .filter(|r| {
                let ray = obvhs::ray::Ray::new(
                    r.origin_m.as_vec3a(),
                    r.direction.as_vec3a() + glam::Vec3A::ZERO,
                    0.0,
                    f32::INFINITY,
                );
                !bvh.ray_traverse_miss(ray, |ray, id| tris[bvh.primitive_indices[id] as usize].intersect(ray))
            })
            .count()
    };
    eprintln!("obvhs as shipped: {} of {} blocked", shipped(&coherent), coherent.len());
    g.bench_function("obvhs_shipped_scattered", |b| b.iter(|| shipped(black_box(&scattered))));
    g.bench_function("obvhs_shipped_coherent", |b| b.iter(|| shipped(black_box(&coherent))));
    g.finish();

    let mut g = c.benchmark_group("shadow_map_512");
    g.sample_size(10);
    g.bench_function("one_core", |b| {
        b.iter(|| one_core.install(|| ShadowMapBuilder::new(&scene, sun, 512).complete(&scene)))
    });
    g.bench_function("all_cores", |b| b.iter(|| ShadowMapBuilder::new(&scene, sun, 512).complete(&scene)));
    g.finish();
}

criterion_group!(benches, triangulation, bvh_and_shadows);
criterion_main!(benches);
