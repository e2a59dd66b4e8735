//! The rendered image checked from outside: scenes whose pictures are known in closed form
//! (an orthographic sphere, a marker seen from known orbits, a plane lit at a known angle),
//! and renders that must not depend on the number of threads. The expectations come from
//! the documented camera and shading models, written out here, and from hand-derived
//! orientation facts ("+y is on the right when looking down -x with +z up"), so that a
//! mirrored image or a sign error in the camera fails even if it is consistent in itself.
//!
//! Cameras are explicit (look-at, or orbit with a distance): the default framing is a
//! front-end choice.

mod common;

use common::*;
use lipvol::camera::Projection;
use lipvol::render::{Control, Frame, render};
use lipvol::{AnyVolume, Camera, Method, Scene, Shading};

fn frame(
    volume: AnyVolume,
    method: Method,
    iso: f64,
    camera: &Camera,
    w: usize,
    h: usize,
) -> Frame {
    let scene = Scene::new(volume).unwrap();
    let p = scene.prepare(method, iso).unwrap();
    render(&p, camera, w, h, &Shading::default(), &Control::default()).unwrap()
}

/// Orthographic view of the sphere volume `V = |x - c|^2` at iso `R^2`, from +z with +y
/// up: pixel centre `(px, py)` looks at world `(c + X, c + Y)` with
/// `X = ((px + 0.5) / W * 2 - 1) * H_view / 2 * aspect`, `Y = (1 - (py + 0.5) / H * 2) * H_view / 2`.
/// Trilinear interpolation of `x^2` between integers exceeds it by `frac (1 - frac) <= 1/4`
/// per axis, so the interpolated surface lies between the spheres of radius
/// `sqrt(R^2 - 3/4)` and `R`: a pixel at distance `rho < sqrt(R^2 - 3/4)` from the axis
/// must hit at a depth between `D - sqrt(R^2 - rho^2)` and `D - sqrt(R^2 - 3/4 - rho^2)`;
/// one at `rho > R` must miss.
#[test]
fn orthographic_sphere_is_a_disk_with_spherical_depths() {
    let n = 33;
    let c = (n as f64 - 1.0) / 2.0;
    let r = 11.0;
    let dist = 40.0;
    let view_h = 30.0;
    let (w, h) = (48usize, 40usize);
    let camera = Camera::look_at(
        [c, c, c + dist],
        [c, c, c],
        [0.0, 1.0, 0.0],
        Projection::Orthographic { height: view_h },
    )
    .unwrap();
    let inner = (r * r - 0.75f64).sqrt();
    let aspect = w as f64 / h as f64;
    for m in [Method::DEFAULT, Method::Dda, Method::Levoy] {
        let f = frame(
            lipvol::generate::sphere(n).unwrap(),
            m,
            r * r,
            &camera,
            w,
            h,
        );
        let (mut inside, mut outside) = (0, 0);
        for py in 0..h {
            for px in 0..w {
                let x = (2.0 * (px as f64 + 0.5) / w as f64 - 1.0) * 0.5 * view_h * aspect;
                let y = (1.0 - 2.0 * (py as f64 + 0.5) / h as f64) * 0.5 * view_h;
                let rho = x.hypot(y);
                let depth = f.depth[py * w + px] as f64;
                let rgba = &f.rgba[4 * (py * w + px)..4 * (py * w + px) + 4];
                if rho < inner - 1e-3 {
                    inside += 1;
                    let (near, far) = (
                        dist - (r * r - rho * rho).sqrt(),
                        dist - (inner * inner - rho * rho).sqrt(),
                    );
                    assert!(
                        depth >= near - 1e-4 && depth <= far + 1e-4,
                        "{m} pixel ({px},{py}) rho {rho}: depth {depth} not in [{near}, {far}]"
                    );
                    assert_ne!(rgba, Shading::default().background, "{m} ({px},{py})");
                } else if rho > r + 1e-3 {
                    outside += 1;
                    assert!(
                        depth.is_infinite(),
                        "{m} pixel ({px},{py}) rho {rho} hit at {depth}"
                    );
                    assert_eq!(rgba, Shading::default().background, "{m} ({px},{py})");
                }
            }
        }
        assert!(
            inside > 300 && outside > 300,
            "{inside} inside, {outside} outside"
        );
    }
}

