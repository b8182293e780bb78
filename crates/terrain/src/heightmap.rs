//! Heightmaps: a regular grid of heights, georeferenced by its north-west sample, read
//! from greyscale PNG, Terrain-RGB, Terrarium, SRTM `.hgt` and GeoTIFF files, and placed
//! on the planet's sphere.
//!
//! Grid convention: sample `(column i, row j)` is at index `j * width + i`; row 0 is the
//! northern edge, column 0 the western edge (the order of every format read here).
//!
//! Placement on the sphere:
//! - arc-second spacing `Δ`: sample `(i, j)` lies at latitude `φ₀ − jΔ`, longitude
//!   `λ₀ + iΔ`, at radius `R + h`;
//! - metre spacing `s`: the grid is laid on the sphere around the north-west sample by the
//!   azimuthal equidistant map: with east and north offsets `e = i s`, `n = −j s` and
//!   `d = √(e² + n²)`, the direction is `cos(d/R) up + sin(d/R) (e east + n north)/d`, so
//!   ground distances from the corner are exact and the surface curves away (785 m at 100 km).

use crate::error::TerrainError;
use atmo_core::error::{InvalidField, check_range};
use atmo_core::place::{EnuFrame, GeoPosition};
use glam::{DVec3, Vec3};
use std::path::Path;

/// The largest heightmap accepted, in samples (16384 x 16384).
pub const MAX_SAMPLES: u64 = 1 << 28;

/// The largest ratio of decoded bytes to file bytes a compressed file can justify
/// (deflate's ceiling is about 1032:1); a header claiming more is refused before any
/// allocation.
pub const MAX_COMPRESSION_RATIO: u64 = 1100;

/// Earth's ground radius used by default, m (the atmosphere model's bottom radius).
pub const EARTH_RADIUS_M: f64 = 6_360_000.0;

/// Distance between neighbouring samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spacing {
    /// Metres on the ground, the same east-west and north-south.
    Metres(f64),
    /// Arc-seconds of latitude and longitude (SRTM: 1 or 3).
    ArcSeconds(f64),
}

impl Spacing {
    /// The spacing in metres along a meridian on a sphere of radius `planet_radius_m`.
    pub fn north_south_m(&self, planet_radius_m: f64) -> f64 {
        match *self {
            Spacing::Metres(s) => s,
            Spacing::ArcSeconds(a) => (a / 3600.0).to_radians() * planet_radius_m,
        }
    }

    fn value(&self) -> f64 {
        match *self {
            Spacing::Metres(v) | Spacing::ArcSeconds(v) => v,
        }
    }
}

/// Where the grid lies: the north-west sample's latitude and longitude, and the spacing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoReference {
    /// Latitude of sample (0, 0), degrees north. Default 0.
    pub latitude_deg: f64,
    /// Longitude of sample (0, 0), degrees east. Default 0.
    pub longitude_deg: f64,
    /// Sample spacing. Default 30 m.
    pub spacing: Spacing,
}

impl Default for GeoReference {
    fn default() -> Self {
        GeoReference { latitude_deg: 0.0, longitude_deg: 0.0, spacing: Spacing::Metres(30.0) }
    }
}

impl GeoReference {
    /// Checks the corner and the spacing (> 0, finite; at most 100 km or 3600 arc-seconds).
    pub fn validate(&self) -> Result<(), InvalidField> {
        check_range("latitude_deg", self.latitude_deg, -90.0, 90.0)?;
        check_range("longitude_deg", self.longitude_deg, -180.0, 180.0)?;
        let (name, max) = match self.spacing {
            Spacing::Metres(_) => ("spacing_m", 1e5),
            Spacing::ArcSeconds(_) => ("spacing_arcsec", 3600.0),
        };
        let s = self.spacing.value();
        if !(s > 0.0 && s <= max) {
            return Err(InvalidField::new(name, s, format!("(0, {max}]")));
        }
        Ok(())
    }
}

/// A regular grid of heights above the planet's sphere, m.
#[derive(Debug, Clone, PartialEq)]
pub struct Heightmap {
    /// Samples per row (west to east), >= 2.
    pub width: usize,
    /// Rows (north to south), >= 2.
    pub height: usize,
    /// Heights in metres, row-major from the north-west sample. All finite.
    pub heights_m: Vec<f32>,
    /// Where the grid lies on the planet.
    pub georef: GeoReference,
    /// How many void samples (SRTM's -32768) were filled from their neighbours on loading.
    pub voids_filled: usize,
}

