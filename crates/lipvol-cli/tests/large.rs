//! Volumes larger than memory, end to end: `--mmap` renders the image a read renders, byte
//! for byte; `info` says whether the samples were mapped; a truncated file is refused at
//! open (exit 2, the file named).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn lipvol(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lipvol"))
        .args(args)
        .output()
        .expect("run lipvol")
}

fn ok(o: Output) -> Output {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Asserts exit code 2 and a message mentioning every one of `needles`.
fn refused(o: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr should mention {n:?}: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

/// A u16 ball (distance from an off-centre point, times 7) as a little-endian `.npy`
/// `[19, 17, 23]`; NumPy's header layout (64-byte aligned data).
pub fn ball_npy(dir: &Path, name: &str) -> PathBuf {
    let (nx, ny, nz) = (23usize, 17usize, 19usize);
    let mut data = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let (x, y, z) = (i as f64 - 10.3, j as f64 - 8.1, k as f64 - 9.7);
                let v = ((x * x + y * y + z * z).sqrt() * 7.0).round() as u16;
                data.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    write_npy(
        &dir.join(name),
        "<u2",
        &format!("({nz}, {ny}, {nx})"),
        &data,
    )
}

/// Writes a `.npy` of `descr` and `shape` (a Python tuple) holding `data`, in NumPy's
/// header layout (64-byte aligned data).
fn write_npy(path: &Path, descr: &str, shape: &str, data: &[u8]) -> PathBuf {
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    std::fs::write(path, out).unwrap();
    path.to_path_buf()
}

#[test]
fn mmap_renders_the_same_bytes_and_info_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let vol = ball_npy(dir.path(), "ball.npy");
    let mut outputs = Vec::new();
    for (tag, extra) in [("read", &[][..]), ("map", &["--mmap"][..])] {
        let png = dir.path().join(format!("{tag}.png"));
        let depth = dir.path().join(format!("{tag}.npy"));
        let mut args = vec![
            "render",
            s(&vol),
            "--iso",
            "42",
            "--size",
            "64x48",
            "-o",
            s(&png),
            "--depth",
            s(&depth),
            "-q",
        ];
        args.extend_from_slice(extra);
        ok(lipvol(&args));
        outputs.push((std::fs::read(&png).unwrap(), std::fs::read(&depth).unwrap()));
    }
    assert_eq!(outputs[0].1, outputs[1].1, "depth images differ");
    assert_eq!(outputs[0].0, outputs[1].0, "PNG images differ");

    let info = String::from_utf8(ok(lipvol(&["info", s(&vol), "--mmap"])).stdout).unwrap();
    assert!(info.contains("samples memory-mapped"), "{info}");
    let info = String::from_utf8(ok(lipvol(&["info", s(&vol)])).stdout).unwrap();
    assert!(!info.contains("memory-mapped"), "{info}");
}

#[test]
fn mmap_refuses_a_truncated_file_at_open() {
    let dir = tempfile::tempdir().unwrap();
    let vol = ball_npy(dir.path(), "cut.npy");
    let len = std::fs::metadata(&vol).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&vol)
        .unwrap()
        .set_len(len - 7)
        .unwrap();
    let out = dir.path().join("out.png");
    let o = lipvol(&[
        "render",
        s(&vol),
        "--iso",
        "42",
        "-o",
        s(&out),
        "--mmap",
        "-q",
    ]);
    refused(&o, &[s(&vol), "bytes"]);
    assert!(!out.exists());
}

fn render_png(vol: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "render",
        s(vol),
        "--iso",
        "42",
        "--size",
        "64x48",
        "-o",
        s(out),
        "-q",
    ];
    args.extend_from_slice(extra);
    lipvol(&args)
}

