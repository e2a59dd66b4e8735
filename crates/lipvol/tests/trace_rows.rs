//! Explicit rays read in place (`render::RayRows`, what `lipvol trace` and Python's
//! `Renderer.trace` use) trace to the same bits as the same rows turned into `Ray`s first
//! (`rays_from_rows` + `trace_clipped`, the path they used before), for every method, with
//! and without a clip, for first hits and every crossing, whatever the layout: interleaved
//! `(N, 6)` rows, separate `(N, 3)` arrays, one row broadcast to all (stride 0). The
//! parallel check refuses the same rows with the same words, naming the first bad row of a
//! large batch, wherever the chunks split it.

mod common;

use common::Rng;
use common::*;
use lipvol::clip::Clip;
use lipvol::render::{self, Control, RayRows};
use lipvol::{Method, Scene};

/// `n` rows: random rays through the volume (or near it), their directions scaled by a
/// random factor (rows need not be unit length: normalising is part of what is compared).
fn random_rows(scene: &Scene, rng: &mut Rng, n: usize) -> Vec<[f64; 6]> {
    (0..n)
        .map(|_| {
            let r = random_ray(scene.grid(), rng);
            let s = rng.range(0.01, 100.0);
            [
                r.origin[0],
                r.origin[1],
                r.origin[2],
                s * r.dir[0],
                s * r.dir[1],
                s * r.dir[2],
            ]
        })
        .collect()
}

fn bits(t: &[f64]) -> Vec<u64> {
    t.iter().map(|x| x.to_bits()).collect()
}

/// Traces `rows` both ways (and as `layout`) and compares.
fn same_both_ways(
    scene: &Scene,
    m: Method,
    iso: f64,
    rows: &[[f64; 6]],
    rays: RayRows<'_>,
    clip: &Clip,
) {
    let prepared = scene.prepare_set(m, &[iso], &Default::default()).unwrap();
    let control = Control::default();
    let reference = render::rays_from_rows(rows).unwrap();
    let checked = rays.check().unwrap();
    assert_eq!(checked.len(), rows.len());
    let (want, want_stats) = render::trace_clipped(&prepared, &reference, clip, &control).unwrap();
    let (got, got_stats) = render::trace_rows_clipped(&prepared, &checked, clip, &control).unwrap();
    assert_eq!(bits(&got), bits(&want), "{m}");
    assert_eq!(got_stats, want_stats, "{m}");
    assert!(want.iter().any(|t| t.is_finite()), "{m}: some ray must hit");
    if m.is_exact() {
        let (want, _) =
            render::trace_crossings_clipped(&prepared, &reference, clip, &control).unwrap();
        let (got, _) =
            render::trace_crossings_rows_clipped(&prepared, &checked, clip, &control).unwrap();
        assert_eq!(got.len(), want.len(), "{m}");
        for ((ri, ci), (rj, cj)) in got.iter().zip(&want) {
            assert_eq!(ri, rj, "{m}");
            assert_eq!(ci.t.to_bits(), cj.t.to_bits(), "{m}");
            assert_eq!((ci.iso, ci.direction()), (cj.iso, cj.direction()), "{m}");
        }
    }
}

/// A bumpy ball with per-sample noise (several crossings along many rays).
fn scene(rng: &mut Rng) -> Scene {
    let salt = rng.unit();
    Scene::new(volume_f32([19, 16, 13], [1.0, 1.5, 0.75], |x, y, z| {
        let noise = ((x * 12.9898 + y * 78.233 + z * 37.719 + salt).sin() * 43758.5453).fract();
        ((x - 9.0).powi(2) + (y - 7.0).powi(2) + (z - 6.0).powi(2)).sqrt()
            + 2.0 * (0.7 * x).sin() * (0.5 * y).cos()
            + noise
    }))
    .unwrap()
}

#[test]
fn interleaved_and_separate_rows_trace_as_rays_do() {
    let mut rng = Rng(0x5eed_10b5);
    let scene = scene(&mut rng);
    // More than one chunk of the tracers (4096 first hits, 1024 crossings per chunk).
    let rows = random_rows(&scene, &mut rng, 9000);
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let origins: Vec<f64> = rows.iter().flat_map(|r| [r[0], r[1], r[2]]).collect();
    let directions: Vec<f64> = rows.iter().flat_map(|r| [r[3], r[4], r[5]]).collect();
    let mut clip = Clip::none();
    clip.add_plane([0.3, -1.0, 0.2], 9.0).unwrap();
    for m in Method::ALL.iter().copied() {
        for c in [&Clip::none(), &clip] {
            let interleaved = RayRows::interleaved(&flat).unwrap();
            same_both_ways(&scene, m, 5.0, &rows, interleaved, c);
            let separate = RayRows::new(&origins, 3, &directions, 3, rows.len()).unwrap();
            same_both_ways(&scene, m, 5.0, &rows, separate, c);
        }
    }
}

