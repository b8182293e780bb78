//! `atmo terrain`: a heightmap to an adaptive mesh on the planet, and optionally a
//! sun-space shadow map with a picture of the shadowed terrain.

use anyhow::{Context, bail};
use clap::{ArgGroup, Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use terrain::heightmap::{EARTH_RADIUS_M, HeightFormat, LoadOptions, Spacing, load};
use terrain::mesh::TerrainMesh;
use terrain::scene::OcclusionScene;
use terrain::shadow_map::ShadowMapBuilder;
use terrain::triangulate::TriangulationSettings;

/// Heightmap encodings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// 8- or 16-bit greyscale PNG: h = offset + scale x value.
    Png,
    /// Mapbox Terrain-RGB PNG.
    TerrainRgb,
    /// Terrarium PNG.
    Terrarium,
    /// SRTM .hgt (big-endian i16, 1201² or 3601²).
    Hgt,
    /// GeoTIFF, one band.
    Geotiff,
}

#[derive(Debug, Args)]
#[command(group(ArgGroup::new("budget").required(true).args(["max_error", "max_triangles"])))]
pub struct TerrainArgs {
    /// The heightmap file.
    #[arg(long)]
    pub heightmap: PathBuf,
    /// Its encoding (default: from the extension; .png is greyscale).
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// Greyscale PNG: metres per grey level.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub scale: f64,
    /// Greyscale PNG: height of grey level 0, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub offset: f64,
    /// Sample spacing, metres (default: from the file, else 30 m).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "spacing_arcsec")]
    pub spacing: Option<f64>,
    /// Sample spacing, arc-seconds.
    #[arg(long, allow_hyphen_values = true)]
    pub spacing_arcsec: Option<f64>,
    /// Latitude of the north-west sample, degrees north (default: from the file, else 0).
    #[arg(long, allow_hyphen_values = true, requires = "lon")]
    pub lat: Option<f64>,
    /// Longitude of the north-west sample, degrees east.
    #[arg(long, allow_hyphen_values = true, requires = "lat")]
    pub lon: Option<f64>,
    /// Largest vertical error of the mesh at any sample, m.
    #[arg(long, allow_hyphen_values = true)]
    pub max_error: Option<f64>,
    /// Triangle budget (stops refining when reached).
    #[arg(long)]
    pub max_triangles: Option<usize>,
    /// Write the mesh as Wavefront OBJ.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Sun zenith angle at the tile's centre, degrees in [0, 180].
    #[arg(long, requires = "sun_azimuth")]
    pub sun_zenith: Option<f64>,
    /// Sun azimuth, degrees clockwise from north.
    #[arg(long, allow_hyphen_values = true, requires = "sun_zenith")]
    pub sun_azimuth: Option<f64>,
    /// Write a picture of the terrain seen from above, shaded and shadowed through the
    /// sun-space shadow map (PNG); its depths go beside it as FILE-depth.png.
    #[arg(long, requires = "sun_zenith")]
    pub shadow_map: Option<PathBuf>,
    /// An sRGB albedo image aligned with the heightmap (the picture's colours); without one,
    /// surfaces follow the height and slope rules (grass, rock, snow, water).
    #[arg(long)]
    pub albedo: Option<PathBuf>,
    /// The picture's largest side, pixels (the heightmap is sampled every n-th sample to fit).
    #[arg(long, default_value_t = 2048)]
    pub picture_size: usize,
    /// Shadow-map texels per side.
    #[arg(long, default_value_t = 512)]
    pub resolution: usize,
}

fn spinner(message: &'static str) -> ProgressBar {
    let bar = ProgressBar::new_spinner().with_message(message);
    bar.set_style(ProgressStyle::with_template("{spinner} {msg} {elapsed}").expect("valid template"));
    bar.enable_steady_tick(Duration::from_millis(100));
    bar
}

