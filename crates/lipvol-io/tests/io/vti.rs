//! VTK XML ImageData: files written by VTK's own vtkXMLImageDataWriter (VTK 9.7, by
//! scripts/make-vti-fixtures.py) in every encoding it has, read with the samples and the
//! affine VTK put in them; hand-made files for what VTK does not write; refusals.

use std::path::PathBuf;

use lipvol::DType;
use lipvol_io::{IoError, ReadOptions, read_volume};

use crate::common::*;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/vti")
        .join(name)
}

/// `v = i + 10 j + 100 k` over 5x4x3 points, x fastest.
fn expected(scale: f64) -> Vec<f64> {
    let mut v = Vec::new();
    for k in 0..3 {
        for j in 0..4 {
            for i in 0..5 {
                v.push(scale * f64::from(i + 10 * j + 100 * k));
            }
        }
    }
    v
}

/// World position of extent point `(i, j, k)`: Origin + D S (i, j, k), D a rotation of 30
/// degrees about z, as the fixture script set them.
fn world(p: [f64; 3]) -> [f64; 3] {
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let q = [0.5 * p[0], 1.25 * p[1], 2.0 * p[2]];
    [
        1.5 + c * q[0] - s * q[1],
        -2.0 + s * q[0] + c * q[1],
        3.0 + q[2],
    ]
}

#[test]
fn every_vtk_encoding() {
    let cases = [
        ("ascii.vti", DType::I16),
        ("binary.vti", DType::F32),
        ("binary_zlib.vti", DType::F32),
        ("appended_raw.vti", DType::U16),
        ("appended_raw_zlib.vti", DType::F64),
        ("appended_base64_zlib.vti", DType::I32),
        ("appended_base64.vti", DType::U8),
        ("big_endian.vti", DType::I16),
    ];
    for (name, dtype) in cases {
        let r = read_volume(fixture(name), &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(r.format, "vti");
        assert_eq!(r.frame, None);
        assert_eq!(r.volume.dtype(), dtype, "{name}");
        assert_eq!(r.volume.grid().dims, [5, 4, 3], "{name}");
        assert_eq!(values(&r.volume), expected(1.0), "{name}");
        let g = r.volume.grid();
        // Sample (0,0,0) is extent point (2,-1,0); sample (4,3,2) is (6,2,2).
        for (idx, ext) in [
            ([0.0, 0.0, 0.0], [2.0, -1.0, 0.0]),
            ([4.0, 3.0, 2.0], [6.0, 2.0, 2.0]),
        ] {
            let got = g.index_to_world(idx);
            let want = world(ext);
            for a in 0..3 {
                assert!(
                    (got[a] - want[a]).abs() < 1e-12,
                    "{name}: {got:?} vs {want:?}"
                );
            }
        }
    }
}

#[test]
fn scalars_attribute_or_a_named_array() {
    let p = fixture("two_arrays.vti");
    let r = read_volume(&p, &ReadOptions::default()).unwrap();
    // PointData Scalars="twice" names the second array.
    assert_eq!(r.volume.dtype(), DType::F64);
    assert_eq!(values(&r.volume), expected(2.0));
    assert!(
        r.notes
            .iter()
            .any(|n| n.contains("'twice'") && n.contains("v")),
        "{:?}",
        r.notes
    );
    let o = ReadOptions {
        array: Some("v".into()),
        ..ReadOptions::default()
    };
    let r = read_volume(&p, &o).unwrap();
    assert_eq!(r.volume.dtype(), DType::F32);
    assert_eq!(values(&r.volume), expected(1.0));
    let o = ReadOptions {
        array: Some("nope".into()),
        ..ReadOptions::default()
    };
    let e = read_volume(&p, &o).unwrap_err();
    names_file(&e, &p);
    assert!(
        e.to_string().contains("'nope'") && e.to_string().contains("'twice'"),
        "{e}"
    );
}

fn doc(attrs: &str, array: &str, appended: &[u8]) -> Vec<u8> {
    let mut v = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" {attrs}>\n\
         <ImageData WholeExtent=\"0 1 0 1 0 1\" Origin=\"0 0 0\" Spacing=\"1 1 1\">\n\
         <Piece Extent=\"0 1 0 1 0 1\"><PointData>{array}</PointData></Piece></ImageData>\n"
    )
    .into_bytes();
    if !appended.is_empty() {
        v.extend_from_slice(b"<AppendedData encoding=\"raw\">\n _");
        v.extend_from_slice(appended);
        v.extend_from_slice(b"\n</AppendedData>\n");
    }
    v.extend_from_slice(b"</VTKFile>\n");
    v
}

