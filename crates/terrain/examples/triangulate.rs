//! Triangulates a generated 1025 x 1025 fractal heightmap to 1 m error and prints the
//! triangle count, the measured error and the time.
//!
//! `cargo run --release -p terrain --example triangulate [max_error_m]`

use terrain::generate::fractal;
use terrain::triangulate::{TriangulationSettings, triangulate};

fn main() {
    let max_error_m: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(1.0);
    let map = fractal(1025, 1025, 30.0, 1500.0, 7);
    let values: Vec<f64> = map.heights_m.iter().map(|&h| h as f64).collect();
    if let Ok(p) = std::env::var("DUMP") {
        std::fs::write(p, values.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
    }
    let start = std::time::Instant::now();
    let t = triangulate(map.width, map.height, &values, &TriangulationSettings::within(max_error_m))
        .expect("a generated map triangulates");
    println!(
        "{} x {} samples, max error {max_error_m} m: {} triangles, {} vertices, measured error {:.3} m, {:.2} s",
        map.width,
        map.height,
        t.triangles.len(),
        t.vertices.len(),
        t.max_error_m,
        start.elapsed().as_secs_f64()
    );
}
