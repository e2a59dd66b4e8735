//! NRRD: round trips, detached headers, byte orders, orientation, and every refusal.

use std::io::Write;

use flate2::Compression;
use flate2::write::GzEncoder;
use lipvol::DType;
use lipvol_io::{IoError, ReadOptions, read_volume, write_nrrd};

use crate::common::*;

fn gz(bytes: &[u8]) -> Vec<u8> {
    let mut e = GzEncoder::new(Vec::new(), Compression::default());
    e.write_all(bytes).unwrap();
    e.finish().unwrap()
}

fn opts() -> ReadOptions {
    ReadOptions::default()
}

/// An attached NRRD with `fields` after the magic, then the data.
fn nrrd(fields: &str, data: &[u8]) -> Vec<u8> {
    let mut v = format!("NRRD0004\n{fields}\n").into_bytes();
    v.extend_from_slice(data);
    v
}

fn header_text(path: &std::path::Path) -> String {
    let bytes = std::fs::read(path).unwrap();
    let end = bytes.windows(2).position(|w| w == b"\n\n").unwrap();
    String::from_utf8(bytes[..end].to_vec()).unwrap()
}

#[test]
fn round_trip_every_dtype_raw_and_gzip() {
    let t = TempDir::new("nrrd-rt");
    for d in DType::ALL {
        for gzip in [false, true] {
            for origin in [[0.0; 3], [-1.5, 2.0, 1e-3]] {
                let v = test_volume(d, [5, 4, 3], [0.5, 1.0, 1.4], origin);
                let p = t.path(&format!("v-{d}-{gzip}.nrrd"));
                write_nrrd(&p, &v, gzip).unwrap();
                let r = read_volume(&p, &opts()).unwrap();
                assert_eq!(r.format, "nrrd");
                assert_eq!(r.volume.dtype(), d);
                assert_eq!(r.volume.grid(), v.grid(), "{d} gzip={gzip}");
                let (a, b) = (values(&v), values(&r.volume));
                assert_eq!(a.len(), b.len());
                for (x, y) in a.iter().zip(&b) {
                    assert_eq!(x.to_bits(), y.to_bits(), "{d} gzip={gzip}");
                }
                assert!(r.volume.grid().is_axis_aligned());
                let h = header_text(&p);
                assert!(h.starts_with("NRRD0004\n"));
                assert!(
                    h.contains("dimension: 3\n") && h.contains("sizes: 5 4 3\n"),
                    "{h}"
                );
                assert!(h.contains("endian: little\n"));
                assert!(h.contains(if gzip {
                    "encoding: gzip"
                } else {
                    "encoding: raw"
                }));
                if origin == [0.0; 3] {
                    assert!(h.contains("spacings: 0.5 1 1.4\n"), "{h}");
                } else {
                    assert!(h.contains("space origin: (-1.5,2,0.001)\n"), "{h}");
                    assert!(
                        h.contains("space directions: (0.5,0,0) (0,1,0) (0,0,1.4)\n"),
                        "{h}"
                    );
                }
            }
        }
    }
    // Only the finished files are left: no temporaries.
    assert!(
        t.entries()
            .iter()
            .all(|n| n.ends_with(".nrrd") && !n.starts_with('.'))
    );
}

#[test]
fn nan_samples_pass_through() {
    let t = TempDir::new("nrrd-nan");
    let g = lipvol::Grid::new([2, 2, 2], [1.0; 3], [0.0; 3]).unwrap();
    let mut data = vec![1.0f32; 8];
    data[3] = f32::NAN;
    let v: lipvol::AnyVolume = lipvol::Volume::new(g, data).unwrap().into();
    let p = t.path("n.nrrd");
    write_nrrd(&p, &v, true).unwrap();
    let r = read_volume(&p, &opts()).unwrap();
    assert_eq!(r.volume.non_finite(), Some((1, [1, 1, 0])));
}

