//! The newcomer's aids end to end: `info`'s histogram, percentiles and suggestions,
//! `--iso pN/auto`, the warning when nothing is hit, and the camera options' conflicts.

use std::path::{Path, PathBuf};
use std::process::Output;

const LOBSTER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/lobster.nrrd");

fn run(args: &[&str]) -> Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_lipvol"))
        .args(args)
        .output()
        .expect("run lipvol")
}

fn err_text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A `(nz, ny, nx)` float32 `.npy` of `values` (C order).
fn npy_f32(dir: &Path, name: &str, shape: [usize; 3], values: &[f32]) -> PathBuf {
    let mut header = format!(
        "{{'descr': '<f4', 'fortran_order': False, 'shape': ({}, {}, {}), }}",
        shape[0], shape[1], shape[2]
    );
    while (11 + header.len()) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    let p = dir.join(name);
    std::fs::write(&p, bytes).expect("write");
    p
}

/// NumPy's linear percentile of `xs`, from a sort (the reference for `info`).
fn percentile(xs: &[f64], q: f64) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let g = q / 100.0 * (v.len() - 1) as f64;
    let j = g.floor() as usize;
    let k = (j + 1).min(v.len() - 1);
    v[j] + (g - j as f64) * (v[k] - v[j])
}

#[test]
fn info_reports_histogram_percentiles_suggestions_and_nan_counts() {
    let dir = tempfile::tempdir().expect("tmp");
    // Two populations (around 10 and around 90) and two NaNs.
    let mut values: Vec<f32> = (0..4 * 5 * 6)
        .map(|i| {
            if i % 3 == 0 {
                90.0 + (i % 7) as f32
            } else {
                10.0 + (i % 5) as f32
            }
        })
        .collect();
    values[3] = f32::NAN;
    values[17] = f32::NAN;
    let p = npy_f32(dir.path(), "two.npy", [4, 5, 6], &values);
    let o = run(&["info", p.to_str().expect("utf8"), "--json", "--bins", "8"]);
    assert!(o.status.success(), "{}", err_text(&o));
    assert!(o.stdout.ends_with(b"}\n"));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(j["samples"]["nan"], 2);
    assert_eq!(j["samples"]["finite"], 118);
    assert!(
        j.get("hierarchy_bytes").is_none(),
        "no hierarchy with NaN: {j}"
    );
    let finite: Vec<f64> = values
        .iter()
        .filter(|v| v.is_finite())
        .map(|&v| v as f64)
        .collect();
    let counts: Vec<u64> = j["histogram"]["counts"]
        .as_array()
        .expect("counts")
        .iter()
        .map(|c| c.as_u64().expect("count"))
        .collect();
    assert_eq!(counts.len(), 8);
    assert_eq!(counts.iter().sum::<u64>(), 118);
    // Range 10..96 in 8 bins of 10.75: the low population fills bin 0, the high one bin 7.
    assert_eq!(
        counts[0],
        finite.iter().filter(|&&v| v < 20.75).count() as u64
    );
    assert_eq!(
        counts[7],
        finite.iter().filter(|&&v| v >= 85.25).count() as u64
    );
    for pair in j["percentiles"].as_array().expect("percentiles") {
        let name = pair[0].as_str().expect("name");
        let q: f64 = name[1..].parse().expect("pN");
        let got = pair[1].as_f64().expect("value");
        assert!((got - percentile(&finite, q)).abs() < 1e-9, "{name}: {got}");
    }
    let auto = j["suggested_iso"]["auto"].as_f64().expect("auto");
    assert!(
        auto > 14.0 && auto < 90.0,
        "auto {auto} should split the populations"
    );
    // The text form says the same, with a sparkline.
    let o = run(&["info", p.to_str().expect("utf8")]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    for needle in [
        "2 NaN",
        "histogram",
        "percentiles",
        "suggested",
        "--replace-nan",
    ] {
        assert!(text.contains(needle), "{needle}: {text}");
    }
}

#[test]
fn iso_percentile_and_auto_resolve_and_say_so() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("l.png");
    let o = run(&[
        "render",
        LOBSTER,
        "--iso",
        "p99",
        "--size",
        "24x16",
        "-o",
        out.to_str().expect("utf8"),
    ]);
    assert!(o.status.success(), "{}", err_text(&o));
    // NumPy: np.percentile(lobster, 99) == 137.0 (the samples are read back by the IO tests).
    assert!(
        err_text(&o).contains("--iso p99 resolved to 137"),
        "{}",
        err_text(&o)
    );
    let o = run(&[
        "render",
        LOBSTER,
        "--iso",
        "auto",
        "--size",
        "24x16",
        "-o",
        out.to_str().expect("utf8"),
    ]);
    assert!(o.status.success(), "{}", err_text(&o));
    assert!(
        err_text(&o).contains("--iso auto resolved to"),
        "{}",
        err_text(&o)
    );
    let o = run(&[
        "render",
        LOBSTER,
        "--iso",
        "50%",
        "-o",
        out.to_str().expect("utf8"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err_text(&o).contains("p50"), "{}", err_text(&o));
}

#[test]
fn nothing_hit_is_said_with_the_data_range() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("black.png");
    let o = run(&[
        "render",
        LOBSTER,
        "--iso",
        "300",
        "--size",
        "16",
        "-q",
        "-o",
        out.to_str().expect("utf8"),
    ]);
    assert!(o.status.success(), "{}", err_text(&o));
    let e = err_text(&o);
    assert!(
        e.contains("warning") && e.contains("0 .. 255") && e.contains("above"),
        "{e}"
    );
    // Inside the range but looking away from the surface: said differently.
    let o = run(&[
        "render",
        LOBSTER,
        "--iso",
        "40",
        "--size",
        "8",
        "-q",
        "--eye",
        "0,0,-100",
        "--look-at",
        "0,-100,-200",
        "-o",
        out.to_str().expect("utf8"),
    ]);
    let e = err_text(&o);
    assert!(e.contains("outside the view"), "{e}");
}

#[test]
fn camera_conflicts_and_ranges_are_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("c.png");
    let o_s = out.to_str().expect("utf8");
    for (extra, needle) in [
        (&["--eye", "0,-500,0", "--azimuth", "30"][..], "--azimuth"),
        (&["--eye", "0,-500,0", "--zoom", "2"][..], "--zoom"),
        (&["--elevation", "100"][..], "-90 .. 90"),
        (&["--view", "front", "--azimuth", "10"][..], "--view"),
        (&["--view", "sideways"][..], "sideways"),
        (&["--margin", "0.7"][..], "margin"),
    ] {
        let mut args = vec![
            "render", LOBSTER, "--iso", "40", "--size", "8", "-q", "-o", o_s,
        ];
        args.extend_from_slice(extra);
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", err_text(&o));
        assert!(err_text(&o).contains(needle), "{extra:?}: {}", err_text(&o));
        assert!(!out.exists());
    }
    // An azimuth past 180 is wrapped, with a note; --up and --roll work on orbits.
    let o = run(&[
        "render",
        LOBSTER,
        "--iso",
        "40",
        "--size",
        "8",
        "--azimuth",
        "400",
        "--up",
        "0,1,0",
        "--roll",
        "10",
        "-o",
        o_s,
    ]);
    assert!(o.status.success(), "{}", err_text(&o));
    assert!(
        err_text(&o).contains("azimuth 400 degrees taken as 40"),
        "{}",
        err_text(&o)
    );
}

