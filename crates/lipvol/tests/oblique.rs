//! Oblique grids (a full affine): a volume placed by a rotation and translation `T` renders
//! what the axis-aligned volume renders from the camera moved by `T`, rays hit at the
//! `T`-image of the same world points, and on rotated and skewed grids every exact method
//! still finds `dda`'s hit (the Lipschitz bounds stay safe through `A^-1`).

mod common;

use common::*;
use lipvol::camera::{Camera, Projection};
use lipvol::ray::{IndexRay, Ray};
use lipvol::render::{Control, render};
use lipvol::stats::RayLog;
use lipvol::{AnyVolume, Grid, Method, Scene, Shading, Volume, with_volume};

type Mat = [[f64; 3]; 3];

fn mul(m: &Mat, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

/// A rotation from a random unit quaternion, times a reflection of x when `reflect`.
fn rotation(rng: &mut Rng, reflect: bool) -> Mat {
    let q: [f64; 4] = std::array::from_fn(|_| rng.range(-1.0, 1.0));
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    let [w, x, y, z] = q.map(|v| v / n);
    let mut m = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    if reflect {
        for row in &mut m {
            row[0] = -row[0];
        }
    }
    m
}

/// The same samples on `grid`.
fn placed(v: &AnyVolume, grid: Grid) -> AnyVolume {
    with_volume!(v, v => Volume::new(grid, v.samples().to_vec()).unwrap().into())
}

fn smooth(dims: [usize; 3], spacing: [f64; 3], origin: [f64; 3]) -> AnyVolume {
    let g = Grid::new(dims, spacing, origin).unwrap();
    AnyVolume::from_fn_f32(g, |i, j, k| {
        let (x, y, z) = (i as f64, j as f64, k as f64);
        ((0.31 * x).sin() * (0.23 * y).cos() + 0.5 * (0.4 * z + 0.2 * x).sin()) as f32
    })
}

fn first_hit(scene: &Scene, method: Method, iso: f64, ray: &Ray) -> Option<f64> {
    let p = scene.prepare(method, iso).unwrap();
    let ir = IndexRay::new(scene.grid(), ray)?;
    p.first_hit(&ir, &mut RayLog::new())
}

#[test]
fn affine_maps_index_points_and_corners() {
    let mut rng = Rng(11);
    let r = rotation(&mut rng, false);
    let g = Grid::new([4, 5, 6], [0.5, 2.0, 1.5], [1.0, -2.0, 3.0])
        .unwrap()
        .with_direction(r)
        .unwrap();
    let a = g.affine();
    let p = [1.5, 2.25, 4.0];
    let x = g.index_to_world(p);
    for row in 0..3 {
        let by_hand = a[row][3] + (0..3).map(|c| a[row][c] * p[c]).sum::<f64>();
        assert!((x[row] - by_hand).abs() < 1e-12);
    }
    // The box's corners: index corners through the affine; the bounds enclose them all.
    let (lo, hi) = g.world_bounds();
    for (b, c) in g.world_corners().iter().enumerate() {
        let idx = [0, 1, 2].map(|ax| ((b >> ax) & 1) as f64 * (g.dims[ax] - 1) as f64);
        let w = g.index_to_world(idx);
        for ax in 0..3 {
            assert!((c[ax] - w[ax]).abs() < 1e-12);
            assert!(c[ax] >= lo[ax] - 1e-12 && c[ax] <= hi[ax] + 1e-12);
        }
    }
    // Direction columns are normalised; a singular direction matrix is refused.
    let scaled = g
        .with_direction([[2.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 0.5]])
        .unwrap();
    assert!(scaled.is_axis_aligned());
    let flat = [[1.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    assert!(g.with_direction(flat).is_err());
    assert!(
        g.with_direction([[f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
            .is_err()
    );
}

#[test]
fn rays_through_the_inverse_affine_hit_the_transformed_points() {
    let mut rng = Rng(5);
    let v0 = smooth([19, 15, 11], [0.7, 1.1, 1.3], [1.0, -2.0, 3.0]);
    let g0 = *v0.grid();
    let s0 = Scene::new(v0.clone()).unwrap();
    for reflect in [false, true] {
        let r = rotation(&mut rng, reflect);
        let shift = [4.0, -7.0, 2.5];
        let t = |x: [f64; 3]| {
            let y = mul(&r, x);
            [y[0] + shift[0], y[1] + shift[1], y[2] + shift[2]]
        };
        let g1 = Grid::new(g0.dims, g0.spacing, t(g0.origin))
            .unwrap()
            .with_direction(r)
            .unwrap();
        let s1 = Scene::new(placed(&v0, g1)).unwrap();
        let mut both = 0;
        for i in 0..400 {
            let ray0 = random_ray(&g0, &mut rng);
            let ray1 = Ray::new(t(ray0.origin), mul(&r, ray0.dir)).unwrap();
            for iso in [0.0, 0.45] {
                let h0 = first_hit(&s0, Method::Dda, iso, &ray0);
                let h1 = first_hit(&s1, Method::Dda, iso, &ray1);
                match (h0, h1) {
                    (Some(a), Some(b)) => {
                        both += 1;
                        // t is world distance in both: the same number, and the points agree.
                        assert!(
                            (a - b).abs() < 1e-9 * (1.0 + a.abs()),
                            "ray {i}: {a} vs {b}"
                        );
                        let (p0, p1) = (t(ray0.at(a)), ray1.at(b));
                        for ax in 0..3 {
                            assert!((p0[ax] - p1[ax]).abs() < 1e-8, "ray {i}: {p0:?} vs {p1:?}");
                        }
                    }
                    (None, None) => {}
                    other => panic!("ray {i} iso {iso} reflect {reflect}: {other:?}"),
                }
            }
        }
        assert!(both > 150, "too few hits ({both}) to mean anything");
    }
}

/// Every exact method against `dda` and `dda` against the independent oracle, on an oblique grid.
fn check_methods(v: AnyVolume, isos: &[f64], seed: u64) {
    let scene = Scene::new(v).unwrap();
    let g = *scene.grid();
    let mut rng = Rng(seed);
    let mut rays: Vec<Ray> = (0..300).map(|_| random_ray(&g, &mut rng)).collect();
    rays.extend(inside_rays(&g, &mut rng, 60));
    let mut hits = 0;
    for &iso in isos {
        for ray in &rays {
            let reference = first_hit(&scene, Method::Dda, iso, ray);
            let scale = IndexRay::new(&g, ray).map(|r| r.cells_per_t).unwrap_or(1.0);
            // The independent oracle (its own inverse affine, clipping and root search).
            let exact = oracle::first_hit(scene.volume(), ray, iso);
            match (reference, exact) {
                (None, None) => {}
                (Some(a), Some(b)) => assert!(
                    ((a - b) * scale).abs() <= 1e-6,
                    "dda {a} vs the oracle's {b} on {ray:?}"
                ),
                other => panic!("dda vs the oracle: {other:?} on {ray:?}"),
            }
            hits += reference.is_some() as usize;
            for &m in Method::ALL.iter().filter(|m| m.is_exact()) {
                let got = first_hit(&scene, m, iso, ray);
                match (reference, got) {
                    (None, None) => {}
                    (Some(a), Some(b)) if ((a - b) * scale).abs() <= 1e-6 => {}
                    other => panic!("method {m} iso {iso} {ray:?}: dda vs {other:?}"),
                }
            }
        }
    }
    assert!(hits > 100, "too few hits ({hits}) to mean anything");
}

#[test]
fn every_method_matches_dda_on_rotated_grids() {
    let mut rng = Rng(21);
    let v = smooth([17, 13, 9], [0.7, 1.3, 2.1], [0.5, 0.0, -1.0]);
    let g = v.grid().with_direction(rotation(&mut rng, true)).unwrap();
    check_methods(placed(&v, g), &[0.05, 0.3, -0.4], 3);
    let u = noise_u8([9, 8, 7], &mut rng);
    let g = u.grid().with_direction(rotation(&mut rng, false)).unwrap();
    check_methods(placed(&u, g), &[100.5, 180.5], 4);
}

#[test]
fn every_method_matches_dda_on_skewed_grids() {
    // Sheared axes: |D^-1 d| exceeds 1 for some unit d, so the bounds must shrink the spacing.
    let skew = [[1.0, 0.8, 0.3], [0.0, 0.6, -0.5], [0.0, 0.0, 0.8]];
    let v = smooth([17, 13, 9], [0.7, 1.3, 2.1], [0.5, 0.0, -1.0]);
    let g = v.grid().with_direction(skew).unwrap();
    assert!(g.bound_spacing().iter().zip(g.spacing).all(|(b, s)| *b < s));
    check_methods(placed(&v, g), &[0.05, 0.3, -0.4], 5);
    let mut rng = Rng(8);
    let u = noise_u8([9, 8, 7], &mut rng);
    let g = u.grid().with_direction(skew).unwrap();
    check_methods(placed(&u, g), &[90.5, 200.5], 6);
}

#[test]
fn oblique_volume_renders_as_the_moved_camera_sees_the_aligned_one() {
    let mut rng = Rng(33);
    let v0 = smooth([24, 20, 16], [1.0, 0.9, 1.2], [0.0; 3]);
    let g0 = *v0.grid();
    let r = rotation(&mut rng, false);
    let shift = [10.0, 5.0, -3.0];
    let t = |x: [f64; 3]| {
        let y = mul(&r, x);
        [y[0] + shift[0], y[1] + shift[1], y[2] + shift[2]]
    };
    let g1 = Grid::new(g0.dims, g0.spacing, t(g0.origin))
        .unwrap()
        .with_direction(r)
        .unwrap();
    let v1 = placed(&v0, g1);
    let persp = Projection::Perspective { fov_deg: 30.0 };
    let c0 = Camera::orbit(&g0, 30.0, 40.0, None, persp).unwrap();
    let (lo, hi) = g0.world_bounds();
    let centre = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
    let eye0 = c0.ray(16, 16, 33, 33).origin;
    let c1 = Camera::look_at(t(eye0), t(centre), mul(&r, [0.0, 0.0, 1.0]), persp).unwrap();
    let c0 = Camera::look_at(eye0, centre, [0.0, 0.0, 1.0], persp).unwrap();
    let shading = Shading::default();
    let (w, h) = (96, 80);
    let mut frames = Vec::new();
    for (v, cam) in [(v0, c0), (v1, c1)] {
        let scene = Scene::new(v).unwrap();
        let p = scene.prepare(Method::Lipschitz, 0.2).unwrap();
        frames.push(render(&p, &cam, w, h, &shading, &Control::default()).unwrap());
    }
    let (f0, f1) = (&frames[0], &frames[1]);
    let (mut hit, mut differ) = (0, 0);
    for i in 0..w * h {
        let (a, b) = (f0.depth[i], f1.depth[i]);
        if a.is_finite() != b.is_finite() {
            differ += 1;
            continue;
        }
        if a.is_finite() {
            hit += 1;
            assert!(
                (a - b).abs() <= 1e-4 * a.abs(),
                "pixel {i}: depth {a} vs {b}"
            );
            for k in 0..3 {
                let (ca, cb) = (f0.rgba[4 * i + k] as i32, f1.rgba[4 * i + k] as i32);
                assert!((ca - cb).abs() <= 1, "pixel {i}: colour {ca} vs {cb}");
            }
        }
    }
    assert!(hit > w * h / 5, "too few hit pixels ({hit})");
    // Only rays grazing a silhouette may flip under rounding.
    assert!(
        differ * 500 <= w * h,
        "{differ} pixels hit in one image only"
    );
}

#[test]
fn orbit_frames_every_corner_of_the_oriented_box() {
    let mut rng = Rng(2);
    let g = Grid::new([40, 10, 10], [1.0; 3], [3.0, 0.0, 0.0])
        .unwrap()
        .with_direction(rotation(&mut rng, false))
        .unwrap();
    let cam = Camera::orbit(
        &g,
        -90.0,
        55.0,
        None,
        Projection::Perspective { fov_deg: 30.0 },
    )
    .unwrap();
    // A corner is in view when the ray to it deviates from the view axis by at most the
    // half field of view (square image).
    let axis = cam.ray(0, 0, 1, 1).dir;
    let eye = cam.ray(0, 0, 1, 1).origin;
    let tan_half = 15f64.to_radians().tan();
    for c in g.world_corners() {
        let r = [c[0] - eye[0], c[1] - eye[1], c[2] - eye[2]];
        let along: f64 = (0..3).map(|a| r[a] * axis[a]).sum();
        let lateral = ((0..3).map(|a| r[a] * r[a]).sum::<f64>() - along * along)
            .max(0.0)
            .sqrt();
        assert!(
            lateral <= along * tan_half * 2f64.sqrt() + 1e-9,
            "corner {c:?} outside the view"
        );
    }
}
