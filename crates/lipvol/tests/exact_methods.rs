//! The comparison methods of issue 3: `minmax`, `levoy` and `distance` find exactly `dda`'s
//! hits; `march` and `macrocell` (inexact by design) agree on almost every ray of a smooth
//! surface and demonstrably miss thin features; the per-threshold structures match brute
//! force; options and caching behave as documented.

mod common;

use common::oracle;
use common::*;
use lipvol::field::Field;
use lipvol::method::MethodOptions;
use lipvol::ray::{IndexRay, Ray};
use lipvol::stats::RayLog;
use lipvol::traversal::distance::Distance;
use lipvol::traversal::levoy::Levoy;
use lipvol::{AnyVolume, Grid, Method, Scene, with_volume};

/// Tolerance on hit distances, in cells of index-space distance.
const TOL_CELLS: f64 = 1e-6;

/// The exact methods added here.
const EXACT: [Method; 3] = [Method::MinMax, Method::Levoy, Method::Distance];

struct Traced {
    hits: Vec<Option<f64>>,
    samples: u64,
}

fn trace(scene: &Scene, method: Method, iso: f64, options: &MethodOptions, rays: &[Ray]) -> Traced {
    let p = scene.prepare_with(method, iso, options).unwrap();
    let mut samples = 0;
    let hits = rays
        .iter()
        .map(|r| {
            let ir = IndexRay::new(scene.grid(), r)?;
            let mut log = RayLog::new();
            let h = p.first_hit(&ir, &mut log);
            samples += log.samples as u64;
            if let Some(t) = h {
                assert!(
                    t >= ir.t_min && t <= ir.t_max,
                    "{method}: hit {t} outside [{}, {}]",
                    ir.t_min,
                    ir.t_max
                );
            }
            h
        })
        .collect();
    Traced { hits, samples }
}

fn scale(g: &Grid, r: &Ray) -> f64 {
    IndexRay::new(g, r).map(|x| x.cells_per_t).unwrap_or(1.0)
}

/// Asserts that every method in [`EXACT`] finds `dda`'s hits; returns the number of hits.
fn same_as_dda(name: &str, volume: AnyVolume, isos: &[f64], rays: &[Ray]) -> usize {
    let scene = Scene::new(volume).unwrap();
    let g = *scene.grid();
    let opts = MethodOptions::default();
    let mut hit_count = 0;
    for &iso in isos {
        let reference = trace(&scene, Method::Dda, iso, &opts, rays);
        hit_count += reference.hits.iter().filter(|h| h.is_some()).count();
        for m in EXACT {
            let got = trace(&scene, m, iso, &opts, rays);
            for (i, (a, b)) in reference.hits.iter().zip(&got.hits).enumerate() {
                match (a, b) {
                    (None, None) => {}
                    (Some(x), Some(y)) if ((x - y) * scale(&g, &rays[i])).abs() <= TOL_CELLS => {}
                    _ => panic!(
                        "{name}: {m} iso {iso} ray {i} {:?}: dda {a:?} vs {b:?}",
                        rays[i]
                    ),
                }
            }
        }
    }
    hit_count
}

/// Hit counts of `dda` and the oracle agree up to the rare touches (a ray meeting the
/// iso-value at one lattice point only) that rounding decides; `hard_rays.rs` checks those
/// ray by ray.
fn close_counts(got: usize, expect: usize) -> bool {
    got.abs_diff(expect) <= 2 + expect / 20
}

/// Random rays (from outside and inside, some axis-parallel), rays starting inside, and
/// rays along faces and edges.
fn ray_set(g: &Grid, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = Rng(seed);
    let mut rays: Vec<Ray> = (0..n).map(|_| random_ray(g, &mut rng)).collect();
    rays.extend(inside_rays(g, &mut rng, n / 4));
    rays.extend(face_and_edge_rays(g));
    rays
}

