//! MetaImage: `.mha` with LOCAL data, `.mhd` with raw, zraw, LIST and pattern data files,
//! TransformMatrix as ITK reads it, byte order, refusals, and round trips of the writer.

use std::io::Write;

use flate2::Compression;
use flate2::write::ZlibEncoder;
use lipvol::DType;
use lipvol_io::{ReadOptions, read_volume, write_metaimage};

use crate::common::*;

fn header(extra: &str, data_file: &str) -> String {
    format!(
        "ObjectType = Image\nNDims = 3\nDimSize = 3 2 2\nElementType = MET_USHORT\n{extra}ElementDataFile = {data_file}\n"
    )
}

fn seq() -> Vec<f64> {
    (0..12).map(f64::from).collect()
}

#[test]
fn local_data_transform_and_byte_order() {
    let t = TempDir::new("mha-local");
    for msb in [false, true] {
        let mut bytes = header(
            &format!(
                "BinaryDataByteOrderMSB = {}\nElementSpacing = 0.5 2 3\nOffset = 1 2 3\n\
                 TransformMatrix = 0 1 0 -1 0 0 0 0 1\nAnatomicalOrientation = RAI\n",
                if msb { "True" } else { "False" }
            ),
            "LOCAL",
        )
        .into_bytes();
        bytes.extend(encode_all(DType::U16, &seq(), msb));
        let p = t.write("a.mha", &bytes);
        let r = read_volume(&p, &ReadOptions::default()).unwrap();
        assert_eq!(r.format, "metaimage");
        assert_eq!(r.frame, Some("LPS"));
        assert_eq!(values(&r.volume), seq());
        let g = r.volume.grid();
        assert_eq!(g.spacing, [0.5, 2.0, 3.0]);
        // Axis 0 along +y, axis 1 along -x (values listed axis by axis).
        assert_eq!(
            g.index_to_world([1.0, 1.0, 1.0]),
            [1.0 - 2.0, 2.0 + 0.5, 3.0 + 3.0]
        );
    }
}

#[test]
fn detached_raw_zraw_list_and_pattern() {
    let t = TempDir::new("mhd-files");
    let raw = encode_all(DType::U16, &seq(), false);
    t.write("d.raw", &raw);
    t.write("one.mhd", header("", "d.raw").as_bytes());
    let mut z = ZlibEncoder::new(Vec::new(), Compression::default());
    z.write_all(&raw).unwrap();
    let zraw = z.finish().unwrap();
    t.write("d.zraw", &zraw);
    t.write(
        "z.mhd",
        header(
            &format!(
                "CompressedData = True\nCompressedDataSize = {}\n",
                zraw.len()
            ),
            "d.zraw",
        )
        .as_bytes(),
    );
    t.write("s0.raw", &raw[..12]);
    t.write("s1.raw", &raw[12..]);
    t.write(
        "list.mhd",
        (header("", "LIST 2D") + "s0.raw\ns1.raw\n").as_bytes(),
    );
    t.write("pat.mhd", header("", "s%d.raw 0 1 1").as_bytes());
    for name in ["one.mhd", "z.mhd", "list.mhd", "pat.mhd"] {
        let r = read_volume(t.path(name), &ReadOptions::default()).unwrap();
        assert_eq!(values(&r.volume), seq(), "{name}");
    }
    // A zlib stream with a wrong checksum, or cut off, is refused.
    let mut bad = zraw.clone();
    let n = bad.len();
    bad[n - 1] ^= 0x55;
    t.write("d.zraw", &bad);
    let e = read_volume(t.path("z.mhd"), &ReadOptions::default()).unwrap_err();
    names_file(&e, &t.path("z.mhd"));
    assert!(e.to_string().contains("zlib"), "{e}");
    t.write("d.zraw", &zraw[..n - 2]);
    let e = read_volume(t.path("z.mhd"), &ReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("zlib"), "{e}");
}

#[test]
fn refusals() {
    let t = TempDir::new("mha-bad");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "nodata.mha",
            "ObjectType = Image\nNDims = 3\n".into(),
            "ElementDataFile",
        ),
        (
            "ndims.mha",
            header("", "LOCAL")
                .replace("NDims = 3", "NDims = 2")
                .replace("3 2 2", "3 2"),
            "2",
        ),
        (
            "type.mha",
            header("", "LOCAL").replace("MET_USHORT", "MET_LONG_LONG"),
            "MET_LONG_LONG",
        ),
        (
            "dims.mha",
            header("", "LOCAL").replace("3 2 2", "3 x 2"),
            "DimSize",
        ),
        ("short.mha", header("", "LOCAL") + "abc", "holds"),
        ("missing.mhd", header("", "nothere.raw"), "nothere.raw"),
        (
            "huge.mha",
            header("", "LOCAL").replace("3 2 2", "100000 100000 100000"),
            "bytes",
        ),
        (
            "spacing.mha",
            header("ElementSpacing = 1 0 1\n", "LOCAL"),
            "zero",
        ),
        (
            "chan.mha",
            header("ElementNumberOfChannels = 3\n", "LOCAL"),
            "channel",
        ),
    ];
    for (name, text, word) in cases {
        let p = t.write(name, text.as_bytes());
        let e = read_volume(&p, &ReadOptions::default()).unwrap_err();
        names_file(&e, &p);
        assert!(e.is_input_error(), "{name}: {e}");
        assert!(e.to_string().contains(word), "{name}: {e}");
    }
}

#[test]
fn writer_round_trips_type_spacing_and_affine() {
    let t = TempDir::new("mha-write");
    for d in DType::ALL {
        let v = test_volume(d, [5, 4, 3], [0.5, 1.25, 2.0], [1.0, -2.0, 3.5]);
        let c = 0.6;
        let s = 0.8;
        let rot = [[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]];
        let g = v.grid().with_direction(rot).unwrap();
        let v = lipvol::with_volume!(&v, v => lipvol::Volume::new(g, v.samples().to_vec()).unwrap().into());
        let p = t.path("w.mha");
        write_metaimage(&p, &v, Some("LPS")).unwrap();
        let r = read_volume(&p, &ReadOptions::default()).unwrap();
        assert_eq!(r.volume.dtype(), d);
        assert_eq!(values(&r.volume), values(&v));
        let (a, b) = (r.volume.grid().affine(), v.grid().affine());
        for row in 0..3 {
            for col in 0..4 {
                assert!(
                    (a[row][col] - b[row][col]).abs() < 1e-12,
                    "{d}: {a:?} vs {b:?}"
                );
            }
        }
    }
}
