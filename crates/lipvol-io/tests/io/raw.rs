//! Raw volumes: exact sizes, byte orders, header skip.

use lipvol::DType;
use lipvol_io::{Endian, IoError, RawOptions, ReadOptions, read_raw, read_volume};

use crate::common::*;

fn with_raw(raw: RawOptions) -> ReadOptions {
    ReadOptions {
        raw: Some(raw),
        ..ReadOptions::default()
    }
}

#[test]
fn every_dtype_both_endians() {
    let t = TempDir::new("raw-all");
    for d in DType::ALL {
        for big in [false, true] {
            let vals: Vec<f64> = (0..30).map(|n| test_value(d, n)).collect();
            let vals: Vec<f64> = if d == DType::F32 {
                vals.iter().map(|&v| v as f32 as f64).collect()
            } else {
                vals
            };
            let mut bytes = b"HDR!".to_vec();
            bytes.extend(encode_all(d, &vals, big));
            let p = t.write(&format!("{d}-{big}.raw"), &bytes);
            let raw = RawOptions {
                dims: [5, 3, 2],
                dtype: d,
                endian: if big { Endian::Big } else { Endian::Little },
                header_skip: 4,
            };
            let r = read_volume(&p, &with_raw(raw)).unwrap();
            assert_eq!(r.format, "raw");
            assert_eq!(r.volume.dtype(), d);
            assert_eq!(r.volume.grid().dims, [5, 3, 2]);
            assert_eq!(values(&r.volume), vals, "{d} big={big}");
        }
    }
}

#[test]
fn size_must_match_exactly() {
    let t = TempDir::new("raw-size");
    let raw = RawOptions::new([10, 10, 10], DType::U16);
    for len in [1999usize, 2001, 0] {
        let p = t.write("v.raw", &vec![0; len]);
        let e = read_volume(&p, &with_raw(raw)).unwrap_err();
        names_file(&e, &p);
        let mut want = format!(
            "{}: raw options say 10x10x10 uint16 after a 0-byte header skip (2000 bytes) but the file holds {len} bytes",
            p.display()
        );
        if len > 2000 {
            // Too many bytes: the surplus is offered as a header to skip.
            want += &format!(
                ", {} more: a {}-byte header would explain it (--header-skip {})",
                len - 2000,
                len - 2000,
                len - 2000
            );
        }
        assert_eq!(e.to_string(), want);
    }
    // With a skip already given, the hint counts it in.
    let mut skipped = raw;
    skipped.header_skip = 100;
    let p = t.write("h.raw", &vec![0; 2352]);
    let e = read_volume(&p, &with_raw(skipped)).unwrap_err();
    assert!(
        e.to_string()
            .contains("252 more: a 352-byte header would explain it (--header-skip 352)"),
        "{e}"
    );
    let p = t.write("ok.dat", &[0; 2000]);
    let r = read_raw(&p, &raw, &ReadOptions::default()).unwrap();
    assert_eq!(r.volume.grid().spacing, [1.0; 3]);
}

#[test]
fn refusals() {
    let t = TempDir::new("raw-refuse");
    let p = t.write("v.raw", &[0; 8]);
    let e = read_volume(&p, &with_raw(RawOptions::new([8, 1, 1], DType::U8))).unwrap_err();
    assert!(matches!(e, IoError::AxisTooSmall { axis: 1, .. }), "{e}");
    let e = read_volume(
        &p,
        &with_raw(RawOptions::new([usize::MAX, 2, 2], DType::U8)),
    )
    .unwrap_err();
    assert!(matches!(e, IoError::SizeOverflow { .. }), "{e}");
    let o = ReadOptions {
        raw: Some(RawOptions::new([2, 2, 2], DType::U8)),
        max_bytes: 7,
        ..ReadOptions::default()
    };
    assert!(matches!(
        read_volume(&p, &o),
        Err(IoError::TooLarge {
            bytes: 8,
            limit: 7,
            ..
        })
    ));
    let o = ReadOptions {
        raw: Some(RawOptions::new([2, 2, 2], DType::U8)),
        spacing: Some([1.0, f64::NAN, 1.0]),
        ..ReadOptions::default()
    };
    assert!(matches!(
        read_volume(&p, &o),
        Err(IoError::BadSpacing { axis: 1, .. })
    ));
}
