//! DICOM: synthetic series written by pydicom (scripts/make-dicom-fixtures.py) with known
//! oblique geometry and shuffled file order; series selection; refusals (uneven spacing, an
//! unsupported transfer syntax, files that are no DICOM).

use std::path::PathBuf;

use lipvol::DType;
use lipvol_io::{IoError, ReadOptions, read_volume};

use crate::common::*;

const CT: &str = "1.2.826.0.1.3680043.8.498.100";
const MR: &str = "1.2.826.0.1.3680043.8.498.200";

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/dicom")
        .join(name)
}

fn series(uid: &str) -> ReadOptions {
    ReadOptions {
        series: Some(uid.into()),
        ..ReadOptions::default()
    }
}

/// The geometry the fixture script wrote: row direction r, column direction c, normal n.
fn frame() -> ([f64; 3], [f64; 3], [f64; 3]) {
    let (a, b) = (20f64.to_radians(), 30f64.to_radians());
    let r = [a.cos(), a.sin(), 0.0];
    let c = [-a.sin() * b.cos(), a.cos() * b.cos(), b.sin()];
    let n = [
        r[1] * c[2] - r[2] * c[1],
        r[2] * c[0] - r[0] * c[2],
        r[0] * c[1] - r[1] * c[0],
    ];
    (r, c, n)
}

#[test]
fn oblique_series_sorted_by_position_and_rescaled() {
    let r = read_volume(fixture("series"), &series(CT)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.format, "dicom");
    assert_eq!(r.frame, Some("LPS"));
    assert_eq!(r.rescale, Some((2.0, -1024.0)));
    assert_eq!(r.volume.dtype(), DType::F32);
    let g = r.volume.grid();
    assert_eq!(g.dims, [6, 5, 4]);
    let mut want = Vec::new();
    for k in 0..4 {
        for y in 0..5 {
            for x in 0..6 {
                want.push(2.0 * f64::from(x + 10 * y + 100 * k) - 1024.0);
            }
        }
    }
    assert_eq!(values(&r.volume), want);
    for (a, s) in [0.8, 0.7, 2.5].iter().enumerate() {
        assert!((g.spacing[a] - s).abs() < 1e-5, "{:?}", g.spacing);
    }
    let (rd, cd, n) = frame();
    for idx in [[0.0, 0.0, 0.0], [5.0, 4.0, 3.0], [2.0, 1.0, 1.0]] {
        let got = g.index_to_world(idx);
        for a in 0..3 {
            let p0 = [-10.0, 20.0, 30.0][a];
            let w = p0 + idx[0] * 0.8 * rd[a] + idx[1] * 0.7 * cd[a] + idx[2] * 2.5 * n[a];
            assert!((got[a] - w).abs() < 1e-4, "{idx:?}: {got:?}");
        }
    }
}

#[test]
fn several_series_are_listed_and_one_is_chosen() {
    let e = read_volume(fixture("series"), &ReadOptions::default()).unwrap_err();
    names_file(&e, &fixture("series"));
    let m = e.to_string();
    assert!(
        m.contains("2 series") && m.contains(CT) && m.contains(MR) && m.contains("--series"),
        "{m}"
    );
    let r = read_volume(fixture("series"), &series(MR)).unwrap();
    assert_eq!(r.volume.dtype(), DType::U16);
    assert_eq!(r.rescale, None);
    assert_eq!(r.volume.grid().spacing, [0.8, 0.7, 4.0]);
    assert_eq!(r.volume.grid().dims, [6, 5, 3]);
    // A glob names the files too.
    let r = read_volume(fixture("series").join("mr*"), &ReadOptions::default()).unwrap();
    assert_eq!(r.volume.grid().dims, [6, 5, 3]);
    let e = read_volume(fixture("series"), &series("1.2.3")).unwrap_err();
    assert!(
        e.to_string().contains("no series 1.2.3") && e.to_string().contains(CT),
        "{e}"
    );
}

#[test]
fn refusals_name_the_file_and_problem() {
    // A missing slice: the gap between its neighbours is twice the others.
    let t = TempDir::new("dicom-gap");
    for f in ["a.dcm", "b.dcm", "d.dcm"] {
        std::fs::copy(fixture("series").join(f), t.path(f)).unwrap();
    }
    t.write("notes.txt", b"not a DICOM file");
    let e = read_volume(t.dir(), &ReadOptions::default()).unwrap_err();
    names_file(&e, t.dir());
    let m = e.to_string();
    assert!(
        m.contains("uneven slice spacing")
            && m.contains("d.dcm")
            && m.contains("b.dcm")
            && m.contains("5.0000"),
        "{m}"
    );
    // JPEG 2000 needs a C codec: refused with its name.
    let p = fixture("jpeg2000.dcm");
    let e = read_volume(&p, &ReadOptions::default()).unwrap_err();
    names_file(&e, &p);
    assert!(
        e.to_string().contains("JPEG 2000") && e.to_string().contains("1.2.840.10008.1.2.4.90"),
        "{e}"
    );
    // A truncated file, and garbage with a .dcm name.
    let whole = std::fs::read(fixture("series/a.dcm")).unwrap();
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("cut.dcm", whole[..whole.len() - 30].to_vec()),
        ("head.dcm", whole[..200].to_vec()),
        ("garbage.dcm", b"hello".repeat(100)),
    ];
    let t = TempDir::new("dicom-bad");
    for (name, bytes) in cases {
        let p = t.write(name, &bytes);
        let e: IoError = read_volume(&p, &ReadOptions::default()).expect_err(name);
        names_file(&e, &p);
    }
    // A single slice is no volume.
    let e = read_volume(fixture("series/a.dcm"), &ReadOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            IoError::AxisTooSmall {
                axis: 2,
                size: 1,
                ..
            }
        ),
        "{e}"
    );
}