#[test]
fn overwrite_is_atomic_and_complete() {
    let t = TempDir::new("nrrd-over");
    let p = t.path("v.nrrd");
    std::fs::write(&p, b"old").unwrap();
    let v = test_volume(DType::U16, [3, 3, 3], [1.0; 3], [0.0; 3]);
    write_nrrd(&p, &v, false).unwrap();
    assert_eq!(
        values(&read_volume(&p, &opts()).unwrap().volume),
        values(&v)
    );
    assert_eq!(t.entries(), ["v.nrrd"]);
    // A write into a missing directory fails cleanly, naming the file.
    let bad = t.path("no/such/dir/v.nrrd");
    let e = write_nrrd(&bad, &v, false).unwrap_err();
    assert!(
        matches!(&e, IoError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound)
    );
    assert!(e.to_string().starts_with(&bad.display().to_string()));
}

#[test]
fn detached_header_single_file() {
    let t = TempDir::new("nhdr");
    let vals: Vec<f64> = (0..24).map(|n| n as f64 * 100.0 - 1000.0).collect();
    t.write("data/vol.raw", &encode_all(DType::I16, &vals, true));
    let h = t.write(
        "vol.nhdr",
        b"NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nspacings: 1 2 3\nendian: big\nencoding: raw\ndata file: data/vol.raw\n",
    );
    let r = read_volume(&h, &opts()).unwrap();
    assert_eq!(r.volume.dtype(), DType::I16);
    assert_eq!(r.volume.grid().dims, [4, 3, 2]);
    assert_eq!(r.volume.grid().spacing, [1.0, 2.0, 3.0]);
    assert_eq!(values(&r.volume), vals);

    // `datafile` spelling, gzip-compressed detached data, and a blank line ending the header.
    t.write("vol.raw.gz", &gz(&encode_all(DType::I16, &vals, false)));
    let h = t.write(
        "gz.nhdr",
        b"NRRD0005\ntype: int16\ndimension: 3\nsizes: 4 3 2\nendian: little\nencoding: gz\ndatafile: vol.raw.gz\n\n",
    );
    assert_eq!(values(&read_volume(&h, &opts()).unwrap().volume), vals);
}

#[test]
fn detached_header_list_and_pattern() {
    let t = TempDir::new("nhdr-multi");
    let vals: Vec<f64> = (0..24).map(|n| n as f64).collect();
    for k in 0..2 {
        t.write(
            &format!("slice{:03}.raw", k + 1),
            &encode_all(DType::U8, &vals[k * 12..(k + 1) * 12], false),
        );
    }
    let h = t.write(
        "list.nhdr",
        b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nencoding: raw\ndata file: LIST\nslice001.raw\nslice002.raw\n",
    );
    assert_eq!(values(&read_volume(&h, &opts()).unwrap().volume), vals);
    let h = t.write(
        "fmt.nhdr",
        b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nencoding: raw\ndata file: slice%03d.raw 1 2 1 2\n",
    );
    assert_eq!(values(&read_volume(&h, &opts()).unwrap().volume), vals);
    // Rows as parts: subdim 1 needs 3*2 files.
    let h = t.write(
        "bad.nhdr",
        b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nencoding: raw\ndata file: slice%03d.raw 1 2 1 1\n",
    );
    let e = read_volume(&h, &opts()).unwrap_err();
    assert!(matches!(e, IoError::Format { .. }), "{e}");
    assert!(e.to_string().contains("needs 6"), "{e}");
    // A missing slice is named.
    let h = t.write(
        "gap.nhdr",
        b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nencoding: raw\ndata file: slice%03d.raw 2 3 1\n",
    );
    let e = read_volume(&h, &opts()).unwrap_err();
    assert!(
        matches!(&e, IoError::MissingDataFile { data_file, .. } if data_file.ends_with("slice003.raw")),
        "{e}"
    );
}

#[test]
fn missing_detached_data_file() {
    let t = TempDir::new("nhdr-missing");
    let h = t.write(
        "v.nhdr",
        b"NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nendian: little\nencoding: raw\ndata file: nowhere.raw\n",
    );
    let e = read_volume(&h, &opts()).unwrap_err();
    names_file(&e, &h);
    assert!(matches!(e, IoError::MissingDataFile { .. }));
    assert!(e.to_string().contains("nowhere.raw"), "{e}");
    // A .nhdr that names no data file and has none after it.
    let h = t.write(
        "none.nhdr",
        b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n",
    );
    let e = read_volume(&h, &opts()).unwrap_err();
    assert!(e.to_string().contains("no 'data file'"), "{e}");
}

