//! Every exact method finds the same first hit as `dda`, and `dda` agrees with the
//! independent oracle of `common/oracle.rs`, on random volumes and rays (edge cases
//! included; the hard rays against the oracle for every method are in `hard_rays.rs`).

mod common;

use common::oracle;
use common::*;
use lipvol::ray::{IndexRay, Ray};
use lipvol::stats::RayLog;
use lipvol::{AnyVolume, Method, Scene};

/// Tolerance on hit distances, in cells of index-space distance.
const TOL_CELLS: f64 = 1e-6;

fn hits(scene: &Scene, method: Method, iso: f64, rays: &[Ray]) -> Vec<Option<f64>> {
    let p = scene.prepare(method, iso).unwrap();
    rays.iter()
        .map(|r| {
            let ir = IndexRay::new(scene.grid(), r)?;
            p.first_hit(&ir, &mut RayLog::new())
        })
        .collect()
}

/// Compares every method with `dda` on `rays`; returns how many rays hit.
fn check_all(name: &str, volume: AnyVolume, isos: &[f64], rays: &[Ray]) -> usize {
    let scene = Scene::new(volume).unwrap();
    let g = *scene.grid();
    let mut hit_count = 0;
    for &iso in isos {
        let reference = hits(&scene, Method::Dda, iso, rays);
        hit_count += reference.iter().filter(|h| h.is_some()).count();
        for &m in Method::ALL.iter().filter(|m| m.is_exact()) {
            let got = hits(&scene, m, iso, rays);
            for (i, (a, b)) in reference.iter().zip(&got).enumerate() {
                let scale = IndexRay::new(&g, &rays[i])
                    .map(|r| r.cells_per_t)
                    .unwrap_or(1.0);
                match (a, b) {
                    (None, None) => {}
                    (Some(x), Some(y)) if ((x - y) * scale).abs() <= TOL_CELLS => {}
                    _ => panic!(
                        "{name}: method {m} iso {iso} ray {i} {:?}: dda {a:?} vs {b:?}",
                        rays[i]
                    ),
                }
            }
        }
    }
    hit_count
}

fn rays_for(g: &lipvol::Grid, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = Rng(seed);
    (0..n).map(|_| random_ray(g, &mut rng)).collect()
}

#[test]
fn spheres_all_methods_match_dda() {
    for (n, seed) in [(8usize, 1u64), (17, 2), (32, 3)] {
        let v = lipvol::generate::sphere(n).unwrap();
        let r = (n as f64 - 1.0) / 2.0;
        let rays = rays_for(v.grid(), 400, seed);
        let hits = check_all(
            "sphere",
            v,
            &[0.25 * r * r, 0.8 * r * r, 0.0, 3.0 * r * r],
            &rays,
        );
        assert!(hits > 100, "too few hits ({hits}) to mean anything");
    }
}

#[test]
fn smooth_fields_with_anisotropic_spacing_match_dda() {
    let v = volume_f32([23, 17, 11], [0.7, 1.3, 2.1], |x, y, z| {
        (0.31 * x).sin() * (0.23 * y).cos() + 0.5 * (0.4 * z + 0.2 * x).sin()
    });
    let rays = rays_for(v.grid(), 600, 7);
    let hits = check_all("smooth", v, &[0.0, 0.3, -0.4, 0.9], &rays);
    assert!(hits > 200);
}

#[test]
fn noise_and_masks_match_dda() {
    let mut rng = Rng(99);
    let noise = noise_u8([13, 9, 20], &mut rng);
    let rays = rays_for(noise.grid(), 500, 11);
    assert!(check_all("noise", noise, &[127.5, 200.0, 3.0, 255.0, 0.0], &rays) > 200);
    let mask = mask_u8([19, 21, 14], &mut rng, 0.03);
    let rays = rays_for(mask.grid(), 500, 12);
    assert!(check_all("mask", mask, &[127.5, 1.0], &rays) > 20);
}

