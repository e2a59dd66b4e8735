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
    let rows = random_rows(&scene, &mut rng, 5000);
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