#[test]
fn big_endian_u16_and_f32() {
    let t = TempDir::new("nrrd-be");
    for (d, name) in [(DType::U16, "ushort"), (DType::F32, "float")] {
        let vals: Vec<f64> = (0..27)
            .map(|n| n as f64 * 1000.5 + 0.5 * (n % 2) as f64)
            .collect();
        let vals: Vec<f64> = vals
            .iter()
            .map(|&v| if d == DType::U16 { v.round() } else { v })
            .collect();
        for (enc, data) in [
            ("raw", encode_all(d, &vals, true)),
            ("gzip", gz(&encode_all(d, &vals, true))),
        ] {
            let p = t.write(
                &format!("{name}-{enc}.nrrd"),
                &nrrd(
                    &format!(
                        "type: {name}\ndimension: 3\nsizes: 3 3 3\nendian: big\nencoding: {enc}\n"
                    ),
                    &data,
                ),
            );
            let r = read_volume(&p, &opts()).unwrap();
            assert_eq!(r.volume.dtype(), d);
            assert_eq!(values(&r.volume), vals, "{name} {enc}");
        }
    }
}

#[test]
fn space_directions_diagonal() {
    let t = TempDir::new("nrrd-dir");
    let p = t.write(
        "d.nrrd",
        &nrrd(
            "type: uchar\ndimension: 3\nspace: left-posterior-superior\nsizes: 2 2 2\n\
             space directions: (-1.5,0,0) (0, 2, 0) (0,0,3)\nspace origin: (10,-20,30.5)\n\
             kinds: space space space\nencoding: raw\n",
            &[0; 8],
        ),
    );
    let r = read_volume(&p, &opts()).unwrap();
    assert_eq!(r.volume.grid().spacing, [1.5, 2.0, 3.0]);
    assert_eq!(r.volume.grid().origin, [10.0, -20.0, 30.5]);
    assert_eq!(r.frame, Some("LPS"));
    // A negative diagonal step is a flipped axis, kept in the direction matrix.
    let d = r.volume.grid().direction();
    assert_eq!(*d, [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    assert_eq!(
        r.volume.grid().index_to_world([1.0, 1.0, 1.0]),
        [8.5, -18.0, 33.5]
    );
}

#[test]
fn space_directions_non_diagonal() {
    let t = TempDir::new("nrrd-rot");
    let p = t.write(
        "r.nrrd",
        &nrrd(
            "type: uchar\ndimension: 3\nspace dimension: 3\nsizes: 2 2 2\n\
             space directions: (0.6,0.8,0) (-1.6,1.2,0) (0,0,5)\nendian: little\nencoding: raw\n",
            &[0; 8],
        ),
    );
    let r = read_volume(&p, &opts()).unwrap();
    let s = r.volume.grid().spacing;
    assert!(
        (s[0] - 1.0).abs() < 1e-12 && (s[1] - 2.0).abs() < 1e-12 && s[2] == 5.0,
        "{s:?}"
    );
    // The affine's columns are the file's direction vectors.
    let m = r.volume.grid().affine();
    let col = |c: usize| [m[0][c], m[1][c], m[2][c]];
    let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12);
    assert!(close(col(0), [0.6, 0.8, 0.0]), "{m:?}");
    assert!(close(col(1), [-1.6, 1.2, 0.0]), "{m:?}");
    assert!(close(col(2), [0.0, 0.0, 5.0]), "{m:?}");
    assert!(!r.volume.grid().is_axis_aligned());
    assert_eq!(r.frame, None);
}

#[test]
fn skips_comments_ascii_and_crlf() {
    let t = TempDir::new("nrrd-misc");
    // byte skip -1: the data is the last bytes of the file.
    let mut data = b"some foreign header".to_vec();
    data.extend_from_slice(&encode_all(
        DType::U16,
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0],
        false,
    ));
    let p = t.write(
        "skip.nrrd",
        &nrrd(
            "# a comment\ntype: uint16\ndimension:3\nsizes: 2 2 2\nendian: little\n\
             encoding: raw\nbyte skip: -1\nmy key:=my: value\n",
            &data,
        ),
    );
    let r = read_volume(&p, &opts()).unwrap();
    assert_eq!(values(&r.volume), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
    assert_eq!(r.comments, ["a comment"]);
    assert!(r.notes.iter().any(|n| n.contains("no spacing")));

    // line skip then byte skip, with trailing bytes ignored.
    let mut data = b"line one\nline two\nXY".to_vec();
    data.extend_from_slice(&[9, 8, 7, 6, 5, 4, 3, 2, 0xAA, 0xBB]);
    let p = t.write(
        "lines.nrrd",
        &nrrd(
            "type: signed char\ndimension: 3\nsizes: 2 2 2\nencoding: raw\nline skip: 2\nbyte skip: 2\n",
            &data,
        ),
    );
    let r = read_volume(&p, &opts()).unwrap();
    assert_eq!(values(&r.volume), [9.0, 8.0, 7.0, 6.0, 5.0, 4.0, 3.0, 2.0]);
    assert!(
        r.notes
            .iter()
            .any(|n| n.contains("2 bytes after the data ignored")),
        "{:?}",
        r.notes
    );

    // gzip with byte skip applies to the decompressed data.
    let p = t.write(
        "gzskip.nrrd",
        &nrrd(
            "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\nbyte skip: 3\n",
            &gz(&[100, 101, 102, 1, 2, 3, 4, 5, 6, 7, 8]),
        ),
    );
    assert_eq!(
        values(&read_volume(&p, &opts()).unwrap().volume),
        [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
    );

    // ascii, CRLF line ends, unknown fields noted.
    let p = t.write(
        "text.nrrd",
        b"NRRD0004\r\ntype: double\r\ndimension: 3\r\nsizes: 2 2 2\r\nencoding: ascii\r\nspacings: 1 1 2.5\r\nfancy: thing\r\n\r\n1 2.5\n-3e2, 4\n5 6 7 nan\n",
    );
    let r = read_volume(&p, &opts()).unwrap();
    let v = values(&r.volume);
    assert_eq!(&v[..7], &[1.0, 2.5, -300.0, 4.0, 5.0, 6.0, 7.0]);
    assert!(v[7].is_nan());
    assert_eq!(r.volume.grid().spacing, [1.0, 1.0, 2.5]);
    assert!(r.notes.iter().any(|n| n.contains("fancy")));

    // ascii with too few values.
    let p = t.write(
        "short.nrrd",
        &nrrd(
            "type: int\ndimension: 3\nsizes: 2 2 2\nencoding: text\n",
            b"1 2 3\n",
        ),
    );
    let e = read_volume(&p, &opts()).unwrap_err();
    names_file(&e, &p);
    assert!(
        matches!(
            e,
            IoError::DataSize {
                expected: 8,
                found: 3,
                unit: "values",
                ..
            }
        ),
        "{e}"
    );
    // ascii with a value that is not of the type.
    let p = t.write(
        "bad.nrrd",
        &nrrd(
            "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: text\n",
            b"1 2 3 4 5 6 7 256\n",
        ),
    );
    let e = read_volume(&p, &opts()).unwrap_err();
    assert!(e.to_string().contains("'256'"), "{e}");
}

#[test]
fn header_inconsistent_with_data_states_both_sizes() {
    let t = TempDir::new("nrrd-short");
    let p = t.write(
        "lobster.nrrd",
        &nrrd(
            "type: uint8\ndimension: 3\nsizes: 301 324 56\nencoding: raw\n",
            &[0; 12],
        ),
    );
    let e = read_volume(&p, &opts()).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: header says 301x324x56 uint8 (5461344 bytes) but the data holds 12 bytes",
            p.display()
        )
    );
    assert!(e.is_input_error());
}

