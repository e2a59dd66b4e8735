//! Frame-level culling (`crates/lipvol/src/cull.rs`) changes no pixel, and its intervals
//! are conservative.
//!
//! 1. Every exact method draws the identical image and depth buffer with culling and
//!    without (`Control::no_culling`), under every integrator (plain, `k x k` samples,
//!    composite, shadows, clip planes with caps), on random volumes and cameras
//!    (perspective and orthographic, eyes outside and inside the volume) — and culling
//!    does remove rays there (otherwise the comparison would prove nothing).
//! 2. A single active node seen so that its padded box's projection falls on tile edges,
//!    with the camera moved across them in sub-pixel steps: the same.
//! 3. A proptest, against the uncut rays: every crossing of every primary ray (at pixel
//!    centres and at sub-pixel positions) lies inside its tile's interval, whichever
//!    hierarchy level the boxes come from; a tile holding such a ray is never empty.
//! 4. A proptest of item 1 on random volumes (sparse blobs, noise, masks; sizes down to
//!    one cell), random iso sets of 1-4 values (sample values among them, so thresholds
//!    at the ends of the value range and exactly on samples), random cameras and looks,
//!    with the boxes taken from a random hierarchy level.
//! 5. Hard cases, each with every exact method and every look: volumes of 1-2 cells
//!    along an axis, eyes on a face plane and inside an active node, grazing
//!    orthographic views along the faces, thresholds equal to the smallest and largest
//!    sample, rotated and skewed grids, ambient occlusion and colour by a field.
//!
//! The references are the renders and crossings of the uncut rays (`dda`'s for the
//! proptest), which do not use the culling code at all.

mod common;

use common::Rng;
use common::*;
use lipvol::clip::Clip;
use lipvol::colormap::Colormap;
use lipvol::crossing::{AllCrossings, IsoSet, Segment};
use lipvol::cull::{ActiveBoxes, CULL_TILE, TileSpans};
use lipvol::integrator::Occlusion;
use lipvol::integrator::{Caps, Light, Look, Solid, SurfaceStyle};
use lipvol::ray::IndexRay;
use lipvol::render::{Control, Frame, render_look};
use lipvol::stats::RayLog;
use lipvol::surface_color::{ColorSource, SurfaceColor};
use lipvol::{AnyVolume, Camera, Grid, Method, Prepared, Projection, Scene, Shading, Volume};
use proptest::prelude::*;

fn draw(scene: &Scene, m: Method, isos: &[f64], look: &Look, cam: &Camera, cull: bool) -> Frame {
    let p = scene.prepare_set(m, isos, &Default::default()).unwrap();
    draw_prepared(&p, look, cam, (40, 32), cull)
}

fn draw_prepared(
    p: &Prepared<'_>,
    look: &Look,
    cam: &Camera,
    (w, h): (usize, usize),
    cull: bool,
) -> Frame {
    let control = Control {
        no_culling: !cull,
        ..Control::default()
    };
    render_look(p, cam, w, h, look, &control).unwrap()
}

/// Every exact method, culled with the boxes of hierarchy level `level` (the default
/// choice when `None`), against the same method unculled: colour and depth bit for bit,
/// and the same ray count. Returns the rays culled.
fn same_at_level(
    scene: &Scene,
    cam: &Camera,
    isos: &[f64],
    look: &Look,
    size: (usize, usize),
    level: Option<usize>,
    what: &str,
) -> Result<u64, TestCaseError> {
    let mut culled = 0;
    for m in Method::ALL.iter().copied().filter(|m| m.is_exact()) {
        let mut p = scene.prepare_set(m, isos, &Default::default()).unwrap();
        if let Some(k) = level {
            let k = k.min(scene.hierarchy().levels.len() - 1);
            p.cull_boxes = Some(ActiveBoxes::of_level(scene.hierarchy(), k, &p.isos));
        }
        let want = draw_prepared(&p, look, cam, size, false);
        let got = draw_prepared(&p, look, cam, size, true);
        prop_assert_eq!(
            want.stats.culled_rays,
            0,
            "{} {}: culled without culling",
            what,
            m
        );
        prop_assert!(
            got.rgba == want.rgba,
            "{}: {} image differs with culling",
            what,
            m
        );
        prop_assert!(
            got.depth == want.depth,
            "{}: {} depth differs with culling",
            what,
            m
        );
        prop_assert_eq!(got.stats.rays, want.stats.rays, "{} {}", what, m);
        culled += got.stats.culled_rays;
    }
    Ok(culled)
}