#[test]
fn one_row_broadcasts_to_every_ray() {
    let mut rng = Rng(77);
    let scene = scene(&mut rng);
    let rows = random_rows(&scene, &mut rng, 20000); // enough to cull the pinhole
    let directions: Vec<f64> = rows.iter().flat_map(|r| [r[3], r[4], r[5]]).collect();
    let origins: Vec<f64> = rows.iter().flat_map(|r| [r[0], r[1], r[2]]).collect();
    // One origin for all (a pinhole), and one direction for all (a parallel bundle).
    let eye = [30.0, -12.0, 20.0];
    let from_eye: Vec<[f64; 6]> = rows
        .iter()
        .map(|r| {
            [
                eye[0],
                eye[1],
                eye[2],
                9.5 - eye[0] + r[3],
                12.0 - eye[1] + r[4],
                4.5 - eye[2] + r[5],
            ]
        })
        .collect();
    let dirs_from_eye: Vec<f64> = from_eye.iter().flat_map(|r| [r[3], r[4], r[5]]).collect();
    let dir = [-0.4, 0.9, 0.3];
    let parallel: Vec<[f64; 6]> = rows
        .iter()
        .map(|r| [r[0], r[1], r[2], dir[0], dir[1], dir[2]])
        .collect();
    for m in [
        Method::Dda,
        Method::LipschitzPlus,
        Method::MinMax,
        Method::March,
    ] {
        let a = RayRows::new(&eye, 0, &dirs_from_eye, 3, from_eye.len()).unwrap();
        same_both_ways(&scene, m, 5.0, &from_eye, a, &Clip::none());
        let b = RayRows::new(&origins, 3, &dir, 0, parallel.len()).unwrap();
        same_both_ways(&scene, m, 5.0, &parallel, b, &Clip::none());
    }
    // Both broadcast: one ray.
    let one = RayRows::new(&eye, 0, &dir, 0, 1).unwrap().check().unwrap();
    assert_eq!(one.len(), 1);
    assert!(!directions.is_empty());
}

#[test]
fn short_slices_and_partial_rows_are_refused() {
    let v = [0.0; 12];
    assert!(RayRows::new(&v, 3, &v, 3, 4).is_some());
    assert!(RayRows::new(&v, 3, &v, 3, 5).is_none());
    assert!(RayRows::new(&v[..2], 0, &v, 3, 1).is_none());
    assert!(RayRows::new(&v, 0, &v, 0, usize::MAX).is_some()); // broadcast: any count fits
    assert!(RayRows::new(&v, 3, &v, 3, usize::MAX).is_none()); // no overflow
    assert!(RayRows::new(&[], 3, &[], 3, 0).is_some_and(|r| r.is_empty()));
    assert_eq!(RayRows::interleaved(&v).map(|r| r.len()), Some(2));
    assert!(RayRows::interleaved(&v[..7]).is_none());
    assert_eq!(RayRows::interleaved(&[]).map(|r| r.len()), Some(0));
}

