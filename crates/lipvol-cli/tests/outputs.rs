//! What `render` and `trace` write and how they are told to: the picture format from the
//! extension (PNG, JPEG; others refused before any work), `trace --out` as `.npy` or CSV,
//! the shading weights and colours (names included) against the Blinn-Phong formula,
//! `--threads`, and the dtypes a rays file may have.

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

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

/// Asserts exit code 2 and that stderr mentions every one of `needles`.
fn refused(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr should mention {n:?}: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

/// A distance field `|p - c|` of an `n^3` volume as `.npy`; returns the centre `c`.
fn sphere(dir: &Path, n: usize) -> (PathBuf, f64) {
    let c = (n - 1) as f64 / 2.0;
    let mut data = Vec::with_capacity(n * n * n);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let d = [x as f64 - c, y as f64 - c, z as f64 - c];
                data.push((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() as f32);
            }
        }
    }
    let p = dir.join("sphere.npy");
    lipvol_io::write_npy_f32(&p, &[n, n, n], &data).expect("write");
    (p, c)
}

fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(path).expect("open"),
    ));
    let mut reader = decoder.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("png frame");
    assert_eq!(info.color_type, png::ColorType::Rgba);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn decode_jpeg(path: &Path) -> (u16, u16, Vec<u8>) {
    let mut d = jpeg_decoder::Decoder::new(std::fs::File::open(path).expect("open"));
    let px = d.decode().expect("jpeg");
    let info = d.info().expect("info");
    assert_eq!(info.pixel_format, jpeg_decoder::PixelFormat::RGB24);
    (info.width, info.height, px)
}

#[test]
fn the_picture_format_follows_the_extension() {
    let dir = tempfile::tempdir().expect("tmp");
    let (vol, _) = sphere(dir.path(), 24);
    let render = |out: &Path, extra: &[&str]| {
        let mut a = vec!["render", s(&vol), "--iso", "8", "--size", "48x40", "-q"];
        a.extend_from_slice(&["-o", s(out)]);
        a.extend_from_slice(extra);
        lipvol(&a)
    };
    let png_path = dir.path().join("a.png");
    assert!(render(&png_path, &[]).status.success());
    let (w, h, rgba) = decode_png(&png_path);
    assert_eq!((w, h), (48, 40));
    for name in ["a.jpg", "b.JPEG", "c.jpeg"] {
        let p = dir.path().join(name);
        let o = render(&p, &[]);
        assert!(o.status.success(), "{}", stderr(&o));
        let bytes = std::fs::read(&p).expect("read");
        assert_eq!(&bytes[..3], &[0xFF, 0xD8, 0xFF], "{name} is a JPEG");
        let (jw, jh, rgb) = decode_jpeg(&p);
        assert_eq!((jw, jh), (48, 40));
        // The same picture, up to JPEG's loss at quality 90 (alpha dropped).
        let diff: Vec<i32> = rgba
            .chunks_exact(4)
            .zip(rgb.chunks_exact(3))
            .flat_map(|(a, b)| (0..3).map(move |k| (a[k] as i32 - b[k] as i32).abs()))
            .collect();
        let mean = diff.iter().sum::<i32>() as f64 / diff.len() as f64;
        assert!(mean < 3.0, "{name}: mean difference {mean} from the PNG");
    }
    // The figures follow their extension too.
    let (work, hist) = (dir.path().join("w.jpg"), dir.path().join("h.jpeg"));
    let o = render(
        &dir.path().join("d.png"),
        &["--work-image", s(&work), "--step-histogram", s(&hist)],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(decode_jpeg(&work).0 >= 48);
    assert_eq!(decode_jpeg(&hist).0, 860);

    // Unknown extensions are refused before the volume is even opened: the volume named
    // here does not exist, and the message is about the extension.
    let missing = dir.path().join("missing.nrrd");
    for (args, needle) in [
        (vec!["-o", "x.bmp"], "x.bmp: the image: extension .bmp"),
        (vec!["-o", "x"], "x: the image: no extension"),
        (
            vec!["-o", "x.png", "--work-image", "w.tiff"],
            "w.tiff: --work-image: extension .tiff",
        ),
        (
            vec!["-o", "x.png", "--step-histogram", "h.svg"],
            "h.svg: --step-histogram: extension .svg",
        ),
    ] {
        let mut a = vec!["render", s(&missing), "--iso", "1"];
        let named: Vec<String> = args
            .iter()
            .map(|x| {
                if x.contains('.') || *x == "x" {
                    s(&dir.path().join(x)).to_string()
                } else {
                    x.to_string()
                }
            })
            .collect();
        a.extend(named.iter().map(String::as_str));
        let o = lipvol(&a);
        refused(&o, &[needle, "name it .png, .jpg or .jpeg"]);
    }
    for x in ["x.bmp", "x", "w.tiff", "h.svg"] {
        assert!(!dir.path().join(x).exists(), "{x} written");
    }
}

fn parse_csv(path: &Path) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("csv");
    let mut lines = text.lines();
    let header = lines.next().expect("a header row").to_string();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().expect(x)).collect())
        .collect();
    (header, rows)
}

