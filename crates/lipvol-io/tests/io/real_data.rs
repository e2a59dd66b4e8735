//! The real volumes shipped in the repository's `data/` (data/README.md): each must be
//! there (a missing file fails, it does not skip), and lipvol-io must read exactly what the
//! test's own reader (`independent_nrrd.rs`) reads: dimensions, spacing, type and every
//! sample. The documented facts (sizes, types, spacings, the lobster's value classes)
//! come from data/README.md, not from the program's output.

use std::path::PathBuf;

use lipvol::DType;
use lipvol_io::{ReadOptions, read_volume, write_nrrd};

use crate::common::{TempDir, values};
use crate::independent_nrrd;

fn data_file(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(name);
    assert!(
        p.is_file(),
        "{} is missing: the repository ships it (data/README.md)",
        p.display()
    );
    p
}

/// Reads `name` both ways and compares; returns the samples for further checks.
fn check(name: &str, dims: [usize; 3], dtype: DType, spacing: [f64; 3]) -> Vec<f64> {
    let p = data_file(name);
    let oracle = independent_nrrd::read(&p);
    assert_eq!(oracle.sizes, dims, "{name}: data/README.md sizes");
    assert_eq!(
        oracle.spacings,
        Some(spacing),
        "{name}: data/README.md spacings"
    );
    let r = read_volume(&p, &ReadOptions::default()).unwrap();
    assert_eq!(r.volume.dtype(), dtype, "{name} ({})", oracle.type_name);
    let g = r.volume.grid();
    assert_eq!(g.dims, oracle.sizes, "{name}");
    assert_eq!(g.spacing, spacing, "{name}");
    assert_eq!(g.origin, [0.0; 3]);
    assert!(g.is_axis_aligned());
    for c in &oracle.comments {
        assert!(
            r.comments.iter().any(|k| k.contains(c.as_str())),
            "{name}: comment {c:?} not kept in {:?}",
            r.comments
        );
    }
    let v = values(&r.volume);
    assert_eq!(v.len(), oracle.values.len());
    if let Some(i) = (0..v.len()).find(|&i| v[i] != oracle.values[i]) {
        panic!(
            "{name}: sample {i} is {} but the test reader reads {}",
            v[i], oracle.values[i]
        );
    }
    v
}

#[test]
fn lobster() {
    let v = check("lobster.nrrd", [301, 324, 56], DType::U8, [1.0, 1.0, 1.4]);
    // data/README.md: 0 outside the CT field of view, resin 5-22, tissue around 140.
    let count = |lo: f64, hi: f64| v.iter().filter(|&&x| x >= lo && x <= hi).count();
    assert!(count(0.0, 0.0) > v.len() / 20, "no zero background");
    assert!(count(5.0, 22.0) > v.len() / 10, "no resin");
    assert!(count(100.0, 255.0) > 1000, "no tissue");
}

#[test]
fn headsq() {
    check("headsq.nrrd", [64, 64, 93], DType::I16, [3.2, 3.2, 1.5]);
}

#[test]
fn embryo() {
    check("embryo.nrrd", [256, 256, 256], DType::U8, [1.0, 1.0, 1.0]);
}

#[test]
fn stent() {
    check("stent.nrrd", [128, 128, 256], DType::I16, [1.0, 1.0, 1.0]);
}

/// `write_nrrd`'s output, read back by the test's own reader: the header fields a reader
/// needs and every sample, raw and gzip.
#[test]
fn written_nrrd_reads_back_independently() {
    let dir = TempDir::new("indep-nrrd");
    let src = read_volume(data_file("headsq.nrrd"), &ReadOptions::default()).unwrap();
    let expect = values(&src.volume);
    for gzip in [false, true] {
        let p = dir.path(&format!("headsq-{gzip}.nrrd"));
        write_nrrd(&p, &src.volume, gzip).unwrap();
        let back = independent_nrrd::read(&p);
        assert_eq!(back.sizes, [64, 64, 93]);
        assert_eq!(back.spacings, Some([3.2, 3.2, 1.5]));
        assert_eq!(back.type_name, "int16");
        assert_eq!(back.fields["encoding"], if gzip { "gzip" } else { "raw" });
        assert!(back.values == expect, "gzip={gzip}: samples differ");
    }
}

/// The same for every sample type, on a small synthetic volume with anisotropic spacing.
#[test]
fn written_nrrd_of_every_type_reads_back_independently() {
    use lipvol::{AnyVolume, Grid, Volume};
    let dir = TempDir::new("indep-nrrd-types");
    let g = Grid::new([5, 4, 3], [0.5, 1.25, 2.0], [0.0; 3]).unwrap();
    let n = g.sample_count();
    let x = |i: usize| i as f64 * 7.0 - 100.0;
    let vols: Vec<(AnyVolume, &str)> = vec![
        (
            AnyVolume::U8(Volume::new(g, (0..n).map(|i| (i * 5) as u8).collect()).unwrap()),
            "uint8",
        ),
        (
            AnyVolume::I8(Volume::new(g, (0..n).map(|i| x(i) as i8).collect()).unwrap()),
            "int8",
        ),
        (
            AnyVolume::U16(Volume::new(g, (0..n).map(|i| (i * 1000) as u16).collect()).unwrap()),
            "uint16",
        ),
        (
            AnyVolume::I16(Volume::new(g, (0..n).map(|i| (x(i) * 50.0) as i16).collect()).unwrap()),
            "int16",
        ),
        (
            AnyVolume::U32(Volume::new(g, (0..n).map(|i| (i as u32) << 25).collect()).unwrap()),
            "uint32",
        ),
        (
            AnyVolume::I32(Volume::new(g, (0..n).map(|i| (x(i) * 1e7) as i32).collect()).unwrap()),
            "int32",
        ),
        (
            AnyVolume::F32(Volume::new(g, (0..n).map(|i| (x(i) / 3.0) as f32).collect()).unwrap()),
            "float",
        ),
        (
            AnyVolume::F64(Volume::new(g, (0..n).map(|i| x(i) / 3.0 + 1e-12).collect()).unwrap()),
            "double",
        ),
    ];
    for (v, type_name) in vols {
        for gzip in [false, true] {
            let p = dir.path(&format!("{type_name}-{gzip}.nrrd"));
            write_nrrd(&p, &v, gzip).unwrap();
            let back = independent_nrrd::read(&p);
            assert_eq!(back.type_name, type_name);
            assert_eq!(back.sizes, [5, 4, 3]);
            assert_eq!(back.spacings, Some([0.5, 1.25, 2.0]));
            assert!(
                back.values == values(&v),
                "{type_name} gzip={gzip}: samples differ"
            );
        }
    }
}