impl Heightmap {
    /// A heightmap from samples: checks the size (2..=16384 per side, `width * height`
    /// samples), that every height is finite and within [-12 000, 12 000] m, and the
    /// georeference.
    pub fn from_samples(
        width: usize,
        height: usize,
        heights_m: Vec<f32>,
        georef: GeoReference,
    ) -> Result<Self, TerrainError> {
        Self::from_samples_in("<memory>", width, height, heights_m, georef)
    }

    fn from_samples_in(
        origin: &str,
        width: usize,
        height: usize,
        heights_m: Vec<f32>,
        georef: GeoReference,
    ) -> Result<Self, TerrainError> {
        check_dimensions(origin, width as u64, height as u64)?;
        if heights_m.len() != width * height {
            return Err(TerrainError::format(
                origin,
                format!("{} heights for a {width} x {height} grid (expected {})", heights_m.len(), width * height),
            ));
        }
        if let Some(k) = heights_m.iter().position(|h| !h.is_finite()) {
            return Err(TerrainError::format(
                origin,
                format!(
                    "height at column {}, row {} is {} (heights must be finite)",
                    k % width,
                    k / width,
                    heights_m[k]
                ),
            ));
        }
        if let Some(k) = heights_m.iter().position(|h| h.abs() > 12_000.0) {
            return Err(TerrainError::format(
                origin,
                format!(
                    "height at column {}, row {} is {} m (allowed [-12000, 12000] m: check the scale and offset)",
                    k % width,
                    k / width,
                    heights_m[k]
                ),
            ));
        }
        georef.validate().map_err(|e| TerrainError::format(origin, e.to_string()))?;
        Ok(Heightmap { width, height, heights_m, georef, voids_filled: 0 })
    }

    /// The height of sample `(i, j)`, m.
    pub fn height_m(&self, i: usize, j: usize) -> f32 {
        self.heights_m[j * self.width + i]
    }

    /// The unit direction from the planet's centre of the (possibly fractional) grid point
    /// `(i, j)`, by the placement rules of the module documentation.
    pub fn direction(&self, i: f64, j: f64, planet_radius_m: f64) -> DVec3 {
        let g = &self.georef;
        match g.spacing {
            Spacing::ArcSeconds(a) => {
                let place = GeoPosition {
                    latitude_deg: g.latitude_deg - j * a / 3600.0,
                    longitude_deg: g.longitude_deg + i * a / 3600.0,
                    altitude_m: 0.0,
                };
                place.enu_frame().up
            }
            Spacing::Metres(s) => {
                let corner =
                    GeoPosition { latitude_deg: g.latitude_deg, longitude_deg: g.longitude_deg, altitude_m: 0.0 }
                        .enu_frame();
                let (east, north) = (i * s, -j * s);
                let d = east.hypot(north);
                if d == 0.0 {
                    return corner.up;
                }
                let (st, ct) = (d / planet_radius_m).sin_cos();
                ct * corner.up + st * (east * corner.east + north * corner.north) / d
            }
        }
    }

    /// The planet-centred position of sample `(i, j)`, m.
    pub fn planet_centred_m(&self, i: usize, j: usize, planet_radius_m: f64) -> DVec3 {
        (planet_radius_m + self.height_m(i, j) as f64) * self.direction(i as f64, j as f64, planet_radius_m)
    }

    /// The tile frame of this grid: its origin is the grid's centre on the sphere.
    pub fn tile_frame(&self, planet_radius_m: f64) -> TileFrame {
        let dir = self.direction((self.width - 1) as f64 / 2.0, (self.height - 1) as f64 / 2.0, planet_radius_m);
        TileFrame::at(GeoPosition::from_planet_centred_m(dir * planet_radius_m, planet_radius_m), planet_radius_m)
    }

    /// Every sample in the tile frame (f32 east, north, up metres from the origin).
    pub fn local_positions(&self, frame: &TileFrame) -> Vec<Vec3> {
        let r = frame.planet_radius_m;
        (0..self.height)
            .flat_map(|j| (0..self.width).map(move |i| (i, j)))
            .map(|(i, j)| frame.to_local(self.planet_centred_m(i, j, r)))
            .collect()
    }