/// A random camera: perspective or orthographic, at a random orbit, sometimes close enough
/// that the eye sits inside the volume, or looking from inside at a random point.
fn random_camera(g: &lipvol::Grid, rng: &mut Rng) -> Camera {
    let perspective = rng.unit() < 0.6;
    let projection = if perspective {
        Projection::Perspective {
            fov_deg: rng.range(15.0, 80.0),
        }
    } else {
        Projection::Orthographic {
            height: Camera::framing_height(g) * rng.range(0.4, 1.2),
        }
    };
    let (lo, hi) = g.world_bounds();
    if rng.unit() < 0.25 {
        let eye = std::array::from_fn(|a| rng.range(lo[a], hi[a]));
        let target = std::array::from_fn(|a| rng.range(lo[a], hi[a]));
        if let Ok(c) = Camera::look_at(eye, target, [0.3, 0.2, 1.0], projection) {
            return c;
        }
    }
    let diag = (0..3).map(|a| (hi[a] - lo[a]).powi(2)).sum::<f64>().sqrt();
    let distance = (rng.unit() < 0.7).then(|| diag * rng.range(0.2, 2.0));
    Camera::orbit(
        g,
        rng.range(-180.0, 180.0),
        rng.range(-80.0, 80.0),
        distance,
        projection,
    )
    .unwrap()
}

