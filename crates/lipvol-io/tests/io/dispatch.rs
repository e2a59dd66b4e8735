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
