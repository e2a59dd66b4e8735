//! `--culling on|off` on `render` and `trace`: culling changes the work (rays proven to meet
//! no surface are never traversed, counted as `culled_rays`), never the answer.

use std::path::Path;
use std::process::{Command, Output};

fn lipvol(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lipvol"))
        .args(args)
        .output()
        .expect("run lipvol")
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Two off-centre balls in a 40^3 volume (a distance field, as `.npy`), so that much of a
/// view sees nothing and culling has rays to cut.
fn balls(path: &Path) {
    let n = 40;
    let centres = [[10.0, 12.0, 14.0], [29.0, 27.0, 25.0]];
    let mut data = Vec::with_capacity(n * n * n);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let p = [x as f64, y as f64, z as f64];
                let d = centres
                    .iter()
                    .map(|c| {
                        ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2))
                            .sqrt()
                    })
                    .fold(f64::INFINITY, f64::min);
                data.push(d as f32);
            }
        }
    }
    lipvol_io::write_npy_f32(path, &[n, n, n], &data).unwrap();
}

/// `culled_rays` of a `--stats` file (at its top level, or under `"stats"` for `trace`).
fn culled(path: &Path) -> u64 {
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let s = v.get("stats").unwrap_or(&v);
    s["culled_rays"].as_u64().expect("culled_rays in the stats")
}

#[test]
fn culling_off_traces_every_ray_and_changes_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    balls(dir.path().join("v.npy").as_path());
    let vol = p("v.npy");
    // One eye, 128 x 128 pixel rays (a bundle `trace` culls like a frame: one origin, at
    // least 16384 rays).
    let cam = lipvol::Camera::look_at(
        [70.0, -45.0, 50.0],
        [19.5, 19.5, 19.5],
        [0.0, 0.0, 1.0],
        lipvol::Projection::Perspective {
            fov_deg: lipvol::camera::DEFAULT_FOV,
        },
    )
    .unwrap();
    let (w, h) = (128, 128);
    let mut rows = Vec::with_capacity(w * h * 6);
    for py in 0..h {
        for px in 0..w {
            let r = cam.ray(px, py, w, h);
            rows.extend_from_slice(&r.origin);
            rows.extend_from_slice(&r.dir);
        }
    }
    lipvol_io::write_npy_f64(dir.path().join("rays.npy").as_path(), &[w * h, 6], &rows).unwrap();
    for method in ["lipschitz+", "dda"] {
        let mut outs = Vec::new();
        for culling in ["on", "off"] {
            let (out, stats) = (
                p(&format!("t-{culling}.npy")),
                p(&format!("ts-{culling}.json")),
            );
            ok(&lipvol(&[
                "trace",
                &vol,
                "--iso",
                "6",
                "--method",
                method,
                "--rays",
                &p("rays.npy"),
                "--out",
                &out,
                "--stats",
                &stats,
                "--culling",
                culling,
                "-q",
            ]));
            let (img, rstats) = (
                p(&format!("r-{culling}.png")),
                p(&format!("rs-{culling}.json")),
            );
            ok(&lipvol(&[
                "render",
                &vol,
                "--iso",
                "6",
                "--method",
                method,
                "--eye",
                "70,-45,50",
                "--look-at",
                "19.5,19.5,19.5",
                "--size",
                "96x80",
                "-o",
                &img,
                "--stats",
                &rstats,
                "--culling",
                culling,
                "-q",
            ]));
            outs.push((
                std::fs::read(&out).unwrap(),
                culled(Path::new(&stats)),
                std::fs::read(&img).unwrap(),
                culled(Path::new(&rstats)),
            ));
        }
        let (on, off) = (&outs[0], &outs[1]);
        assert!(
            on.0 == off.0,
            "{method}: trace distances differ with --culling off"
        );
        assert!(
            on.2 == off.2,
            "{method}: render images differ with --culling off"
        );
        assert!(on.1 > 1000, "{method}: trace culled only {} rays", on.1);
        assert!(on.3 > 500, "{method}: render culled only {} rays", on.3);
        assert_eq!(
            (off.1, off.3),
            (0, 0),
            "{method}: --culling off culled rays"
        );
    }
    // A bad value names the option.
    let o = lipvol(&[
        "trace",
        &vol,
        "--iso",
        "6",
        "--rays",
        &p("rays.npy"),
        "--out",
        &p("x.npy"),
        "--culling",
        "maybe",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--culling"));
}