#[test]
fn header_encoded_apart_and_content_sniffing() {
    use base64::Engine;
    let b64 = base64::engine::general_purpose::STANDARD;
    let data: Vec<u8> = (0u8..8).collect();
    // Some writers encode the byte count and the data as two base64 runs.
    let text = format!("{}{}", b64.encode(8u32.to_le_bytes()), b64.encode(&data));
    let t = TempDir::new("vti-apart");
    let bytes = doc(
        "",
        &format!("<DataArray type=\"UInt8\" Name=\"a\" format=\"binary\">\n  {text}\n</DataArray>"),
        b"",
    );
    // No extension: told by content.
    let p = t.write("volume", &bytes);
    let r = read_volume(&p, &ReadOptions::default()).unwrap();
    assert_eq!(r.format, "vti");
    assert_eq!(values(&r.volume), (0..8).map(f64::from).collect::<Vec<_>>());
}

#[test]
fn refusals_name_the_file_and_problem() {
    use base64::Engine;
    let b64 = base64::engine::general_purpose::STANDARD;
    let arr = |t: &str, fmt: &str, body: &str| {
        format!(
            "<DataArray type=\"{t}\" Name=\"a\" format=\"{fmt}\" offset=\"0\">{body}</DataArray>"
        )
    };
    let mut short = 8u32.to_le_bytes().to_vec();
    short.extend_from_slice(&[1, 2, 3]);
    let mut zlib_bad = Vec::new();
    for v in [1u32, 8, 8, 10] {
        zlib_bad.extend_from_slice(&v.to_le_bytes());
    }
    zlib_bad.extend_from_slice(b"not zlib!!");
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "truncated_xml",
            b"<?xml version=\"1.0\"?><VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1"
                .to_vec(),
            "XML is broken",
        ),
        (
            "not_image",
            String::from_utf8(doc("", "", b""))
                .unwrap()
                .replace("type=\"ImageData\"", "type=\"PolyData\"")
                .into_bytes(),
            "PolyData",
        ),
        (
            "lz4",
            doc(
                "compressor=\"vtkLZ4DataCompressor\"",
                &arr("UInt8", "ascii", "0 1 2 3 4 5 6 7"),
                b"",
            ),
            "vtkLZ4DataCompressor",
        ),
        (
            "int64",
            doc("", &arr("Int64", "ascii", "0 1 2 3 4 5 6 7"), b""),
            "Int64",
        ),
        (
            "few_ascii",
            doc("", &arr("UInt8", "ascii", "0 1 2"), b""),
            "8 values",
        ),
        (
            "bad_ascii",
            doc("", &arr("UInt8", "ascii", "0 1 2 x 4 5 6 7"), b""),
            "'x'",
        ),
        (
            "vector",
            doc(
                "",
                "<DataArray type=\"UInt8\" NumberOfComponents=\"3\" Name=\"a\" format=\"ascii\">0</DataArray>",
                b"",
            ),
            "3 components",
        ),
        (
            "bad_base64",
            doc("", &arr("UInt8", "binary", "!!!!????"), b""),
            "base64",
        ),
        (
            "short_base64",
            doc("", &arr("UInt8", "binary", &b64.encode(&short)), b""),
            "8 bytes",
        ),
        (
            "short_appended",
            doc("", &arr("UInt8", "appended", ""), &short),
            "8 bytes",
        ),
        (
            "bad_zlib",
            doc(
                "compressor=\"vtkZLibDataCompressor\"",
                &arr("UInt8", "appended", ""),
                &zlib_bad,
            ),
            "zlib block 0",
        ),
        (
            "no_appended",
            doc("", &arr("UInt8", "appended", ""), b""),
            "no <AppendedData>",
        ),
        ("no_points", doc("", "", b""), "no point data"),
    ];
    let t = TempDir::new("vti-bad");
    for (stem, bytes, part) in cases {
        let p = t.write(&format!("{stem}.vti"), &bytes);
        let e: IoError = read_volume(&p, &ReadOptions::default()).expect_err(stem);
        names_file(&e, &p);
        assert!(e.to_string().contains(part), "{stem}: {e}");
    }
}
