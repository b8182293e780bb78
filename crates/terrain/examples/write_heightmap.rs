//! Writes a generated heightmap as a 16-bit greyscale PNG (10 cm per grey level), to try
//! `atmo terrain` without downloading data:
//!
//! ```sh
//! cargo run --release -p terrain --example write_heightmap -- fractal alps.png
//! cargo run --release -- terrain --heightmap alps.png --scale 0.1 --spacing 30 --lat 46 --lon 7.5 \
//!     --max-error 1 --sun-zenith 80 --sun-azimuth 240 --shadow-map alps-shadow.png --resolution 2048
//! ```
//!
//! Shapes: `fractal` (1025², 3000 m of relief), `ridge` (801 x 201, 100 m), `cliffs`
//! (513², 60 m steps).

use terrain::generate::{cliffs, fractal, ridge};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (shape, out) = match args.as_slice() {
        [_, shape, out] => (shape.as_str(), out.as_str()),
        _ => {
            eprintln!("usage: write_heightmap fractal|ridge|cliffs OUT.png");
            std::process::exit(2);
        }
    };
    let map = match shape {
        "fractal" => fractal(1025, 1025, 30.0, 3000.0, 11),
        "ridge" => ridge(801, 201, 5.0, 600, 100.0, 200.0),
        "cliffs" => cliffs(513, 513, 10.0, 200.0, 60.0, 64, 4),
        other => {
            eprintln!("unknown shape {other}: fractal, ridge or cliffs");
            std::process::exit(2);
        }
    };
    let img = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(map.width as u32, map.height as u32, |x, y| {
        image::Luma([(map.height_m(x as usize, y as usize) / 0.1).round().clamp(0.0, 65535.0) as u16])
    });
    if let Err(e) = img.save(out) {
        eprintln!("cannot write {out}: {e}");
        std::process::exit(1);
    }
    println!("{out}: {} x {} samples, 0.1 m per level", map.width, map.height);
}
