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
