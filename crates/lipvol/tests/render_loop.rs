//! The render loop's shortcuts (`crates/lipvol/src/render.rs`, session 7) change no bit.
//!
//! 1. `Camera::pixel_rays` gives every pixel the ray `Camera::ray` gives it, bit for bit
//!    (perspective and orthographic, any field of view and image size, odd and 1-pixel
//!    sides).
//! 2. `IndexRay::from_index_origin` of a shared origin's `IndexRay::index_origin` is
//!    `IndexRay::new`, field for field, on axis-aligned, rotated and skewed grids,
//!    including rays that miss the box and rays along an axis.
//! 3. A frame of the default integrator (bands written in place, empty culling tiles
//!    filled in one go, the two shortcuts above) equals, pixel for pixel, the per-pixel
//!    computation the render loop did before them: `Camera::ray`, `render::cast_within`
//!    over the pixel's tile interval (or the whole ray), headlight shading — colour, depth,
//!    work and the ray counts, culled and unculled, for every exact method, on image sizes
//!    that are not multiples of the band or the tile.
//! 4. `Camera::octants`, the set of octants whose forward distances a frame builds before
//!    its rays (`lipschitz+`, session 8), holds the octant of every pixel's index-space
//!    direction; and a frame builds exactly those octants' maps before any ray, so that a
//!    second frame of the same view builds nothing.

mod common;

use common::Rng;
use common::*;
use lipvol::cull::{Span, TileSpans};
use lipvol::ray::IndexRay;
use lipvol::render::{self, Control};
use lipvol::{AnyVolume, Camera, Grid, Method, Projection, Ray, RenderStats, Scene, Shading};
use proptest::prelude::*;

fn camera(g: &Grid, rng: &mut Rng) -> Camera {
    let projection = if rng.unit() < 0.6 {
        Projection::Perspective {
            fov_deg: rng.range(1.0, 170.0),
        }
    } else {
        Projection::Orthographic {
            height: Camera::framing_height(g) * rng.range(0.1, 3.0),
        }
    };
    let (lo, hi) = g.world_bounds();
    if rng.unit() < 0.3 {
        let eye = std::array::from_fn(|a| rng.range(lo[a], hi[a]));
        let target = std::array::from_fn(|a| rng.range(lo[a], hi[a]));
        if let Ok(c) = Camera::look_at(eye, target, [0.3, 0.2, 1.0], projection) {
            return c;
        }
    }
    Camera::orbit(
        g,
        rng.range(-180.0, 180.0),
        rng.range(-85.0, 85.0),
        None,
        projection,
    )
    .unwrap()
}