/// The parallel check reports what the sequential one does: the first bad row.
#[test]
fn the_first_bad_row_is_named() {
    let good = [1.0, 2.0, 3.0, 0.5, -0.25, 2.0];
    let n = 100_003;
    let message = |rows: &[[f64; 6]]| {
        let flat: Vec<f64> = rows.iter().flatten().copied().collect();
        let got = RayRows::interleaved(&flat)
            .unwrap()
            .check()
            .err()
            .map(|e| e.to_string());
        let want = render::rays_from_rows(rows).err().map(|e| e.to_string());
        assert_eq!(got, want);
        got
    };
    let mut rows = vec![good; n];
    assert_eq!(message(&rows), None);
    rows[17] = [0.0, 0.0, 0.0, 1e-160, 0.0, 0.0]; // |d|^2 = 1e-320, subnormal but > 0
    rows[18] = [0.0, 0.0, 0.0, 1e150, -1e150, 1e150]; // |d|^2 finite
    assert_eq!(message(&rows), None);
    // Alone, at chunk edges, at both ends, and several (the smallest index wins).
    for (bad, at, problem) in [
        (
            [1.0, 2.0, 3.0, 0.0, 0.0, 0.0],
            vec![54321],
            "ray 54321: direction has zero length",
        ),
        (
            [f64::NAN, 2.0, 3.0, 1.0, 0.0, 0.0],
            vec![4095, 4096],
            "ray 4095: origin or direction is not finite",
        ),
        (
            [1.0, 2.0, 3.0, f64::INFINITY, 0.0, 0.0],
            vec![n - 1],
            "not finite",
        ),
        (
            [1.0, 2.0, 3.0, 0.0, 0.0, 0.0],
            vec![99_000, 70_000, 0],
            "ray 0: direction has zero length",
        ),
        (
            [1.0, 2.0, 3.0, 0.0, -0.0, 0.0],
            vec![99_999, 88_888, 77_777, 8193],
            "ray 8193:",
        ),
        // A length that underflows to 0 is zero (as before), one that does not is not.
        (
            [0.0, 0.0, 0.0, 1e-200, 0.0, 1e-170],
            vec![60000],
            "ray 60000: direction has zero length",
        ),
        // An overflowing length is not a finite direction either (as before).
        (
            [0.0, 0.0, 0.0, 1e300, 1e300, 0.0],
            vec![12345],
            "ray 12345: direction has zero length",
        ),
    ] {
        let mut rows = rows.clone();
        for &i in &at {
            rows[i] = bad;
        }
        let m = message(&rows).unwrap();
        assert!(m.contains(problem), "{m}");
    }
    // A broadcast row that is bad is ray 0's.
    let d: Vec<f64> = (0..30).map(|i| i as f64 + 1.0).collect();
    let e = RayRows::new(&[0.0, 0.0, 0.0], 0, &d, 3, 10)
        .unwrap()
        .check();
    assert!(e.is_ok());
    let e = RayRows::new(&d, 3, &[0.0; 3], 0, 10)
        .unwrap()
        .check()
        .err()
        .unwrap();
    assert!(
        e.to_string().contains("ray 0: direction has zero length"),
        "{e}"
    );
    rows.clear();
    assert_eq!(message(&rows), None);
}

// --- Culling of rays that share an origin (`render.rs`, `PinholeSpans`) -----------------

/// Gaussian blobs on a sheared-spacing grid: a sparse surface, so that culling removes
/// rays (the comparisons below would prove nothing otherwise).
fn blobs(dims: [usize; 3], rng: &mut Rng, n: usize) -> Scene {
    let centres: Vec<([f64; 3], f64)> = (0..n)
        .map(|_| {
            (
                std::array::from_fn(|a| rng.range(0.0, (dims[a] - 1) as f64)),
                rng.range(1.0, 4.0),
            )
        })
        .collect();
    Scene::new(lipvol::AnyVolume::from_fn_f32(
        grid(dims, [1.0, 0.8, 1.3]),
        |i, j, k| {
            let p = [i as f64, j as f64, k as f64];
            centres
                .iter()
                .map(|(c, r)| {
                    let d2: f64 = (0..3).map(|a| (p[a] - c[a]).powi(2)).sum();
                    100.0 * (-d2 / (r * r)).exp()
                })
                .fold(0.0, f64::max) as f32
        },
    ))
    .unwrap()
}

/// Traces `rows` (one origin for all) culled and not: the same bits (first hits and every
/// crossing of `isos`), for every exact method; returns the rays culled (by the default
/// method) and whether some ray hit.
fn culled_same(scene: &Scene, isos: &[f64], rows: &[[f64; 6]], clip: &Clip) -> (u64, bool) {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let rays = RayRows::interleaved(&flat).unwrap().check().unwrap();
    let plain = Control::default();
    let off = Control {
        no_culling: true,
        ..Control::default()
    };
    let mut culled = 0;
    let mut hit = false;
    for m in Method::ALL.iter().copied().filter(|m| m.is_exact()) {
        let p = scene.prepare_set(m, isos, &Default::default()).unwrap();
        let (want, want_s) = render::trace_rows_clipped(&p, &rays, clip, &off).unwrap();
        let (got, got_s) = render::trace_rows_clipped(&p, &rays, clip, &plain).unwrap();
        assert_eq!(bits(&got), bits(&want), "{m}");
        assert_eq!(want_s.culled_rays, 0);
        assert_eq!(
            (got_s.rays, got_s.hit_rays),
            (want_s.rays, want_s.hit_rays),
            "{m}"
        );
        let (want, _) = render::trace_crossings_rows_clipped(&p, &rays, clip, &off).unwrap();
        let (got, got_cs) = render::trace_crossings_rows_clipped(&p, &rays, clip, &plain).unwrap();
        assert_eq!(got_cs.culled_rays, got_s.culled_rays, "{m}");
        assert_eq!(got.len(), want.len(), "{m}");
        for ((ri, ci), (rj, cj)) in got.iter().zip(&want) {
            assert_eq!(
                (ri, ci.t.to_bits(), ci.iso),
                (rj, cj.t.to_bits(), cj.iso),
                "{m}"
            );
        }
        if m == Method::LipschitzPlus {
            culled = got_s.culled_rays;
        }
        hit |= want.iter().any(|_| true);
    }
    (culled, hit)
}

