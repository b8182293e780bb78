//! Surface properties aligned with a heightmap: a linear-colour albedo and a specular
//! reflectance per sample, from images or from documented rules on height and slope.

use crate::error::TerrainError;
use crate::heightmap::Heightmap;
use std::path::Path;

/// What the ground reflects at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Diffuse (Lambertian) albedo, linear RGB in [0, 1].
    pub albedo: [f32; 3],
    /// Specular reflectance at normal incidence, in [0, 1] (water 0.02, snow 0.05).
    pub reflectance: f32,
}

/// Rules that derive a surface from height and slope when no image is given.
///
/// In order: slope above `rock_slope_deg` is rock; height at or above `snow_line_m` (with a
/// slope under the rock limit) is snow; height at or below `water_level_m` on a flat sample
/// (slope under 1 deg) is water; everything else is grass. Defaults: rock above 35 deg,
/// snow from 2500 m, water at or below 0 m. The albedos are typical broadband values
/// (grass 0.1..0.25, rock 0.2, snow 0.8, water 0.06).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceRules {
    /// Steeper than this is rock, degrees.
    pub rock_slope_deg: f64,
    /// From this height up, snow, m.
    pub snow_line_m: f64,
    /// Flat samples at or below this height are water, m.
    pub water_level_m: f64,
}

impl Default for SurfaceRules {
    fn default() -> Self {
        SurfaceRules { rock_slope_deg: 35.0, snow_line_m: 2500.0, water_level_m: 0.0 }
    }
}

/// Grass: linear RGB albedo (about 0.15 broadband).
pub const GRASS: Surface = Surface { albedo: [0.10, 0.17, 0.06], reflectance: 0.01 };
/// Bare rock.
pub const ROCK: Surface = Surface { albedo: [0.22, 0.20, 0.18], reflectance: 0.02 };
/// Fresh snow.
pub const SNOW: Surface = Surface { albedo: [0.80, 0.82, 0.85], reflectance: 0.05 };
/// Still water (its colour is mostly the sky's reflection).
pub const WATER: Surface = Surface { albedo: [0.04, 0.06, 0.08], reflectance: 0.02 };

impl SurfaceRules {
    /// The surface of a sample of `height_m` and `slope_deg`.
    pub fn classify(&self, height_m: f64, slope_deg: f64) -> Surface {
        if slope_deg > self.rock_slope_deg {
            ROCK
        } else if height_m >= self.snow_line_m {
            SNOW
        } else if height_m <= self.water_level_m && slope_deg < 1.0 {
            WATER
        } else {
            GRASS
        }
    }

    /// The surface of every sample of `map` (slopes from central differences).
    pub fn apply(&self, map: &Heightmap, planet_radius_m: f64) -> Vec<Surface> {
        let slopes = slopes_deg(map, planet_radius_m);
        map.heights_m.iter().zip(slopes).map(|(&h, s)| self.classify(h as f64, s)).collect()
    }
}

/// The slope of every sample, degrees: `atan |∇h|`, with central differences inside the
/// grid and one-sided ones on its edges.
pub fn slopes_deg(map: &Heightmap, planet_radius_m: f64) -> Vec<f64> {
    let (dx, dy) = map.spacing_m(planet_radius_m);
    let (w, h) = (map.width, map.height);
    let mut out = Vec::with_capacity(w * h);
    for j in 0..h {
        for i in 0..w {
            let (i0, i1) = (i.saturating_sub(1), (i + 1).min(w - 1));
            let (j0, j1) = (j.saturating_sub(1), (j + 1).min(h - 1));
            let gx = (map.height_m(i1, j) - map.height_m(i0, j)) as f64 / ((i1 - i0) as f64 * dx);
            let gy = (map.height_m(i, j1) - map.height_m(i, j0)) as f64 / ((j1 - j0) as f64 * dy);
            out.push(gx.hypot(gy).atan().to_degrees());
        }
    }
    out
}

