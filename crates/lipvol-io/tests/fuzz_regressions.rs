//! Replays, on stable, every input the fuzzers (fuzz/, cargo-fuzz) found to crash a reader,
//! kept in fuzz/regressions/TARGET/, and the seed corpus fuzz/seeds/TARGET/: each must give a
//! volume or an error, never a panic. The seeds are real files, so most must read.

use std::path::{Path, PathBuf};

use lipvol_io::{Format, fuzz_read};

fn fuzz_dir(sub: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz")
        .join(sub)
}

/// `(format, file)` for every file under `dir/TARGET/`.
fn inputs(dir: &Path) -> Vec<(Format, PathBuf)> {
    let mut out = Vec::new();
    let Ok(targets) = std::fs::read_dir(dir) else {
        return out;
    };
    for t in targets.flatten() {
        let name = t.file_name().to_string_lossy().into_owned();
        let format = Format::parse(&name)
            .unwrap_or_else(|| panic!("{}: not a format's name", t.path().display()));
        for f in std::fs::read_dir(t.path()).unwrap().flatten() {
            out.push((format, f.path()));
        }
    }
    out.sort_by(|a, b| a.1.cmp(&b.1));
    out
}

#[test]
fn crashing_inputs_are_refused_cleanly() {
    for (format, path) in inputs(&fuzz_dir("regressions")) {
        let bytes = std::fs::read(&path).unwrap();
        // A panic fails the test with the input's name in the backtrace; print it first.
        eprintln!("replaying {}", path.display());
        let _ = fuzz_read(format, &bytes);
    }
}

#[test]
fn seeds_read() {
    let seeds = inputs(&fuzz_dir("seeds"));
    assert!(seeds.len() >= 20, "only {} seeds", seeds.len());
    let mut failed = Vec::new();
    for (format, path) in &seeds {
        let bytes = std::fs::read(path).unwrap();
        if let Err(e) = fuzz_read(*format, &bytes) {
            failed.push(format!("{}: {e}", path.display()));
        }
    }
    // The two seeds made to be refused: a single DICOM slice and a JPEG 2000 one.
    assert_eq!(failed.len(), 2, "{failed:#?}");
    assert!(
        failed.iter().any(|f| f.contains("JPEG 2000")),
        "{failed:#?}"
    );
}

/// The DICOM inputs that made the parser reserve gigabytes (an element declaring more bytes
/// than the file holds, or a binary value whose odd length made the reader lose its place) are refused by the length check
/// before the parser reads them, each with the reason the check found.
#[test]
fn dicom_lengths_past_the_end_are_refused_before_reading() {
    let dir = fuzz_dir("regressions").join("dicom");
    let expected = [
        ("oom-huge-element-length", "but only"),
        (
            "oom-odd-binary-length",
            "not a whole number of its 2-byte values",
        ),
    ];
    let mut seen = 0;
    for f in std::fs::read_dir(&dir).unwrap().flatten() {
        let name = f.file_name().to_string_lossy().into_owned();
        let Some((_, needle)) = expected.iter().find(|(p, _)| name.starts_with(p)) else {
            continue;
        };
        let bytes = std::fs::read(f.path()).unwrap();
        let err = fuzz_read(Format::Dicom, &bytes)
            .err()
            .unwrap_or_else(|| panic!("{} read as a volume", f.path().display()));
        let msg = err.to_string();
        assert!(msg.contains(needle), "{}: {msg}", f.path().display());
        seen += 1;
    }
    assert!(
        seen >= 4,
        "only {seen} DICOM regressions in {}",
        dir.display()
    );
}