    /// Ground spacing in metres east-west and north-south at the grid's centre.
    pub fn spacing_m(&self, planet_radius_m: f64) -> (f64, f64) {
        match self.georef.spacing {
            Spacing::Metres(s) => (s, s),
            Spacing::ArcSeconds(_) => {
                let ns = self.georef.spacing.north_south_m(planet_radius_m);
                let lat =
                    self.georef.latitude_deg - (self.height - 1) as f64 / 2.0 * self.georef.spacing.value() / 3600.0;
                (ns * lat.to_radians().cos(), ns)
            }
        }
    }
}

/// A local frame for a tile: f64 planet-centred origin on the ground sphere and its
/// east-north-up axes. Geometry is stored in f32 relative to it (1 mm precision up to
/// ~16 km from the origin, 1 cm up to ~160 km), so large worlds stay precise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TileFrame {
    /// The origin, planet-centred, m.
    pub origin_m: DVec3,
    /// Its place.
    pub place: GeoPosition,
    /// East, north and up at the origin.
    pub axes: EnuFrame,
    /// The planet's radius, m.
    pub planet_radius_m: f64,
}

impl TileFrame {
    /// The frame at `place` (its altitude is ignored: the origin is on the ground sphere).
    pub fn at(place: GeoPosition, planet_radius_m: f64) -> Self {
        let place = GeoPosition { altitude_m: 0.0, ..place };
        TileFrame { origin_m: place.planet_centred_m(planet_radius_m), place, axes: place.enu_frame(), planet_radius_m }
    }

    /// A planet-centred position in the frame, f32 metres east, north, up.
    pub fn to_local(&self, planet_centred_m: DVec3) -> Vec3 {
        self.axes.from_planet(planet_centred_m - self.origin_m).as_vec3()
    }

    /// A local position back in planet-centred f64 metres.
    pub fn to_planet(&self, local_m: Vec3) -> DVec3 {
        self.origin_m + self.axes.to_planet(local_m.as_dvec3())
    }
}

/// How a heightmap file encodes heights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeightFormat {
    /// 8- or 16-bit greyscale PNG: `h = offset_m + scale_m * value`.
    GreyPng {
        /// Metres per grey level.
        scale_m: f64,
        /// Height of grey level 0, m.
        offset_m: f64,
    },
    /// Mapbox Terrain-RGB PNG: `h = -10000 + (R 65536 + G 256 + B) 0.1`.
    TerrainRgb,
    /// Terrarium PNG: `h = R 256 + G + B / 256 - 32768`.
    Terrarium,
    /// SRTM `.hgt`: big-endian i16 metres, 1201² or 3601² samples, voids -32768.
    Hgt,
    /// GeoTIFF (one band, integer or float samples), georeferenced by its tie point and
    /// pixel scale when they are in degrees.
    GeoTiff,
}

impl HeightFormat {
    /// The format a file name suggests: `.hgt`, `.tif`/`.tiff`, else a greyscale PNG with
    /// scale 1 m and offset 0.
    pub fn from_path(path: &Path) -> HeightFormat {
        match path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
            Some("hgt") => HeightFormat::Hgt,
            Some("tif") | Some("tiff") => HeightFormat::GeoTiff,
            _ => HeightFormat::GreyPng { scale_m: 1.0, offset_m: 0.0 },
        }
    }
}

/// Options for [`load`]: every field may be left to the file.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LoadOptions {
    /// The encoding; `None`: from the file name ([`HeightFormat::from_path`]).
    pub format: Option<HeightFormat>,
    /// The north-west sample's latitude and longitude, degrees; `None`: from the file
    /// (`.hgt` name, GeoTIFF tags) or (0, 0).
    pub corner_deg: Option<(f64, f64)>,
    /// The spacing; `None`: from the file (`.hgt` size, GeoTIFF tags) or 30 m.
    pub spacing: Option<Spacing>,
}