#[test]
fn spheres_match_dda() {
    // Powers of two and not; the sphere's centre is a sample only for odd n.
    for (n, seed) in [(8usize, 1u64), (17, 2), (33, 3), (40, 4)] {
        let v = lipvol::generate::sphere(n).unwrap();
        let r = (n as f64 - 1.0) / 2.0;
        let rays = ray_set(v.grid(), 400, seed);
        let isos = [0.25 * r * r, 0.8 * r * r, r * r, 0.0, 3.0 * r * r, 2.0];
        assert!(same_as_dda("sphere", v, &isos, &rays) > 300);
    }
}

#[test]
fn smooth_anisotropic_fields_match_dda() {
    let v = volume_f32([23, 17, 11], [0.7, 1.3, 2.1], |x, y, z| {
        (0.31 * x).sin() * (0.23 * y).cos() + 0.5 * (0.4 * z + 0.2 * x).sin()
    });
    let rays = ray_set(v.grid(), 600, 7);
    assert!(same_as_dda("smooth", v, &[0.0, 0.3, -0.4, 0.9], &rays) > 300);
    let v = volume_f32([37, 5, 19], [2.0, 0.25, 1.0], |x, y, z| {
        (0.2 * x + 0.9 * y).cos() + 0.1 * z
    });
    let rays = ray_set(v.grid(), 500, 8);
    assert!(same_as_dda("smooth-2", v, &[0.5, 1.0, 1.7], &rays) > 200);
}

#[test]
fn noise_matches_dda() {
    let mut rng = Rng(99);
    let noise = noise_u8([13, 9, 20], &mut rng);
    let rays = ray_set(noise.grid(), 500, 11);
    // Integer thresholds equal sample values (flat contacts); 0 and 255 are the extremes.
    assert!(
        same_as_dda(
            "noise",
            noise,
            &[127.5, 200.0, 3.0, 255.0, 0.0, 128.0],
            &rays
        ) > 500
    );
}

#[test]
fn sparse_masks_match_dda() {
    // Thin features (single voxels) and large empty regions where the distance map leaps.
    let mut rng = Rng(5);
    for (dims, density, seed) in [
        ([19, 21, 14], 0.03, 12u64),
        ([40, 33, 29], 0.002, 13),
        ([9, 50, 7], 0.01, 14),
    ] {
        let mask = mask_u8(dims, &mut rng, density);
        let rays = ray_set(mask.grid(), 800, seed);
        assert!(same_as_dda("mask", mask, &[127.5, 1.0, 255.0, 0.0], &rays) > 50);
    }
}

#[test]
fn long_empty_runs_cap_the_distance_map() {
    // A blob at the far end of a 300-cell row: distances exceed the 255 cap.
    let v = volume_f32([301, 9, 8], [1.0; 3], |x, y, z| {
        let (dx, dy, dz) = (x - 296.0, y - 4.0, z - 3.5);
        (dx * dx + dy * dy + dz * dz).sqrt()
    });
    let g = *v.grid();
    let mut rays = ray_set(&g, 300, 21);
    for y in [3.7, 4.0, 4.2] {
        for z in [3.0, 3.5, 4.1] {
            rays.push(Ray::new([-5.0, y, z], [1.0, 0.0, 0.0]).unwrap());
            rays.push(Ray::new([-5.0, y, z], [1.0, 0.001, -0.002]).unwrap());
        }
    }
    assert!(same_as_dda("long", v.clone(), &[2.0, 3.0], &rays) > 20);
    with_volume!(&v, vol => {
        let d = Distance::new(Field::new(vol), 2.0);
        assert_eq!(d.map().get([0, 4, 3]), 255);
        assert_eq!(d.map().get([100, 4, 3]), 194);
    });
}