#[test]
fn truncated_raw_and_gzip() {
    let t = TempDir::new("nrrd-trunc");
    let v = test_volume(DType::F32, [10, 10, 10], [1.0; 3], [0.0; 3]);
    for gzip in [false, true] {
        let full = t.path("full.nrrd");
        write_nrrd(&full, &v, gzip).unwrap();
        let bytes = std::fs::read(&full).unwrap();
        for cut in [20, 100, bytes.len() / 2] {
            let p = t.write("cut.nrrd", &bytes[..bytes.len() - cut]);
            let e = read_volume(&p, &opts()).unwrap_err();
            names_file(&e, &p);
            let msg = e.to_string();
            assert!(msg.contains("4000 bytes"), "gzip={gzip} cut={cut}: {msg}");
            assert!(
                matches!(e, IoError::DataSize { .. } | IoError::Format { .. }),
                "{msg}"
            );
            if !gzip {
                assert!(matches!(e, IoError::DataSize { expected: 4000, .. }));
            }
        }
    }
    // Data that is not gzip at all.
    let p = t.write(
        "notgz.nrrd",
        &nrrd(
            "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n",
            &[7; 100],
        ),
    );
    let e = read_volume(&p, &opts()).unwrap_err();
    names_file(&e, &p);
    assert!(matches!(e, IoError::Format { .. }), "{e}");
    // Trailing bytes after the gzip stream are fine.
    let mut data = gz(&[1, 2, 3, 4, 5, 6, 7, 8]);
    data.extend_from_slice(b"trailing junk");
    let p = t.write(
        "trail.nrrd",
        &nrrd(
            "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n",
            &data,
        ),
    );
    assert_eq!(values(&read_volume(&p, &opts()).unwrap().volume).len(), 8);
}

