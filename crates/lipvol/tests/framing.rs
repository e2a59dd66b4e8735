//! The default framing (`lipvol::view`): the framed box fills the image within the margin
//! at any aspect ratio, the rendered surface lies inside it, and explicit cameras are the
//! same as before framing existed.

use lipvol::render::{self, Control};
use lipvol::view::{Framing, ViewSpec, box_corners, project, surface_box};
use lipvol::{AnyVolume, Camera, Grid, Projection, Scene, Shading};

/// `f = max(|x - 24|, |y - 24|, |z - 24|)` on 49^3 unit samples: the surface `f = T` is the
/// cube of half-side `T` around (24, 24, 24), whose corners are known exactly.
fn cube_scene() -> Scene {
    let g = Grid::new([49, 49, 49], [1.0; 3], [0.0; 3]).expect("grid");
    let v = AnyVolume::from_fn_f32(g, |i, j, k| {
        let d = |a: usize| (a as f32 - 24.0).abs();
        d(i).max(d(j)).max(d(k))
    });
    Scene::new(v).expect("finite")
}

const ISO: f64 = 14.5;
const SIZES: [(usize, usize); 4] = [(80, 80), (60, 100), (100, 60), (120, 30)];

fn cube_corners() -> [[f64; 3]; 8] {
    box_corners([24.0 - ISO; 3], [24.0 + ISO; 3])
}

