//! NumPy .npy: every dtype in both byte orders and both memory orders, refusals, and the
//! array reader/writers for rays and depth images.

use lipvol::DType;
use lipvol_io::npy::read_npy_array_f64_limited;
use lipvol_io::{
    IoError, ReadOptions, read_npy_array_f64, read_volume, write_npy_f32, write_npy_f64,
};

use crate::common::*;

const NX: usize = 4;
const NY: usize = 3;
const NZ: usize = 2;

/// The value of logical sample (i, j, k) for type `d`: distinct per position and using the
/// high bytes of wide types, so a byte-order or axis mix-up shows.
fn logical(d: DType, i: usize, j: usize, k: usize) -> f64 {
    let n = (i + NX * (j + NY * k)) as f64; // 0..24
    match d {
        DType::U8 => n * 10.0,
        DType::I8 => n * 10.0 - 120.0,
        DType::U16 => n * 2700.0 + 3.0,
        DType::I16 => n * 2700.0 - 32000.0,
        DType::U32 => n * 170_000_000.0 + 1.0,
        DType::I32 => n * 170_000_000.0 - 2_000_000_000.0,
        DType::F32 => n * 0.75 - 8.5,
        DType::F64 => n * 1e100 - 3.125,
    }
}

/// File bytes of the volume in C order (`a[k, j, i]`, i fastest) or Fortran order (k fastest).
fn array_bytes(d: DType, big: bool, fortran: bool) -> Vec<u8> {
    let mut out = Vec::new();
    if fortran {
        for i in 0..NX {
            for j in 0..NY {
                for k in 0..NZ {
                    out.extend(encode(d, logical(d, i, j, k), big));
                }
            }
        }
    } else {
        for k in 0..NZ {
            for j in 0..NY {
                for i in 0..NX {
                    out.extend(encode(d, logical(d, i, j, k), big));
                }
            }
        }
    }
    out
}

#[test]
fn every_dtype_both_endians_both_orders() {
    let t = TempDir::new("npy-all");
    for d in DType::ALL {
        let orders: &[&str] = if d.size() == 1 {
            &["<", ">", "|"]
        } else {
            &["<", ">"]
        };
        for &o in orders {
            for fortran in [false, true] {
                let descr = format!("{o}{}", npy_code(d));
                let bytes = npy_bytes(
                    &descr,
                    fortran,
                    &format!("({NZ}, {NY}, {NX})"),
                    &array_bytes(d, o == ">", fortran),
                );
                let p = t.write(
                    &format!("{d}-{}-{fortran}.npy", o.replace('|', "n")),
                    &bytes,
                );
                let r = read_volume(&p, &ReadOptions::default()).unwrap();
                assert_eq!(r.format, "npy");
                assert_eq!(r.volume.dtype(), d, "{descr}");
                let g = *r.volume.grid();
                assert_eq!(g.dims, [NX, NY, NZ]);
                assert_eq!(g.spacing, [1.0; 3]);
                assert_eq!(g.origin, [0.0; 3]);
                let v = values(&r.volume);
                for k in 0..NZ {
                    for j in 0..NY {
                        for i in 0..NX {
                            assert_eq!(
                                v[g.index(i, j, k)],
                                logical(d, i, j, k),
                                "{descr} fortran={fortran} at ({i},{j},{k})"
                            );
                        }
                    }
                }
                if fortran {
                    assert!(r.notes.iter().any(|n| n.contains("Fortran")));
                }
            }
        }
    }
}

#[test]
fn bool_versions_and_python2_shapes() {
    let t = TempDir::new("npy-misc");
    let data: Vec<u8> = (0..8).map(|n| (n % 3 == 0) as u8).collect();
    let p = t.write("b.npy", &npy_bytes("|b1", false, "(2, 2, 2)", &data));
    let r = read_volume(&p, &ReadOptions::default()).unwrap();
    assert_eq!(r.volume.dtype(), DType::U8);
    assert_eq!(values(&r.volume), [1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0]);
    // Version 2 and 3 headers, a Python 2 shape, double-quoted keys, and trailing bytes.
    let dict = "{\"descr\": \"<u2\", \"fortran_order\": False, \"shape\": (2L, 2L, 2L)}";
    let mut data = encode_all(DType::U16, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0], false);
    data.extend_from_slice(&[0xFF; 3]);
    for major in [2, 3] {
        let p = t.write(&format!("v{major}.npy"), &npy_bytes_v(major, dict, &data));
        let r = read_volume(&p, &ReadOptions::default()).unwrap();
        assert_eq!(values(&r.volume), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        assert!(
            r.notes.iter().any(|n| n.contains("3 bytes after")),
            "{:?}",
            r.notes
        );
    }
}