#[test]
fn refusals() {
    let t = TempDir::new("nrrd-refuse");
    let base = |fields: &str| nrrd(fields, &[0; 64]);
    let cases: Vec<Case> = vec![
        (
            "empty",
            Vec::new(),
            |e| matches!(e, IoError::Format { .. }),
            "empty",
        ),
        (
            "garbage",
            (0..200u32).map(|i| (i * 37 % 251) as u8).collect(),
            |e| matches!(e, IoError::Format { .. }),
            "not a NRRD",
        ),
        (
            "magic",
            b"NRRD0009\ntype: uchar\n\n".to_vec(),
            |e| matches!(e, IoError::Unsupported { .. }),
            "NRRD0009",
        ),
        (
            "type",
            base("type: quaternion\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"),
            |e| matches!(e, IoError::Unsupported { .. }),
            "quaternion",
        ),
        (
            "int64",
            base("type: int64\ndimension: 3\nsizes: 2 2 2\nendian: little\nencoding: raw\n"),
            |e| matches!(e, IoError::Unsupported { .. }),
            "64-bit",
        ),
        (
            "block",
            base("type: block\nblock size: 4\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"),
            |e| matches!(e, IoError::Unsupported { .. }),
            "block",
        ),
        (
            "2d",
            base("type: uchar\ndimension: 2\nsizes: 8 8\nencoding: raw\n"),
            |e| matches!(e, IoError::Dimensions { found: 2, .. }),
            "needs exactly 3",
        ),
        (
            "4d",
            base("type: uchar\ndimension: 4\nsizes: 1 4 4 4\nencoding: raw\n"),
            |e| matches!(e, IoError::Dimensions { found: 4, .. }),
            "needs exactly 3",
        ),
        (
            "dimsizes",
            base("type: uchar\ndimension: 3\nsizes: 4 4\nencoding: raw\n"),
            |e| matches!(e, IoError::Format { .. }),
            "sizes lists 2",
        ),
        (
            "size1",
            base("type: uchar\ndimension: 3\nsizes: 8 1 8\nencoding: raw\n"),
            |e| {
                matches!(
                    e,
                    IoError::AxisTooSmall {
                        axis: 1,
                        size: 1,
                        ..
                    }
                )
            },
            "along y",
        ),
        (
            "size0",
            base("type: uchar\ndimension: 3\nsizes: 8 8 0\nencoding: raw\n"),
            |e| {
                matches!(
                    e,
                    IoError::AxisTooSmall {
                        axis: 2,
                        size: 0,
                        ..
                    }
                )
            },
            "at least 2",
        ),
        (
            "overflow",
            base("type: uchar\ndimension: 3\nsizes: 4294967296 4294967296 2\nencoding: raw\n"),
            |e| matches!(e, IoError::SizeOverflow { .. }),
            "overflow",
        ),
        (
            "overflow-bytes",
            base(
                "type: double\ndimension: 3\nsizes: 1073741824 1073741824 2\nendian: little\nencoding: raw\n",
            ),
            |e| matches!(e, IoError::SizeOverflow { .. }),
            "overflow",
        ),
        (
            "hugesize",
            base("type: uchar\ndimension: 3\nsizes: 2 2 99999999999999999999999\nencoding: raw\n"),
            |e| matches!(e, IoError::Format { .. }),
            "whole number",
        ),
        (
            "nosizes",
            base("type: uchar\ndimension: 3\nencoding: raw\n"),
            |e| matches!(e, IoError::Format { .. }),
            "no 'sizes'",
        ),
        (
            "noenc",
            base("type: uchar\ndimension: 3\nsizes: 2 2 2\n"),
            |e| matches!(e, IoError::Format { .. }),
            "no 'encoding'",
        ),
        (
            "noendian",
            base("type: ushort\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"),
            |e| matches!(e, IoError::Format { .. }),
            "endian",
        ),
        (
            "badendian",
            base("type: ushort\ndimension: 3\nsizes: 2 2 2\nendian: middle\nencoding: raw\n"),
            |e| matches!(e, IoError::Format { .. }),
            "middle",
        ),
        (
            "bzip2",
            base("type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: bzip2\n"),
            |e| matches!(e, IoError::Unsupported { .. }),
            "bzip2",
        ),
        (
            "twice",
            base("type: uchar\ndimension: 3\nsizes: 2 2 2\nsizes: 2 2 2\nencoding: raw\n"),
            |e| matches!(e, IoError::Format { .. }),
            "twice",
        ),
        (
            "zero-spacing",
            base("type: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 1 0 1\nencoding: raw\n"),
            |e| matches!(e, IoError::BadSpacing { axis: 1, .. }),
            "spacing along y is 0",
        ),
        (
            "neg-spacing",
            base("type: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 1 1 -2\nencoding: raw\n"),
            |e| matches!(e, IoError::BadSpacing { axis: 2, .. }),
            "is -2",
        ),
        (
            "nan-spacing",
            base("type: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: nan 1 1\nencoding: raw\n"),
            |e| matches!(e, IoError::BadSpacing { axis: 0, .. }),
            "NaN",
        ),
        (
            "inf-spacing",
            base("type: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 1 inf 1\nencoding: raw\n"),
            |e| matches!(e, IoError::BadSpacing { axis: 1, .. }),
            "inf",
        ),
        (
            "spacing-count",
            base("type: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 1 1\nencoding: raw\n"),
            |e| matches!(e, IoError::Format { .. }),
            "2 entries",
        ),
        (
            "zero-direction",
            base(
                "type: uchar\ndimension: 3\nsizes: 2 2 2\nspace dimension: 3\nspace directions: (1,0,0) (0,0,0) (0,0,1)\nencoding: raw\n",
            ),
            |e| matches!(e, IoError::BadSpacing { axis: 1, .. }),
            "spacing along y",
        ),
        (
            "none-direction",
            base(
                "type: uchar\ndimension: 3\nsizes: 3 2 2\nspace dimension: 3\nspace directions: none (0,1,0) (0,0,1)\nencoding: raw\n",
            ),
            |e| matches!(e, IoError::Format { .. }),
            "'none'",
        ),
        (
            "2d-space",
            base("type: uchar\ndimension: 3\nsizes: 2 2 2\nspace dimension: 2\nencoding: raw\n"),
            |e| matches!(e, IoError::Unsupported { .. }),
            "3-D space",
        ),
        (
            "kinds",
            base(
                "type: uchar\ndimension: 3\nsizes: 3 2 2\nkinds: RGB-color space space\nencoding: raw\n",
            ),
            |e| matches!(e, IoError::Format { .. }),
            "RGB-color",
        ),
        (
            "badline",
            base("type: uchar\nthis is not a field\n"),
            |e| matches!(e, IoError::Format { .. }),
            "line 3",
        ),
        (
            "skip-1-gzip",
            base("type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\nbyte skip: -1\n"),
            |e| matches!(e, IoError::Format { .. }),
            "raw encoding",
        ),
        (
            "linestoo",
            nrrd(
                "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\nline skip: 5\n",
                b"a\nb\n",
            ),
            |e| matches!(e, IoError::Format { .. }),
            "line skip 5",
        ),
    ];
    for (name, bytes, check, text) in cases {
        let p = t.write(&format!("{name}.nrrd"), &bytes);
        let e = read_volume(&p, &opts()).unwrap_err();
        names_file(&e, &p);
        assert!(check(&e), "{name}: wrong class: {e:?}");
        assert!(
            e.to_string().contains(text),
            "{name}: message lacks '{text}': {e}"
        );
    }
}

