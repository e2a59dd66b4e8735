//! The real volumes in `shared/data`, where present (skipped otherwise).

use std::path::PathBuf;

use lipvol::DType;
use lipvol_io::{ReadOptions, read_volume};

use crate::common::values;

/// `shared/data` of this project: `$LIPVOL_DATA_DIR`, beside or above the workspace, or
/// `/work/shared/data`.
fn data_dir() -> Option<PathBuf> {
    let ws = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut candidates: Vec<PathBuf> = std::env::var_os("LIPVOL_DATA_DIR")
        .map(PathBuf::from)
        .into_iter()
        .collect();
    candidates.extend([
        ws.join("shared/data"),
        ws.join("../shared/data"),
        PathBuf::from("/work/shared/data"),
    ]);
    candidates
        .into_iter()
        .find(|d| d.join("lobster.nrrd").is_file())
}

fn check(name: &str, dims: [usize; 3], dtype: DType, spacing: [f64; 3], range: (f64, f64)) {
    let Some(dir) = data_dir() else {
        eprintln!("skipping {name}: shared/data not found");
        return;
    };
    let p = dir.join(name);
    if !p.is_file() {
        eprintln!("skipping {name}: not in {}", dir.display());
        return;
    }
    let r = read_volume(&p, &ReadOptions::default()).unwrap();
    assert_eq!(r.volume.dtype(), dtype, "{name}");
    let g = r.volume.grid();
    assert_eq!(g.dims, dims, "{name}");
    assert_eq!(g.spacing, spacing, "{name}");
    assert_eq!(g.origin, [0.0; 3]);
    assert!(g.is_axis_aligned());
    assert!(
        !r.comments.is_empty(),
        "{name}: the source comments are kept"
    );
    let v = values(&r.volume);
    let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!((lo, hi), range, "{name}");
}

#[test]
fn lobster() {
    check(
        "lobster.nrrd",
        [301, 324, 56],
        DType::U8,
        [1.0, 1.0, 1.4],
        (0.0, 255.0),
    );
}

#[test]
fn headsq() {
    check(
        "headsq.nrrd",
        [64, 64, 93],
        DType::I16,
        [3.2, 3.2, 1.5],
        (0.0, 3926.0),
    );
}

#[test]
fn other_volumes() {
    check(
        "bucky.nrrd",
        [32, 32, 32],
        DType::U8,
        [1.0; 3],
        (0.0, 255.0),
    );
    check(
        "hydrogen.nrrd",
        [128, 128, 128],
        DType::U8,
        [1.0; 3],
        (0.0, 250.0),
    );
    check(
        "stent.nrrd",
        [128, 128, 256],
        DType::I16,
        [1.0; 3],
        (0.0, 2000.0),
    );
}