/// Reads a heightmap file. Refuses, naming the file, truncated or corrupt files, headers
/// claiming more samples than [`MAX_SAMPLES`] or than the file's size can hold, wrong
/// `.hgt` sizes, non-finite heights and invalid spacings, without allocating for claims the
/// file cannot back.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Heightmap, TerrainError> {
    let name = path.display().to_string();
    let file_len =
        std::fs::metadata(path).map_err(|e| TerrainError::Io { path: name.clone(), reason: e.to_string() })?.len();
    let format = options.format.unwrap_or_else(|| HeightFormat::from_path(path));
    let mut georef = GeoReference::default();
    let (width, height, heights, voids) = match format {
        HeightFormat::Hgt => {
            let (w, h, values, voids, corner) = read_hgt(path, &name, file_len)?;
            georef.spacing = Spacing::ArcSeconds(if w == 1201 { 3.0 } else { 1.0 });
            if let Some(c) = corner {
                georef.latitude_deg = c.0;
                georef.longitude_deg = c.1;
            }
            (w, h, values, voids)
        }
        HeightFormat::GeoTiff => {
            let (w, h, values, tags) = read_geotiff(path, &name, file_len)?;
            if let Some((lat, lon, spacing)) = tags {
                georef.latitude_deg = lat;
                georef.longitude_deg = lon;
                georef.spacing = spacing;
            }
            (w, h, values, 0)
        }
        _ => {
            let (w, h, values) = read_png(path, &name, file_len, format)?;
            (w, h, values, 0)
        }
    };
    if let Some((lat, lon)) = options.corner_deg {
        georef.latitude_deg = lat;
        georef.longitude_deg = lon;
    }
    if let Some(s) = options.spacing {
        georef.spacing = s;
    }
    let mut map = Heightmap::from_samples_in(&name, width, height, heights, georef)?;
    map.voids_filled = voids;
    Ok(map)
}

/// Refuses grids under 2 x 2, over 16384 per side or over [`MAX_SAMPLES`].
fn check_dimensions(origin: &str, width: u64, height: u64) -> Result<(), TerrainError> {
    if width < 2 || height < 2 || width > 16384 || height > 16384 || width * height > MAX_SAMPLES {
        return Err(TerrainError::format(
            origin,
            format!("{width} x {height} samples: allowed 2..=16384 per side ({MAX_SAMPLES} samples at most)"),
        ));
    }
    Ok(())
}

/// Refuses a header whose decoded size the file's bytes cannot justify.
fn check_justified(
    origin: &str,
    width: u64,
    height: u64,
    bytes_per_sample: u64,
    file_len: u64,
) -> Result<(), TerrainError> {
    check_dimensions(origin, width, height)?;
    let decoded = width * height * bytes_per_sample;
    if decoded > file_len.saturating_mul(MAX_COMPRESSION_RATIO) {
        return Err(TerrainError::format(
            origin,
            format!(
                "header claims {width} x {height} samples ({decoded} bytes) but the file has only {file_len} bytes"
            ),
        ));
    }
    Ok(())
}

fn read_png(
    path: &Path,
    name: &str,
    file_len: u64,
    format: HeightFormat,
) -> Result<(usize, usize, Vec<f32>), TerrainError> {
    let io = |e: std::io::Error| TerrainError::Io { path: name.to_string(), reason: e.to_string() };
    let decode = |e: image::ImageError| TerrainError::format(name, format!("not a readable PNG: {e}"));
    let (w, h) = image::ImageReader::open(path)
        .map_err(io)?
        .with_guessed_format()
        .map_err(io)?
        .into_dimensions()
        .map_err(decode)?;
    let bytes_per_sample = if matches!(format, HeightFormat::GreyPng { .. }) { 2 } else { 4 };
    check_justified(name, w as u64, h as u64, bytes_per_sample, file_len)?;
    let mut reader = image::ImageReader::open(path).map_err(io)?.with_guessed_format().map_err(io)?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(w);
    limits.max_image_height = Some(h);
    limits.max_alloc = Some(w as u64 * h as u64 * 8 + (1 << 20));
    reader.limits(limits);
    let img = reader.decode().map_err(decode)?;
    let values: Vec<f32> = match format {
        HeightFormat::GreyPng { scale_m, offset_m } => {
            check_range("scale_m", scale_m, -1e4, 1e4).map_err(|e| TerrainError::format(name, e.to_string()))?;
            check_range("offset_m", offset_m, -1e5, 1e5).map_err(|e| TerrainError::format(name, e.to_string()))?;
            let grey = match img {
                image::DynamicImage::ImageLuma8(g) => g.into_raw().into_iter().map(f64::from).collect::<Vec<_>>(),
                image::DynamicImage::ImageLuma16(g) => g.into_raw().into_iter().map(f64::from).collect(),
                other => {
                    return Err(TerrainError::format(
                        name,
                        format!(
                            "a {:?} PNG is not a greyscale heightmap (use --format terrain-rgb or terrarium for colour encodings)",
                            other.color()
                        ),
                    ));
                }
            };
            grey.into_iter().map(|v| (offset_m + scale_m * v) as f32).collect()
        }
        HeightFormat::TerrainRgb | HeightFormat::Terrarium => {
            let rgb = img.to_rgb8();
            rgb.pixels()
                .map(|p| {
                    let [r, g, b] = p.0.map(f64::from);
                    let h = if format == HeightFormat::TerrainRgb {
                        -10000.0 + (r * 65536.0 + g * 256.0 + b) * 0.1
                    } else {
                        r * 256.0 + g + b / 256.0 - 32768.0
                    };
                    h as f32
                })
                .collect()
        }
        HeightFormat::Hgt | HeightFormat::GeoTiff => unreachable!("handled by their readers"),
    };
    Ok((w as usize, h as usize, values))
}

