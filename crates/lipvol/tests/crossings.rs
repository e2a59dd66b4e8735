//! The crossings query: every exact method delivers `dda`'s crossings, crossing for
//! crossing (random volumes, iso sets of 1-4 values, segments starting in cells, on faces
//! and on surfaces); `dda`'s crossings agree with an independent sampler that uses only
//! `Field::value`; a ray restarted at a crossing finds exactly the crossings after it; the
//! first hit is the query's first crossing.

mod common;

use common::Rng;
use common::*;
use lipvol::crossing::{AllCrossings, AnyHit, Crossing, FirstHit, OnSurface, Segment};
use lipvol::field::Field;
use lipvol::method::MethodOptions;
use lipvol::ray::{IndexRay, Ray};
use lipvol::stats::RayLog;
use lipvol::{AnyVolume, Method, Prepared, Scene, with_volume};
use proptest::prelude::*;

fn exact_methods() -> impl Iterator<Item = Method> {
    Method::ALL.iter().copied().filter(|m| m.is_exact())
}

fn all(p: &Prepared<'_>, r: &IndexRay, seg: &Segment) -> Vec<Crossing> {
    let mut sink = AllCrossings::default();
    p.crossings(r, seg, &mut sink, &mut RayLog::new()).unwrap();
    sink.crossings
}

/// A random volume: u8 noise (iso-values often equal samples, crossings on faces and
/// corners) or a smooth f32 field with anisotropic spacing.
fn volume(seed: u64, dims: [usize; 3], smooth: bool) -> AnyVolume {
    let mut rng = Rng(seed | 1);
    if smooth {
        let (a, b, c) = (
            rng.range(0.2, 1.1),
            rng.range(0.2, 1.1),
            rng.range(0.2, 1.1),
        );
        let g = grid(dims, [rng.range(0.5, 2.0), rng.range(0.5, 2.0), 1.0]);
        AnyVolume::from_fn_f32(g, move |i, j, k| {
            let (x, y, z) = (i as f64, j as f64, k as f64);
            ((a * x).sin() * (b * y).cos() + (c * z).sin() * 0.7 + 0.05 * x) as f32
        })
    } else {
        noise_u8(dims, &mut rng)
    }
}

fn isos(seed: u64, n: usize, smooth: bool) -> Vec<f64> {
    let mut rng = Rng(seed | 1);
    let mut v: Vec<f64> = Vec::new();
    while v.len() < n {
        let x = if smooth {
            rng.range(-1.2, 1.4)
        } else if rng.unit() < 0.5 {
            // A sample value: crossings exactly at lattice points and on faces.
            rng.below(256) as f64
        } else {
            rng.range(0.0, 255.0)
        };
        if !v.contains(&x) {
            v.push(x);
        }
    }
    v
}

/// Segments of `r` to query: the whole ray, from inside a cell, from a cell face, and
/// from each crossing of the whole ray (on the surface, continuing on its side).
fn segments(r: &IndexRay, whole: &[Crossing], rng: &mut Rng) -> Vec<Segment> {
    let mut out = vec![Segment::WHOLE];
    let len = r.t_max - r.t_min;
    out.push(Segment::new(r.t_min + rng.unit() * len, f64::INFINITY));
    out.push(Segment::new(
        r.t_min + rng.unit() * len,
        r.t_min + rng.unit() * len,
    ));
    // On a face: where the ray meets an integer plane along a moving axis.
    for a in 0..3 {
        if r.d[a] != 0.0 {
            let p0 = r.at(r.t_min)[a];
            let p1 = r.at(r.t_max)[a];
            let (lo, hi) = (p0.min(p1).ceil(), p0.max(p1).floor());
            if lo <= hi {
                let plane = lo + (rng.below((hi - lo) as usize + 1)) as f64;
                out.push(Segment::new((plane - r.o[a]) * r.inv_d[a], f64::INFINITY));
            }
        }
    }
    for c in whole {
        out.push(Segment::after(c));
    }
    out
}