fn max_ndc(cam: &Camera, corners: &[[f64; 3]], w: usize, h: usize) -> f64 {
    corners
        .iter()
        .map(|&p| {
            let q = project(cam, p, w, h).expect("in front of the eye");
            q[0].abs().max(q[1].abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn surface_box_holds_the_surface_and_little_more() {
    let scene = cube_scene();
    let (lo, hi) = surface_box(&scene, ISO).expect("the cube is inside");
    for k in 0..3 {
        assert!(lo[k] <= 24.0 - ISO && hi[k] >= 24.0 + ISO, "{lo:?} {hi:?}");
        // At most one 4-cell node beyond the cells the surface crosses.
        assert!(
            lo[k] >= 24.0 - ISO - 5.0 && hi[k] <= 24.0 + ISO + 5.0,
            "{lo:?} {hi:?}"
        );
    }
    assert_eq!(surface_box(&scene, 100.0), None);
}

#[test]
fn framed_box_touches_the_margin_at_every_aspect() {
    let scene = cube_scene();
    let (lo, hi) = surface_box(&scene, ISO).expect("inside");
    let corners = box_corners(lo, hi);
    for ortho in [false, true] {
        for (az, el) in [(-90.0, 55.0), (10.0, 0.0), (200.0, -80.0)] {
            for (w, h) in SIZES {
                for (margin, zoom) in [(0.05, None), (0.0, None), (0.2, Some(1.5))] {
                    let spec = ViewSpec {
                        azimuth: Some(az),
                        elevation: Some(el),
                        ortho,
                        margin,
                        zoom,
                        ..ViewSpec::default()
                    };
                    let cam = spec.resolve(&scene, ISO, w, h).expect("camera").camera;
                    let want = (1.0 - 2.0 * margin) * zoom.unwrap_or(1.0);
                    let got = max_ndc(&cam, &corners, w, h);
                    assert!(
                        (got - want).abs() < 1e-9,
                        "ortho {ortho} az {az} el {el} {w}x{h} margin {margin}: {got} vs {want}"
                    );
                }
            }
        }
    }
}

#[test]
fn rendered_surface_fills_the_frame_and_nothing_is_cut_off() {
    let scene = cube_scene();
    let prepared = scene
        .prepare(lipvol::Method::DEFAULT, ISO)
        .expect("prepare");
    for ortho in [false, true] {
        for (w, h) in SIZES {
            let spec = ViewSpec {
                ortho,
                ..ViewSpec::default()
            };
            let cam = spec.resolve(&scene, ISO, w, h).expect("camera").camera;
            let frame = render::render(
                &prepared,
                &cam,
                w,
                h,
                &Shading::default(),
                &Control::default(),
            )
            .expect("render");
            // Bounding box of the hit pixels, in pixels.
            let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
            for y in 0..h {
                for x in 0..w {
                    if frame.depth[y * w + x].is_finite() {
                        x0 = x0.min(x);
                        x1 = x1.max(x);
                        y0 = y0.min(y);
                        y1 = y1.max(y);
                    }
                }
            }
            assert!(x0 <= x1, "{w}x{h}: nothing hit");
            // The exact cube's projection, in pixels.
            let px = |q: [f64; 2]| ((q[0] + 1.0) * 0.5 * w as f64, (1.0 - q[1]) * 0.5 * h as f64);
            let (mut cx0, mut cx1, mut cy0, mut cy1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for p in cube_corners() {
                let (x, y) = px(project(&cam, p, w, h).expect("in front"));
                cx0 = cx0.min(x);
                cx1 = cx1.max(x);
                cy0 = cy0.min(y);
                cy1 = cy1.max(y);
            }
            let close = |pixel: usize, edge: f64| (pixel as f64 + 0.5 - edge).abs() <= 1.5;
            assert!(
                close(x0, cx0) && close(x1, cx1) && close(y0, cy0) && close(y1, cy1),
                "ortho {ortho} {w}x{h}: hits x {x0}..{x1} y {y0}..{y1}, cube x {cx0:.1}..{cx1:.1} y {cy0:.1}..{cy1:.1}"
            );
            // Inside the margin (5% each side), with a pixel for rounding.
            let (mx, my) = (0.05 * w as f64, 0.05 * h as f64);
            assert!(
                x0 as f64 + 1.0 >= mx.floor() && (x1 as f64) < w as f64 - mx + 1.0,
                "{w}x{h}: x {x0}..{x1}"
            );
            assert!(
                y0 as f64 + 1.0 >= my.floor() && (y1 as f64) < h as f64 - my + 1.0,
                "{w}x{h}: y {y0}..{y1}"
            );
            // Fills: the cube reaches at least 80% of the framed extent on the tight axis.
            let fill = max_ndc(&cam, &cube_corners(), w, h) / 0.9;
            assert!(fill > 0.8, "ortho {ortho} {w}x{h}: fill {fill}");
        }
    }
}

#[test]
fn explicit_cameras_are_unchanged() {
    let scene = cube_scene();
    let grid = *scene.grid();
    let eye = [100.0, -50.0, 30.0];
    let spec = ViewSpec {
        eye: Some(eye),
        ..ViewSpec::default()
    };
    let p = Projection::Perspective { fov_deg: 30.0 };
    let want = Camera::look_at(eye, [24.0, 24.0, 24.0], [0.0, 0.0, 1.0], p).expect("camera");
    assert_eq!(
        spec.resolve(&scene, ISO, 64, 32).expect("camera").camera,
        want
    );
    for ortho in [false, true] {
        let spec = ViewSpec {
            azimuth: Some(30.0),
            elevation: Some(20.0),
            distance: Some(150.0),
            ortho,
            framing: Framing::Surface,
            ..ViewSpec::default()
        };
        let proj = if ortho {
            Projection::Orthographic {
                height: Camera::framing_height(&grid),
            }
        } else {
            p
        };
        let want = Camera::orbit(&grid, 30.0, 20.0, Some(150.0), proj).expect("orbit");
        let got = spec.resolve(&scene, ISO, 64, 32).expect("camera").camera;
        for k in 0..3 {
            assert!((got.eye[k] - want.eye[k]).abs() < 1e-9);
            assert!((got.forward[k] - want.forward[k]).abs() < 1e-12);
            assert!((got.up[k] - want.up[k]).abs() < 1e-12);
        }
        assert_eq!(got.projection, want.projection);
    }
}

#[test]
fn conflicts_and_ranges_are_refused() {
    let scene = cube_scene();
    let bad = |spec: ViewSpec, needle: &str| {
        let e = spec
            .resolve(&scene, ISO, 8, 8)
            .expect_err("refused")
            .to_string();
        assert!(e.contains(needle), "{e}");
    };
    bad(
        ViewSpec {
            eye: Some([0.0, -100.0, 0.0]),
            azimuth: Some(30.0),
            ..ViewSpec::default()
        },
        "--azimuth",
    );
    bad(
        ViewSpec {
            elevation: Some(100.0),
            ..ViewSpec::default()
        },
        "-90 .. 90",
    );
    bad(
        ViewSpec {
            view: Some(lipvol::view::NamedView::Front),
            elevation: Some(10.0),
            ..ViewSpec::default()
        },
        "--view",
    );
    let wrapped = ViewSpec {
        azimuth: Some(390.0),
        ..ViewSpec::default()
    }
    .resolve(&scene, ISO, 8, 8)
    .expect("wrapped");
    assert!(wrapped.notes[0].contains("30"), "{:?}", wrapped.notes);
}

#[test]
fn roll_turns_the_image() {
    let scene = cube_scene();
    let base = ViewSpec::default()
        .resolve(&scene, ISO, 8, 8)
        .expect("camera")
        .camera;
    let rolled = ViewSpec {
        roll: Some(90.0),
        ..ViewSpec::default()
    }
    .resolve(&scene, ISO, 8, 8)
    .expect("camera")
    .camera;
    // Up turns to the old right; the viewing direction stays.
    for k in 0..3 {
        assert!((rolled.up[k] - base.right[k]).abs() < 1e-9);
        assert!((rolled.forward[k] - base.forward[k]).abs() < 1e-9);
    }
}