/// SRTM void value.
pub const HGT_VOID: i16 = -32768;

#[allow(clippy::type_complexity)]
fn read_hgt(
    path: &Path,
    name: &str,
    file_len: u64,
) -> Result<(usize, usize, Vec<f32>, usize, Option<(f64, f64)>), TerrainError> {
    let side = match file_len {
        l if l == 1201 * 1201 * 2 => 1201,
        l if l == 3601 * 3601 * 2 => 3601,
        l => {
            return Err(TerrainError::format(
                name,
                format!("{l} bytes is not an SRTM .hgt size (1201² x 2 = 2884802 or 3601² x 2 = 25934402 bytes)"),
            ));
        }
    };
    let bytes = std::fs::read(path).map_err(|e| TerrainError::Io { path: name.to_string(), reason: e.to_string() })?;
    if bytes.len() as u64 != file_len {
        return Err(TerrainError::format(name, "file changed while being read"));
    }
    let raw: Vec<i16> = bytes.chunks_exact(2).map(|c| i16::from_be_bytes([c[0], c[1]])).collect();
    let (heights, voids) = fill_voids(name, side, side, &raw)?;
    // SRTM tiles are named by their south-west corner: N34W119.hgt covers 34..35 N.
    let corner = path.file_stem().and_then(|s| s.to_str()).and_then(parse_hgt_name).map(|(lat, lon)| (lat + 1.0, lon));
    Ok((side, side, heights, voids, corner))
}

/// The south-west corner of an SRTM tile name such as `N34W119`.
pub fn parse_hgt_name(stem: &str) -> Option<(f64, f64)> {
    let s = stem.to_ascii_uppercase();
    let b = s.as_bytes();
    if b.len() < 7 {
        return None;
    }
    let lat: f64 = s.get(1..3)?.parse().ok()?;
    let lon: f64 = s.get(4..7)?.parse().ok()?;
    let lat = match b[0] {
        b'N' => lat,
        b'S' => -lat,
        _ => return None,
    };
    let lon = match b[3] {
        b'E' => lon,
        b'W' => -lon,
        _ => return None,
    };
    Some((lat, lon))
}

/// Fills SRTM voids: repeatedly, every void sample with valid 8-neighbours takes their
/// mean, so holes close from their rims inwards. Refuses a grid with no valid sample.
pub fn fill_voids(name: &str, width: usize, height: usize, raw: &[i16]) -> Result<(Vec<f32>, usize), TerrainError> {
    let mut heights: Vec<f32> = raw.iter().map(|&v| if v == HGT_VOID { f32::NAN } else { v as f32 }).collect();
    let voids = heights.iter().filter(|h| h.is_nan()).count();
    if voids == heights.len() {
        return Err(TerrainError::format(name, "every sample is a void (-32768)"));
    }
    let mut pending: Vec<usize> = (0..heights.len()).filter(|&k| heights[k].is_nan()).collect();
    while !pending.is_empty() {
        let mut filled = Vec::new();
        let mut still = Vec::new();
        for &k in &pending {
            let (i, j) = ((k % width) as i64, (k / width) as i64);
            let (mut sum, mut n) = (0.0f64, 0);
            for dj in -1..=1 {
                for di in -1..=1 {
                    let (x, y) = (i + di, j + dj);
                    if (di, dj) != (0, 0) && x >= 0 && y >= 0 && x < width as i64 && y < height as i64 {
                        let v = heights[y as usize * width + x as usize];
                        if !v.is_nan() {
                            sum += v as f64;
                            n += 1;
                        }
                    }
                }
            }
            if n > 0 { filled.push((k, (sum / n as f64) as f32)) } else { still.push(k) }
        }
        for (k, v) in filled {
            heights[k] = v;
        }
        pending = still;
    }
    Ok((heights, voids))
}