fn grid_of(kind: usize, dims: [usize; 3], rng: &mut Rng) -> Grid {
    let g = Grid::new(
        dims,
        [
            rng.range(0.3, 2.0),
            rng.range(0.3, 2.0),
            rng.range(0.3, 2.0),
        ],
        [
            rng.range(-5.0, 5.0),
            rng.range(-5.0, 5.0),
            rng.range(-5.0, 5.0),
        ],
    )
    .unwrap();
    match kind {
        0 => g,
        1 => {
            // A rotation about z.
            let (s, c) = rng.range(-3.0, 3.0).sin_cos();
            g.with_direction([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
                .unwrap()
        }
        _ => g
            .with_direction([[1.0, 0.3, 0.0], [0.0, 1.0, 0.2], [0.1, 0.0, 1.0]])
            .unwrap(),
    }
}

fn bits(v: [f64; 3]) -> [u64; 3] {
    v.map(f64::to_bits)
}

fn same_index_ray(a: &IndexRay, b: &IndexRay) -> bool {
    bits(a.o) == bits(b.o)
        && bits(a.d) == bits(b.d)
        && bits(a.inv_d) == bits(b.inv_d)
        && bits(a.abs_d) == bits(b.abs_d)
        && a.t_min.to_bits() == b.t_min.to_bits()
        && a.t_max.to_bits() == b.t_max.to_bits()
        && a.cells_per_t.to_bits() == b.cells_per_t.to_bits()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn pixel_rays_are_camera_rays_bit_for_bit(
        seed in any::<u64>(),
        w in 1usize..70,
        h in 1usize..70,
    ) {
        let mut rng = Rng(seed | 1);
        let g = grid_of(rng.below(3), [9, 7, 5], &mut rng);
        let cam = camera(&g, &mut rng);
        let rays = cam.pixel_rays(w, h);
        for py in 0..h {
            for px in 0..w {
                let (a, b) = (rays.ray(px, py), cam.ray(px, py, w, h));
                prop_assert_eq!(bits(a.origin), bits(b.origin), "({}, {}) of {}x{}", px, py, w, h);
                prop_assert_eq!(bits(a.dir), bits(b.dir), "({}, {}) of {}x{}", px, py, w, h);
            }
        }
        let perspective = matches!(cam.projection, Projection::Perspective { .. });
        prop_assert_eq!(rays.shared_origin(), perspective.then_some(cam.eye));
    }

    #[test]
    fn index_rays_from_a_shared_origin_are_index_rays(seed in any::<u64>()) {
        let mut rng = Rng(seed | 1);
        let g = grid_of(rng.below(3), [2 + rng.below(11), 2 + rng.below(11), 2 + rng.below(11)], &mut rng);
        let (lo, hi) = g.world_bounds();
        let origin: [f64; 3] = std::array::from_fn(|a| rng.range(lo[a] - 20.0, hi[a] + 20.0));
        let o = IndexRay::index_origin(&g, origin);
        for k in 0..64 {
            let dir = match k % 8 {
                // Along an axis, and with a subnormal component.
                0 => [0.0, 0.0, if rng.unit() < 0.5 { 1.0 } else { -1.0 }],
                1 => [1.0, 1e-310, 0.0],
                _ => {
                    let target: [f64; 3] = std::array::from_fn(|a| rng.range(lo[a] - 2.0, hi[a] + 2.0));
                    [0, 1, 2].map(|a| target[a] - origin[a])
                }
            };
            let Some(ray) = Ray::new(origin, dir) else { continue };
            let want = IndexRay::new(&g, &ray);
            let got = IndexRay::from_index_origin(&g, o, ray.dir);
            match (&got, &want) {
                (Some(a), Some(b)) => prop_assert!(same_index_ray(a, b), "{:?} vs {:?}", a, b),
                (None, None) => {}
                _ => prop_assert!(false, "{:?} vs {:?}", got, want),
            }
        }
    }
}

/// The render loop as it was before the bands: per pixel `Camera::ray`, the tile's
/// interval, `cast_within`, headlight shading.
fn reference(
    scene: &Scene,
    m: Method,
    iso: f64,
    cam: &Camera,
    (w, h): (usize, usize),
    cull: bool,
) -> (Vec<u8>, Vec<f32>, Vec<u32>, RenderStats) {
    let p = scene.prepare(m, iso).unwrap();
    let shading = Shading::default();
    let spans = cull.then(|| TileSpans::new(p.cull_boxes.as_ref().unwrap(), &p.grid, cam, w, h));
    let (mut rgba, mut depth, mut work) = (
        vec![0; 4 * w * h],
        vec![f32::INFINITY; w * h],
        vec![0; w * h],
    );
    let mut stats = RenderStats::default();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let span = spans.as_ref().map_or(Span::ALL, |s| s.span(x, y));
            if span.is_empty() {
                stats.add_culled();
                rgba[4 * i..4 * i + 4].copy_from_slice(&shading.background);
                continue;
            }
            let ray = cam.ray(x, y, w, h);
            let (hit, samples) = render::cast_within(&p, &ray, span, &mut stats, None);
            work[i] = samples;
            let px = match hit {
                Some((t, iray)) => {
                    depth[i] = t as f32;
                    shading.shade(p.gradient(iray.at(t)), ray.dir)
                }
                None => shading.background,
            };
            rgba[4 * i..4 * i + 4].copy_from_slice(&px);
        }
    }
    (rgba, depth, work, stats)
}