#[test]
fn a_saved_index_renders_the_same_image() {
    let dir = tempfile::tempdir().unwrap();
    let vol = ball_npy(dir.path(), "ball.npy");
    let index = dir.path().join("ball.lvh");
    let o = ok(lipvol(&["index", s(&vol), "-o", s(&index)]));
    assert!(String::from_utf8_lossy(&o.stdout).contains("wrote"));
    let (a, b, c) = (
        dir.path().join("a.png"),
        dir.path().join("b.png"),
        dir.path().join("c.png"),
    );
    ok(render_png(&vol, &a, &[]));
    ok(render_png(&vol, &b, &["--index", s(&index)]));
    ok(render_png(&vol, &c, &["--index", s(&index), "--mmap"]));
    let a = std::fs::read(a).unwrap();
    assert_eq!(a, std::fs::read(b).unwrap());
    assert_eq!(a, std::fs::read(c).unwrap());
    // info and trace take it too.
    let info =
        String::from_utf8(ok(lipvol(&["info", s(&vol), "--index", s(&index)])).stdout).unwrap();
    assert!(info.contains("hierarchy"), "{info}");
}

#[test]
fn bad_indexes_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let vol = ball_npy(dir.path(), "ball.npy");
    let index = dir.path().join("ball.lvh");
    ok(lipvol(&["index", s(&vol), "-o", s(&index), "-q"]));
    let bytes = std::fs::read(&index).unwrap();
    let out = dir.path().join("out.png");

    let cut = dir.path().join("cut.lvh");
    std::fs::write(&cut, &bytes[..bytes.len() - 10]).unwrap();
    refused(
        &render_png(&vol, &out, &["--index", s(&cut)]),
        &[s(&cut), "cut short or damaged"],
    );

    let damaged = dir.path().join("damaged.lvh");
    let mut b = bytes.clone();
    b[bytes.len() / 2] ^= 0xff;
    std::fs::write(&damaged, &b).unwrap();
    refused(
        &render_png(&vol, &out, &["--index", s(&damaged)]),
        &[s(&damaged), "damaged"],
    );

    let junk = dir.path().join("junk.lvh");
    std::fs::write(&junk, b"hello").unwrap();
    refused(
        &render_png(&vol, &out, &["--index", s(&junk)]),
        &[s(&junk), "lipvol index"],
    );

    let missing = dir.path().join("missing.lvh");
    refused(
        &render_png(&vol, &out, &["--index", s(&missing)]),
        &[s(&missing)],
    );

    // The index of another volume: other spacing, and other samples of the same shape.
    refused(
        &render_png(&vol, &out, &["--index", s(&index), "--spacing", "1,1,2"]),
        &[s(&index), "spacing"],
    );
    let other = ball_npy(dir.path(), "other.npy");
    let mut b = std::fs::read(&other).unwrap();
    let last = b.len() - 1;
    b[last] ^= 1;
    std::fs::write(&other, &b).unwrap();
    refused(
        &render_png(&other, &out, &["--index", s(&index)]),
        &[s(&index), "samples changed"],
    );
    assert!(!out.exists(), "no output after a refusal");
}

#[test]
fn info_memory_accounts_for_each_part() {
    let dir = tempfile::tempdir().unwrap();
    let vol = ball_npy(dir.path(), "ball.npy");
    let json = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["info", s(&vol), "--json", "--memory"];
        args.extend_from_slice(extra);
        serde_json::from_slice(&ok(lipvol(&args)).stdout).unwrap()
    };
    let read = json(&[]);
    let m = &read["memory"];
    let (nx, ny, nz) = (23u64, 17u64, 19u64);
    assert_eq!(m["samples_bytes"], nx * ny * nz * 2);
    assert_eq!(m["samples_mapped"], false);
    assert_eq!(m["hierarchy_bytes"], read["hierarchy_bytes"]);
    assert_eq!(m["distance_map_bytes"], (nx - 1) * (ny - 1) * (nz - 1));
    assert!(m["levoy_occupancy_bytes"].as_u64().unwrap() > 0);
    assert_eq!(m["image_bytes"], 512 * 512 * 24);
    // One byte per 4^3-cell node (6 x 4 x 5 of them), plus the active nodes' cell masks.
    let leap = m["leap_map_bytes"].as_u64().unwrap();
    assert!(leap >= 6 * 4 * 5, "{leap}");
    assert!(m["leap_cache_limit_bytes"].as_u64().unwrap() >= leap);
    let resident = m["samples_bytes"].as_u64().unwrap()
        + m["hierarchy_bytes"].as_u64().unwrap()
        + leap
        + m["image_bytes"].as_u64().unwrap();
    assert_eq!(m["default_render_resident_bytes"], resident);
    let mapped = json(&["--mmap"]);
    assert_eq!(mapped["memory"]["samples_mapped"], true);
    assert_eq!(
        mapped["memory"]["default_render_resident_bytes"]
            .as_u64()
            .unwrap(),
        resident - nx * ny * nz * 2
    );
    let text = String::from_utf8(ok(lipvol(&["info", s(&vol), "--memory"])).stdout).unwrap();
    assert!(text.contains("per threshold"), "{text}");
    assert!(
        !String::from_utf8(ok(lipvol(&["info", s(&vol)])).stdout)
            .unwrap()
            .contains("per threshold")
    );
}