/// Surfaces from images aligned with the heightmap (the whole image covers the whole grid,
/// resampled bilinearly): an sRGB albedo image (decoded to linear) and, optionally, a
/// greyscale reflectance image (0..255 → 0..1; without one, 0.02).
pub fn from_images(map: &Heightmap, albedo: &Path, reflectance: Option<&Path>) -> Result<Vec<Surface>, TerrainError> {
    let open = |p: &Path| -> Result<image::DynamicImage, TerrainError> {
        let name = p.display().to_string();
        let mut reader = image::ImageReader::open(p)
            .map_err(|e| TerrainError::Io { path: name.clone(), reason: e.to_string() })?
            .with_guessed_format()
            .map_err(|e| TerrainError::Io { path: name.clone(), reason: e.to_string() })?;
        let mut limits = image::Limits::default();
        limits.max_alloc = Some(1 << 30);
        reader.limits(limits);
        reader.decode().map_err(|e| TerrainError::format(name, format!("not a readable image: {e}")))
    };
    let albedo = open(albedo)?.to_rgb8();
    let refl = reflectance.map(open).transpose()?.map(|i| i.to_luma8());
    let to_linear = |c: f32| if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) };
    let mut out = Vec::with_capacity(map.width * map.height);
    for j in 0..map.height {
        for i in 0..map.width {
            let (u, v) = (i as f32 / (map.width - 1) as f32, j as f32 / (map.height - 1) as f32);
            let rgb = bilinear(albedo.width(), albedo.height(), u, v, |x, y| {
                albedo.get_pixel(x, y).0.map(|c| c as f32 / 255.0)
            });
            let r = refl
                .as_ref()
                .map(|g| bilinear(g.width(), g.height(), u, v, |x, y| [g.get_pixel(x, y).0[0] as f32 / 255.0; 3])[0])
                .unwrap_or(0.02);
            out.push(Surface { albedo: rgb.map(to_linear), reflectance: r });
        }
    }
    Ok(out)
}

fn bilinear(w: u32, h: u32, u: f32, v: f32, texel: impl Fn(u32, u32) -> [f32; 3]) -> [f32; 3] {
    let (x, y) = (u * (w - 1) as f32, v * (h - 1) as f32);
    let (x0, y0) = (x.floor() as u32, y.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let (a, b, c, d) = (texel(x0, y0), texel(x1, y0), texel(x0, y1), texel(x1, y1));
    std::array::from_fn(|k| {
        let top = a[k] + fx * (b[k] - a[k]);
        let bottom = c[k] + fx * (d[k] - c[k]);
        top + fy * (bottom - top)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::heightmap::{EARTH_RADIUS_M, GeoReference, Spacing};

    #[test]
    fn rules_follow_their_documented_order() {
        let r = SurfaceRules::default();
        assert_eq!(r.classify(100.0, 10.0), GRASS);
        assert_eq!(r.classify(3000.0, 40.0), ROCK);
        assert_eq!(r.classify(3000.0, 10.0), SNOW);
        assert_eq!(r.classify(0.0, 0.5), WATER);
        assert_eq!(r.classify(0.0, 5.0), GRASS);
    }

    #[test]
    fn slope_of_a_known_plane() {
        // 1 m rise per 10 m east: atan(0.1) = 5.71 deg everywhere.
        let heights = (0..5 * 4).map(|k| (k % 5) as f32).collect();
        let map = Heightmap::from_samples(
            5,
            4,
            heights,
            GeoReference { spacing: Spacing::Metres(10.0), ..Default::default() },
        )
        .unwrap();
        for s in slopes_deg(&map, EARTH_RADIUS_M) {
            assert!((s - 0.1f64.atan().to_degrees()).abs() < 1e-9);
        }
    }

    #[test]
    fn images_resample_onto_the_grid() {
        let dir = std::env::temp_dir().join(format!("atmo-surface-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("albedo.png");
        image::RgbImage::from_fn(2, 2, |x, _| if x == 0 { image::Rgb([0, 0, 0]) } else { image::Rgb([255, 255, 255]) })
            .save(&path)
            .unwrap();
        let map = Heightmap::from_samples(3, 3, vec![0.0; 9], GeoReference::default()).unwrap();
        let s = from_images(&map, &path, None).unwrap();
        assert_eq!(s[0].albedo, [0.0; 3]);
        assert_eq!(s[2].albedo, [1.0; 3]);
        // The middle column is sRGB 0.5, linear 0.214.
        assert!((s[1].albedo[0] - 0.214).abs() < 1e-3);
        let e = from_images(&map, &dir.join("missing.png"), None).unwrap_err().to_string();
        assert!(e.contains("missing.png"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
