//! TIFF: stacks written by tifffile (scripts/make-tiff-fixtures.py) uncompressed, zlib, LZW,
//! BigTIFF, OME-TIFF with physical sizes (one and two channels), a directory and a glob of
//! slices in natural order; refusals.

use std::path::PathBuf;

use lipvol::DType;
use lipvol_io::{ReadOptions, read_volume};

use crate::common::*;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/tiff")
        .join(name)
}

/// `v = x + 10 y + 100 z` over 6x5x4 samples, x fastest, plus `add`.
fn expected(add: f64, modulo: Option<f64>) -> Vec<f64> {
    let mut v = Vec::new();
    for z in 0..4 {
        for y in 0..5 {
            for x in 0..6 {
                let s = f64::from(x + 10 * y + 100 * z);
                v.push(modulo.map_or(s, |m| s % m) + add);
            }
        }
    }
    v
}

#[test]
fn tifffile_stacks() {
    let cases = [
        ("stack_u16.tif", DType::U16, 0.0, None),
        ("stack_zlib_f32.tif", DType::F32, 0.0, None),
        ("stack_lzw_i16.tif", DType::I16, -200.0, None),
        ("bigtiff_u8.tif", DType::U8, 0.0, Some(256.0)),
    ];
    for (name, dtype, add, modulo) in cases {
        let r = read_volume(fixture(name), &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(r.format, "tiff");
        assert_eq!(r.volume.dtype(), dtype, "{name}");
        assert_eq!(r.volume.grid().dims, [6, 5, 4], "{name}");
        assert_eq!(values(&r.volume), expected(add, modulo), "{name}");
        assert_eq!(r.volume.grid().spacing, [1.0; 3]);
        assert!(
            r.notes.iter().any(|n| n.contains("no spacing")),
            "{:?}",
            r.notes
        );
    }
}

#[test]
fn ome_physical_sizes_and_channels() {
    for name in ["ome.ome.tif", "ome_2ch.ome.tif"] {
        let r = read_volume(fixture(name), &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(r.volume.grid().dims, [6, 5, 4], "{name}");
        assert_eq!(r.volume.grid().spacing, [0.25, 0.5, 2.0], "{name}");
        // Channel 0 only (channel 1 is v + 1000).
        assert_eq!(values(&r.volume), expected(0.0, None), "{name}");
    }
    let r = read_volume(fixture("ome_2ch.ome.tif"), &ReadOptions::default()).unwrap();
    assert!(
        r.notes.iter().any(|n| n.contains("channel 0")),
        "{:?}",
        r.notes
    );
}

#[test]
fn slices_in_natural_order() {
    // s1, s2, s3, s10 hold z = 0, 1, 2, 3; byte order would put s10 second.
    let dir = fixture("slices");
    let pattern = dir.join("s*.tif");
    for p in [dir.clone(), pattern] {
        let r = read_volume(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.format, "tiff");
        assert_eq!(r.volume.grid().dims, [6, 5, 4]);
        assert_eq!(values(&r.volume), expected(0.0, None));
    }
    // A pattern that names one file is no volume.
    let p = dir.join("s3*.tif");
    let e = read_volume(&p, &ReadOptions::default()).unwrap_err();
    names_file(&e, &p);
    assert!(e.to_string().contains("1 TIFF slice file(s) found"), "{e}");
}

#[test]
fn refusals_name_the_file_and_problem() {
    let t = TempDir::new("tiff-bad");
    let good = std::fs::read(fixture("stack_u16.tif")).unwrap();
    let mut cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("cut", good[..good.len() / 2].to_vec(), "TIFF"),
        ("header_only", good[..8].to_vec(), "TIFF"),
    ];
    // Point the first IFD past the end of the file.
    let mut far = good.clone();
    far[4..8].copy_from_slice(&0x7fff_fff0u32.to_le_bytes());
    cases.push(("far_ifd", far, "TIFF"));
    for (stem, bytes, part) in cases {
        let p = t.write(&format!("{stem}.tif"), &bytes);
        let e = read_volume(&p, &ReadOptions::default()).expect_err(stem);
        names_file(&e, &p);
        assert!(e.to_string().contains(part), "{stem}: {e}");
    }
    // A memory limit below the stack's size refuses it before the pages are all read.
    let o = ReadOptions {
        max_bytes: 100,
        ..ReadOptions::default()
    };
    let e = read_volume(fixture("stack_u16.tif"), &o).unwrap_err();
    assert!(matches!(e, lipvol_io::IoError::TooLarge { .. }), "{e}");
    // Slices of two sizes.
    let d = TempDir::new("tiff-mixed");
    std::fs::copy(fixture("slices/s1.tif"), d.path("a1.tif")).unwrap();
    std::fs::copy(fixture("bigtiff_u8.tif"), d.path("a2.tif")).unwrap();
    let e = read_volume(d.dir(), &ReadOptions::default()).unwrap_err();
    assert!(
        e.to_string().contains("a2.tif") && e.to_string().contains("several pages"),
        "{e}"
    );
}