#[test]
fn spacing_and_origin_from_options() {
    let t = TempDir::new("npy-opts");
    let p = t.write("v.npy", &npy_bytes("<f4", false, "(2, 2, 2)", &[0; 32]));
    let o = ReadOptions {
        spacing: Some([0.5, 0.25, 2.0]),
        origin: Some([-1.0, 0.0, 3.0]),
        ..ReadOptions::default()
    };
    let g = *read_volume(&p, &o).unwrap().volume.grid();
    assert_eq!((g.spacing, g.origin), ([0.5, 0.25, 2.0], [-1.0, 0.0, 3.0]));
    let o = ReadOptions {
        spacing: Some([0.0, 1.0, 1.0]),
        ..ReadOptions::default()
    };
    let e = read_volume(&p, &o).unwrap_err();
    names_file(&e, &p);
    assert!(matches!(e, IoError::BadSpacing { axis: 0, .. }));
}

#[test]
fn refusals() {
    let t = TempDir::new("npy-refuse");
    let d8 = [0u8; 8 * 16];
    let cases: Vec<Case> = vec![
        (
            "empty",
            Vec::new(),
            |e| matches!(e, IoError::Format { .. }),
            "empty",
        ),
        (
            "garbage",
            b"PK\x03\x04 this is a zip".to_vec(),
            |e| matches!(e, IoError::Format { .. }),
            "not a NumPy",
        ),
        (
            "cut-header",
            npy_bytes("<f4", false, "(2, 2, 2)", &[])[..40].to_vec(),
            |e| matches!(e, IoError::Format { .. }),
            "cut off",
        ),
        (
            "cut-prefix",
            b"\x93NUMPY\x01".to_vec(),
            |e| matches!(e, IoError::Format { .. }),
            "cut off",
        ),
        (
            "version",
            npy_bytes_v(1, "{}", &[])
                .iter()
                .enumerate()
                .map(|(i, &b)| if i == 6 { 9 } else { b })
                .collect(),
            |e| matches!(e, IoError::Unsupported { .. }),
            "version 9",
        ),
        (
            "complex128",
            npy_bytes("<c16", false, "(2, 2, 2)", &d8),
            |e| matches!(e, IoError::Unsupported { .. }),
            "'<c16' (complex128)",
        ),
        (
            "object",
            npy_bytes("|O", false, "(2, 2, 2)", &d8),
            |e| matches!(e, IoError::Unsupported { .. }),
            "'|O'",
        ),
        (
            "int64",
            npy_bytes("<i8", false, "(2, 2, 2)", &d8),
            |e| matches!(e, IoError::Unsupported { .. }),
            "'<i8' (64-bit signed integer)",
        ),
        (
            "uint64",
            npy_bytes(">u8", false, "(2, 2, 2)", &d8),
            |e| matches!(e, IoError::Unsupported { .. }),
            "'>u8'",
        ),
        (
            "unicode",
            npy_bytes("<U5", false, "(2, 2, 2)", &d8),
            |e| matches!(e, IoError::Unsupported { .. }),
            "unicode",
        ),
        (
            "half",
            npy_bytes("<f2", false, "(2, 2, 2)", &d8),
            |e| matches!(e, IoError::Unsupported { .. }),
            "16-bit float",
        ),
        (
            "structured",
            npy_bytes_v(
                1,
                "{'descr': [('a', '<f4'), ('b', '<i4')], 'fortran_order': False, 'shape': (2, 2, 2), }",
                &d8,
            ),
            |e| matches!(e, IoError::Unsupported { .. }),
            "structured",
        ),
        (
            "2d",
            npy_bytes("<f4", false, "(4, 4)", &d8),
            |e| matches!(e, IoError::Dimensions { found: 2, .. }),
            "needs exactly 3",
        ),
        (
            "4d",
            npy_bytes("<f4", false, "(1, 2, 2, 2)", &d8),
            |e| matches!(e, IoError::Dimensions { found: 4, .. }),
            "1x2x2x2",
        ),
        (
            "size1",
            npy_bytes("<f4", false, "(2, 2, 1)", &d8),
            |e| {
                matches!(
                    e,
                    IoError::AxisTooSmall {
                        axis: 0,
                        size: 1,
                        ..
                    }
                )
            },
            "along x",
        ),
        (
            "overflow",
            npy_bytes("<f4", false, "(4294967296, 4294967296, 4)", &d8),
            |e| matches!(e, IoError::SizeOverflow { .. }),
            "overflow",
        ),
        (
            "negative",
            npy_bytes("<f4", false, "(2, -2, 2)", &d8),
            |e| matches!(e, IoError::Format { .. }),
            "shape entry -2",
        ),
        (
            "no-shape",
            npy_bytes_v(1, "{'descr': '<f4', 'fortran_order': False}", &d8),
            |e| matches!(e, IoError::Format { .. }),
            "no 'shape'",
        ),
        (
            "bad-dict",
            npy_bytes_v(
                1,
                "{'descr': '<f4', 'fortran_order': Maybe, 'shape': (2, 2, 2)}",
                &d8,
            ),
            |e| matches!(e, IoError::Format { .. }),
            "Maybe",
        ),
        (
            "truncated",
            npy_bytes("<f4", false, "(2, 3, 4)", &[0; 50]),
            |e| {
                matches!(
                    e,
                    IoError::DataSize {
                        expected: 96,
                        found: 50,
                        ..
                    }
                )
            },
            "header says shape (2, 3, 4) <f4 (96 bytes) but the data holds 50 bytes",
        ),
    ];
    for (name, bytes, check, text) in cases {
        let p = t.write(&format!("{name}.npy"), &bytes);
        let e = read_volume(&p, &ReadOptions::default()).unwrap_err();
        names_file(&e, &p);
        assert!(check(&e), "{name}: wrong class: {e:?}");
        assert!(
            e.to_string().contains(text),
            "{name}: message lacks '{text}': {e}"
        );
    }
}