/// A 21^3 volume, 0 everywhere but a 3x3x3 block of 1s around sample `m`, at iso 0.5.
fn marker(m: [usize; 3]) -> AnyVolume {
    volume_f32([21, 21, 21], [1.0; 3], |x, y, z| {
        let near = |a: f64, b: usize| (a - b as f64).abs() <= 1.0;
        if near(x, m[0]) && near(y, m[1]) && near(z, m[2]) {
            1.0
        } else {
            0.0
        }
    })
}

/// Centroid (px, py) of the hit pixels.
fn centroid(f: &Frame) -> (f64, f64) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for py in 0..f.height {
        for px in 0..f.width {
            if f.depth[py * f.width + px].is_finite() {
                sx += px as f64 + 0.5;
                sy += py as f64 + 0.5;
                n += 1.0;
            }
        }
    }
    assert!(n > 0.0, "the marker is not in the image");
    (sx / n, sy / n)
}

/// Where world point `p` lands (pixel coordinates, origin at the top-left corner) in a
/// pinhole camera at `eye` with unit `forward`, `right`, `up` and vertical field of view
/// `fov`: the documented model, solved for the pixel.
fn project(
    p: [f64; 3],
    eye: [f64; 3],
    axes: [[f64; 3]; 3],
    fov: f64,
    w: usize,
    h: usize,
) -> (f64, f64) {
    let q = [p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]];
    let dot = |a: [f64; 3]| a[0] * q[0] + a[1] * q[1] + a[2] * q[2];
    let [forward, right, up] = axes;
    let t = (0.5 * fov.to_radians()).tan();
    let aspect = w as f64 / h as f64;
    let xn = dot(right) / (dot(forward) * t * aspect);
    let yn = dot(up) / (dot(forward) * t);
    ((xn + 1.0) * 0.5 * w as f64, (1.0 - yn) * 0.5 * h as f64)
}