#[test]
fn constant_volumes_and_thresholds_outside_the_range() {
    let v = volume_f32([6, 7, 8], [1.0; 3], |_, _, _| 5.0);
    let rays = ray_set(v.grid(), 200, 5);
    let scene = Scene::new(v.clone()).unwrap();
    let opts = MethodOptions::default();
    for m in EXACT {
        // Equal to the constant: a hit at the entry of every ray that enters the box.
        let h = trace(&scene, m, 5.0, &opts, &rays).hits;
        for (r, x) in rays.iter().zip(&h) {
            // The entry by the test's own clipping, not the `IndexRay` under test.
            match oracle::clip(scene.grid(), r) {
                Some(c) => {
                    let t = x.unwrap_or_else(|| panic!("{m}: missed a ray entering the box"));
                    assert!(
                        ((t - c.t0) * c.cells_per_t).abs() <= 1e-12,
                        "{m}: {t} vs {}",
                        c.t0
                    );
                }
                None => assert_eq!(*x, None, "{m}"),
            }
        }
        for iso in [4.0, 5.1, -1e9, 1e9] {
            assert!(
                trace(&scene, m, iso, &opts, &rays)
                    .hits
                    .iter()
                    .all(|x| x.is_none()),
                "{m} {iso}"
            );
        }
    }
    let entering = rays
        .iter()
        .filter(|r| oracle::clip(scene.grid(), r).is_some())
        .count();
    assert!(entering > 100);
    assert_eq!(
        same_as_dda("constant", v, &[5.0, 4.9, 5.1], &rays),
        entering
    );
}

#[test]
fn data_min_max_and_outside_thresholds() {
    let v = volume_f32([12, 11, 13], [1.0, 1.5, 0.8], |x, y, z| {
        (x - 5.5).powi(2) + (y - 4.0).powi(2) + (z - 6.2).powi(2)
    });
    let (lo, hi) = v.value_range();
    let rays = ray_set(v.grid(), 400, 23);
    let isos = [lo, hi, lo - 1.0, hi + 1.0, 0.5 * (lo + hi)];
    let expect = rays
        .iter()
        .flat_map(|r| isos.map(|iso| oracle::first_hit(&v, r, iso)))
        .filter(|h| h.is_some())
        .count();
    assert!(expect > 200);
    let got = same_as_dda("range", v.clone(), &isos, &rays);
    assert!(close_counts(got, expect), "dda hits {got}, oracle {expect}");
}

#[test]
fn tiny_volumes_match_dda() {
    let mut rng = Rng(31);
    for dims in [[2, 2, 2], [2, 3, 5], [3, 2, 2], [5, 2, 3]] {
        for trial in 0..6 {
            let v = if trial % 2 == 0 {
                noise_u8(dims, &mut rng)
            } else {
                let c: Vec<f64> = (0..4).map(|_| rng.range(-1.0, 1.0)).collect();
                volume_f32(dims, [1.0, 0.6, 1.9], move |x, y, z| {
                    c[0] + c[1] * x + c[2] * y * z + c[3] * x * y * z
                })
            };
            let (lo, hi) = v.value_range();
            let rays = ray_set(v.grid(), 300, 40 + trial as u64);
            let isos = [lo, hi, 0.5 * (lo + hi), lo + 0.1 * (hi - lo), hi + 1.0];
            let expect = rays
                .iter()
                .flat_map(|r| isos.map(|iso| oracle::first_hit(&v, r, iso)))
                .filter(|h| h.is_some())
                .count();
            assert!(expect > 50, "{dims:?}: {expect} hits");
            let got = same_as_dda("tiny", v.clone(), &isos, &rays);
            assert!(
                close_counts(got, expect),
                "{dims:?}: dda hits {got}, oracle {expect}"
            );
        }
    }
}

/// Occupied (corner range contains `iso`) per cell, by brute force.
fn occupied<T: lipvol::Voxel>(f: &Field<'_, T>, iso: f64) -> Vec<bool> {
    let c = f.cell_dims();
    let mut out = Vec::new();
    for z in 0..c[2] {
        for y in 0..c[1] {
            for x in 0..c[0] {
                let v = f.corners([x, y, z]);
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                out.push(lo <= iso && iso <= hi);
            }
        }
    }
    out
}

