//! The `lipvol` binary end to end: one test per class of bad input (exit code, message
//! naming the file and the problem, no output left behind), plus valid variants.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn lipvol(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lipvol"))
        .args(args)
        .output()
        .expect("run lipvol")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts exit code 2 and that stderr mentions every one of `needles`.
fn refused(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "expected exit 2, got {:?}; stderr: {err}",
        o.status
    );
    for n in needles {
        assert!(err.contains(n), "stderr should mention {n:?}: {err}");
    }
    assert!(!err.contains("panicked"), "panic: {err}");
}

/// A `.npy` file: 3-D C-order array `a[z, y, x]` with `descr` and raw little-endian bytes.
fn npy_bytes(descr: &str, shape: &[usize], fortran: bool, data: &[u8]) -> Vec<u8> {
    let shape_txt = match shape.len() {
        1 => format!("({},)", shape[0]),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header = format!(
        "{{'descr': '{descr}', 'fortran_order': {}, 'shape': {shape_txt}, }}",
        if fortran { "True" } else { "False" }
    );
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    out
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A small sphere-like f32 volume as `.npy` (nz=6, ny=7, nx=8).
fn sphere_npy(dir: &Path) -> PathBuf {
    let (nx, ny, nz) = (8, 7, 6);
    let mut v = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let (x, y, z) = (i as f32 - 3.5, j as f32 - 3.0, k as f32 - 2.5);
                v.push(x * x + y * y + z * z);
            }
        }
    }
    let p = dir.join("sphere.npy");
    std::fs::write(&p, npy_bytes("<f4", &[nz, ny, nx], false, &f32_bytes(&v))).unwrap();
    p
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn nrrd(header_fields: &str, data: &[u8]) -> Vec<u8> {
    let mut b = format!("NRRD0004\n{header_fields}\n").into_bytes();
    b.extend_from_slice(data);
    b
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn render_refused(volume: &Path, extra: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.png");
    let mut args = vec!["render", s(volume), "-o", s(&out), "-q"];
    if !extra.contains(&"--iso") {
        args.extend_from_slice(&["--iso", "5"]);
    }
    args.extend_from_slice(extra);
    refused(&lipvol(&args), needles);
    assert!(!out.exists(), "no output may be left behind");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no temporary files either"
    );
}