fn camera_rows(cam: &lipvol::Camera, w: usize, h: usize) -> Vec<[f64; 6]> {
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let r = cam.ray(x, y, w, h);
            [
                r.origin[0],
                r.origin[1],
                r.origin[2],
                r.dir[0],
                r.dir[1],
                r.dir[2],
            ]
        })
        .collect()
}

#[test]
fn a_cameras_rays_are_culled_and_trace_to_the_same_bits_and_the_render_depth() {
    use lipvol::{Camera, Projection};
    let mut rng = Rng(0xc011_10b5);
    let (w, h) = (160, 128); // 20480 rays: above TRACE_CULL_MIN_RAYS
    assert!(w * h >= render::TRACE_CULL_MIN_RAYS);
    for v in 0..3 {
        let scene = blobs([24, 21, 17], &mut rng, 2 + v);
        let g = *scene.grid();
        let fov = Projection::Perspective { fov_deg: 40.0 };
        let cams = [
            Camera::orbit(
                &g,
                rng.range(-180.0, 180.0),
                rng.range(-80.0, 80.0),
                None,
                fov,
            )
            .unwrap(),
            Camera::orbit(
                &g,
                30.0,
                20.0,
                Some(60.0),
                Projection::Perspective { fov_deg: 90.0 },
            )
            .unwrap(),
            // Inside the volume, looking across it.
            Camera::look_at([3.0, 4.0, 5.0], [20.0, 14.0, 12.0], [0.0, 0.0, 1.0], fov).unwrap(),
        ];
        for (c, cam) in cams.iter().enumerate() {
            let rows = camera_rows(cam, w, h);
            let (culled, hit) = culled_same(&scene, &[50.0], &rows, &Clip::none());
            assert!(hit);
            // The render's depth, pixel for pixel (the render culls per 4 x 4 tile).
            let p = scene.prepare(Method::LipschitzPlus, 50.0).unwrap();
            let frame =
                render::render(&p, cam, w, h, &Default::default(), &Control::default()).unwrap();
            let flat: Vec<f64> = rows.iter().flatten().copied().collect();
            let rays = RayRows::interleaved(&flat).unwrap().check().unwrap();
            let (t, _) =
                render::trace_rows_clipped(&p, &rays, &Clip::none(), &Control::default()).unwrap();
            let depth: Vec<u32> = t.iter().map(|&x| (x as f32).to_bits()).collect();
            let want: Vec<u32> = frame.depth.iter().map(|x| x.to_bits()).collect();
            assert_eq!(depth, want);
            // (Measured: 12-14 k and 19.5 k of the 20480 rays for the outside cameras; 0-4 k
            // for the one inside, whose nearby boxes cover every tile.)
            if c < 2 {
                assert!(culled > 0, "nothing culled: the comparison proves nothing");
            }
        }
        // Several iso-values, and a clip plane.
        let rows = camera_rows(&cams[0], w, h);
        let mut clip = Clip::none();
        clip.add_plane([0.2, 1.0, -0.3], 9.0).unwrap();
        let (culled, _) = culled_same(&scene, &[20.0, 50.0, 80.0], &rows, &clip);
        assert!(v > 0 || culled > 0);
    }
}

#[test]
fn one_origin_rays_in_any_order_are_culled_exactly_and_others_are_not_culled() {
    let mut rng = Rng(99);
    let scene = blobs([20, 22, 18], &mut rng, 3);
    let n = 20000;
    // Random directions within 50 degrees of a view from outside, in random order (no
    // image order: each ray finds its own tile).
    let eye: [f64; 3] = [-25.0, 8.0, 30.0];
    let centre: [f64; 3] = [10.0, 9.0, 11.0];
    let view = [centre[0] - eye[0], centre[1] - eye[1], centre[2] - eye[2]];
    let rows: Vec<[f64; 6]> = (0..n)
        .map(|_| {
            let s = 0.35 * (view[0] * view[0] + view[1] * view[1] + view[2] * view[2]).sqrt();
            let d: [f64; 3] = std::array::from_fn(|a| view[a] + rng.range(-s, s));
            [eye[0], eye[1], eye[2], d[0], d[1], d[2]]
        })
        .collect();
    let (culled, hit) = culled_same(&scene, &[50.0], &rows, &Clip::none());
    assert!(culled > 0 && hit);
    // A wider spread than 60 degrees from the mean: traced whole (and the same).
    let mut wide = rows.clone();
    wide[7][3..].copy_from_slice(&[-view[0], view[1], -view[2]]);
    assert_eq!(culled_same(&scene, &[50.0], &wide, &Clip::none()).0, 0);
    // One ray from elsewhere: not one origin, traced whole.
    let mut other = rows.clone();
    other[n - 1][0] += 1e-9;
    assert_eq!(culled_same(&scene, &[50.0], &other, &Clip::none()).0, 0);
    // Too few rays to be worth culling.
    assert_eq!(
        culled_same(&scene, &[50.0], &rows[..1000], &Clip::none()).0,
        0
    );
}

