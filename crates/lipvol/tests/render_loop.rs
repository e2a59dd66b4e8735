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