/// Orbits with explicit azimuth, elevation, distance and field of view; a marker near one
/// corner of the box must land in the quadrant that the orbit convention (azimuth from +x
/// towards +y about +z, elevation above the xy plane, +z up; straight down: +y up) puts it
/// in, at the pixel the pinhole model predicts. Axes by hand for each view:
/// - az 0, el 0: the eye on +x looking down -x: right = +y, up = +z;
/// - az 90, el 0: the eye on +y looking down -y: right = -x, up = +z;
/// - az 180, el 0: right = -y, up = +z;
/// - el 90: looking down -z: right = +x, up = +y.
#[test]
fn perspective_marker_lands_where_the_orbit_puts_it() {
    let m = [15usize, 4, 16];
    let p = [m[0] as f64, m[1] as f64, m[2] as f64];
    let c = [10.0; 3];
    let (w, h) = (96usize, 72usize);
    let dist = 60.0;
    type View = (f64, f64, [[f64; 3]; 3]);
    let views: [View; 4] = [
        (
            0.0,
            0.0,
            [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        ),
        (
            90.0,
            0.0,
            [[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        ),
        (
            180.0,
            0.0,
            [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
        ),
        (
            0.0,
            90.0,
            [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        ),
    ];
    for (az, el, axes) in views {
        let [forward, right, up] = axes;
        let eye = [
            c[0] - dist * forward[0],
            c[1] - dist * forward[1],
            c[2] - dist * forward[2],
        ];
        // The marker's offset along the image axes decides its quadrant.
        let off = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        let along = |a: [f64; 3]| a[0] * off[0] + a[1] * off[1] + a[2] * off[2];
        let (to_right, to_top) = (along(right) > 0.0, along(up) > 0.0);
        for fov in [20.0, 35.0] {
            let g = lipvol::Grid::new([21, 21, 21], [1.0; 3], [0.0; 3]).unwrap();
            let camera = Camera::orbit(
                &g,
                az,
                el,
                Some(dist),
                Projection::Perspective { fov_deg: fov },
            )
            .unwrap();
            let f = frame(marker(m), Method::DEFAULT, 0.5, &camera, w, h);
            let (cx, cy) = centroid(&f);
            let name = format!("az {az} el {el} fov {fov}: centroid ({cx:.1}, {cy:.1})");
            assert_eq!(cx > w as f64 / 2.0, to_right, "{name}: mirrored left-right");
            assert_eq!(cy < h as f64 / 2.0, to_top, "{name}: flipped top-bottom");
            let (ex, ey) = project(p, eye, axes, fov, w, h);
            assert!(
                (cx - ex).abs() < 1.5 && (cy - ey).abs() < 1.5,
                "{name}: expected ({ex:.1}, {ey:.1})"
            );
        }
    }
}

/// A plane `f = x` (normal +x) seen by an orthographic camera whose view direction makes
/// angle `theta` with the normal: with the headlight, `n.l = n.h = cos theta`, and every
/// hit pixel has colour `base * (ambient + diffuse cos) + specular cos^shininess` (clamped,
/// times 255, rounded) from the documented Blinn-Phong model; misses are the background.
#[test]
fn blinn_phong_value_at_a_known_normal() {
    let v = volume_f32([9, 9, 9], [0.5, 1.0, 1.0], |x, _, _| x);
    let shading = Shading {
        base: [0.9, 0.5, 0.2],
        ambient: 0.1,
        diffuse: 0.7,
        specular: 0.3,
        shininess: 3.0,
        background: [1, 2, 3, 255],
    };
    let scene = Scene::new(v).unwrap();
    for theta_deg in [0.0f64, 40.0, 75.0] {
        let th = theta_deg.to_radians();
        // On the plane (world x = 0.5 * 2): every ray of the narrow view meets it inside
        // the box, even at 75 degrees.
        let target = [1.0, 4.0, 4.0];
        let eye = [
            target[0] + 30.0 * th.cos(),
            target[1] + 30.0 * th.sin(),
            target[2],
        ];
        let camera = Camera::look_at(
            eye,
            target,
            [0.0, 0.0, 1.0],
            Projection::Orthographic { height: 1.0 },
        )
        .unwrap();
        let cos = th.cos();
        let expect: Vec<u8> = (0..3)
            .map(|k| {
                let c = shading.base[k] * (shading.ambient + shading.diffuse * cos)
                    + shading.specular * cos.powf(shading.shininess);
                (c.clamp(0.0, 1.0) * 255.0).round() as u8
            })
            .collect();
        for m in [Method::DEFAULT, Method::Dda] {
            let p = scene.prepare(m, 2.0).unwrap();
            let f = render(&p, &camera, 16, 16, &shading, &Control::default()).unwrap();
            let mut hit = 0;
            for i in 0..16 * 16 {
                let px = &f.rgba[4 * i..4 * i + 4];
                if f.depth[i].is_finite() {
                    hit += 1;
                    for k in 0..3 {
                        assert!(
                            (px[k] as i32 - expect[k] as i32).abs() <= 1,
                            "{m} theta {theta_deg}: pixel {i} {px:?}, expected {expect:?}"
                        );
                    }
                    assert_eq!(px[3], 255);
                } else {
                    assert_eq!(px, shading.background, "{m} theta {theta_deg}: pixel {i}");
                }
            }
            assert_eq!(hit, 256, "{m} theta {theta_deg}: the plane fills the view");
        }
    }
}

/// 1, 2 and 7 worker threads give the same image, depths and per-pixel work.
#[test]
fn images_do_not_depend_on_the_thread_count() {
    let v = lipvol::generate::blobs_u8([40, 36, 30], 3).unwrap();
    let scene = Scene::new(v).unwrap();
    let g = *scene.grid();
    let camera = Camera::orbit(
        &g,
        30.0,
        25.0,
        Some(90.0),
        Projection::Perspective { fov_deg: 35.0 },
    )
    .unwrap();
    for m in [Method::DEFAULT, Method::Lipschitz, Method::March] {
        let p = scene.prepare(m, 128.0).unwrap();
        let frames: Vec<Frame> = [1, 2, 7]
            .iter()
            .map(|&n| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .unwrap()
                    .install(|| {
                        render(
                            &p,
                            &camera,
                            97,
                            75,
                            &Shading::default(),
                            &Control::default(),
                        )
                        .unwrap()
                    })
            })
            .collect();
        let hits = frames[0].depth.iter().filter(|d| d.is_finite()).count();
        assert!(
            hits > 500 && hits < 97 * 75,
            "{m}: {hits} hit pixels is not a test"
        );
        for f in &frames[1..] {
            assert!(f.rgba == frames[0].rgba, "{m}: colours differ");
            assert!(
                f.depth
                    .iter()
                    .zip(&frames[0].depth)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{m}: depths differ"
            );
            assert!(f.work == frames[0].work, "{m}: work differs");
            assert_eq!(
                format!("{:?}", f.stats.summary()),
                format!("{:?}", frames[0].stats.summary()),
                "{m}: stats differ"
            );
        }
    }
}