#[test]
fn too_large_is_refused_before_reading() {
    let t = TempDir::new("nrrd-large");
    // The header promises 2 GB; nothing like it is allocated.
    let p = t.write(
        "big.nrrd",
        &nrrd(
            "type: float\ndimension: 3\nsizes: 1000 1000 500\nendian: little\nencoding: gzip\n",
            &gz(&[0; 16]),
        ),
    );
    let o = ReadOptions {
        max_bytes: 1 << 20,
        ..ReadOptions::default()
    };
    let e = read_volume(&p, &o).unwrap_err();
    names_file(&e, &p);
    assert!(
        matches!(
            e,
            IoError::TooLarge {
                bytes: 2_000_000_000,
                limit: 1048576,
                ..
            }
        ),
        "{e}"
    );
    // Within the limit it reads (and then finds the data short).
    let small = t.write(
        "small.nrrd",
        &nrrd(
            "type: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n",
            &[1; 64],
        ),
    );
    let o = ReadOptions {
        max_bytes: 64,
        ..ReadOptions::default()
    };
    assert!(read_volume(&small, &o).is_ok());
    let o = ReadOptions {
        max_bytes: 63,
        ..ReadOptions::default()
    };
    assert!(matches!(
        read_volume(&small, &o),
        Err(IoError::TooLarge { .. })
    ));
}

