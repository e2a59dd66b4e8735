//! Choosing the format from the extension.

use lipvol::DType;
use lipvol_io::{IoError, RawOptions, ReadOptions, read_volume, write_nrrd};

use crate::common::*;

#[test]
fn by_extension() {
    let t = TempDir::new("dispatch");
    let v = test_volume(DType::U8, [2, 2, 2], [1.0; 3], [0.0; 3]);
    let p = t.path("UPPER.NRRD");
    write_nrrd(&p, &v, false).unwrap();
    assert_eq!(
        read_volume(&p, &ReadOptions::default()).unwrap().format,
        "nrrd"
    );
    // A NRRD with attached data under .nhdr is read as NRRD too.
    let q = t.path("x.nhdr");
    std::fs::copy(&p, &q).unwrap();
    assert_eq!(
        read_volume(&q, &ReadOptions::default()).unwrap().format,
        "nrrd"
    );
    // Raw options do not turn a .nrrd into raw.
    let o = ReadOptions {
        raw: Some(RawOptions::new([2, 2, 2], DType::U8)),
        ..ReadOptions::default()
    };
    assert_eq!(read_volume(&p, &o).unwrap().format, "nrrd");
    // Any other extension with raw options is raw.
    let r = t.write("vol.bin", &[3; 8]);
    assert_eq!(read_volume(&r, &o).unwrap().format, "raw");
    let r = t.write("noext", &[3; 8]);
    assert_eq!(read_volume(&r, &o).unwrap().format, "raw");
}

#[test]
fn unknown_without_raw_options() {
    let t = TempDir::new("dispatch-unknown");
    let p = t.write("vol.foo", &[0; 8]);
    let e = read_volume(&p, &ReadOptions::default()).unwrap_err();
    names_file(&e, &p);
    assert!(matches!(e, IoError::Unsupported { .. }));
    assert!(
        e.to_string().contains("'.foo'") && e.to_string().contains(".nrrd"),
        "{e}"
    );
    let p = t.write("vol.raw", &[0; 8]);
    let e = read_volume(&p, &ReadOptions::default()).unwrap_err();
    names_file(&e, &p);
    assert!(e.to_string().contains("sizes and sample type"), "{e}");
}

#[test]
fn zarr_stores_are_refused_with_where_to_open_them() {
    // Zarr is read by the Python package (docs/ARCHITECTURE.md): every shape a user may
    // give a store in gets the same message naming lipvol.open_zarr, not the directory
    // reader's "none of its files is a slice".
    let t = TempDir::new("dispatch-zarr");
    let v2 = t.write("v2.zarr/.zarray", b"{}");
    let v3 = t.write("v3/zarr.json", b"{}");
    let group = t.write("group/.zgroup", b"{}");
    t.write("empty.ZARR/0/0.0.0", &[0; 8]);
    let cases = [
        v2.parent().unwrap().to_path_buf(),
        v3.parent().unwrap().to_path_buf(),
        group.parent().unwrap().to_path_buf(),
        t.path("empty.ZARR"),
        v2.clone(),
        v3.clone(),
    ];
    for p in cases {
        let e = read_volume(&p, &ReadOptions::default()).unwrap_err();
        names_file(&e, &p);
        assert!(matches!(e, IoError::Unsupported { .. }), "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains("is a Zarr store") && msg.contains("lipvol.open_zarr(path)"),
            "{msg}"
        );
    }
    // A plain directory of slices is still the slice reader's, and a missing `.zarr` path
    // is "not found".
    t.write("slices/a.txt", b"x");
    let e = read_volume(t.path("slices"), &ReadOptions::default()).unwrap_err();
    assert!(!e.to_string().contains("Zarr"), "{e}");
    let e = read_volume(t.path("missing.zarr"), &ReadOptions::default()).unwrap_err();
    assert!(matches!(e, IoError::Io { .. }), "{e}");
}