fn blobs(dims: [usize; 3], rng: &mut Rng, grid: Grid) -> AnyVolume {
    let centres: Vec<([f64; 3], f64)> = (0..4)
        .map(|_| {
            (
                std::array::from_fn(|a| rng.range(0.0, (dims[a] - 1) as f64)),
                rng.range(1.0, 4.0),
            )
        })
        .collect();
    AnyVolume::from_fn_f32(grid, |i, j, k| {
        let p = [i as f64, j as f64, k as f64];
        centres
            .iter()
            .map(|(c, r)| {
                let d2: f64 = (0..3).map(|a| (p[a] - c[a]).powi(2)).sum();
                100.0 * (-d2 / (r * r)).exp()
            })
            .fold(0.0, f64::max) as f32
    })
}

#[test]
fn the_banded_frame_is_the_per_pixel_frame() {
    let mut rng = Rng(0x005e_ed7b);
    let mut culled = 0;
    for case in 0..12 {
        let dims = [4 + rng.below(28), 4 + rng.below(28), 4 + rng.below(20)];
        let g = grid_of(case % 3, dims, &mut rng);
        let vol = if case % 4 == 3 {
            noise_u8(dims, &mut rng)
        } else {
            blobs(dims, &mut rng, g)
        };
        let vol = match vol {
            // Noise on the case's grid too.
            AnyVolume::U8(v) => {
                AnyVolume::U8(lipvol::Volume::new(g, v.samples().to_vec()).unwrap())
            }
            v => v,
        };
        let scene = Scene::new(vol).unwrap();
        let iso = if case % 4 == 3 {
            128.0
        } else {
            rng.range(20.0, 80.0)
        };
        // Sizes around the band (8 rows) and the culling tile.
        let size = [(37, 23), (1, 1), (9, 3), (64, 48), (5, 17)][case % 5];
        let cam = camera(scene.grid(), &mut rng);
        for m in Method::ALL.iter().copied().filter(|m| m.is_exact()) {
            for cull in [true, false] {
                let p = scene.prepare(m, iso).unwrap();
                let control = Control {
                    no_culling: !cull,
                    ..Control::default()
                };
                let f = render::render(&p, &cam, size.0, size.1, &Shading::default(), &control)
                    .unwrap();
                let (rgba, depth, work, stats) = reference(&scene, m, iso, &cam, size, cull);
                let what = format!("case {case} {m} cull {cull} {size:?}");
                assert_eq!(f.rgba, rgba, "{what}");
                let db: Vec<u32> = f.depth.iter().map(|d| d.to_bits()).collect();
                let wb: Vec<u32> = depth.iter().map(|d| d.to_bits()).collect();
                assert_eq!(db, wb, "{what}");
                assert_eq!(f.work, work, "{what}");
                assert_eq!(
                    (
                        f.stats.rays,
                        f.stats.rays_in_volume,
                        f.stats.hit_rays,
                        f.stats.miss_rays
                    ),
                    (
                        stats.rays,
                        stats.rays_in_volume,
                        stats.hit_rays,
                        stats.miss_rays
                    ),
                    "{what}"
                );
                assert_eq!(f.stats.culled_rays, stats.culled_rays, "{what}");
                assert_eq!(
                    (
                        f.stats.samples_hit,
                        f.stats.samples_miss,
                        f.stats.steps_hit,
                        f.stats.steps_miss
                    ),
                    (
                        stats.samples_hit,
                        stats.samples_miss,
                        stats.steps_hit,
                        stats.steps_miss
                    ),
                    "{what}"
                );
                culled += f.stats.culled_rays;
            }
        }
    }
    // Culling did remove rays, so the culled comparisons compared something.
    assert!(culled > 0);
}