// --- Culling of rays that share a direction (`render.rs`, a parallel `PinholeSpans`) ----

#[test]
fn an_orthographic_cameras_rays_are_culled_and_trace_to_the_same_bits_and_the_render_depth() {
    use lipvol::{Camera, Projection};
    let mut rng = Rng(0x000a_74c0);
    let (w, h) = (160, 128); // 20480 rays: above TRACE_CULL_MIN_RAYS
    for v in 0..3 {
        let scene = blobs([24, 21, 17], &mut rng, 2 + v);
        let g = *scene.grid();
        let framing = Camera::framing_height(&g);
        let cams = [
            Camera::orbit(
                &g,
                rng.range(-180.0, 180.0),
                rng.range(-80.0, 80.0),
                None,
                Projection::Orthographic { height: framing },
            )
            .unwrap(),
            // A close-up, its image plane through the volume.
            Camera::look_at(
                [12.0, 10.0, 11.0],
                [30.0, 14.0, 5.0],
                [0.0, 0.0, 1.0],
                Projection::Orthographic {
                    height: 0.5 * framing,
                },
            )
            .unwrap(),
        ];
        for cam in &cams {
            let rows = camera_rows(cam, w, h);
            let (culled, hit) = culled_same(&scene, &[50.0], &rows, &Clip::none());
            assert!(hit);
            assert!(culled > 0, "nothing culled: the comparison proves nothing");
            let p = scene.prepare(Method::LipschitzPlus, 50.0).unwrap();
            let frame =
                render::render(&p, cam, w, h, &Default::default(), &Control::default()).unwrap();
            let flat: Vec<f64> = rows.iter().flatten().copied().collect();
            let rays = RayRows::interleaved(&flat).unwrap().check().unwrap();
            let (t, _) =
                render::trace_rows_clipped(&p, &rays, &Clip::none(), &Control::default()).unwrap();
            let depth: Vec<u32> = t.iter().map(|&x| (x as f32).to_bits()).collect();
            let want: Vec<u32> = frame.depth.iter().map(|x| x.to_bits()).collect();
            assert_eq!(depth, want);
        }
        let rows = camera_rows(&cams[0], w, h);
        let mut clip = Clip::none();
        clip.add_plane([0.2, 1.0, -0.3], 9.0).unwrap();
        culled_same(&scene, &[20.0, 50.0, 80.0], &rows, &clip);
    }
}

#[test]
fn one_direction_rays_from_anywhere_are_culled_exactly_and_others_are_not_culled() {
    let mut rng = Rng(1234);
    let scene = blobs([20, 22, 18], &mut rng, 3);
    let n = 20000;
    // Origins scattered in and around the volume (not on one plane), in random order, one
    // direction row for all, not of unit length.
    let d: [f64; 3] = [0.7, -0.3, 0.45];
    let rows: Vec<[f64; 6]> = (0..n)
        .map(|_| {
            let o: [f64; 3] = [
                rng.range(-40.0, 10.0),
                rng.range(-5.0, 30.0),
                rng.range(-8.0, 25.0),
            ];
            [o[0], o[1], o[2], 3.0 * d[0], 3.0 * d[1], 3.0 * d[2]]
        })
        .collect();
    let (culled, hit) = culled_same(&scene, &[50.0], &rows, &Clip::none());
    assert!(culled > 0 && hit);
    // One ray of another direction: not a parallel bundle, traced whole (and the same).
    let mut other = rows.clone();
    other[n / 2][5] += 1e-12;
    assert_eq!(culled_same(&scene, &[50.0], &other, &Clip::none()).0, 0);
    // Too few rays to be worth culling.
    assert_eq!(
        culled_same(&scene, &[50.0], &rows[..1000], &Clip::none()).0,
        0
    );
}
