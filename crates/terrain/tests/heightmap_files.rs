//! Heightmap files: every format reads back what was written, and bad files are refused
//! with a message naming the file and the problem, without panics and without allocating
//! for sizes the file cannot back.

use std::path::{Path, PathBuf};
use terrain::heightmap::{HeightFormat, LoadOptions, Spacing, load};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("atmo-heightmaps-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn err(path: &Path, options: &LoadOptions) -> String {
    let e = load(path, options).expect_err("must be refused").to_string();
    assert!(e.contains(&path.display().to_string()), "message does not name the file: {e}");
    e
}

/// CRC-32 (ISO 3309), for hand-made PNG chunks.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

/// A PNG made of a signature, an IHDR claiming `width` x `height` 16-bit grey samples and no data.
fn png_header_only(width: u32, height: u32) -> Vec<u8> {
    let mut out = vec![0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
    let mut chunk = b"IHDR".to_vec();
    chunk.extend(width.to_be_bytes());
    chunk.extend(height.to_be_bytes());
    chunk.extend([16, 0, 0, 0, 0]);
    out.extend(13u32.to_be_bytes());
    out.extend(&chunk);
    out.extend(crc32(&chunk).to_be_bytes());
    // An empty IDAT and the end: decoders read the header up to the first IDAT.
    for name in [b"IDAT", b"IEND"] {
        out.extend(0u32.to_be_bytes());
        out.extend(name);
        out.extend(crc32(name).to_be_bytes());
    }
    out
}

#[test]
fn grey_png_terrain_rgb_and_terrarium_decode_their_heights() {
    let d = dir("png");
    let grey = d.join("grey.png");
    image::ImageBuffer::<image::Luma<u16>, _>::from_fn(4, 3, |x, y| image::Luma([(1000 * x + 10 * y) as u16]))
        .save(&grey)
        .unwrap();
    let opts =
        LoadOptions { format: Some(HeightFormat::GreyPng { scale_m: 0.5, offset_m: -100.0 }), ..Default::default() };
    let map = load(&grey, &opts).unwrap();
    assert_eq!((map.width, map.height), (4, 3));
    assert_eq!(map.height_m(3, 2), -100.0 + 0.5 * 3020.0);

    let grey8 = d.join("grey8.png");
    image::GrayImage::from_fn(2, 2, |x, _| image::Luma([(100 * x) as u8])).save(&grey8).unwrap();
    assert_eq!(load(&grey8, &LoadOptions::default()).unwrap().height_m(1, 0), 100.0);

    // Terrain-RGB: h = -10000 + (R 65536 + G 256 + B) 0.1; 1234.5 m is code 112345.
    let rgb = d.join("terrain-rgb.png");
    let code = 112_345u32;
    image::RgbImage::from_fn(2, 2, |_, _| image::Rgb([(code >> 16) as u8, (code >> 8) as u8, code as u8]))
        .save(&rgb)
        .unwrap();
    let map = load(&rgb, &LoadOptions { format: Some(HeightFormat::TerrainRgb), ..Default::default() }).unwrap();
    assert!((map.height_m(0, 0) - 1234.5).abs() < 1e-3);
    // Terrarium: h = R 256 + G + B / 256 - 32768; 500.5 m is (129, 244, 128).
    let map = {
        let p = d.join("terrarium.png");
        image::RgbImage::from_fn(2, 2, |_, _| image::Rgb([129, 244, 128])).save(&p).unwrap();
        load(&p, &LoadOptions { format: Some(HeightFormat::Terrarium), ..Default::default() }).unwrap()
    };
    assert!((map.height_m(1, 1) - 500.5).abs() < 1e-3);
    // A colour PNG read as greyscale is refused with the hint.
    let e = err(&rgb, &LoadOptions::default());
    assert!(e.contains("terrain-rgb"), "{e}");
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn hgt_reads_big_endian_metres_fills_voids_and_takes_its_corner_from_the_name() {
    let d = dir("hgt");
    let p = d.join("N34W119.hgt");
    let mut bytes = Vec::with_capacity(1201 * 1201 * 2);
    for k in 0..1201 * 1201 {
        let v: i16 = if k == 1201 * 600 + 600 { -32768 } else { 250 };
        bytes.extend(v.to_be_bytes());
    }
    std::fs::write(&p, &bytes).unwrap();
    let map = load(&p, &LoadOptions::default()).unwrap();
    assert_eq!((map.width, map.height, map.voids_filled), (1201, 1201, 1));
    assert_eq!(map.height_m(600, 600), 250.0);
    assert_eq!(map.georef.latitude_deg, 35.0);
    assert_eq!(map.georef.longitude_deg, -119.0);
    assert_eq!(map.georef.spacing, Spacing::ArcSeconds(3.0));
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn geotiff_reads_samples_and_georeference() {
    use tiff::encoder::{TiffEncoder, colortype};
    use tiff::tags::Tag;
    let d = dir("tiff");
    let p = d.join("dem.tif");
    {
        let f = std::fs::File::create(&p).unwrap();
        let mut enc = TiffEncoder::new(f).unwrap();
        let mut img = enc.new_image::<colortype::Gray32Float>(3, 2).unwrap();
        // Tie point: pixel (0, 0) at lon 7.5, lat 46.25; 1 arc-second pixels.
        img.encoder().write_tag(Tag::ModelTiepointTag, &[0.0f64, 0.0, 0.0, 7.5, 46.25, 0.0][..]).unwrap();
        let s = 1.0 / 3600.0;
        img.encoder().write_tag(Tag::ModelPixelScaleTag, &[s, s, 0.0f64][..]).unwrap();
        img.write_data(&[1.0f32, 2.0, 3.0, 4.0, 5.0, 6.5]).unwrap();
    }
    let map = load(&p, &LoadOptions::default()).unwrap();
    assert_eq!((map.width, map.height), (3, 2));
    assert_eq!(map.height_m(2, 1), 6.5);
    assert!((map.georef.latitude_deg - 46.25).abs() < 1e-12 && (map.georef.longitude_deg - 7.5).abs() < 1e-12);
    match map.georef.spacing {
        Spacing::ArcSeconds(a) => assert!((a - 1.0).abs() < 1e-9),
        s => panic!("{s:?}"),
    }
    // NaN heights are refused, naming the sample.
    let nan = d.join("nan.tif");
    {
        let f = std::fs::File::create(&nan).unwrap();
        let mut enc = TiffEncoder::new(f).unwrap();
        enc.write_image::<colortype::Gray32Float>(2, 2, &[1.0, f32::NAN, 3.0, 4.0]).unwrap();
    }
    let e = err(&nan, &LoadOptions::default());
    assert!(e.contains("NaN") && e.contains("column 1, row 0"), "{e}");
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn truncated_and_corrupt_pngs_are_refused() {
    let d = dir("corrupt");
    let good = d.join("good.png");
    image::ImageBuffer::<image::Luma<u16>, _>::from_fn(64, 64, |x, y| image::Luma([(x * 977 + y * 131) as u16]))
        .save(&good)
        .unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let truncated = d.join("truncated.png");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let e = err(&truncated, &LoadOptions::default());
    assert!(e.contains("PNG"), "{e}");
    let corrupt = d.join("corrupt.png");
    let mut c = bytes.clone();
    for b in &mut c[60..bytes.len() - 20] {
        *b ^= 0x5A;
    }
    std::fs::write(&corrupt, &c).unwrap();
    err(&corrupt, &LoadOptions::default());
    let garbage = d.join("garbage.png");
    std::fs::write(&garbage, b"not an image at all").unwrap();
    err(&garbage, &LoadOptions::default());
    let empty = d.join("empty.png");
    std::fs::write(&empty, b"").unwrap();
    err(&empty, &LoadOptions::default());
    let missing = d.join("missing.png");
    assert!(err(&missing, &LoadOptions::default()).contains("cannot read"));
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn absurd_sizes_are_refused_before_allocating() {
    let d = dir("absurd");
    // A header claiming 10^6 x 10^6 samples.
    let huge = d.join("huge.png");
    std::fs::write(&huge, png_header_only(1_000_000, 1_000_000)).unwrap();
    let e = err(&huge, &LoadOptions::default());
    assert!(e.contains("1000000 x 1000000") && e.contains("16384"), "{e}");
    // Within the per-side limit, but far more samples than 100 bytes can hold compressed.
    let big = d.join("big.png");
    std::fs::write(&big, png_header_only(16000, 16000)).unwrap();
    let e = err(&big, &LoadOptions::default());
    assert!(e.contains("header claims"), "{e}");
    // The same for a TIFF header (little-endian, one IFD, 10^6 x 10^6 16-bit samples in
    // one deflated strip).
    let tif = d.join("huge.tif");
    let mut t = b"II*\0".to_vec();
    t.extend(8u32.to_le_bytes());
    let entries: [(u16, u16, u32, u32); 8] = [
        (256, 4, 1, 1_000_000),
        (257, 4, 1, 1_000_000),
        (258, 3, 1, 16),
        (259, 3, 1, 8),
        (262, 3, 1, 1),
        (273, 4, 1, 200),
        (278, 4, 1, 1_000_000),
        (279, 4, 1, 2),
    ];
    t.extend((entries.len() as u16).to_le_bytes());
    for (tag, ty, count, value) in entries {
        t.extend(tag.to_le_bytes());
        t.extend(ty.to_le_bytes());
        t.extend(count.to_le_bytes());
        t.extend(value.to_le_bytes());
    }
    t.extend(0u32.to_le_bytes());
    t.resize(210, 0);
    std::fs::write(&tif, &t).unwrap();
    let e = err(&tif, &LoadOptions::default());
    assert!(e.contains("1000000 x 1000000"), "{e}");
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn wrong_hgt_sizes_and_bad_spacings_are_refused() {
    let d = dir("hgt-bad");
    let p = d.join("N10E010.hgt");
    std::fs::write(&p, vec![0u8; 1201 * 1201 * 2 - 2]).unwrap();
    let e = err(&p, &LoadOptions::default());
    assert!(e.contains("not an SRTM .hgt size"), "{e}");
    let all_void = d.join("N11E010.hgt");
    std::fs::write(&all_void, [0x80u8, 0x00].repeat(1201 * 1201)).unwrap();
    assert!(err(&all_void, &LoadOptions::default()).contains("void"));
    let png = d.join("ok.png");
    image::GrayImage::from_fn(4, 4, |_, _| image::Luma([7])).save(&png).unwrap();
    for spacing in [Spacing::Metres(0.0), Spacing::Metres(-30.0), Spacing::Metres(f64::NAN), Spacing::ArcSeconds(0.0)] {
        let e = err(&png, &LoadOptions { spacing: Some(spacing), ..Default::default() });
        assert!(e.contains("spacing"), "{e}");
    }
    let e = err(&png, &LoadOptions { corner_deg: Some((95.0, 0.0)), ..Default::default() });
    assert!(e.contains("latitude_deg"), "{e}");
    std::fs::remove_dir_all(d).ok();
}