#[test]
fn occupancy_pyramid_and_distance_map_match_brute_force() {
    let mut rng = Rng(8);
    let cases = [
        mask_u8([11, 6, 9], &mut rng, 0.02),
        noise_u8([5, 8, 4], &mut rng),
        mask_u8([2, 3, 5], &mut rng, 0.3),
    ];
    for v in cases {
        for iso in [127.5, 255.0, 0.0, 300.0] {
            with_volume!(&v, vol => {
                let f = Field::new(vol);
                let cd = f.cell_dims();
                let occ = occupied(&f, iso);
                let at = |i: usize| [i % cd[0], (i / cd[0]) % cd[1], i / (cd[0] * cd[1])];
                let levoy = Levoy::new(f, iso);
                let pyramid = levoy.occupancy();
                assert_eq!(pyramid.levels[0].count(), occ.iter().filter(|&&o| o).count());
                assert_eq!(pyramid.levels.last().unwrap().dims, [1, 1, 1]);
                for (k, level) in pyramid.levels.iter().enumerate() {
                    assert_eq!(level.shift as usize, k);
                    for z in 0..level.dims[2] {
                        for y in 0..level.dims[1] {
                            for x in 0..level.dims[0] {
                                let want = (0..occ.len()).any(|i| {
                                    let c = at(i);
                                    occ[i] && c[0] >> k == x && c[1] >> k == y && c[2] >> k == z
                                });
                                assert_eq!(level.get(x, y, z), want, "level {k} node {x} {y} {z}");
                            }
                        }
                    }
                }
                let dist = Distance::new(f, iso);
                for i in 0..occ.len() {
                    let c = at(i);
                    let want = (0..occ.len())
                        .filter(|&j| occ[j])
                        .map(|j| (0..3).map(|a| c[a].abs_diff(at(j)[a])).max().unwrap())
                        .min()
                        .unwrap_or(255)
                        .min(255);
                    assert_eq!(dist.map().get(c) as usize, want, "cell {c:?} iso {iso}");
                }
            });
        }
    }
}

#[test]
fn skipping_methods_take_fewer_samples_than_dda() {
    // levoy tests only occupied cells, minmax every cell of a node whose range holds T,
    // dda every cell: over many rays the totals are ordered so.
    let mut rng = Rng(17);
    let cases = [
        (mask_u8([30, 28, 26], &mut rng, 0.01), 127.5),
        (noise_u8([20, 18, 16], &mut rng), 250.0),
        (lipvol::generate::sphere(32).unwrap(), 100.0),
    ];
    let opts = MethodOptions::default();
    for (v, iso) in cases {
        let rays = ray_set(v.grid(), 600, 3);
        let scene = Scene::new(v).unwrap();
        let dda = trace(&scene, Method::Dda, iso, &opts, &rays).samples;
        let minmax = trace(&scene, Method::MinMax, iso, &opts, &rays).samples;
        let levoy = trace(&scene, Method::Levoy, iso, &opts, &rays).samples;
        let distance = trace(&scene, Method::Distance, iso, &opts, &rays).samples;
        assert!(
            levoy <= minmax && minmax < dda,
            "levoy {levoy} minmax {minmax} dda {dda}"
        );
        assert!(distance < dda, "distance {distance} dda {dda}");
    }
}

/// How the inexact methods compare with `dda` on `rays`: (rays compared, rays that agree).
/// Also checks that they never report a crossing before `dda`'s first one.
fn agreement(
    scene: &Scene,
    method: Method,
    iso: f64,
    options: &MethodOptions,
    rays: &[Ray],
    tol: f64,
) -> (usize, usize) {
    let g = *scene.grid();
    let reference = trace(scene, Method::Dda, iso, &MethodOptions::default(), rays).hits;
    let got = trace(scene, method, iso, options, rays).hits;
    let mut agree = 0;
    for (i, (a, b)) in reference.iter().zip(&got).enumerate() {
        let s = scale(&g, &rays[i]);
        match (a, b) {
            (None, None) => agree += 1,
            (Some(x), Some(y)) => {
                assert!(
                    (y - x) * s >= -tol,
                    "{method} ray {i}: hit {y} before dda's first {x}"
                );
                if ((x - y) * s).abs() <= tol {
                    agree += 1;
                }
            }
            (Some(_), None) => {}
            (None, Some(y)) => panic!("{method} ray {i}: hit {y} where dda finds none"),
        }
    }
    (reference.len(), agree)
}