/// The octant [`lipvol::traversal::leap::LeapMap::octant_of`] gives a ray of index
/// direction `d` (a subnormal component is 0 for [`IndexRay::new`]), or `None` where a
/// component is so close to 0 against the others that rounding may give either sign
/// (`Camera::octants` leaves such rays to the lazy build).
fn octant_of_direction(d: [f64; 3]) -> Option<u8> {
    let len = d.iter().map(|v| v.abs()).fold(0.0, f64::max);
    if d.iter().any(|v| *v != 0.0 && v.abs() < 1e-12 * len) {
        return None;
    }
    Some((0..3).fold(0u8, |o, a| {
        o | (((d[a] < 0.0) && (1.0 / d[a]).is_finite()) as u8) << a
    }))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn camera_octants_hold_every_pixel_rays_octant(
        seed in any::<u64>(),
        w in 1usize..40,
        h in 1usize..40,
    ) {
        let mut rng = Rng(seed | 1);
        let g = grid_of(rng.below(3), [9, 7, 5], &mut rng);
        let cam = camera(&g, &mut rng);
        let set = cam.octants(&g, w, h);
        prop_assert!(set != 0);
        for py in 0..h {
            for px in 0..w {
                let d = IndexRay::index_direction(&g, cam.ray(px, py, w, h).dir);
                if let Some(o) = octant_of_direction(d) {
                    prop_assert!(set >> o & 1 == 1, "pixel ({}, {}) of {}x{}: octant {} not in {:08b}", px, py, w, h, o, set);
                }
            }
        }
        // An orthographic camera's rays share one direction, so one octant.
        if matches!(cam.projection, Projection::Orthographic { .. }) {
            prop_assert_eq!(set.count_ones(), 1);
        }
    }
}

#[test]
fn a_frame_builds_its_views_octants_before_its_rays() {
    use lipvol::traversal::leap::LeapMap;
    let mut rng = Rng(0x5eed_0c7a);
    let volume = noise_u8([24, 20, 16], &mut rng);
    let (w, h) = (48, 40);
    let one_octant = {
        let scene = Scene::new(volume.clone()).unwrap();
        LeapMap::build(scene.hierarchy(), lipvol::IsoSet::one(128.0)).octant_bytes()
    };
    for (azimuth, elevation) in [(30.0, 35.0), (0.0, 0.0), (90.0, 89.0), (200.0, -40.0)] {
        for away in [false, true] {
            // A fresh scene per frame: its cache holds no octant yet.
            let scene = Scene::new(volume.clone()).unwrap();
            let orbit = Camera::orbit(
                scene.grid(),
                azimuth,
                elevation,
                None,
                Projection::Perspective { fov_deg: 40.0 },
            )
            .unwrap();
            // Looking away from the volume, no ray enters it, so whatever is built is
            // built ahead of the rays.
            let cam = if away {
                let e = orbit.eye;
                let target = [0, 1, 2].map(|a| e[a] - orbit.forward[a]);
                Camera::look_at(e, target, [0.3, 0.2, 1.0], orbit.projection).unwrap()
            } else {
                orbit
            };
            let set = cam.octants(scene.grid(), w, h);
            let p = scene.prepare(Method::LipschitzPlus, 128.0).unwrap();
            let (_, before) = scene.leap_cache_usage();
            let f =
                render::render(&p, &cam, w, h, &Shading::default(), &Control::default()).unwrap();
            let (_, after) = scene.leap_cache_usage();
            let what = format!("view ({azimuth}, {elevation}) away {away}: octants {set:08b}");
            // Exactly the view's octants: none left to a ray, none a ray needed besides.
            assert_eq!(
                after - before,
                set.count_ones() as usize * one_octant,
                "{what}"
            );
            if away {
                assert_eq!(f.stats.hit_rays, 0, "{what}");
            } else {
                assert!(f.stats.hit_rays > 0, "{what}");
            }
        }
    }
}