#[test]
fn the_printed_camera_repeats_the_view() {
    let dir = tempfile::tempdir().expect("tmp");
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    let (da, db) = (dir.path().join("a.npy"), dir.path().join("b.npy"));
    let stats = dir.path().join("s.json");
    let o = run(&[
        "render",
        LOBSTER,
        "--iso",
        "40",
        "--size",
        "30x20",
        "--zoom",
        "1.3",
        "-o",
        a.to_str().expect("utf8"),
        "--depth",
        da.to_str().expect("utf8"),
        "--stats",
        stats.to_str().expect("utf8"),
        "-q",
    ]);
    assert!(o.status.success(), "{}", err_text(&o));
    let bytes = std::fs::read(&stats).expect("stats");
    assert!(bytes.ends_with(b"\n"));
    let j: serde_json::Value = serde_json::from_slice(&bytes).expect("json");
    let camera = j["camera"].as_str().expect("camera").to_string();
    let mut args = vec!["render", LOBSTER, "--iso", "40", "--size", "30x20", "-q"];
    args.extend(camera.split(' '));
    args.extend([
        "-o",
        b.to_str().expect("utf8"),
        "--depth",
        db.to_str().expect("utf8"),
    ]);
    let o = run(&args);
    assert!(o.status.success(), "{camera}: {}", err_text(&o));
    let (x, y) = (
        std::fs::read(&da).expect("a"),
        std::fs::read(&db).expect("b"),
    );
    let hits = |d: &[u8]| {
        d[128..]
            .chunks(4)
            .filter(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]).is_finite())
            .count()
    };
    assert!(hits(&x) > 0);
    // The same pixels are hit (depths may differ in the last digits of the eye).
    assert_eq!(hits(&x), hits(&y), "{camera}");
}

#[test]
fn output_names_must_say_the_format() {
    // Formats are chosen by extension (tests/outputs.rs); one no writer knows is refused.
    let dir = tempfile::tempdir().expect("tmp");
    let bmp = dir.path().join("x.bmp");
    let o = run(&[
        "render",
        LOBSTER,
        "--iso",
        "40",
        "-o",
        bmp.to_str().expect("utf8"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err_text(&o).contains(".jpg") && err_text(&o).contains(".png"),
        "{}",
        err_text(&o)
    );
    assert!(!bmp.exists());
    let txt = dir.path().join("t.txt");
    let rays = dir.path().join("r.npy");
    let o = run(&[
        "trace",
        LOBSTER,
        "--iso",
        "40",
        "--rays",
        rays.to_str().expect("utf8"),
        "--out",
        txt.to_str().expect("utf8"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err_text(&o).contains(".npy or .csv"), "{}", err_text(&o));
    assert!(!txt.exists());
}