#[test]
fn renders_and_writes_depth_and_stats() {
    let dir = tempfile::tempdir().unwrap();
    let vol = sphere_npy(dir.path());
    let (png, depth, stats) = (
        dir.path().join("a.png"),
        dir.path().join("d.npy"),
        dir.path().join("s.json"),
    );
    let o = lipvol(&[
        "render",
        s(&vol),
        "--iso",
        "6",
        "-o",
        s(&png),
        "--size",
        "40x30",
        "--depth",
        s(&depth),
        "--stats",
        s(&stats),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let png_bytes = std::fs::read(&png).unwrap();
    assert_eq!(&png_bytes[1..4], b"PNG");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    for key in [
        "rays",
        "hit_rays",
        "samples_per_ray_hit",
        "samples_per_ray_miss",
        "avg_step_hit",
        "avg_step_miss",
        "render_ms",
        "build_once_ms",
        "method",
        "iso",
    ] {
        assert!(json.get(key).is_some(), "stats lack {key}: {json}");
    }
    assert_eq!(json["rays"], 1200);
    assert!(json["hit_rays"].as_u64().unwrap() > 50);
    // depth: 30 x 40 float32 with +inf for background.
    let d = std::fs::read(&depth).unwrap();
    assert_eq!(d.len() % 4, 0);
    let header_len = u16::from_le_bytes([d[8], d[9]]) as usize + 10;
    let vals: Vec<f32> = d[header_len..]
        .chunks(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(vals.len(), 1200);
    assert!(vals.iter().any(|v| v.is_infinite()) && vals.iter().any(|v| v.is_finite()));
}

#[test]
fn missing_file() {
    render_refused(
        Path::new("/nonexistent/vol.nrrd"),
        &[],
        &["/nonexistent/vol.nrrd"],
    );
}

#[test]
fn empty_garbage_and_truncated_files() {
    let dir = tempfile::tempdir().unwrap();
    let empty = write(dir.path(), "empty.nrrd", b"");
    render_refused(&empty, &[], &["empty.nrrd"]);
    let garbage = write(
        dir.path(),
        "garbage.nrrd",
        b"\x00\x01hello this is not a volume",
    );
    render_refused(&garbage, &[], &["garbage.nrrd"]);
    let npy_garbage = write(dir.path(), "garbage.npy", b"not numpy at all");
    render_refused(&npy_garbage, &[], &["garbage.npy"]);
    // Header promises 4x4x4 u8 = 64 bytes; 10 given.
    let short = write(
        dir.path(),
        "short.nrrd",
        &nrrd(
            "type: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n",
            &[1u8; 10],
        ),
    );
    render_refused(&short, &[], &["short.nrrd", "64"]);
    // Truncated gzip stream.
    let gz = write(
        dir.path(),
        "trunc.nrrd",
        &nrrd(
            "type: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: gzip\n",
            &[0x1f, 0x8b, 8, 0, 0, 0],
        ),
    );
    render_refused(&gz, &[], &["trunc.nrrd"]);
}

#[test]
fn bad_headers() {
    let dir = tempfile::tempdir().unwrap();
    let data = [7u8; 64];
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "type.nrrd",
            "type: complex\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n",
            &["type.nrrd", "complex"],
        ),
        (
            "dim2.nrrd",
            "type: uint8\ndimension: 2\nsizes: 8 8\nencoding: raw\n",
            &["dim2.nrrd", "3"],
        ),
        (
            "size1.nrrd",
            "type: uint8\ndimension: 3\nsizes: 1 8 8\nencoding: raw\n",
            &["size1.nrrd", "at least 2"],
        ),
        (
            "overflow.nrrd",
            "type: uint8\ndimension: 3\nsizes: 18446744073709551615 4 4\nencoding: raw\n",
            &["overflow.nrrd"],
        ),
        (
            "huge.nrrd",
            "type: float\ndimension: 3\nsizes: 100000 100000 100000\nendian: little\nencoding: raw\n",
            &["huge.nrrd", "bytes"],
        ),
        (
            "spacing0.nrrd",
            "type: uint8\ndimension: 3\nsizes: 4 4 4\nspacings: 1 0 1\nencoding: raw\n",
            &["spacing0.nrrd", "spacing"],
        ),
        (
            "spacingneg.nrrd",
            "type: uint8\ndimension: 3\nsizes: 4 4 4\nspacings: 1 1 -2\nencoding: raw\n",
            &["spacingneg.nrrd", "spacing"],
        ),
        (
            "spacingnan.nrrd",
            "type: uint8\ndimension: 3\nsizes: 4 4 4\nspacings: nan 1 1\nencoding: raw\n",
            &["spacingnan.nrrd", "spacing"],
        ),
        (
            "detached.nhdr",
            "type: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\ndata file: nowhere.raw\n",
            &["detached.nhdr", "nowhere.raw"],
        ),
    ];
    for (name, header, needles) in cases {
        let p = write(
            dir.path(),
            name,
            &nrrd(header, if name.ends_with(".nhdr") { &[] } else { &data }),
        );
        let out_dir = tempfile::tempdir().unwrap();
        let out = out_dir.path().join("o.png");
        refused(
            &lipvol(&["render", s(&p), "--iso", "5", "-o", s(&out), "-q"]),
            needles,
        );
        assert!(!out.exists());
    }
}

#[test]
fn command_line_spacing_is_checked() {
    let dir = tempfile::tempdir().unwrap();
    let vol = sphere_npy(dir.path());
    render_refused(&vol, &["--spacing", "1,0,1"], &["spacing"]);
    render_refused(&vol, &["--spacing", "1,-1,1"], &["spacing"]);
}

#[test]
fn nan_voxels_refused_unless_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let mut v = vec![1.0f32; 2 * 3 * 4];
    v[5] = f32::NAN;
    v[7] = f32::INFINITY;
    let p = write(
        dir.path(),
        "nan.npy",
        &npy_bytes("<f4", &[2, 3, 4], false, &f32_bytes(&v)),
    );
    // Index 5 with nx=4, ny=3 is (x, y, z) = (1, 1, 0).
    render_refused(
        &p,
        &[],
        &["nan.npy", "2 sample", "[1, 1, 0]", "--replace-nan"],
    );
    let out = dir.path().join("ok.png");
    let o = lipvol(&[
        "render",
        s(&p),
        "--iso",
        "0.5",
        "-o",
        s(&out),
        "-q",
        "--replace-nan",
        "0",
        "--size",
        "8",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.exists());
}

#[test]
fn non_finite_iso_zero_image_and_degenerate_camera() {
    let dir = tempfile::tempdir().unwrap();
    let vol = sphere_npy(dir.path());
    render_refused(&vol, &["--iso", "nan"], &["nan"]);
    render_refused(&vol, &["--iso", "inf"], &["inf"]);
    render_refused(&vol, &["--size", "0x10"], &["0 x 10"]);
    render_refused(&vol, &["--size", "100000x10"], &["at most"]);
    render_refused(&vol, &["--size", "20000x20000"], &["at most", "pixels"]);
    render_refused(&vol, &["--method", "march", "--step", "0"], &["step"]);
    render_refused(
        &vol,
        &["--eye", "3.5,3,2.5", "--look-at", "3.5,3,2.5"],
        &["camera", "coincide"],
    );
    render_refused(
        &vol,
        &["--eye", "0,0,10", "--look-at", "0,0,0", "--up", "0,0,1"],
        &["camera", "parallel"],
    );
    render_refused(&vol, &["--fov", "0"], &["camera", "field of view"]);
    render_refused(&vol, &["--method", "magic"], &["magic", "lipschitz+"]);
}

#[test]
fn rays_files_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let vol = sphere_npy(dir.path());
    let out = dir.path().join("t.npy");
    let trace = |rays: &Path| {
        lipvol(&[
            "trace",
            s(&vol),
            "--iso",
            "6",
            "--rays",
            s(rays),
            "--out",
            s(&out),
            "-q",
        ])
    };
    let wrong = write(
        dir.path(),
        "wrong.npy",
        &npy_bytes("<f8", &[2, 5], false, &f64_bytes(&[0.0; 10])),
    );
    refused(&trace(&wrong), &["wrong.npy", "(N, 6)"]);
    let nan = write(
        dir.path(),
        "nanray.npy",
        &npy_bytes(
            "<f8",
            &[1, 6],
            false,
            &f64_bytes(&[0.0, f64::NAN, 0.0, 1.0, 0.0, 0.0]),
        ),
    );
    refused(&trace(&nan), &["nanray.npy", "ray 0", "finite"]);
    let zero = write(
        dir.path(),
        "zero.npy",
        &npy_bytes(
            "<f8",
            &[2, 6],
            false,
            &f64_bytes(&[-5.0, 3.0, 2.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ),
    );
    refused(&trace(&zero), &["zero.npy", "ray 1", "zero length"]);
    let ints = write(
        dir.path(),
        "ints.npy",
        &npy_bytes("<c16", &[1, 6], false, &[0u8; 96]),
    );
    refused(&trace(&ints), &["ints.npy"]);
    assert!(!out.exists());
}

#[test]
fn trace_writes_distances_that_match_the_sphere() {
    let dir = tempfile::tempdir().unwrap();
    let vol = sphere_npy(dir.path());
    // Along +x through the centre row (y=3, z=2.5): V = (x-3.5)^2 + 0.25 = 6.25 at x = 1.5.
    let rays = write(
        dir.path(),
        "rays.npy",
        &npy_bytes(
            "<f4",
            &[2, 6],
            false,
            &f32_bytes(&[
                -10.0, 3.0, 2.5, 2.0, 0.0, 0.0, -10.0, 100.0, 2.5, 1.0, 0.0, 0.0,
            ]),
        ),
    );
    for method in ["dda", "global", "lipschitz", "lipschitz+"] {
        let out = dir.path().join(format!("t-{method}.npy"));
        let o = lipvol(&[
            "trace",
            s(&vol),
            "--iso",
            "6.25",
            "--rays",
            s(&rays),
            "--out",
            s(&out),
            "--method",
            method,
            "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let d = std::fs::read(&out).unwrap();
        let h = u16::from_le_bytes([d[8], d[9]]) as usize + 10;
        let t: Vec<f64> = d[h..]
            .chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(t.len(), 2);
        // The samples are at integers; trilinear along the row is piecewise linear between
        // V(1)=6.5 and V(2)=2.5 (plus 0.25): first crossing of 6.25 at x = 1 + 0.25/4.
        assert!((t[0] - (10.0 + 1.0625)).abs() < 1e-6, "{method}: {}", t[0]);
        assert!(t[1].is_infinite());
    }
}

#[test]
fn valid_variants_big_endian_fortran_detached() {
    let dir = tempfile::tempdir().unwrap();
    let (nx, ny, nz) = (5usize, 4usize, 3usize);
    let val = |i: usize, j: usize, k: usize| (i * 100 + j * 10 + k) as u16;
    // Big-endian, Fortran-ordered .npy of shape (nz, ny, nx): memory runs z fastest.
    let mut be = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            for k in 0..nz {
                be.extend_from_slice(&val(i, j, k).to_be_bytes());
            }
        }
    }
    let npy = write(
        dir.path(),
        "be.npy",
        &npy_bytes(">u2", &[nz, ny, nx], true, &be),
    );
    // The same volume as a detached little-endian NRRD.
    let mut le = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                le.extend_from_slice(&val(i, j, k).to_le_bytes());
            }
        }
    }
    write(dir.path(), "data.raw", &le);
    let nhdr = write(
        dir.path(),
        "det.nhdr",
        b"NRRD0004\ntype: ushort\ndimension: 3\nsizes: 5 4 3\nendian: little\nencoding: raw\ndata file: data.raw\n",
    );
    let mut outputs = Vec::new();
    for (name, vol) in [("npy", &npy), ("nhdr", &nhdr)] {
        let out = dir.path().join(format!("{name}.png"));
        let o = lipvol(&[
            "render",
            s(vol),
            "--iso",
            "222",
            "-o",
            s(&out),
            "--size",
            "24",
            "-q",
        ]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        outputs.push(std::fs::read(&out).unwrap());
        let info = lipvol(&["info", s(vol), "--json"]);
        assert!(info.status.success());
        let j: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
        assert_eq!(j["dims"], serde_json::json!([5, 4, 3]));
        assert_eq!(j["value_range"], serde_json::json!([0.0, 432.0]));
    }
    assert_eq!(
        outputs[0], outputs[1],
        "the same volume through two formats renders the same"
    );
}