#[test]
fn too_large_before_allocating() {
    let t = TempDir::new("npy-large");
    let p = t.write(
        "big.npy",
        &npy_bytes("<f8", false, "(1000, 1000, 1000)", &[0; 64]),
    );
    let o = ReadOptions {
        max_bytes: 1 << 30,
        ..ReadOptions::default()
    };
    let e = read_volume(&p, &o).unwrap_err();
    assert!(
        matches!(
            e,
            IoError::TooLarge {
                bytes: 8_000_000_000,
                ..
            }
        ),
        "{e}"
    );
    // Under the limit but short: refused from the file size, also before allocating.
    let o = ReadOptions {
        max_bytes: u64::MAX,
        ..ReadOptions::default()
    };
    assert!(matches!(
        read_volume(&p, &o),
        Err(IoError::DataSize { found: 64, .. })
    ));
    // A Fortran array needs room for the reordering copy too.
    let p = t.write("f.npy", &npy_bytes("|u1", true, "(4, 4, 4)", &[0; 64]));
    let o = ReadOptions {
        max_bytes: 100,
        ..ReadOptions::default()
    };
    assert!(matches!(
        read_volume(&p, &o),
        Err(IoError::TooLarge { bytes: 128, .. })
    ));
}

#[test]
fn arrays_for_rays_any_order_and_endianness() {
    let t = TempDir::new("npy-rays");
    // shape (2, 3): C order a[r, c] = 10 r + c.
    let c_vals = [0.0, 1.0, 2.0, 10.0, 11.0, 12.0];
    let f_vals = [0.0, 10.0, 1.0, 11.0, 2.0, 12.0];
    for (descr, d, big) in [
        ("<f4", DType::F32, false),
        (">f8", DType::F64, true),
        (">f4", DType::F32, true),
        ("<i2", DType::I16, false),
    ] {
        for (fortran, vals) in [(false, c_vals), (true, f_vals)] {
            let p = t.write(
                "r.npy",
                &npy_bytes(descr, fortran, "(2, 3)", &encode_all(d, &vals, big)),
            );
            let (shape, v) = read_npy_array_f64(&p).unwrap();
            assert_eq!(shape, [2, 3]);
            assert_eq!(v, c_vals, "{descr} fortran={fortran}");
        }
    }
    // 1-D, 0-D and empty arrays.
    let p = t.write(
        "1d.npy",
        &npy_bytes(
            "<f8",
            false,
            "(3,)",
            &encode_all(DType::F64, &[1.5, 2.5, 3.5], false),
        ),
    );
    assert_eq!(
        read_npy_array_f64(&p).unwrap(),
        (vec![3], vec![1.5, 2.5, 3.5])
    );
    let p = t.write(
        "0d.npy",
        &npy_bytes("<f8", false, "()", &encode_all(DType::F64, &[7.0], false)),
    );
    assert_eq!(read_npy_array_f64(&p).unwrap(), (vec![], vec![7.0]));
    let p = t.write("empty.npy", &npy_bytes("<f4", true, "(0, 6)", &[]));
    assert_eq!(read_npy_array_f64(&p).unwrap(), (vec![0, 6], vec![]));
    // Refusals name the file.
    let p = t.write("c.npy", &npy_bytes("<c8", false, "(2,)", &[0; 16]));
    let e = read_npy_array_f64(&p).unwrap_err();
    names_file(&e, &p);
    assert!(e.to_string().contains("complex64"), "{e}");
    let p = t.write("short.npy", &npy_bytes("<f4", false, "(100, 6)", &[0; 16]));
    assert!(matches!(
        read_npy_array_f64(&p),
        Err(IoError::DataSize {
            expected: 2400,
            found: 16,
            ..
        })
    ));
    let p = t.write(
        "huge.npy",
        &npy_bytes("<f4", false, "(1000000, 6)", &[0; 16]),
    );
    assert!(matches!(
        read_npy_array_f64_limited(&p, 1000),
        Err(IoError::TooLarge { .. })
    ));
}