#[test]
fn sampling_methods_agree_on_a_smooth_sphere() {
    let v = lipvol::generate::sphere(33).unwrap();
    let mut rng = Rng(61);
    let rays: Vec<Ray> = (0..3000).map(|_| random_ray(v.grid(), &mut rng)).collect();
    let scene = Scene::new(v).unwrap();
    let opts = MethodOptions::default();
    for iso in [64.0, 150.0, 225.0] {
        let (n, ok) = agreement(&scene, Method::March, iso, &opts, &rays, TOL_CELLS);
        assert!(
            ok * 100 >= n * 99,
            "march agrees on {ok} of {n} rays (iso {iso})"
        );
        // Bisection to step / 2^20 plus a secant step: close to the exact root.
        let (n, ok) = agreement(&scene, Method::Macrocell, iso, &opts, &rays, 1e-5);
        assert!(
            ok * 100 >= n * 99,
            "macrocell agrees on {ok} of {n} rays (iso {iso})"
        );
    }
}

#[test]
fn march_misses_thin_features_that_dda_finds() {
    let mut rng = Rng(77);
    let mask = mask_u8([30, 30, 30], &mut rng, 0.01);
    let rays: Vec<Ray> = (0..3000)
        .map(|_| random_ray(mask.grid(), &mut rng))
        .collect();
    let scene = Scene::new(mask).unwrap();
    let coarse = MethodOptions { step: 0.5 };
    let fine = MethodOptions { step: 0.05 };
    let (n, ok_coarse) = agreement(&scene, Method::March, 127.5, &coarse, &rays, TOL_CELLS);
    let (_, ok_fine) = agreement(&scene, Method::March, 127.5, &fine, &rays, TOL_CELLS);
    assert!(
        ok_coarse < n,
        "march at step 0.5 found every thin feature: the comparison shows nothing"
    );
    assert!(
        ok_fine > ok_coarse,
        "a finer step should miss less ({ok_fine} vs {ok_coarse})"
    );
    let (_, ok_macro) = agreement(&scene, Method::Macrocell, 127.5, &coarse, &rays, 1e-5);
    assert!(ok_macro < n, "macrocell found every thin feature");
}

#[test]
fn options_are_checked_and_default_to_half_a_cell() {
    let scene = Scene::new(lipvol::generate::sphere(9).unwrap()).unwrap();
    assert_eq!(MethodOptions::default().step, 0.5);
    for step in [0.0, -0.5, f64::NAN, f64::INFINITY, 1e-5] {
        assert!(
            scene
                .prepare_with(Method::March, 4.0, &MethodOptions { step })
                .is_err(),
            "{step}"
        );
    }
    let p = scene
        .prepare_with(Method::March, 4.0, &MethodOptions { step: 2.0 })
        .unwrap();
    assert_eq!(p.options.step, 2.0);
    assert_eq!(
        scene.prepare(Method::March, 4.0).unwrap().options,
        MethodOptions::default()
    );
    for m in Method::ALL {
        assert_eq!(m.name().parse::<Method>().unwrap(), *m);
    }
    assert!(!Method::March.is_exact() && !Method::Macrocell.is_exact());
    assert!(EXACT.iter().all(|m| m.is_exact()));
}

#[test]
fn macrocell_grid_is_built_once_per_scene() {
    let scene = Scene::new(lipvol::generate::sphere(20).unwrap()).unwrap();
    assert!(scene.macrocell_build_seconds().is_none());
    scene.prepare(Method::Dda, 10.0).unwrap();
    assert!(scene.macrocell_build_seconds().is_none());
    let _a = scene.prepare(Method::Macrocell, 10.0).unwrap();
    let first = scene.macrocells() as *const _;
    let built = scene.macrocell_build_seconds().unwrap();
    let _b = scene.prepare(Method::Macrocell, 30.0).unwrap();
    assert_eq!(scene.macrocells() as *const _, first);
    assert_eq!(scene.macrocell_build_seconds().unwrap(), built);
    // 20^3 samples: 19 cells per axis, blocks of 8.
    assert_eq!(scene.macrocells().dims, [3, 3, 3]);
}