/// `levoy`'s occupancy bits count once built, as `info --memory` gives them: a limit one
/// byte short of image, hierarchy and bits is refused naming them, the exact sum renders
/// the unbudgeted image.
#[test]
fn max_memory_counts_levoy_occupancy_bits() {
    let dir = tempfile::tempdir().unwrap();
    let vol = ball_npy(dir.path(), "ball.npy");
    let info: serde_json::Value =
        serde_json::from_slice(&ok(lipvol(&["info", s(&vol), "--json", "--memory"])).stdout)
            .unwrap();
    let m = &info["memory"];
    let bits = m["levoy_occupancy_bytes"].as_u64().unwrap();
    let need = 64 * 48 * 24 + m["hierarchy_bytes"].as_u64().unwrap() + bits;
    let free = dir.path().join("free.png");
    ok(render_png(&vol, &free, &["--method", "levoy"]));
    let out = dir.path().join("out.png");
    let short = format!("--max-memory={}", need - 1);
    refused(
        &render_png(&vol, &out, &["--method", "levoy", "--mmap", &short]),
        &[s(&vol), "occupancy bits", "more than --max-memory"],
    );
    assert!(!out.exists());
    let exact = format!("--max-memory={need}");
    ok(render_png(
        &vol,
        &out,
        &["--method", "levoy", "--mmap", &exact],
    ));
    assert_eq!(std::fs::read(&free).unwrap(), std::fs::read(&out).unwrap());
}