#[test]
fn writers_round_trip_atomically() {
    let t = TempDir::new("npy-write");
    let vals32: Vec<f32> = (0..24).map(|n| n as f32 * 0.5 - 3.0).collect();
    let p = t.path("t.npy");
    std::fs::write(&p, b"previous").unwrap();
    write_npy_f32(&p, &[2, 3, 4], &vals32).unwrap();
    let (shape, v) = read_npy_array_f64(&p).unwrap();
    assert_eq!(shape, [2, 3, 4]);
    assert_eq!(v, vals32.iter().map(|&x| x as f64).collect::<Vec<_>>());
    let bytes = std::fs::read(&p).unwrap();
    let header = String::from_utf8_lossy(&bytes[10..128]);
    assert!(
        header.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }"),
        "{header}"
    );
    assert_eq!(bytes.len(), 128 + 24 * 4, "header padded to 64 bytes");
    // The volume reader reads it too: a[z, y, x] with nz = 2.
    let r = read_volume(&p, &ReadOptions::default()).unwrap();
    assert_eq!(r.volume.grid().dims, [4, 3, 2]);
    assert_eq!(r.volume.dtype(), DType::F32);

    let vals64 = [f64::MAX, -0.0, 1e-300, f64::INFINITY, f64::NAN];
    let p = t.path("d.npy");
    write_npy_f64(&p, &[5], &vals64).unwrap();
    let (shape, v) = read_npy_array_f64(&p).unwrap();
    assert_eq!(shape, [5]);
    for (a, b) in v.iter().zip(&vals64) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
    // A shape that does not match the data is refused, and nothing is written.
    let e = write_npy_f64(t.path("bad.npy"), &[2, 2], &vals64).unwrap_err();
    assert!(e.to_string().contains("bad.npy"), "{e}");
    assert_eq!(t.entries(), ["d.npy", "t.npy"]);
}