#[test]
fn constant_volume_and_out_of_range_isos() {
    let v = volume_f32([6, 7, 8], [1.0; 3], |_, _, _| 5.0);
    let rays = rays_for(v.grid(), 200, 5);
    // Bound 0 everywhere: the iso-value equal to the constant hits at entry, others miss.
    let scene = Scene::new(v.clone()).unwrap();
    let mut entering = 0;
    for m in Method::ALL {
        let h = hits(&scene, *m, 5.0, &rays);
        entering = 0;
        for (r, x) in rays.iter().zip(&h) {
            // The entry point by the test's own clipping, not the `IndexRay` under test.
            match oracle::clip(scene.grid(), r) {
                Some(c) => {
                    entering += 1;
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
        assert!(hits(&scene, *m, 4.0, &rays).iter().all(|x| x.is_none()));
        assert!(hits(&scene, *m, 1e9, &rays).iter().all(|x| x.is_none()));
    }
    assert!(entering > 100, "only {entering} rays enter the box");
    // 5.0 hits every entering ray, 4.9 and 5.1 none.
    assert_eq!(check_all("constant", v, &[5.0, 4.9, 5.1], &rays), entering);
}

#[test]
fn data_min_and_max_as_threshold() {
    let v = volume_f32([12, 12, 12], [1.0; 3], |x, y, z| {
        (x - 5.5).powi(2) + (y - 5.5).powi(2) + (z - 5.5).powi(2)
    });
    let (lo, hi) = v.value_range();
    let rays = rays_for(v.grid(), 400, 21);
    // The minimum is a single sample; the maximum eight corners: few rays reach them.
    let n = check_all("minmax-iso", v.clone(), &[lo, hi], &rays);
    let expect = rays
        .iter()
        .flat_map(|r| [lo, hi].map(|iso| oracle::first_hit(&v, r, iso)))
        .filter(|h| h.is_some())
        .count();
    assert!(
        n > 0 && n.abs_diff(expect) <= 2 + expect / 50,
        "dda hits {n}, oracle {expect}"
    );
}

#[test]
fn rays_along_faces_and_edges() {
    let v = volume_f32([10, 9, 8], [1.0, 1.0, 1.0], |x, y, z| {
        (x * 0.7 + y * 0.3).sin() + 0.2 * z
    });
    let g = *v.grid();
    let mut rays = Vec::new();
    for a in 0..3 {
        for &u in &[0.0, 1.0, 2.0, 3.5] {
            for &w in &[0.0, 1.0, 4.0] {
                let mut o = [0.0; 3];
                let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                o[a] = -2.0;
                o[b] = u;
                o[c] = w;
                let mut d = [0.0; 3];
                d[a] = 1.0;
                rays.push(Ray::new(o, d).unwrap());
                let mut o2 = o;
                o2[a] = (g.dims[a] - 1) as f64 + 3.0;
                rays.push(Ray::new(o2, [-d[0], -d[1], -d[2]]).unwrap());
                // Along a face diagonal: passes through cell edges and corners.
                let mut d3 = d;
                d3[b] = 1.0;
                rays.push(Ray::new(o, d3).unwrap());
            }
        }
    }
    // Along the far faces and edges of the box.
    let far = [
        (g.dims[0] - 1) as f64,
        (g.dims[1] - 1) as f64,
        (g.dims[2] - 1) as f64,
    ];
    rays.push(Ray::new([-1.0, far[1], far[2]], [1.0, 0.0, 0.0]).unwrap());
    rays.push(Ray::new([far[0], -1.0, 0.0], [0.0, 1.0, 0.0]).unwrap());
    rays.push(Ray::new([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]).unwrap());
    assert!(check_all("faces", v, &[0.0, 0.5, 1.0, 1.5], &rays) > 100);
}

/// `dda` against the independent oracle of `common/oracle.rs` (every exact method meets
/// the oracle on hard rays in `hard_rays.rs`; this is the random-ray counterpart).
#[test]
fn dda_agrees_with_the_oracle() {
    let mut rng = Rng(4242);
    let cases: Vec<(AnyVolume, Vec<f64>)> = vec![
        (lipvol::generate::sphere(12).unwrap(), vec![9.0, 20.0]),
        (
            volume_f32([14, 11, 9], [1.0, 0.5, 1.7], |x, y, z| {
                (0.5 * x).sin() + (0.7 * y).cos() * (0.3 * z).sin()
            }),
            vec![0.1, -0.5],
        ),
        (noise_u8([9, 8, 7], &mut rng), vec![100.5, 180.0]),
    ];
    let mut compared = 0;
    for (v, isos) in cases {
        let g = *v.grid();
        let rays = rays_for(&g, 300, 77);
        let scene = Scene::new(v.clone()).unwrap();
        for iso in isos {
            let dda = hits(&scene, Method::Dda, iso, &rays);
            for (i, r) in rays.iter().enumerate() {
                let expect = oracle::first_hit(&v, r, iso);
                let scale = oracle::clip(&g, r).map_or(1.0, |c| c.cells_per_t);
                match (dda[i], expect) {
                    (None, None) => {}
                    (Some(a), Some(b)) => {
                        assert!(
                            ((a - b) * scale).abs() <= 1e-9,
                            "ray {i}: dda {a} oracle {b}"
                        );
                        compared += 1;
                    }
                    (a, b) => panic!("ray {i} iso {iso}: dda {a:?}, oracle {b:?}"),
                }
            }
        }
    }
    assert!(compared > 200);
}