/// `--max-memory`: what does not fit is refused before it is allocated (exit 2, the file and
/// the parts named, no output left), and what fits renders the image an unbudgeted render
/// does.
#[test]
fn max_memory_refuses_what_does_not_fit_and_changes_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let vol = ball_npy(dir.path(), "ball.npy"); // 14858 bytes of samples
    let out = dir.path().join("out.png");
    // The read itself: 10 KiB cannot hold the samples.
    refused(
        &render_png(&vol, &out, &["--max-memory", "10K"]),
        &[s(&vol), "--max-memory", "--mmap"],
    );
    // Mapped, the samples do not count; the 64 x 48 image's buffers (72 KiB) still do.
    refused(
        &render_png(&vol, &out, &["--max-memory", "40K", "--mmap"]),
        &[s(&vol), "image buffers", "more than --max-memory 0.0 MiB"],
    );
    assert!(!out.exists(), "a refused render left {}", out.display());
    // Enough: the same bytes as without a budget, read or mapped, built or loaded.
    let free = dir.path().join("free.png");
    ok(render_png(&vol, &free, &[]));
    let index = dir.path().join("ball.lvh");
    ok(lipvol(&[
        "index",
        s(&vol),
        "--max-memory",
        "1M",
        "-o",
        s(&index),
        "-q",
    ]));
    for extra in [
        &["--max-memory", "1M"][..],
        &["--max-memory", "1M", "--mmap", "--index", s(&index)][..],
    ] {
        let budgeted = dir.path().join("budgeted.png");
        ok(render_png(&vol, &budgeted, extra));
        assert_eq!(
            std::fs::read(&free).unwrap(),
            std::fs::read(&budgeted).unwrap(),
            "{extra:?}"
        );
    }
    // A threshold's own structures count once built, before any ray: the 64 x 48 image
    // (72 KiB) and the hierarchy (1.7 KiB) fit 77 KiB, and so does the default method's
    // leap map (under 1.1 KiB), but not `distance`'s map of a byte per cell (6.2 KiB).
    let tight = ["--mmap", "--max-memory", "77K"];
    let budgeted = dir.path().join("tight.png");
    ok(render_png(&vol, &budgeted, &tight));
    let mut distance = tight.to_vec();
    distance.extend_from_slice(&["--method", "distance"]);
    refused(
        &render_png(&vol, &out, &distance),
        &[s(&vol), "distance map 0.0 MiB", "more than --max-memory"],
    );
    assert!(!out.exists());
    // Sizes that are not sizes.
    for bad in ["0", "12Q", "-1G"] {
        let o = render_png(&vol, &out, &[&format!("--max-memory={bad}")]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("--max-memory"));
    }
    // info --memory says whether a default (512 x 512) render fits.
    let info = |limit: &str| -> serde_json::Value {
        let o = ok(lipvol(&[
            "info",
            s(&vol),
            "--memory",
            "--json",
            "--max-memory",
            limit,
        ]));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let small = info("1M");
    assert_eq!(small["memory"]["max_memory_bytes"], 1 << 20);
    assert_eq!(small["memory"]["default_render_fits"], false);
    assert_eq!(info("64M")["memory"]["default_render_fits"], true);
}

/// `trace --max-memory`: the rays file is read under the limit, and the rays with their
/// distances are counted beside the scene before any ray is traced.
#[test]
fn trace_max_memory_counts_the_rays() {
    let dir = tempfile::tempdir().unwrap();
    let vol = ball_npy(dir.path(), "ball.npy");
    // 2000 rays (N, 6) float64 = 96000 bytes, aimed at the ball's centre from outside.
    let n = 2000usize;
    let mut data = Vec::new();
    for i in 0..n {
        let a = i as f64 * 0.01;
        let (ox, oy, oz) = (11.0 + 40.0 * a.cos(), 8.0 + 40.0 * a.sin(), 9.0);
        for v in [ox, oy, oz, 11.0 - ox, 8.0 - oy, 0.0] {
            data.extend_from_slice(&f64::to_le_bytes(v));
        }
    }
    let rays = write_npy(
        &dir.path().join("rays.npy"),
        "<f8",
        &format!("({n}, 6)"),
        &data,
    );
    let out = dir.path().join("t.npy");
    let trace_with = |extra: &[&str]| {
        let mut args = vec![
            "trace",
            s(&vol),
            "--rays",
            s(&rays),
            "--iso",
            "42",
            "--out",
            s(&out),
            "-q",
        ];
        args.extend_from_slice(extra);
        lipvol(&args)
    };
    let trace = |limit: &str| trace_with(&["--mmap", "--max-memory", limit]);
    // Too small for the file's values: refused while reading it, naming it.
    refused(&trace("50K"), &[s(&rays)]);
    // The values fit the read, but not beside their 16000 bytes of distances.
    refused(
        &trace("100K"),
        &[s(&vol), "rays 0.1 MiB", "distances", "--max-memory"],
    );
    assert!(!out.exists());
    ok(trace("200K"));
    let budgeted = std::fs::read(&out).unwrap();
    ok(trace_with(&[]));
    assert_eq!(budgeted, std::fs::read(&out).unwrap());
    // Rays, distances and the hierarchy (about 111 KiB) fit 116 KiB; `distance`'s map of a
    // byte per cell (6.2 KiB more), counted once prepared, does not.
    ok(trace("116K"));
    refused(
        &trace_with(&["--mmap", "--max-memory", "116K", "--method", "distance"]),
        &[s(&vol), "distance map", "--max-memory"],
    );
}