#[test]
fn raw_needs_dims_and_dtype() {
    let dir = tempfile::tempdir().unwrap();
    let raw = write(dir.path(), "v.raw", &[3u8; 60]);
    render_refused(&raw, &[], &["v.raw"]);
    render_refused(&raw, &["--dims", "5,4,3"], &["--dtype"]);
    render_refused(
        &raw,
        &["--dims", "5,4,4", "--dtype", "uint8"],
        &["v.raw", "80"],
    );
    let out = dir.path().join("raw.png");
    let o = lipvol(&[
        "render",
        s(&raw),
        "--dims",
        "5,4,3",
        "--dtype",
        "u8",
        "--iso",
        "2",
        "-o",
        s(&out),
        "-q",
        "--size",
        "8",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn info_reports_hierarchy() {
    let o = lipvol(&[
        "info",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/lobster.nrrd"),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["dims"], serde_json::json!([301, 324, 56]));
    assert_eq!(j["dtype"], "uint8");
    assert_eq!(j["spacing"], serde_json::json!([1.0, 1.0, 1.4]));
    assert!(j["levels"].as_u64().unwrap() >= 9);
    assert!(j["hierarchy_bytes"].as_u64().unwrap() > 0);
    assert!(j["hierarchy_percent_of_volume"].as_f64().unwrap() > 0.0);
}

#[test]
fn gen_sphere_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("sphere.nrrd");
    let o = lipvol(&["gen", "sphere", "--size", "16", "-o", s(&p)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let info = lipvol(&["info", s(&p), "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(j["dims"], serde_json::json!([16, 16, 16]));
    // Absurd sizes are refused before allocating (where 2048^3 float32 exceeds memory).
    if lipvol_io::default_max_bytes() < 2048u64.pow(3) * 4 {
        let big = dir.path().join("big.nrrd");
        refused(
            &lipvol(&["gen", "sphere", "--size", "2048", "-o", s(&big)]),
            &["bytes", "memory"],
        );
        assert!(!big.exists());
    }
    refused(
        &lipvol(&[
            "gen",
            "sphere",
            "--size",
            "1",
            "-o",
            s(&dir.path().join("one.nrrd")),
        ]),
        &["2 to 2048"],
    );
    // Centre at 7.5: min 3 * 0.25, max 3 * 7.5^2.
    assert_eq!(j["value_range"], serde_json::json!([0.75, 168.75]));
}

/// `lipvol view`: the URL (with the token) is the first line of stdout, the page answers,
/// and a request without the token is refused.
#[test]
fn view_prints_the_url_first_and_serves() {
    use std::io::{BufRead, BufReader, Read, Write};
    let lobster = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/lobster.nrrd");
    let mut child = Command::new(env!("CARGO_BIN_EXE_lipvol"))
        .args(["view", lobster.to_str().unwrap(), "--port", "0"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("run lipvol view");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line.trim().to_string();
    let get = |path: &str| {
        let rest = url.strip_prefix("http://").expect("an http URL");
        let host = rest.split('/').next().unwrap();
        let mut s = std::net::TcpStream::connect(host).unwrap();
        write!(
            s,
            "GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
        )
        .unwrap();
        let mut out = String::new();
        let _ = s.read_to_string(&mut out);
        out
    };
    let token_path = format!("/{}", url.splitn(4, '/').nth(3).unwrap());
    let info = get(&format!("{token_path}api/info"));
    let refused = get("/api/info");
    let _ = child.kill();
    let _ = child.wait();
    assert!(url.starts_with("http://127.0.0.1:"), "{url}");
    assert!(info.starts_with("HTTP/1.1 200"), "{info}");
    assert!(info.contains("\"dims\":[301,324,56]"), "{info}");
    assert!(refused.starts_with("HTTP/1.1 403"), "{refused}");
}

#[test]
fn view_refuses_a_missing_volume() {
    let o = lipvol(&["view", "no-such-volume.nrrd"]);
    refused(&o, &["no-such-volume.nrrd"]);
}

/// `bench`'s `pixels_differing_from_dda` is a real comparison: 0 for the exact methods,
/// and non-zero for `march` on single-voxel features thinner than its half-cell step.
#[test]
fn bench_counts_pixels_that_differ_from_dda() {
    let dir = tempfile::tempdir().unwrap();
    let n = 24;
    // Isolated single voxels (a deterministic sprinkle, about 1 in 60).
    let data: Vec<u8> = (0..n * n * n)
        .map(|i: usize| {
            if i.wrapping_mul(2654435761).is_multiple_of(61) {
                255
            } else {
                0
            }
        })
        .collect();
    let vol = write(
        dir.path(),
        "dots.npy",
        &npy_bytes("|u1", &[n, n, n], false, &data),
    );
    let json = dir.path().join("bench.json");
    let o = lipvol(&[
        "bench",
        "--suite",
        "none",
        s(&vol),
        "--iso",
        "127.5",
        "--methods",
        "dda,lipschitz+,minmax,march",
        "--size",
        "64x64",
        "--repeat",
        "1",
        "--json",
        s(&json),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&json).unwrap();
    let records: Vec<serde_json::Value> = match serde_json::from_str(&text) {
        Ok(serde_json::Value::Array(a)) => a,
        _ => text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect(),
    };
    let diff = |m: &str| {
        let r = records
            .iter()
            .find(|r| r["method"] == m)
            .unwrap_or_else(|| panic!("no record for {m}: {text}"));
        assert!(
            r["hit_rays"].as_u64().unwrap() > 100,
            "{m}: too few hits to mean anything"
        );
        r["pixels_differing_from_dda"].as_u64().unwrap()
    };
    for m in ["dda", "lipschitz+", "minmax"] {
        assert_eq!(diff(m), 0, "{m} differs from dda");
    }
    assert!(
        diff("march") > 0,
        "march found every thin feature: the count shows nothing"
    );
}

/// `bench --look`: every integrator of issue 9 timed per exact method, each record saying
/// its look, and every exact method's image of a look equal to `dda`'s byte for byte;
/// the sampling methods run the plain look only.
#[test]
fn bench_looks_record_each_integrator_equal_to_dda() {
    let dir = tempfile::tempdir().unwrap();
    let n = 24usize;
    // A field rising outwards, r^2 about an off-centre point plus a ripple, so that the
    // second (composite) surface, shadows and occlusion all fall on hit pixels.
    let mut data = Vec::with_capacity(n * n * n * 4);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let (x, y, z) = (i as f32 - 11.3, j as f32 - 12.6, k as f32 - 10.8);
                let f = x * x + y * y + z * z + 6.0 * (0.7 * i as f32).sin();
                data.extend_from_slice(&f.to_le_bytes());
            }
        }
    }
    let vol = write(
        dir.path(),
        "field.npy",
        &npy_bytes("<f4", &[n, n, n], false, &data),
    );
    let json = dir.path().join("bench.json");
    let o = lipvol(&[
        "bench",
        "--suite",
        "none",
        s(&vol),
        "--iso",
        "60",
        "--methods",
        "dda,lipschitz,minmax,distance,march",
        "--look",
        "plain,composite,shadows,ao",
        "--size",
        "48x40",
        "--repeat",
        "1",
        "--json",
        s(&json),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&json).unwrap();
    let records: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
    for look in ["plain", "composite", "shadows", "ao"] {
        for m in ["dda", "lipschitz", "minmax", "distance"] {
            let r = records
                .iter()
                .find(|r| r["method"] == m && r["look"] == look)
                .unwrap_or_else(|| panic!("no record for {m} {look}: {text}"));
            assert!(
                r["hit_rays"].as_u64().unwrap() > 200,
                "{m} {look}: few hits"
            );
            assert_eq!(r["pixels_differing_from_dda"], 0, "{m} {look}");
            assert_eq!(r["pixels_rgba_differing_from_dda"], 0, "{m} {look}");
            let isos = r["look_isos"].as_array().unwrap().len();
            assert_eq!(isos, if look == "composite" { 2 } else { 1 }, "{m} {look}");
        }
        let march = records
            .iter()
            .filter(|r| r["method"] == "march" && r["look"] == look)
            .count();
        assert_eq!(march, usize::from(look == "plain"), "march under {look}");
    }
    let o = lipvol(&[
        "bench",
        "--suite",
        "none",
        s(&vol),
        "--iso",
        "60",
        "--look",
        "fog",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("fog"), "{}", stderr(&o));
}

/// `bench --culling both` times each exact method with and without frame culling in the
/// same run (records marked `culling`), both equal to `dda`; a sampling method once.
#[test]
fn bench_culling_both_records_each_exact_method_twice() {
    let dir = tempfile::tempdir().unwrap();
    let n = 20;
    // A ball in one corner: most tiles of the view are empty.
    let data: Vec<u8> = (0..n * n * n)
        .map(|i: usize| {
            let (x, y, z) = (i % n, (i / n) % n, i / (n * n));
            let d2 = (x as i64 - 5).pow(2) + (y as i64 - 6).pow(2) + (z as i64 - 5).pow(2);
            if d2 < 16 { 200 } else { 0 }
        })
        .collect();
    let vol = write(
        dir.path(),
        "ball.npy",
        &npy_bytes("|u1", &[n, n, n], false, &data),
    );
    let json = dir.path().join("bench.json");
    let o = lipvol(&[
        "bench",
        "--suite",
        "none",
        s(&vol),
        "--iso",
        "100",
        "--methods",
        "lipschitz+,minmax,march",
        "--size",
        "48x40",
        "--repeat",
        "1",
        "--culling",
        "both",
        "--json",
        s(&json),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("lipschitz+ nocull"), "{out}");
    let records: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let got: Vec<(String, bool)> = records
        .iter()
        .map(|r| {
            (
                r["method"].as_str().unwrap().to_string(),
                r["culling"].as_bool().unwrap(),
            )
        })
        .collect();
    let want = [
        ("lipschitz+", true),
        ("lipschitz+", false),
        ("minmax", true),
        ("minmax", false),
        ("march", false),
    ];
    assert_eq!(got, want.map(|(m, c)| (m.to_string(), c)));
    for r in records.iter().filter(|r| r["exact"] == true) {
        assert_eq!(r["pixels_differing_from_dda"], 0, "{r}");
        assert!(r["hit_rays"].as_u64().unwrap() > 20, "{r}");
    }
    let o = lipvol(&[
        "bench",
        "--suite",
        "none",
        s(&vol),
        "--iso",
        "100",
        "--culling",
        "maybe",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--culling"), "{}", stderr(&o));
}