pub fn run(args: TerrainArgs) -> anyhow::Result<()> {
    let format = args.format.map(|f| match f {
        FormatArg::Png => HeightFormat::GreyPng { scale_m: args.scale, offset_m: args.offset },
        FormatArg::TerrainRgb => HeightFormat::TerrainRgb,
        FormatArg::Terrarium => HeightFormat::Terrarium,
        FormatArg::Hgt => HeightFormat::Hgt,
        FormatArg::Geotiff => HeightFormat::GeoTiff,
    });
    let format = format.or_else(|| match HeightFormat::from_path(&args.heightmap) {
        HeightFormat::GreyPng { .. } => Some(HeightFormat::GreyPng { scale_m: args.scale, offset_m: args.offset }),
        f => Some(f),
    });
    let spacing = args.spacing.map(Spacing::Metres).or(args.spacing_arcsec.map(Spacing::ArcSeconds));
    let options = LoadOptions { format, corner_deg: args.lat.zip(args.lon), spacing };
    if let Some(n) = args.sun_zenith
        && !(0.0..=180.0).contains(&n)
    {
        bail!("--sun-zenith {n}: allowed [0, 180] degrees");
    }
    if let Some(a) = args.sun_azimuth
        && !a.is_finite()
    {
        bail!("--sun-azimuth {a}: must be a finite number of degrees");
    }
    if !(1..=8192).contains(&args.resolution) {
        bail!("--resolution {}: allowed 1..=8192 texels", args.resolution);
    }
    let map = load(&args.heightmap, &options)?;
    let settings = TriangulationSettings {
        max_error_m: args.max_error.unwrap_or(0.0),
        max_triangles: args.max_triangles,
        ..Default::default()
    };
    let bar = spinner("triangulating");
    let surfaces = match &args.albedo {
        Some(path) => terrain::surface::from_images(&map, path, None)?,
        None => terrain::surface::SurfaceRules::default().apply(&map, EARTH_RADIUS_M),
    };
    let mesh = TerrainMesh::build(&map, &settings, EARTH_RADIUS_M, Some(&surfaces))?;
    bar.finish_and_clear();
    if let Some(out) = &args.out {
        mesh.write_obj(out)?;
    }
    let (lo, hi) = map.heights_m.iter().fold((f32::MAX, f32::MIN), |(a, b), &h| (a.min(h), b.max(h)));
    let mut json = serde_json::json!({
        "heightmap": {
            "path": args.heightmap.display().to_string(),
            "width": map.width,
            "height": map.height,
            "spacing_m": map.spacing_m(EARTH_RADIUS_M).0,
            "north_west_corner_deg": [map.georef.latitude_deg, map.georef.longitude_deg],
            "min_height_m": lo,
            "max_height_m": hi,
            "voids_filled": map.voids_filled,
        },
        "mesh": {
            "vertices": mesh.positions_m.len(),
            "triangles": mesh.indices.len(),
            "max_error_m": mesh.max_error_m,
            "requested_max_error_m": args.max_error,
            "max_triangles": args.max_triangles,
            "regular_grid_triangles": 2 * (map.width - 1) * (map.height - 1),
            "obj": args.out.as_ref().map(|p| p.display().to_string()),
        },
        "timings_s": { "triangulation": mesh.triangulation_time.as_secs_f64(), "bvh_build": null, "shadow_map": null },
        "shadow_map": null,
    });
    if let (Some(zenith), Some(azimuth)) = (args.sun_zenith, args.sun_azimuth) {
        let bar = spinner("building the BVH");
        let scene = OcclusionScene::new(mesh.triangle_mesh());
        bar.finish_and_clear();
        json["timings_s"]["bvh_build"] = scene.terrain_build_time.as_secs_f64().into();
        let sun = terrain::picture::sun_in_tile(zenith, azimuth);
        let start = Instant::now();
        let style =
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} texels {elapsed}").expect("valid template");
        let bar =
            ProgressBar::new((args.resolution * args.resolution) as u64).with_style(style).with_message("shadow map");
        let mut builder = ShadowMapBuilder::new(&scene, sun, args.resolution);
        while !builder.refine(&scene, Duration::from_millis(100)) {
            bar.set_position(builder.texels_traced as u64);
        }
        bar.finish_and_clear();
        let shadow = builder.map;
        json["timings_s"]["shadow_map"] = start.elapsed().as_secs_f64().into();
        json["shadow_map"] = serde_json::json!({
            "resolution": shadow.resolution,
            "texel_m": shadow.texel_m,
            "bytes": shadow.byte_size(),
            "sun_zenith_deg": zenith,
            "sun_azimuth_deg": azimuth,
        });
        if let Some(path) = &args.shadow_map {
            let picture =
                terrain::picture::shaded_relief(&map, &mesh.frame, &shadow, Some(&surfaces), args.picture_size);
            picture.save(path).with_context(|| format!("cannot write {}", path.display()))?;
            let depth_path = path.with_file_name(format!(
                "{}-depth.png",
                path.file_stem().and_then(|s| s.to_str()).unwrap_or("shadow-map")
            ));
            terrain::picture::depth_image(&shadow)
                .save(&depth_path)
                .with_context(|| format!("cannot write {}", depth_path.display()))?;
            json["shadow_map"]["picture"] = path.display().to_string().into();
            json["shadow_map"]["depth_picture"] = depth_path.display().to_string().into();
            json["shadow_map"]["picture_metres_per_pixel"] = (map.spacing_m(EARTH_RADIUS_M).0
                * map.width.max(map.height).div_ceil(args.picture_size.max(1)).max(1) as f64)
                .into();
        }
    }
    println!("{}", serde_json::to_string_pretty(&json)?);
    Ok(())
}
