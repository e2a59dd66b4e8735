//! `lipvol trace --all-crossings`: every crossing of several iso-values, against the
//! analytic crossings of concentric spheres.

use std::path::Path;
use std::process::{Command, Output};

fn lipvol(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lipvol"))
        .args(args)
        .output()
        .expect("run lipvol")
}

/// A distance field around the centre of an `n^3` volume, as `.npy` (z, y, x).
fn sphere_volume(path: &Path, n: usize) -> f64 {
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
    lipvol_io::write_npy_f32(path, &[n, n, n], &data).unwrap();
    c
}

#[test]
fn all_crossings_of_two_spheres() {
    let dir = tempfile::tempdir().unwrap();
    let vol = dir.path().join("s.npy");
    let c = sphere_volume(&vol, 21);
    // Ray 0 along +x through the centre, ray 1 misses, ray 2 along -y through it.
    let rays = dir.path().join("rays.npy");
    let rows = [
        [-5.0, c, c, 1.0, 0.0, 0.0],
        [-5.0, c, 40.0, 1.0, 0.0, 0.0],
        [c, 30.0, c, 0.0, -2.0, 0.0],
    ];
    lipvol_io::write_npy_f64(&rays, &[3, 6], rows.as_flattened()).unwrap();
    let out = dir.path().join("c.npy");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let (vs, rs, os) = (s(&vol), s(&rays), s(&out));
    for method in ["dda", "lipschitz+", "distance", "levoy"] {
        let o = lipvol(&[
            "trace",
            &vs,
            "--iso",
            "7,4",
            "--method",
            method,
            "--rays",
            &rs,
            "--out",
            &os,
            "--all-crossings",
            "-q",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (shape, v) = lipvol_io::read_npy_array_f64(&out).unwrap();
        assert_eq!(shape, vec![8, 4], "{method}");
        // [ray, t, iso index (values sorted: 4 -> 0, 7 -> 1), direction]
        let want = |ray: f64, start: f64| {
            [
                [ray, start - 7.0, 1.0, -1.0],
                [ray, start - 4.0, 0.0, -1.0],
                [ray, start + 4.0, 0.0, 1.0],
                [ray, start + 7.0, 1.0, 1.0],
            ]
        };
        let expected: Vec<[f64; 4]> = want(0.0, 5.0 + c)
            .into_iter()
            .chain(want(2.0, 30.0 - c))
            .collect();
        for (row, e) in v.chunks(4).zip(&expected) {
            assert_eq!(
                [row[0], row[2], row[3]],
                [e[0], e[2], e[3]],
                "{method}: {row:?}"
            );
            assert!((row[1] - e[1]).abs() < 1e-6, "{method}: {row:?} vs {e:?}");
        }
    }
    // Without --all-crossings: the first hit of either value, per ray.
    let o = lipvol(&[
        "trace", &vs, "--iso", "4,7", "--rays", &rs, "--out", &os, "-q",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (shape, v) = lipvol_io::read_npy_array_f64(&out).unwrap();
    assert_eq!(shape, vec![3]);
    assert!(
        (v[0] - (5.0 + c - 7.0)).abs() < 1e-6 && v[1].is_infinite(),
        "{v:?}"
    );
    // A sampling method refuses, and writes nothing.
    std::fs::remove_file(&out).unwrap();
    let o = lipvol(&[
        "trace",
        &vs,
        "--iso",
        "4",
        "--method",
        "march",
        "--rays",
        &rs,
        "--out",
        &os,
        "--all-crossings",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("use an exact method") && !out.exists(),
        "{err}"
    );
    // A render draws one surface per --iso.
    let png = s(&dir.path().join("x.png"));
    let o = lipvol(&["render", &vs, "--iso", "4,7", "-o", &png, "-q"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--iso takes one value here"), "{err}");
    // Several surfaces composited, with a light's shadows and occlusion.
    let o = lipvol(&[
        "render",
        &vs,
        "--surface",
        "7:#ff0000:0.4",
        "--surface",
        "4:0/0/255",
        "--light",
        "1,1,2",
        "--shadows",
        "--ao",
        "4,3",
        "--spp",
        "2",
        "--size",
        "24",
        "-o",
        &png,
        "-q",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::metadata(&png).unwrap().len() > 0);
    for bad in [
        &["--surface", "7", "--iso", "4"][..],
        &["--surface", "7:#ff0000:1.5"][..],
        &["--surface", "7", "--shadows"][..],
        &["--surface", "7", "--method", "march", "--ao", "4"][..],
    ] {
        let mut args = vec!["render", &vs, "-o", &png, "-q"];
        args.extend_from_slice(bad);
        let o = lipvol(&args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{bad:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// The pixel rays of an explicit camera, as `render` casts them, written as trace rows.
fn camera_rays(eye: [f64; 3], target: [f64; 3], w: usize, h: usize) -> Vec<[f64; 6]> {
    let cam = lipvol::Camera::look_at(
        eye,
        target,
        [0.0, 0.0, 1.0],
        lipvol::Projection::Perspective {
            fov_deg: lipvol::camera::DEFAULT_FOV,
        },
    )
    .unwrap();
    let mut rows = Vec::with_capacity(w * h);
    for py in 0..h {
        for px in 0..w {
            let r = cam.ray(px, py, w, h);
            rows.push([
                r.origin[0],
                r.origin[1],
                r.origin[2],
                r.dir[0],
                r.dir[1],
                r.dir[2],
            ]);
        }
    }
    rows
}

/// `trace --clip-plane/--clip-box` cuts each ray as `render` does: the first hits of the
/// camera's pixel rays are `render --depth` with the same clip (hit for hit, t to float32
/// rounding: the rows are re-normalised on reading), and the clip changes the answer.
#[test]
fn trace_with_clip_is_render_depth() {
    let dir = tempfile::tempdir().unwrap();
    let vol = dir.path().join("s.npy");
    let c = sphere_volume(&vol, 25);
    let (w, h) = (40, 32);
    let eye = [c + 30.0, c - 22.0, c + 18.0];
    let centre = [c, c, c];
    let rays = dir.path().join("rays.npy");
    let rows = camera_rays(eye, centre, w, h);
    lipvol_io::write_npy_f64(&rays, &[rows.len(), 6], rows.as_flattened()).unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let triple = |p: [f64; 3]| format!("{},{},{}", p[0], p[1], p[2]);
    let (vs, rs) = (s(&vol), s(&rays));
    let plane = format!("1,0.5,0,{}", c + 2.0);
    let clip_box = format!("2,0,3,{},{},{}", 2.0 * c, 2.0 * c - 1.0, 2.0 * c - 4.0);
    let clip: [&str; 4] = ["--clip-plane", &plane, "--clip-box", &clip_box];
    for method in ["dda", "lipschitz+", "levoy"] {
        let depth = dir.path().join("d.npy");
        let img = dir.path().join("i.png");
        let mut render = vec![
            "render".to_string(),
            vs.clone(),
            "--iso".into(),
            "9".into(),
            "--method".into(),
            method.into(),
            "--eye".into(),
            triple(eye),
            "--look-at".into(),
            triple(centre),
            "--size".into(),
            format!("{w}x{h}"),
            "-o".into(),
            s(&img),
            "--depth".into(),
            s(&depth),
            "-q".into(),
        ];
        render.extend(clip.iter().map(|x| x.to_string()));
        let args: Vec<&str> = render.iter().map(|x| x.as_str()).collect();
        let o = lipvol(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (_, want) = lipvol_io::read_npy_array_f64(&depth).unwrap();

        let trace = |extra: &[&str]| {
            let out = dir.path().join("t.npy");
            let so = s(&out);
            let mut a = vec![
                "trace", &vs, "--iso", "9", "--method", method, "--rays", &rs, "--out", &so, "-q",
            ];
            a.extend(extra);
            let o = lipvol(&a);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            lipvol_io::read_npy_array_f64(&out).unwrap().1
        };
        let got = trace(&clip);
        assert_eq!(got.len(), want.len());
        for (i, (&t, &d)) in got.iter().zip(&want).enumerate() {
            assert_eq!(
                t.is_finite(),
                d.is_finite(),
                "{method} pixel {i}: {t} vs {d}"
            );
            if t.is_finite() {
                assert!(
                    (t - d).abs() <= 1e-5 * d.abs(),
                    "{method} pixel {i}: {t} vs {d}"
                );
            }
        }
        let open = trace(&[]);
        let moved = open
            .iter()
            .zip(&got)
            .filter(|(a, b)| (*a - *b).abs() > 1e-6 || a.is_finite() != b.is_finite())
            .count();
        assert!(moved > 20, "{method}: the clip moved only {moved} hits");
    }
}

/// `--all-crossings` with a clip: the crossings of the cut rays are those of the whole rays
/// inside each ray's kept interval, and `--clip-plane` refuses a zero normal naming itself.
#[test]
fn clipped_crossings_are_the_kept_part_of_the_whole_rays() {
    let dir = tempfile::tempdir().unwrap();
    let vol = dir.path().join("s.npy");
    let c = sphere_volume(&vol, 21);
    let rays = dir.path().join("rays.npy");
    let mut rows = Vec::new();
    // A fan of rays along +x through the spheres' centre region, a little tilted in y
    // and z: each crosses the spheres 2 or 4 times, and the plane removes the far half.
    for k in 0..24 {
        let f = k as f64;
        rows.push([
            -6.0,
            c + 0.3 * f - 3.5,
            c + 0.2 * (k % 5) as f64 - 0.4,
            1.0,
            0.01 * (f - 12.0),
            0.02 * ((k % 3) as f64 - 1.0),
        ]);
    }
    lipvol_io::write_npy_f64(&rays, &[rows.len(), 6], rows.as_flattened()).unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let (vs, rs) = (s(&vol), s(&rays));
    let run = |extra: &[&str]| {
        let out = dir.path().join("c.npy");
        let so = s(&out);
        let mut a = vec![
            "trace",
            &vs,
            "--iso",
            "3,7",
            "--method",
            "lipschitz+",
            "--rays",
            &rs,
            "--out",
            &so,
            "--all-crossings",
            "-q",
        ];
        a.extend(extra);
        let o = lipvol(&a);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        lipvol_io::read_npy_array_f64(&out).unwrap().1
    };
    // Keeps x <= c + 1.5 (the plane crosses the spheres).
    let d = c + 1.5;
    let plane = format!("1,0,0,{d}");
    let whole = run(&[]);
    let cut = run(&["--clip-plane", &plane]);
    let kept: Vec<&[f64]> = whole
        .chunks(4)
        .filter(|row| {
            let r = &rows[row[0] as usize];
            let len = (r[3] * r[3] + r[4] * r[4] + r[5] * r[5]).sqrt();
            r[0] + row[1] * r[3] / len <= d
        })
        .collect();
    let cut_rows: Vec<&[f64]> = cut.chunks(4).collect();
    let removed = whole.len() / 4 - kept.len();
    assert!(
        removed >= 10 && !kept.is_empty(),
        "the plane removed {removed} crossings"
    );
    assert_eq!(cut_rows.len(), kept.len());
    for (a, b) in cut_rows.iter().zip(&kept) {
        assert_eq!([a[0], a[2], a[3]], [b[0], b[2], b[3]]);
        assert!(
            (a[1] - b[1]).abs() <= 1e-9 * (1.0 + b[1].abs()),
            "{a:?} vs {b:?}"
        );
    }

    let o = lipvol(&[
        "trace",
        &vs,
        "--iso",
        "3",
        "--rays",
        &rs,
        "--out",
        &s(&dir.path().join("x.npy")),
        "--clip-plane",
        "0,0,0,1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--clip-plane #1") && err.contains("non-zero"),
        "{err}"
    );
}