/// Sparse blobs in a u8 volume: most nodes empty, a few active clusters.
fn blobs(dims: [usize; 3], rng: &mut Rng, n: usize) -> AnyVolume {
    let centres: Vec<([f64; 3], f64)> = (0..n)
        .map(|_| {
            (
                std::array::from_fn(|a| rng.range(0.0, (dims[a] - 1) as f64)),
                rng.range(1.0, 4.0),
            )
        })
        .collect();
    AnyVolume::from_fn_f32(grid(dims, [1.0, 0.8, 1.3]), |i, j, k| {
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

fn looks(g: &lipvol::Grid) -> Vec<(Vec<f64>, Look)> {
    let shading = Shading::default();
    let (lo, hi) = g.world_bounds();
    let mid = std::array::from_fn::<f64, 3, _>(|a| 0.5 * (lo[a] + hi[a]));
    let mut clip = Clip::none();
    clip.add_plane([0.4, -0.3, 0.8], 0.4 * mid[0] - 0.3 * mid[1] + 0.8 * mid[2])
        .unwrap();
    let two = vec![
        SurfaceStyle {
            iso: 20.0,
            color: [0.9, 0.4, 0.2],
            opacity: 0.4,
        },
        SurfaceStyle {
            iso: 60.0,
            color: [0.2, 0.5, 0.9],
            opacity: 1.0,
        },
    ];
    vec![
        (vec![40.0], Look::headlight(shading)),
        (
            vec![40.0],
            Look {
                spp: 3,
                ..Look::headlight(shading)
            },
        ),
        (
            vec![20.0, 60.0],
            Look {
                surfaces: two,
                ..Look::headlight(shading)
            },
        ),
        (
            vec![40.0],
            Look {
                light: Light::Directional([0.3, -0.5, 1.0]),
                shadows: true,
                ..Look::headlight(shading)
            },
        ),
        (
            vec![40.0],
            Look {
                clip: clip.clone(),
                caps: Some(Caps {
                    solid: Solid::Above,
                    map: Colormap::Viridis,
                    range: (0.0, 100.0),
                }),
                ..Look::headlight(shading)
            },
        ),
        (
            vec![40.0],
            Look {
                clip,
                ..Look::headlight(shading)
            },
        ),
    ]
}

/// Renders with and without culling and asserts equality; returns the rays culled.
fn assert_same(scene: &Scene, cam: &Camera, isos: &[f64], look: &Look, what: &str) -> u64 {
    let mut culled = 0;
    for m in Method::ALL.iter().copied().filter(|m| m.is_exact()) {
        let want = draw(scene, m, isos, look, cam, false);
        let got = draw(scene, m, isos, look, cam, true);
        assert_eq!(
            want.stats.culled_rays, 0,
            "{what} {m}: culled without culling"
        );
        assert!(
            got.rgba == want.rgba,
            "{what}: {m} image differs with culling"
        );
        assert!(
            got.depth == want.depth,
            "{what}: {m} depth differs with culling"
        );
        assert_eq!(got.stats.rays, want.stats.rays, "{what} {m}");
        culled += got.stats.culled_rays;
    }
    culled
}

#[test]
fn culling_changes_no_pixel_of_any_exact_method() {
    let mut rng = Rng(0x5eed_c011);
    let mut culled = 0;
    let mut hits = 0;
    let mut rays = 0;
    for v in 0..4 {
        let dims = [[23, 19, 17], [30, 12, 21], [17, 17, 33], [26, 24, 9]][v];
        let scene = Scene::new(blobs(dims, &mut rng, 2 + v)).unwrap();
        let g = *scene.grid();
        for c in 0..5 {
            let cam = random_camera(&g, &mut rng);
            for (k, (isos, look)) in looks(&g).iter().enumerate() {
                let what = format!("volume {v} camera {c} look {k}");
                culled += assert_same(&scene, &cam, isos, look, &what);
                let f = draw(&scene, Method::Dda, isos, look, &cam, false);
                hits += f.depth.iter().filter(|d| d.is_finite()).count();
                rays += f.depth.len();
            }
        }
    }
    // Not vacuous: surfaces were drawn, and culling removed rays.
    assert!(hits > rays / 20, "only {hits} of {rays} pixels hit");
    assert!(culled > 0, "no ray was culled");
}

/// One active 4^3-cell node (a single raised sample inside it), seen from above with one
/// world unit per pixel, so that the padded box's projected edges fall on tile edges;
/// the camera then moves across them in sub-pixel steps, and turns to perspective views
/// whose silhouette grazes tile edges.
#[test]
fn a_single_active_node_at_tile_edges() {
    let dims = [33usize, 33, 33];
    let g = grid(dims, [1.0; 3]);
    let mut data = vec![0f32; g.sample_count()];
    let at = |x: usize, y: usize, z: usize| x + dims[0] * (y + dims[1] * z);
    // Sample (10, 10, 10) lies inside node (2, 2, 2) (cells 8..12); its cells 9..10 hold
    // the bump. The node's padded box is [8 - pad, 12 + pad]^3 (`cull::BOX_PAD`).
    let (lo, hi) = (8.0 - lipvol::cull::BOX_PAD, 12.0 + lipvol::cull::BOX_PAD);
    data[at(10, 10, 10)] = 1.0;
    let scene = Scene::new(AnyVolume::F32(Volume::new(g, data).unwrap())).unwrap();
    let boxes = scene
        .prepare(Method::Dda, 0.5)
        .unwrap()
        .cull_boxes
        .clone()
        .unwrap();
    assert_eq!(boxes.len(), 1, "one active node");
    let shading = Shading::default();
    let mut hits = 0;
    let mut culled = 0;
    for step in 0..12 {
        let shift = step as f64 / 4.0;
        // 40 x 32 pixels, 32 world units tall: world x = hi (the box's padded high
        // face) at pixel 16 (a tile edge) for shift 0.
        let eye = [hi - 16.0 + 20.0 + shift, lo + 16.0 - 8.0 - shift, 60.0];
        let cams = [
            ortho_down(eye, 32.0),
            Camera::look_at(
                [10.0 + shift, 10.0 - 0.5 * shift, 40.0],
                [hi, hi, 10.0],
                [0.0, 1.0, 0.0],
                Projection::Perspective { fov_deg: 30.0 },
            )
            .unwrap(),
            Camera::look_at(
                [10.0, 10.0, 10.0 + 0.1 * shift],
                [30.0, 30.0 - shift, 30.0],
                [0.0, 0.0, 1.0],
                Projection::Perspective { fov_deg: 60.0 },
            )
            .unwrap(),
        ];
        for (c, cam) in cams.iter().enumerate() {
            for (isos, look) in [
                (vec![0.5], Look::headlight(shading)),
                (
                    vec![0.5],
                    Look {
                        spp: 2,
                        ..Look::headlight(shading)
                    },
                ),
            ] {
                let what = format!("step {step} camera {c} spp {}", look.spp);
                culled += assert_same(&scene, cam, &isos, &look, &what);
                let f = draw(&scene, Method::Dda, &isos, &look, cam, false);
                hits += f.depth.iter().filter(|d| d.is_finite()).count();
            }
        }
    }
    assert!(hits > 0, "the bump was never seen");
    assert!(culled > 0, "nothing was culled");
}

/// Every crossing of the uncut ray through `(fx, fy)` (found by `dda`).
fn crossings_of(
    p: &lipvol::Prepared<'_>,
    cam: &Camera,
    fx: f64,
    fy: f64,
    w: usize,
    h: usize,
) -> Vec<f64> {
    let ray = cam.ray_at(fx, fy, w, h);
    let Some(iray) = IndexRay::new(&p.grid, &ray) else {
        return Vec::new();
    };
    let mut sink = AllCrossings::default();
    p.crossings(&iray, &Segment::WHOLE, &mut sink, &mut RayLog::new())
        .unwrap();
    sink.crossings.iter().map(|c| c.t).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// No crossing of a primary ray lies outside its tile's interval, for the boxes of
    /// every hierarchy level.
    #[test]
    fn no_crossing_lies_outside_its_tile_interval(
        seed in 1u64..u64::MAX,
        dims in prop::array::uniform3(6usize..28),
        level in 0usize..3,
        n_isos in 1usize..3,
    ) {
        let mut rng = Rng(seed);
        let scene = Scene::new(blobs(dims, &mut rng, 3)).unwrap();
        let g = *scene.grid();
        let cam = random_camera(&g, &mut rng);
        let isos: Vec<f64> = [35.0, 70.0][..n_isos].to_vec();
        let p = scene.prepare_set(Method::Dda, &isos, &Default::default()).unwrap();
        let h = scene.hierarchy();
        let level = level.min(h.levels.len() - 1);
        let boxes = ActiveBoxes::of_level(h, level, &IsoSet::new(&isos).unwrap());
        let (w, hh) = (27usize, 21usize);
        let spans = TileSpans::new(&boxes, &g, &cam, w, hh);
        let mut found = 0;
        for py in 0..hh {
            for px in 0..w {
                let span = spans.span(px, py);
                // The centre and two sub-pixel positions near the pixel's corners.
                for (dx, dy) in [(0.5, 0.5), (0.01, 0.01), (0.99, 0.97)] {
                    for t in crossings_of(&p, &cam, px as f64 + dx, py as f64 + dy, w, hh) {
                        found += 1;
                        prop_assert!(
                            !span.is_empty() && span.t0 <= t && t <= span.t1,
                            "pixel ({px}, {py}) + ({dx}, {dy}) tile {:?}: crossing at {t} outside {:?}",
                            (px / CULL_TILE, py / CULL_TILE),
                            span
                        );
                    }
                }
            }
        }
        // Which cases hit anything at all is the generator's business; the crossings
        // found are what the property was checked on.
        let _ = found;
    }
}

/// The proptest's cases are not all misses: on a fixed volume and a framing camera the
/// same check meets many crossings, and culling leaves many tiles empty.
#[test]
fn the_interval_check_meets_crossings_and_empty_tiles() {
    let mut rng = Rng(99);
    let scene = Scene::new(blobs([28, 25, 22], &mut rng, 6)).unwrap();
    let g = *scene.grid();
    let cam = Camera::orbit(
        &g,
        30.0,
        20.0,
        None,
        Projection::Perspective { fov_deg: 30.0 },
    )
    .unwrap();
    let p = scene.prepare(Method::Dda, 35.0).unwrap();
    let boxes = ActiveBoxes::of_level(scene.hierarchy(), 0, &IsoSet::one(35.0));
    let (w, h) = (64usize, 48usize);
    let spans = TileSpans::new(&boxes, &g, &cam, w, h);
    let mut found = 0;
    for py in 0..h {
        for px in 0..w {
            let span = spans.span(px, py);
            for t in crossings_of(&p, &cam, px as f64 + 0.5, py as f64 + 0.5, w, h) {
                found += 1;
                assert!(!span.is_empty() && span.t0 <= t && t <= span.t1);
            }
        }
    }
    let (empty, total) = spans.empty_tiles();
    assert!(found > 200, "only {found} crossings");
    assert!(
        empty > total / 5 && empty < total,
        "{empty} of {total} tiles empty"
    );
}

/// The looks of the proptest and the hard cases for the iso set `isos`: the plain
/// integrator, 2 x 2 samples, a composite of every value (translucent but the last),
/// shadows, ambient occlusion, colour by value and by gradient, and a clip plane through
/// the volume with caps (the caps start where no node need be active).
fn looks_for(vol: &AnyVolume, isos: &[f64]) -> Vec<Look> {
    let shading = Shading::default();
    let g = vol.grid();
    let (lo, hi) = g.world_bounds();
    let mid: [f64; 3] = std::array::from_fn(|a| 0.5 * (lo[a] + hi[a]));
    let n = [0.5, 0.7, -0.4];
    let mut clip = Clip::none();
    clip.add_plane(n, n[0] * mid[0] + n[1] * mid[1] + n[2] * mid[2])
        .unwrap();
    let mut sorted = isos.to_vec();
    sorted.sort_by(f64::total_cmp);
    let surfaces: Vec<SurfaceStyle> = sorted
        .iter()
        .enumerate()
        .map(|(i, &iso)| SurfaceStyle {
            iso,
            color: [0.9, 0.3 + 0.2 * i as f64, 0.2],
            opacity: if i + 1 == sorted.len() { 1.0 } else { 0.45 },
        })
        .collect();
    let by = |s: ColorSource| Some(SurfaceColor::new(s, Colormap::Magma, vol, None).unwrap());
    let base = Look::headlight(shading);
    vec![
        base.clone(),
        Look {
            spp: 2,
            ..base.clone()
        },
        Look {
            surfaces,
            ..base.clone()
        },
        Look {
            light: Light::Point([hi[0] + 3.0, lo[1] - 2.0, hi[2] + 5.0]),
            shadows: true,
            ..base.clone()
        },
        Look {
            occlusion: Some(Occlusion {
                rays: 6,
                radius: 4.0,
            }),
            ..base.clone()
        },
        Look {
            color: by(ColorSource::Value),
            ..base.clone()
        },
        Look {
            color: by(ColorSource::Gradient),
            ..base.clone()
        },
        Look {
            clip,
            caps: Some(Caps {
                solid: Solid::Above,
                map: Colormap::Viridis,
                range: vol.value_range(),
            }),
            ..base
        },
    ]
}

/// A random volume of one of four kinds: sparse blobs (f32), uniform noise (u8: almost
/// every node active), a sparse mask (u8: isolated voxels, the tiniest surfaces), a smooth
/// ramp with a bump (f32).
fn random_volume(kind: usize, dims: [usize; 3], rng: &mut Rng) -> AnyVolume {
    match kind % 4 {
        0 => {
            let n = 1 + rng.below(3);
            blobs(dims, rng, n)
        }
        1 => noise_u8(dims, rng),
        2 => mask_u8(dims, rng, 0.03),
        _ => {
            let c: [f64; 3] = std::array::from_fn(|a| rng.range(0.0, dims[a] as f64));
            volume_f32(dims, [0.7, 1.1, 0.9], move |x, y, z| {
                let d2 = (x - c[0]).powi(2) + (y - c[1]).powi(2) + (z - c[2]).powi(2);
                0.5 * x + 40.0 * (-d2 / 9.0).exp()
            })
        }
    }
}

/// 1-4 iso-values of `vol`: sample values (an end of the range among them when `ends`),
/// or values strictly inside the range.
fn random_isos(vol: &AnyVolume, n: usize, ends: bool, rng: &mut Rng) -> Vec<f64> {
    let (lo, hi) = vol.value_range();
    let samples = samples_f64(vol);
    let mut out: Vec<f64> = Vec::new();
    if ends {
        out.push(if rng.unit() < 0.5 { lo } else { hi });
    }
    while out.len() < n {
        let v = if rng.unit() < 0.5 {
            samples[rng.below(samples.len())]
        } else {
            rng.range(lo, hi)
        };
        if !out.contains(&v) {
            out.push(v);
        }
        if lo == hi {
            break;
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    /// With culling, every exact method's image and depth equal those of its uncut rays,
    /// bit for bit, on random volumes, iso sets, cameras and looks, with the boxes of a
    /// random hierarchy level (or the default choice).
    #[test]
    fn images_with_culling_equal_those_without(
        seed in 1u64..u64::MAX,
        kind in 0usize..4,
        dims in prop::array::uniform3(2usize..22),
        n_isos in 1usize..5,
        ends in any::<bool>(),
        level in prop::option::of(0usize..4),
        look in 0usize..8,
    ) {
        let mut rng = Rng(seed);
        let vol = random_volume(kind, dims, &mut rng);
        let isos = random_isos(&vol, n_isos, ends, &mut rng);
        let look = looks_for(&vol, &isos).swap_remove(look);
        let scene = Scene::new(vol).unwrap();
        let cam = random_camera(scene.grid(), &mut rng);
        let what = format!("kind {kind} dims {dims:?} isos {isos:?} camera {cam:?}");
        same_at_level(&scene, &cam, &isos, &look, (21, 17), level, &what)?;
    }
}

/// The hard cases, each with every exact method and every look, and the boxes of every
/// hierarchy level: see the module notes (5).
#[test]
fn hard_cases_draw_the_same_with_culling() {
    let mut rng = Rng(0xc0ff_ee11);
    let mut culled = 0;
    let mut hits = 0;
    let mut cases = 0;
    // Thin volumes: one or two cells along some axis, and a single cell.
    let thin: Vec<AnyVolume> = [[2, 2, 2], [2, 9, 7], [11, 3, 2], [3, 2, 13], [17, 15, 2]]
        .iter()
        .map(|&d| random_volume(3, d, &mut rng))
        .collect();
    // Sparse volumes on rotated and skewed grids.
    let oblique: Vec<AnyVolume> = [
        [[0.8, 0.6, 0.0], [-0.6, 0.8, 0.0], [0.0, 0.0, 1.0]],
        [[1.0, 0.0, 0.0], [0.45, 0.9, 0.0], [0.2, -0.3, 0.93]],
        // Strongly sheared (the columns, the axes, are x, (0.95, 0.31, 0) and
        // (0.9, 0.1, 0.42) normalised: sigma_min about 0.2), where a distance bound from
        // the spacing alone, without sigma_min, overshoots.
        [[1.0, 0.95, 0.9], [0.0, 0.31, 0.1], [0.0, 0.0, 0.42]],
    ]
    .iter()
    .map(|&dir| {
        let v = blobs([19, 14, 16], &mut rng, 3);
        let g = v.grid().with_direction(dir).unwrap();
        placed(&v, g)
    })
    .collect();
    let sparse = [
        blobs([24, 20, 18], &mut rng, 2),
        mask_u8([14, 14, 14], &mut rng, 0.01),
    ];
    for vol in thin.iter().chain(&oblique).chain(&sparse) {
        let (lo, hi) = vol.value_range();
        let samples = samples_f64(vol);
        let mid = samples[samples.len() / 2];
        // The smallest and largest sample, one inside the range, and a set of several.
        let mut sets = vec![vec![lo], vec![hi], vec![0.5 * (lo + hi)]];
        let mut several = vec![lo, hi, 0.3 * lo + 0.7 * hi];
        if mid != lo && mid != hi && !several.contains(&mid) {
            several.push(mid);
        }
        sets.push(several);
        let scene = Scene::new(vol.clone()).unwrap();
        let g = *scene.grid();
        for (c, cam) in hard_cameras(&g).iter().enumerate() {
            for isos in &sets {
                for (l, look) in looks_for(vol, isos).iter().enumerate() {
                    // Every level for the plain and the composite look (the others
                    // differ from these after the primary ray, not in its interval).
                    let levels: &[Option<usize>] = if l == 0 || l == 2 {
                        &[None, Some(0), Some(1), Some(2)]
                    } else {
                        &[None]
                    };
                    for &level in levels {
                        let what = format!(
                            "dims {:?} camera {c} isos {isos:?} look {l} level {level:?}",
                            g.dims
                        );
                        culled += same_at_level(&scene, cam, isos, look, (19, 13), level, &what)
                            .unwrap_or_else(|e| panic!("{e}"));
                        cases += 1;
                    }
                    let f = draw_prepared(
                        &scene
                            .prepare_set(Method::Dda, isos, &Default::default())
                            .unwrap(),
                        look,
                        cam,
                        (19, 13),
                        false,
                    );
                    hits += f.depth.iter().filter(|d| d.is_finite()).count();
                }
            }
        }
    }
    assert!(cases > 1000, "{cases} cases");
    assert!(hits > 10_000, "only {hits} pixels hit a surface");
    assert!(culled > 10_000, "only {culled} rays culled");
}

/// The samples as `f64`.
fn samples_f64(v: &AnyVolume) -> Vec<f64> {
    use lipvol::volume::Voxel;
    lipvol::with_volume!(v, v => v.samples().iter().map(|&x| x.to_f64()).collect())
}

/// The same samples on another grid.
fn placed(v: &AnyVolume, grid: Grid) -> AnyVolume {
    let data: Vec<f32> = samples_f64(v).iter().map(|&x| x as f32).collect();
    AnyVolume::F32(Volume::new(grid, data).unwrap())
}

/// Cameras that stress the intervals: framing orbits (perspective and orthographic), an
/// eye on a face plane looking along it, an eye inside the volume (inside an active node
/// when there is one in the middle), and orthographic views along a face and an edge.
fn hard_cameras(g: &Grid) -> Vec<Camera> {
    let (lo, hi) = g.world_bounds();
    let mid: [f64; 3] = std::array::from_fn(|a| 0.5 * (lo[a] + hi[a]));
    let persp = Projection::Perspective { fov_deg: 50.0 };
    let ortho = Projection::Orthographic {
        height: Camera::framing_height(g),
    };
    let mut cams = vec![
        Camera::orbit(g, 30.0, 25.0, None, persp).unwrap(),
        Camera::orbit(g, -120.0, -40.0, None, ortho).unwrap(),
    ];
    let up = [0.1, 0.2, 1.0];
    let at = |eye: [f64; 3], target: [f64; 3], p: Projection| Camera::look_at(eye, target, up, p);
    // On the plane of the low-z face (the volume's own corner points), looking along it.
    let face_eye = [lo[0] - 2.0, mid[1], lo[2]];
    cams.extend(at(face_eye, [hi[0], mid[1] + 0.3, lo[2]], persp));
    // Inside, at the centre, looking at a corner and at the opposite one.
    cams.extend(at(mid, hi, persp));
    cams.extend(at(mid, lo, Projection::Perspective { fov_deg: 120.0 }));
    // Orthographic rays in the plane of a face (grazing it), and along an edge direction.
    cams.extend(at(
        [mid[0], lo[1] - 5.0, lo[2]],
        [mid[0], hi[1], lo[2]],
        ortho,
    ));
    cams.extend(at(
        [lo[0] - 3.0, lo[1] - 3.0, mid[2]],
        [hi[0], hi[1], mid[2]],
        ortho,
    ));
    // Orthographic with the image plane through the middle of the volume.
    cams.extend(at(mid, [mid[0] + 1.0, mid[1] + 0.5, mid[2] - 0.2], ortho));
    cams
}
