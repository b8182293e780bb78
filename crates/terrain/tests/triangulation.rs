//! The triangulation's measured maximum error never exceeds the requested one, on fractal
//! terrain and on terrain with vertical cliffs, and the measurement itself is checked by an
//! independent brute-force location of every sample.

use terrain::generate::{cliffs, fractal};
use terrain::heightmap::EARTH_RADIUS_M;
use terrain::mesh::TerrainMesh;
use terrain::triangulate::{GridTriangulation, TriangulationSettings, triangulate};

/// The error at every sample, found by testing the sample against every triangle in f64
/// barycentric coordinates (no rasterisation, no shared code with the triangulator).
fn brute_force_max_error(t: &GridTriangulation, values: &[f64]) -> f64 {
    let mut max_error: f64 = 0.0;
    for j in 0..t.height {
        for i in 0..t.width {
            let (x, y) = (i as f64, j as f64);
            let mut found = None;
            for tri in &t.triangles {
                let [a, b, c] = tri.map(|k| t.vertices[k as usize].map(|v| v as f64));
                let det = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
                let l1 = ((x - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (y - a[1])) / det;
                let l2 = ((b[0] - a[0]) * (y - a[1]) - (x - a[0]) * (b[1] - a[1])) / det;
                let l0 = 1.0 - l1 - l2;
                if l0 >= -1e-12 && l1 >= -1e-12 && l2 >= -1e-12 {
                    let z = |p: [f64; 2]| values[p[1] as usize * t.width + p[0] as usize];
                    found = Some(l0 * z(a) + l1 * z(b) + l2 * z(c));
                    break;
                }
            }
            let z = found.unwrap_or_else(|| panic!("sample {i} {j} lies in no triangle"));
            max_error = max_error.max((z - values[j * t.width + i]).abs());
        }
    }
    max_error
}

#[test]
fn measured_error_never_exceeds_the_request_on_fractal_and_cliff_terrain() {
    // Fractal relief, and terraces with 60 m vertical steps between neighbouring columns.
    let cases = [
        (fractal(257, 257, 30.0, 1200.0, 5), vec![0.25, 1.0, 4.0, 20.0]),
        (cliffs(193, 129, 10.0, 40.0, 60.0, 24, 8), vec![0.5, 2.0, 10.0]),
    ];
    for (map, errors) in cases {
        for max_error_m in errors {
            let mesh =
                TerrainMesh::build(&map, &TriangulationSettings::within(max_error_m), EARTH_RADIUS_M, None).unwrap();
            assert!(mesh.max_error_m <= max_error_m, "{} > {max_error_m}", mesh.max_error_m);
            // The bound is used, not wasted: the worst sample is close to it.
            assert!(mesh.max_error_m > 0.5 * max_error_m);
        }
    }
}

#[test]
fn the_error_measurement_agrees_with_a_brute_force_location() {
    for (map, e) in [(fractal(49, 41, 30.0, 300.0, 1), 1.5), (cliffs(41, 33, 10.0, 20.0, 30.0, 7, 2), 0.5)] {
        let values: Vec<f64> = map.heights_m.iter().map(|&h| h as f64).collect();
        let t = triangulate(map.width, map.height, &values, &TriangulationSettings::within(e)).unwrap();
        let brute = brute_force_max_error(&t, &values);
        assert!((brute - t.max_error_m).abs() < 1e-9, "brute {brute} vs measured {}", t.max_error_m);
        assert!(brute <= e);
    }
}

#[test]
fn decimation_removes_triangles_and_keeps_the_bound() {
    let map = fractal(257, 257, 30.0, 1200.0, 9);
    let values: Vec<f64> = map.heights_m.iter().map(|&h| h as f64).collect();
    let plain = TriangulationSettings { max_error_m: 1.0, decimation_passes: 0, ..Default::default() };
    let decimated = TriangulationSettings { decimation_passes: 1, ..plain };
    let a = triangulate(257, 257, &values, &plain).unwrap();
    let b = triangulate(257, 257, &values, &decimated).unwrap();
    assert!(b.max_error_m <= 1.0 && a.max_error_m <= 1.0);
    assert!(
        (b.triangles.len() as f64) < 0.97 * a.triangles.len() as f64,
        "{} vs {}",
        b.triangles.len(),
        a.triangles.len()
    );
}
