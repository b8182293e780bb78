//! Terrain and an obstacle in one BVH: a shadow ray, the sun's visibility with penumbra,
//! the sky a point sees, the shadow length along a view ray, and a progressive shadow map.
//!
//! `cargo run --release -p terrain --example occlusion`

use glam::{DAffine3, DVec3, Vec3};
use std::time::Duration;
use terrain::generate::fractal;
use terrain::heightmap::EARTH_RADIUS_M;
use terrain::intersect::Ray;
use terrain::mesh::{TerrainMesh, TriangleMesh};
use terrain::scene::{Occluder, OcclusionScene, QuerySettings};
use terrain::shadow_map::ShadowMapBuilder;
use terrain::triangulate::TriangulationSettings;

fn main() {
    let map = fractal(257, 257, 30.0, 800.0, 3);
    let mesh = TerrainMesh::build(&map, &TriangulationSettings::within(2.0), EARTH_RADIUS_M, None)
        .expect("a generated map triangulates");
    let mut scene = OcclusionScene::new(mesh.triangle_mesh());
    // A 100 m tower on the terrain's highest vertex.
    let top =
        mesh.positions_m.iter().copied().fold(Vec3::splat(f32::MIN), |a, p| if p.z > a.z { p } else { a }).as_dvec3();
    let tower = scene.add_obstacle(
        "tower",
        TriangleMesh::cuboid(Vec3::new(10.0, 10.0, 50.0)),
        DAffine3::from_translation(top + DVec3::Z * 50.0),
    );
    // The sun 8 deg above the west horizon (tile frame: x east, y north, z up).
    let sun = atmo_core::place::direction_from_zenith_azimuth(82.0, 270.0);
    let s = QuerySettings::default();
    let v = mesh.positions_m.len() / 2;
    let (p, n) = ((mesh.positions_m[v] + 0.05 * mesh.normals[v]).as_dvec3(), mesh.normals[v].as_dvec3());
    println!(
        "{} triangles ({} in the tower), BVH {:.1} ms",
        scene.triangle_count(),
        12,
        scene.terrain_build_time.as_secs_f64() * 1e3
    );
    println!(
        "point {p:.1}: sun blocked {}, sun disc visible {:.2}, sky visible {:.2}",
        scene.occluded(&Ray::new(p, sun, f64::INFINITY)),
        scene.sun_visibility(p, sun, &s),
        scene.sky_visibility(p, n, &s)
    );
    // A view ray crossing the tower's shadow 300 m east of it, 50 m above its foot.
    let view = Ray::new(top + DVec3::new(300.0, -100.0, 50.0), DVec3::Y, 200.0);
    println!("view ray across the tower's shadow: {:.1} m of 200 m in shadow", scene.shadow_length_m(&view, sun, &s));
    let mut builder = ShadowMapBuilder::new(&scene, sun, 512);
    let mut frames = 0;
    while !builder.refine(&scene, Duration::from_millis(4)) {
        frames += 1;
    }
    println!("512 x 512 shadow map: {} frames of 4 ms ({} texels)", frames + 1, builder.texels_traced);
    // Moving the tower re-places it without rebuilding any BVH.
    scene.set_obstacle_transform(tower, DAffine3::from_translation(top + DVec3::new(200.0, 0.0, 50.0)));
}