#[test]
fn trace_writes_csv_with_a_header_or_npy() {
    let dir = tempfile::tempdir().expect("tmp");
    let (vol, c) = sphere(dir.path(), 21);
    // Through the centre along +x; missing; through the centre along -y.
    let rows = [
        [-5.0, c, c, 1.0, 0.0, 0.0],
        [-5.0, c, 40.0, 1.0, 0.0, 0.0],
        [c, 30.0, c, 0.0, -2.0, 0.0],
    ];
    let rays = dir.path().join("rays.npy");
    lipvol_io::write_npy_f64(&rays, &[3, 6], rows.as_flattened()).expect("rays");
    let trace = |out: &Path, extra: &[&str]| {
        let mut a = vec!["trace", s(&vol), "--iso", "7,4", "--rays", s(&rays), "-q"];
        a.extend_from_slice(&["--out", s(out)]);
        a.extend_from_slice(extra);
        let o = lipvol(&a);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    for (extra, header, width) in [
        (vec![], "ray,t", 2),
        (vec!["--all-crossings"], "ray,t,iso_index,direction", 4),
    ] {
        let (csv, npy) = (dir.path().join("t.csv"), dir.path().join("t.npy"));
        trace(&csv, &extra);
        trace(&npy, &extra);
        let (h, table) = parse_csv(&csv);
        assert_eq!(h, header);
        let (shape, v) = lipvol_io::read_npy_array_f64(&npy).expect("npy");
        if width == 2 {
            // The .npy holds t only; the CSV adds the ray index.
            assert_eq!(shape, [3]);
            assert_eq!(
                table.iter().map(|r| r[0]).collect::<Vec<_>>(),
                [0.0, 1.0, 2.0]
            );
            let t: Vec<f64> = table.iter().map(|r| r[1]).collect();
            assert_eq!(t[0], v[0]);
            assert!(t[1].is_infinite() && v[1].is_infinite());
            assert_eq!(t[2], v[2]);
            // The outer sphere (r = 7) is hit first, 5 + (c - 7) along +x.
            assert!((t[0] - (5.0 + c - 7.0)).abs() < 0.05, "{t:?}");
        } else {
            assert_eq!(shape, [table.len(), 4]);
            let flat: Vec<f64> = table.iter().flatten().copied().collect();
            assert_eq!(flat, v, "the CSV rows are the .npy rows");
            // Each ray through the centre crosses r = 7 and r = 4 twice each.
            assert_eq!(table.len(), 8);
        }
        assert!(table.iter().all(|r| r.len() == width));
    }
    // float32 prints the float32 value, which reads back exactly.
    let csv = dir.path().join("f.csv");
    trace(&csv, &["--out-dtype", "float32"]);
    let (_, table) = parse_csv(&csv);
    assert_eq!(table[0][1], (table[0][1] as f32) as f64);

    // Another extension is refused before the rays are read (they do not exist here).
    for name in ["t.txt", "t.npz", "t"] {
        let out = dir.path().join(name);
        let o = lipvol(&[
            "trace",
            s(&vol),
            "--iso",
            "4",
            "--rays",
            s(&dir.path().join("none.npy")),
            "--out",
            s(&out),
        ]);
        refused(&o, &[name, "written as .npy or .csv"]);
        assert!(!out.exists());
    }
}

/// Renders the sphere with `extra` and returns the PNG's RGBA and the depth (inf = miss).
fn render_look(dir: &Path, vol: &Path, extra: &[&str]) -> (Vec<u8>, Vec<f32>) {
    let (out, depth) = (dir.join("look.png"), dir.join("look.npy"));
    let mut a = vec!["render", s(vol), "--iso", "8", "--size", "40", "-q"];
    a.extend_from_slice(&["-o", s(&out), "--depth", s(&depth)]);
    a.extend_from_slice(extra);
    let o = lipvol(&a);
    assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
    let (_, v) = lipvol_io::read_npy_array_f64(&depth).expect("depth");
    (decode_png(&out).2, v.iter().map(|&x| x as f32).collect())
}

#[test]
fn shading_options_follow_blinn_phong_and_colours_have_names() {
    let dir = tempfile::tempdir().expect("tmp");
    let (vol, _) = sphere(dir.path(), 24);
    // colour = base (ambient + diffuse n.l) + specular (n.h)^shininess: with only the
    // ambient term every surface pixel is base * ambient, whatever its normal.
    let flat = ["--diffuse", "0", "--specular", "0", "--background", "white"];
    for (color, ambient, expect) in [
        ("red", "1", [255, 0, 0]),
        ("#ff0000", "0.5", [128, 0, 0]),
        ("0,0,255", "1", [0, 0, 255]),
        ("CornflowerBlue", "1", [100, 149, 237]),
    ] {
        let mut a = flat.to_vec();
        a.extend_from_slice(&["--color", color, "--ambient", ambient]);
        let (rgba, depth) = render_look(dir.path(), &vol, &a);
        let hits = depth.iter().filter(|d| d.is_finite()).count();
        assert!(hits > 100, "{hits}");
        for (p, d) in rgba.chunks_exact(4).zip(&depth) {
            let want = if d.is_finite() {
                expect
            } else {
                [255, 255, 255]
            };
            assert_eq!(&p[..3], &want, "{color} ambient {ambient}");
            assert_eq!(p[3], 255);
        }
    }
    // --surface takes the same colours.
    let (a, _) = render_look(dir.path(), &vol, &["--color", "lime"]);
    let (b, _) = render_look(dir.path(), &vol, &["--color", "0,255,0"]);
    assert_eq!(a, b);
    let o = lipvol(&[
        "render",
        s(&vol),
        "--surface",
        "8:lime:0.5",
        "-o",
        s(&dir.path().join("l.png")),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The specular term alone is white highlights: grey levels, brightest facing the eye.
    let (rgba, depth) = render_look(
        dir.path(),
        &vol,
        &[
            "--ambient",
            "0",
            "--diffuse",
            "0",
            "--specular",
            "1",
            "--shininess",
            "1",
        ],
    );
    let lit: Vec<&[u8]> = rgba
        .chunks_exact(4)
        .zip(&depth)
        .filter(|(_, d)| d.is_finite())
        .map(|(p, _)| p)
        .collect();
    assert!(lit.iter().all(|p| p[0] == p[1] && p[1] == p[2]));
    assert!(
        lit.iter().any(|p| p[0] >= 250),
        "a highlight facing the eye"
    );

    let out = dir.path().join("bad.png");
    for (args, needles) in [
        (vec!["--specular", "-1"], vec!["--specular is -1", ">= 0"]),
        (vec!["--ambient", "nan"], vec!["--ambient is NaN"]),
        (
            vec!["--color", "reddish"],
            vec!["'reddish' is not a CSS colour name"],
        ),
        (
            vec!["--background", "300,0,0"],
            vec!["'300' is not an integer from 0 to 255"],
        ),
        (
            vec!["--color", "ff0000"],
            vec!["'ff0000' is not a colour", "#rrggbb"],
        ),
    ] {
        let mut a = vec!["render", s(&vol), "--iso", "8", "-o", s(&out)];
        a.extend_from_slice(&args);
        refused(&lipvol(&a), &needles);
        assert!(!out.exists());
    }
}

#[test]
fn threads_size_the_pool_and_leave_the_image_alone() {
    let dir = tempfile::tempdir().expect("tmp");
    let (vol, _) = sphere(dir.path(), 24);
    let mut images = Vec::new();
    for n in ["1", "3"] {
        let (out, stats) = (
            dir.path().join(format!("{n}.png")),
            dir.path().join("s.json"),
        );
        let o = lipvol(&[
            "render",
            s(&vol),
            "--iso",
            "8",
            "--size",
            "64",
            "--threads",
            n,
            "-o",
            s(&out),
            "--stats",
            s(&stats),
            "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let j: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&stats).expect("stats")).expect("json");
        assert_eq!(j["threads"].to_string(), n);
        images.push(decode_png(&out).2);
    }
    assert_eq!(
        images[0], images[1],
        "the image does not depend on the threads"
    );
    for bad in ["0", "-2", "many"] {
        let o = lipvol(&[
            "render",
            s(&vol),
            "--iso",
            "8",
            "-o",
            "x.png",
            "--threads",
            bad,
        ]);
        assert_eq!(o.status.code(), Some(2), "--threads {bad}");
        assert!(stderr(&o).contains("--threads"), "{}", stderr(&o));
    }
}

/// A `.npy` of shape `(1, 6)` with `descr` and the raw bytes of one row.
fn rays_npy(dir: &Path, name: &str, descr: &str, data: &[u8]) -> PathBuf {
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': (1, 6), }}");
    while (11 + header.len()) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend_from_slice(&(header.len() as u16).to_le_bytes());
    b.extend_from_slice(header.as_bytes());
    b.extend_from_slice(data);
    let p = dir.join(name);
    std::fs::write(&p, b).expect("write");
    p
}

#[test]
fn integer_rays_are_read_exactly_and_bool_rays_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let (vol, _) = sphere(dir.path(), 21);
    let row = [-5i32, 10, 10, 1, 0, 0];
    let ints = rays_npy(
        dir.path(),
        "i.npy",
        "<i4",
        &row.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<_>>(),
    );
    let floats = rays_npy(
        dir.path(),
        "f.npy",
        "<f8",
        &row.iter()
            .flat_map(|&v| (v as f64).to_le_bytes())
            .collect::<Vec<_>>(),
    );
    let bools = rays_npy(dir.path(), "b.npy", "|b1", &[0, 0, 0, 1, 0, 0]);
    let trace = |rays: &Path, out: &Path| {
        lipvol(&[
            "trace",
            s(&vol),
            "--iso",
            "7",
            "--rays",
            s(rays),
            "--out",
            s(out),
            "-q",
        ])
    };
    let (a, b) = (dir.path().join("a.npy"), dir.path().join("b.npy.out.npy"));
    assert!(trace(&ints, &a).status.success());
    assert!(trace(&floats, &b).status.success());
    let ta = lipvol_io::read_npy_array_f64(&a).expect("a").1;
    assert_eq!(ta, lipvol_io::read_npy_array_f64(&b).expect("b").1);
    assert!((ta[0] - 8.0).abs() < 0.05, "{ta:?}");
    let out = dir.path().join("c.npy");
    refused(&trace(&bools, &out), &["b.npy", "real numbers", "bool"]);
    assert!(!out.exists());
}