fn check_methods_agree(seed: u64, dims: [usize; 3], smooth: bool, n_isos: usize) {
    let scene = Scene::new(volume(seed, dims, smooth)).unwrap();
    let set = isos(seed.wrapping_mul(31), n_isos, smooth);
    let opts = MethodOptions::default();
    let dda = scene.prepare_set(Method::Dda, &set, &opts).unwrap();
    let others: Vec<Prepared<'_>> = exact_methods()
        .map(|m| scene.prepare_set(m, &set, &opts).unwrap())
        .collect();
    let mut rng = Rng(seed ^ 0x9e37_79b9);
    let g = *scene.grid();
    let mut rays: Vec<Ray> = (0..24).map(|_| random_ray(&g, &mut rng)).collect();
    rays.extend(inside_rays(&g, &mut rng, 6));
    for ray in &rays {
        let Some(r) = IndexRay::new(&g, ray) else {
            continue;
        };
        let whole = all(&dda, &r, &Segment::WHOLE);
        for seg in segments(&r, &whole, &mut rng) {
            let want = all(&dda, &r, &seg);
            for p in &others {
                let got = all(p, &r, &seg);
                assert_eq!(
                    got, want,
                    "method {} isos {set:?} ray {ray:?} segment {seg:?}",
                    p.method
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn exact_methods_equal_dda_crossing_for_crossing(
        seed in any::<u64>(),
        dims in (2usize..11, 2usize..11, 2usize..11),
        smooth in any::<bool>(),
        n_isos in 1usize..5,
    ) {
        check_methods_agree(seed, [dims.0, dims.1, dims.2], smooth, n_isos);
    }
}

/// Larger volumes, so the octree methods skip whole nodes of several levels.
#[test]
fn exact_methods_equal_dda_on_larger_volumes() {
    for (seed, smooth) in [(3u64, true), (4, false), (5, true)] {
        check_methods_agree(seed, [37, 29, 33], smooth, 1 + (seed as usize % 4));
    }
}

/// Sign changes of `f - T_i` between fine samples of the clipped ray, `(t_a, t_b, i,
/// rising)`: only `Field::value`, nothing of cells or cubics.
fn sampled_changes<T: lipvol::Voxel>(
    field: &Field<'_, T>,
    r: &IndexRay,
    set: &[f64],
    per_cell: f64,
) -> Vec<(f64, f64, usize, bool)> {
    let n = ((r.t_max - r.t_min) * r.cells_per_t * per_cell)
        .ceil()
        .max(1.0) as usize;
    let t_at = |k: usize| {
        if k == n {
            r.t_max
        } else {
            r.t_min + (r.t_max - r.t_min) * k as f64 / n as f64
        }
    };
    let mut out = Vec::new();
    let mut prev = field.value(r.at(t_at(0)));
    for k in 1..=n {
        let v = field.value(r.at(t_at(k)));
        for (i, &iso) in set.iter().enumerate() {
            if (prev - iso) * (v - iso) < 0.0 {
                out.push((t_at(k - 1), t_at(k), i, v > iso));
            }
        }
        prev = v;
    }
    out
}

/// On smooth fields with iso-values no sample equals, every sign change the sampler sees
/// is one of `dda`'s crossings (same iso-value, same direction, inside the sampled
/// interval), each value's crossings alternate in direction, and `dda` finds no crossing
/// the sampler cannot account for except in close pairs (a crossing out and back between
/// two samples).
#[test]
fn dda_crossings_agree_with_sampling() {
    let mut checked = 0;
    for seed in 0..12u64 {
        let dims = [9 + seed as usize % 5, 8, 11];
        let vol = volume(seed + 100, dims, true);
        let scene = Scene::new(vol).unwrap();
        let set = {
            let mut s = isos(seed + 7, 1 + seed as usize % 4, true);
            s.sort_by(f64::total_cmp);
            s
        };
        let dda = scene
            .prepare_set(Method::Dda, &set, &MethodOptions::default())
            .unwrap();
        let g = *scene.grid();
        let mut rng = Rng(seed + 55);
        for _ in 0..60 {
            let ray = random_ray(&g, &mut rng);
            let Some(r) = IndexRay::new(&g, &ray) else {
                continue;
            };
            let got = all(&dda, &r, &Segment::WHOLE);
            let seen =
                with_volume!(scene.volume(), v => sampled_changes(&Field::new(v), &r, &set, 64.0));
            let tol = 1e-9 / r.cells_per_t;
            for &(a, b, i, rising) in &seen {
                assert!(
                    got.iter().any(|c| c.iso == i
                        && c.rising == rising
                        && c.t >= a - tol
                        && c.t <= b + tol),
                    "sampled change ({a}, {b}) of iso {i} rising {rising} not found in {got:?}"
                );
                checked += 1;
            }
            for i in 0..set.len() {
                let dirs: Vec<bool> = got
                    .iter()
                    .filter(|c| c.iso == i)
                    .map(|c| c.rising)
                    .collect();
                assert!(dirs.windows(2).all(|w| w[0] != w[1]), "iso {i}: {dirs:?}");
                let found = dirs.len();
                let sampled = seen.iter().filter(|s| s.2 == i).count();
                assert!(
                    found >= sampled && (found - sampled).is_multiple_of(2),
                    "iso {i}: {found} vs {sampled}"
                );
            }
            assert!(got.windows(2).all(|w| w[0].t <= w[1].t), "{got:?}");
        }
    }
    assert!(checked > 300, "only {checked} sampled crossings checked");
}

/// A ray restarted at its k-th crossing (on that surface, on the side it entered) finds
/// the crossings after it, and never the crossing itself.
#[test]
fn restarting_at_a_crossing_finds_the_rest() {
    let mut restarts = 0;
    for seed in 0..10u64 {
        let smooth = seed % 2 == 0;
        let scene = Scene::new(volume(seed + 300, [12, 10, 9], smooth)).unwrap();
        let set = isos(seed + 11, 1 + seed as usize % 3, smooth);
        let p = scene
            .prepare_set(Method::LipschitzPlus, &set, &MethodOptions::default())
            .unwrap();
        let g = *scene.grid();
        let mut rng = Rng(seed + 99);
        for _ in 0..60 {
            let ray = random_ray(&g, &mut rng);
            let Some(r) = IndexRay::new(&g, &ray) else {
                continue;
            };
            let whole = all(&p, &r, &Segment::WHOLE);
            for (k, c) in whole.iter().enumerate() {
                let rest = all(&p, &r, &Segment::after(c));
                let want = &whole[k + 1..];
                let same = rest.len() == want.len()
                    && rest.iter().zip(want).all(|(a, b)| {
                        a.iso == b.iso
                            && a.rising == b.rising
                            && (a.t - b.t).abs() * r.cells_per_t < 1e-9
                    });
                assert!(same, "restart after {c:?}: {rest:?}, want {want:?}");
                restarts += 1;
            }
        }
    }
    assert!(restarts > 200, "only {restarts} restarts");
}

/// A ray leaving a hit in a new direction (a shadow ray) with the side found from the
/// field does not report its own start: on a sphere's distance field, a ray leaving the
/// surface outwards meets nothing, and one leaving inwards meets the far side at the
/// chord length.
#[test]
fn rays_leaving_a_sphere_do_not_report_their_start() {
    let n = 40usize;
    let c = (n - 1) as f64 / 2.0;
    let radius = 12.0;
    let vol = volume_f32([n; 3], [1.0; 3], |x, y, z| {
        ((x - c).powi(2) + (y - c).powi(2) + (z - c).powi(2)).sqrt()
    });
    let scene = Scene::new(vol).unwrap();
    let g = *scene.grid();
    let mut rng = Rng(5);
    let (mut outward, mut inward) = (0, 0);
    for m in exact_methods() {
        let p = scene.prepare(m, radius).unwrap();
        for _ in 0..200 {
            let ray = random_ray(&g, &mut rng);
            let Some(r) = IndexRay::new(&g, &ray) else {
                continue;
            };
            let mut first = FirstHit::default();
            p.crossings(&r, &Segment::WHOLE, &mut first, &mut RayLog::new())
                .unwrap();
            let Some(hit) = first.hit else { continue };
            let x = ray.at(hit.t);
            let normal: Vec<f64> = (0..3).map(|a| (x[a] - c) / radius).collect();
            // A direction leaving at least 10 degrees off the tangent plane.
            let mut d: [f64; 3] = std::array::from_fn(|_| rng.range(-1.0, 1.0));
            let len = d.iter().map(|v| v * v).sum::<f64>().sqrt();
            d.iter_mut().for_each(|v| *v /= len);
            let cos: f64 = (0..3).map(|a| d[a] * normal[a]).sum();
            if cos.abs() < 0.18 {
                continue;
            }
            let out = Ray::new(x, d).unwrap();
            let Some(ro) = IndexRay::new(&g, &out) else {
                continue;
            };
            let got = all(&p, &ro, &Segment::leaving(0, f64::INFINITY));
            if cos > 0.0 {
                assert!(got.is_empty(), "{m}: outward ray from {x:?} met {got:?}");
                outward += 1;
            } else {
                inward += 1;
                // The chord through the sphere: 2 r |cos|; the sampled sphere is within
                // ~0.05 cells of the true one at this radius.
                let chord = 2.0 * radius * cos.abs();
                assert_eq!(got.len(), 1, "{m}: inward ray from {x:?}: {got:?}");
                assert!(
                    (got[0].t - chord).abs() < 0.1,
                    "{m}: {} vs {chord}",
                    got[0].t
                );
                assert!(got[0].rising, "{m}: leaving the inside is rising");
                // Shadow-ray form: any crossing before the chord's end.
                let mut any = AnyHit::default();
                let seg = Segment {
                    t0: 0.0,
                    t1: chord * 0.9,
                    on_surface: Some(OnSurface { iso: 0, side: None }),
                };
                p.crossings(&ro, &seg, &mut any, &mut RayLog::new())
                    .unwrap();
                assert!(!any.hit, "{m}: nothing before 0.9 of the chord");
            }
        }
    }
    assert!(
        outward > 100 && inward > 100,
        "{outward} outward, {inward} inward rays"
    );
}

/// The render's first hit is the query's first crossing, for every method, and the
/// sampling methods refuse the query.
#[test]
fn first_hit_is_the_first_crossing_and_sampling_methods_refuse() {
    let scene = Scene::new(volume(42, [15, 12, 10], true)).unwrap();
    let g = *scene.grid();
    let mut rng = Rng(8);
    let rays: Vec<Ray> = (0..300).map(|_| random_ray(&g, &mut rng)).collect();
    for m in Method::ALL.iter().copied() {
        let p = scene.prepare(m, 0.3).unwrap();
        for ray in &rays {
            let Some(r) = IndexRay::new(&g, ray) else {
                continue;
            };
            let mut first = FirstHit::default();
            let res = p.crossings(&r, &Segment::WHOLE, &mut first, &mut RayLog::new());
            if m.is_exact() {
                res.unwrap();
                let hit = p.first_hit(&r, &mut RayLog::new());
                assert_eq!(hit, first.hit.map(|c| c.t), "{m}");
                assert_eq!(hit, all(&p, &r, &Segment::WHOLE).first().map(|c| c.t));
            } else {
                let e = res.unwrap_err().to_string();
                assert!(e.contains("use an exact method"), "{e}");
            }
        }
    }
    let e = scene
        .prepare_set(Method::March, &[0.1, 0.2], &MethodOptions::default())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("one iso-value at a time"), "{e}");
    for bad in [&[][..], &[1.0, 1.0][..], &[f64::NAN][..]] {
        assert!(
            scene
                .prepare_set(Method::Dda, bad, &MethodOptions::default())
                .is_err()
        );
    }
}