type GeoTags = Option<(f64, f64, Spacing)>;

fn read_geotiff(path: &Path, name: &str, file_len: u64) -> Result<(usize, usize, Vec<f32>, GeoTags), TerrainError> {
    use tiff::decoder::{Decoder, DecodingResult};
    use tiff::tags::Tag;
    let corrupt = |e: tiff::TiffError| TerrainError::format(name, format!("not a readable TIFF: {e}"));
    let file =
        std::fs::File::open(path).map_err(|e| TerrainError::Io { path: name.to_string(), reason: e.to_string() })?;
    let mut limits = tiff::decoder::Limits::default();
    limits.decoding_buffer_size = (MAX_SAMPLES as usize) * 4;
    let mut dec = Decoder::new(std::io::BufReader::new(file)).map_err(corrupt)?.with_limits(limits);
    let (w, h) = dec.dimensions().map_err(corrupt)?;
    check_justified(name, w as u64, h as u64, 2, file_len)?;
    let mut limits = tiff::decoder::Limits::default();
    limits.decoding_buffer_size = w as usize * h as usize * 8 + 1024;
    dec = dec.with_limits(limits);
    let tie = dec.find_tag(Tag::ModelTiepointTag).ok().flatten().and_then(|v| v.into_f64_vec().ok());
    let scale = dec.find_tag(Tag::ModelPixelScaleTag).ok().flatten().and_then(|v| v.into_f64_vec().ok());
    let tags = match (tie, scale) {
        // A tie point (I, J, K, X, Y, Z) and a pixel scale in degrees: the north-west
        // sample is at (X - I sx, Y + J sy); arc-second spacing needs sx = sy.
        (Some(t), Some(s))
            if t.len() >= 6 && s.len() >= 2 && (s[0] - s[1]).abs() <= 1e-9 * s[0].abs() && s[0] > 0.0 && s[0] < 1.0 =>
        {
            let lon = t[3] - t[0] * s[0];
            let lat = t[4] + t[1] * s[1];
            (lat.abs() <= 90.0 && lon.abs() <= 180.0).then_some((lat, lon, Spacing::ArcSeconds(s[0] * 3600.0)))
        }
        _ => None,
    };
    let data = dec.read_image().map_err(corrupt)?;
    let n = w as usize * h as usize;
    let values: Vec<f32> = match data {
        DecodingResult::U8(v) => v.into_iter().map(f32::from).collect(),
        DecodingResult::U16(v) => v.into_iter().map(f32::from).collect(),
        DecodingResult::I16(v) => {
            let (heights, _) = fill_voids(name, w as usize, h as usize, &v)?;
            heights
        }
        DecodingResult::I32(v) => v.into_iter().map(|x| x as f32).collect(),
        DecodingResult::F32(v) => v,
        DecodingResult::F64(v) => v.into_iter().map(|x| x as f32).collect(),
        _ => {
            return Err(TerrainError::format(
                name,
                "unsupported TIFF sample type (use 8/16-bit, i16, i32, f32 or f64)",
            ));
        }
    };
    if values.len() != n {
        return Err(TerrainError::format(
            name,
            format!(
                "{} samples for {w} x {h} (one band expected, found {} per pixel)",
                values.len(),
                values.len() / n.max(1)
            ),
        ));
    }
    Ok((w as usize, h as usize, values, tags))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(w: usize, h: usize, spacing: Spacing) -> Heightmap {
        Heightmap::from_samples(w, h, vec![0.0; w * h], GeoReference { spacing, ..Default::default() }).unwrap()
    }

    #[test]
    fn metre_grid_keeps_ground_distances_from_the_corner() {
        let map = flat(101, 2, Spacing::Metres(1000.0));
        let r = EARTH_RADIUS_M;
        let a = map.planet_centred_m(0, 0, r);
        let b = map.planet_centred_m(100, 0, r);
        let arc = r * (a.dot(b) / (a.length() * b.length())).acos();
        assert!((arc - 100_000.0).abs() < 1e-3, "arc {arc}");
        // The curvature drop at 100 km: about 785 m below the corner's tangent plane.
        let frame = TileFrame::at(GeoPosition::from_planet_centred_m(a, r), r);
        let drop = -frame.to_local(b).z as f64;
        assert!((drop - 100_000f64.powi(2) / (2.0 * r)).abs() < 2.0, "drop {drop}");
        assert!((drop - 785.0).abs() < 5.0);
    }

    #[test]
    fn arcsecond_grid_follows_latitude_and_longitude() {
        let map = Heightmap::from_samples(
            3,
            3,
            vec![100.0; 9],
            GeoReference { latitude_deg: 35.0, longitude_deg: -119.0, spacing: Spacing::ArcSeconds(1800.0) },
        )
        .unwrap();
        let p = map.planet_centred_m(2, 2, EARTH_RADIUS_M);
        let place = GeoPosition::from_planet_centred_m(p, EARTH_RADIUS_M);
        assert!((place.latitude_deg - 34.0).abs() < 1e-9);
        assert!((place.longitude_deg + 118.0).abs() < 1e-9);
        assert!((place.altitude_m - 100.0).abs() < 1e-6);
    }

    #[test]
    fn tile_frame_round_trips_positions() {
        let map = flat(11, 11, Spacing::Metres(100.0));
        let frame = map.tile_frame(EARTH_RADIUS_M);
        let p = map.planet_centred_m(3, 7, EARTH_RADIUS_M);
        let back = frame.to_planet(frame.to_local(p));
        assert!((back - p).length() < 1e-3);
        // The centre sample is at the origin.
        assert!(frame.to_local(map.planet_centred_m(5, 5, EARTH_RADIUS_M)).length() < 1e-3);
    }

    #[test]
    fn samples_are_validated() {
        let g = GeoReference::default();
        assert!(Heightmap::from_samples(1, 5, vec![0.0; 5], g).is_err());
        assert!(Heightmap::from_samples(2, 2, vec![0.0; 3], g).is_err());
        let e = Heightmap::from_samples(2, 2, vec![0.0, f32::NAN, 0.0, 0.0], g).unwrap_err().to_string();
        assert!(e.contains("column 1, row 0") && e.contains("finite"), "{e}");
        for s in [0.0, -1.0, f64::NAN] {
            let bad = GeoReference { spacing: Spacing::Metres(s), ..g };
            let e = Heightmap::from_samples(2, 2, vec![0.0; 4], bad).unwrap_err().to_string();
            assert!(e.contains("spacing_m"), "{e}");
        }
        let e = Heightmap::from_samples(2, 2, vec![0.0, 5e4, 0.0, 0.0], g).unwrap_err().to_string();
        assert!(e.contains("12000"), "{e}");
    }

    #[test]
    fn voids_fill_from_their_rims() {
        let raw = [10, 10, 10, 10, HGT_VOID, 10, 10, 10, 30];
        let (h, n) = fill_voids("t", 3, 3, &raw).unwrap();
        assert_eq!(n, 1);
        assert!((h[4] - 12.5).abs() < 1e-6);
        assert!(fill_voids("t", 2, 1, &[HGT_VOID, HGT_VOID]).is_err());
    }

    #[test]
    fn hgt_names_give_the_south_west_corner() {
        assert_eq!(parse_hgt_name("N34W119"), Some((34.0, -119.0)));
        assert_eq!(parse_hgt_name("s01e007"), Some((-1.0, 7.0)));
        assert_eq!(parse_hgt_name("X34W119"), None);
        assert_eq!(parse_hgt_name("dem"), None);
    }

    #[test]
    fn formats_follow_the_extension() {
        assert_eq!(HeightFormat::from_path(Path::new("a/N34W119.HGT")), HeightFormat::Hgt);
        assert_eq!(HeightFormat::from_path(Path::new("dem.tif")), HeightFormat::GeoTiff);
        assert!(matches!(HeightFormat::from_path(Path::new("dem.png")), HeightFormat::GreyPng { .. }));
    }

    #[test]
    fn arcsecond_spacing_in_metres() {
        let m = Spacing::ArcSeconds(1.0).north_south_m(EARTH_RADIUS_M);
        assert!((m - 30.84).abs() < 0.01, "{m}");
    }
}
