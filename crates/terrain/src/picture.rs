//! Pictures people look at: the terrain seen from above with the sun's shading and the
//! shadows of a [`SunShadowMap`], and the shadow map's depths.

use crate::heightmap::{Heightmap, TileFrame};
use crate::mesh::grid_normal;
use crate::shadow_map::SunShadowMap;
use crate::surface::{GRASS, Surface};
use glam::DVec3;

/// Picture exposure: an albedo of 0.8 (snow) facing the sun reads white.
pub const EXPOSURE: f64 = 1.25;

/// The terrain seen from straight above, one pixel per sample (every `step`-th sample, so
/// the picture is at most `max_side` pixels wide), shaded like a photograph exposed for the
/// sunlit ground: with `x = lit cos θ / cos θ_flat` (direct sun relative to flat open
/// ground, `lit` from the shadow map), a pixel is
/// `EXPOSURE albedo (0.2 + 0.8 x / (1 + x))`: sky light alone gives 0.2, flat sunlit
/// ground 0.6, slopes facing a low sun up to 1; then sRGB-encoded. Without surfaces
/// everything is grass.
pub fn shaded_relief(
    map: &Heightmap,
    frame: &TileFrame,
    shadow: &SunShadowMap,
    surfaces: Option<&[Surface]>,
    max_side: usize,
) -> image::RgbImage {
    let local = map.local_positions(frame);
    let step = map.width.max(map.height).div_ceil(max_side.max(1)).max(1);
    let (w, h) = (map.width.div_ceil(step), map.height.div_ceil(step));
    let sun = shadow.sun;
    let flat = sun.z.max(0.02);
    let encode = |c: f64| {
        let c = c.clamp(0.0, 1.0);
        let s = if c <= 0.0031308 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
        (s * 255.0).round() as u8
    };
    image::RgbImage::from_fn(w as u32, h as u32, |px, py| {
        let (i, j) = (px as usize * step, py as usize * step);
        let n = grid_normal(&local, map.width, map.height, i, j).as_dvec3();
        let p = local[j * map.width + i].as_dvec3();
        let lit = shadow.lit_fraction(p, n) as f64;
        let x = lit * n.dot(sun).max(0.0) / flat;
        let albedo = surfaces.map_or(GRASS.albedo, |s| s[j * map.width + i].albedo);
        let e = 0.2 + 0.8 * x / (1.0 + x);
        image::Rgb(albedo.map(|a| encode(EXPOSURE * a as f64 * e)))
    })
}

/// The shadow map's depths as greyscale (near = white, far = dark, nothing = black), with
/// y up as seen from the sun.
pub fn depth_image(shadow: &SunShadowMap) -> image::GrayImage {
    let n = shadow.resolution;
    image::GrayImage::from_fn(n as u32, n as u32, |x, y| {
        let d = shadow.depth(x as usize, n - 1 - y as usize);
        let v = if d.is_finite() { 255.0 * (1.0 - 0.8 * d as f64 / shadow.depth_range_m) } else { 0.0 };
        image::Luma([v.clamp(0.0, 255.0) as u8])
    })
}

/// The unit vector towards the sun in a tile frame, from its zenith angle and azimuth
/// (clockwise from north) at the tile origin, degrees.
pub fn sun_in_tile(zenith_deg: f64, azimuth_deg: f64) -> DVec3 {
    atmo_core::place::direction_from_zenith_azimuth(zenith_deg, azimuth_deg)
}