#[test]
fn overrides_replace_file_placement() {
    let t = TempDir::new("nrrd-override");
    let p = t.write(
        "v.nrrd",
        &nrrd(
            "type: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: nan nan nan\nencoding: raw\n",
            &[0; 8],
        ),
    );
    let o = ReadOptions {
        spacing: Some([2.0, 3.0, 4.0]),
        origin: Some([1.0, 1.0, 1.0]),
        ..ReadOptions::default()
    };
    let r = read_volume(&p, &o).unwrap();
    assert_eq!(r.volume.grid().spacing, [2.0, 3.0, 4.0]);
    assert_eq!(r.volume.grid().origin, [1.0, 1.0, 1.0]);
    let o = ReadOptions {
        spacing: Some([2.0, -3.0, 4.0]),
        ..ReadOptions::default()
    };
    assert!(matches!(
        read_volume(&p, &o),
        Err(IoError::BadSpacing { axis: 1, .. })
    ));
    let o = ReadOptions {
        spacing: Some([1.0; 3]),
        origin: Some([f64::NAN, 0.0, 0.0]),
        ..ReadOptions::default()
    };
    let e = read_volume(&p, &o).unwrap_err();
    names_file(&e, &p);
    assert!(matches!(
        e,
        IoError::Volume {
            source: lipvol::Error::BadOrigin { .. },
            ..
        }
    ));
}

#[test]
fn missing_file_is_not_found() {
    let t = TempDir::new("nrrd-nf");
    let p = t.path("absent.nrrd");
    let e = read_volume(&p, &opts()).unwrap_err();
    assert!(
        matches!(&e, IoError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound)
    );
    names_file(&e, &p);
}

#[test]
fn gzip_trailer_is_checked() {
    // The samples all decompress, but the CRC-32 / length trailer is missing or wrong.
    let t = TempDir::new("nrrd-trailer");
    let fields = "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n";
    let good = gz(&[1, 2, 3, 4, 5, 6, 7, 8]);
    let n = good.len();
    let cases: [(&str, Vec<u8>, &str); 4] = [
        ("no-trailer", good[..n - 8].to_vec(), "cut off"),
        ("half-trailer", good[..n - 3].to_vec(), "cut off"),
        (
            "bad-crc",
            {
                let mut b = good.clone();
                b[n - 8] ^= 1;
                b
            },
            "corrupt",
        ),
        (
            "bad-length",
            {
                let mut b = good.clone();
                b[n - 4] ^= 1;
                b
            },
            "corrupt",
        ),
    ];
    for (name, data, word) in cases {
        let p = t.write(&format!("{name}.nrrd"), &nrrd(fields, &data));
        let e = read_volume(&p, &opts()).unwrap_err();
        names_file(&e, &p);
        assert!(matches!(e, IoError::Format { .. }), "{name}: {e}");
        assert!(e.to_string().contains(word), "{name}: {e}");
    }
    let p = t.write("good.nrrd", &nrrd(fields, &good));
    assert_eq!(values(&read_volume(&p, &opts()).unwrap().volume).len(), 8);
}
