//! Blocks of a volume (`lipvol::window`), rendered apart and merged by minimum depth, give
//! the whole volume's render bit for bit: depth and colour, for uneven blocks, blocks two
//! cells wide, rays lying in the blocks' shared faces, several thresholds and sample types.
//! The oracle is `render::render` of the whole volume (the default method and `dda`).

mod common;

use lipvol::ray::{IndexRay, Ray};
use lipvol::render::{self, Control};
use lipvol::stats::RayLog;
use lipvol::window::{self, Block, BlockFrame, HALO};
use lipvol::{AnyVolume, Camera, Grid, Method, Projection, Scene, Shading, Volume, Voxel};

/// Cuts `v` at the sample planes `cuts[a]` (interior indices, ascending) into blocks that
/// share their face samples, each stored with its halo.
fn blocks_of<T: Voxel>(v: &Volume<T>, cuts: [&[usize]; 3]) -> Vec<Block>
where
    Volume<T>: Into<AnyVolume>,
{
    let g = *v.grid();
    let n = g.dims;
    let bounds = |a: usize| {
        let mut b = vec![0];
        b.extend_from_slice(cuts[a]);
        b.push(n[a] - 1);
        b
    };
    let (bx, by, bz) = (bounds(0), bounds(1), bounds(2));
    let mut out = Vec::new();
    for z in bz.windows(2) {
        for y in by.windows(2) {
            for x in bx.windows(2) {
                let lo = [x[0], y[0], z[0]];
                let hi = [x[1], y[1], z[1]];
                let s_lo = [0, 1, 2].map(|a| lo[a].saturating_sub(HALO));
                let s_hi = [0, 1, 2].map(|a| (hi[a] + 1 + HALO).min(n[a]));
                let dims = [0, 1, 2].map(|a| s_hi[a] - s_lo[a]);
                let mut samples = Vec::with_capacity(dims[0] * dims[1] * dims[2]);
                for k in s_lo[2]..s_hi[2] {
                    for j in s_lo[1]..s_hi[1] {
                        for i in s_lo[0]..s_hi[0] {
                            samples.push(v.samples()[g.index(i, j, k)]);
                        }
                    }
                }
                let local = Grid::new(dims, g.spacing, [0.0; 3]).unwrap();
                let stored = Volume::new(local, samples).unwrap().into();
                out.push(Block::new(g, s_lo, stored, lo, hi).unwrap());
            }
        }
    }
    out
}

trait At {
    fn pixels(&self, width: usize) -> Vec<usize>;
    fn entry_at(&self, i: usize, width: usize) -> u8;
    fn hit_at(&self, i: usize, width: usize, side: usize) -> f64;
}

impl At for BlockFrame {
    /// The image pixels of the footprint.
    fn pixels(&self, width: usize) -> Vec<usize> {
        (self.y0..self.y0 + self.h)
            .flat_map(|y| (self.x0..self.x0 + self.w).map(move |x| y * width + x))
            .collect()
    }
    fn entry_at(&self, i: usize, width: usize) -> u8 {
        let (x, y) = (i % width, i / width);
        let inside =
            (self.x0..self.x0 + self.w).contains(&x) && (self.y0..self.y0 + self.h).contains(&y);
        if inside {
            self.entry[(y - self.y0) * self.w + x - self.x0]
        } else {
            0
        }
    }
    fn hit_at(&self, i: usize, width: usize, side: usize) -> f64 {
        let (x, y) = (i % width, i / width);
        self.hit[side][(y - self.y0) * self.w + x - self.x0]
    }
}

/// Merges the blocks' frames: the side comes from the block holding each ray's entry,
/// the depth is the minimum over blocks for that side, the colour that block's.
fn merge(frames: &[BlockFrame], width: usize, height: usize, bg: [u8; 4]) -> (Vec<f32>, Vec<u8>) {
    let mut entry = vec![0u8; width * height];
    for f in frames {
        for y in 0..f.h {
            for x in 0..f.w {
                let i = (f.y0 + y) * width + f.x0 + x;
                entry[i] = entry[i].max(f.entry[y * f.w + x]);
            }
        }
    }
    let mut depth = vec![f64::INFINITY; width * height];
    let mut rgba: Vec<u8> = bg
        .iter()
        .copied()
        .cycle()
        .take(4 * width * height)
        .collect();
    for f in frames {
        for y in 0..f.h {
            for x in 0..f.w {
                let (i, j) = ((f.y0 + y) * width + f.x0 + x, y * f.w + x);
                if entry[i] == 0 {
                    continue;
                }
                let s = entry[i] as usize - 1;
                if f.hit[s][j] < depth[i] {
                    depth[i] = f.hit[s][j];
                    rgba[4 * i..4 * i + 4].copy_from_slice(&f.rgba[s][4 * j..4 * j + 4]);
                }
            }
        }
    }
    (depth.iter().map(|&t| t as f32).collect(), rgba)
}

fn check(volume: AnyVolume, blocks: &[Block], camera: &Camera, isos: &[f64], size: (usize, usize)) {
    let (w, h) = size;
    let shading = Shading::default();
    let scene = Scene::new(volume).unwrap();
    for &iso in isos {
        let frames: Vec<BlockFrame> = blocks
            .iter()
            .map(|b| b.render(camera, w, h, iso, &shading).unwrap())
            .collect();
        let (depth, rgba) = merge(&frames, w, h, shading.background);
        // The two-round form (`lipvol.dask`'s): depths without colours, then only each
        // pixel's kept hit shaded, by the block that found it.
        let bare: Vec<BlockFrame> = blocks
            .iter()
            .map(|b| b.render_depths(camera, w, h, iso).unwrap())
            .collect();
        assert!(bare.iter().all(|f| f.rgba.iter().all(|c| c.is_empty())));
        let mut late = shading.background.repeat(w * h);
        let mut best = vec![(f64::INFINITY, usize::MAX); w * h];
        let entry = |i: usize| bare.iter().map(|f| f.entry_at(i, w)).max().unwrap();
        for (b, f) in bare.iter().enumerate() {
            for i in f.pixels(w) {
                let e = entry(i);
                if e > 0 && f.hit_at(i, w, e as usize - 1) < best[i].0 {
                    best[i] = (f.hit_at(i, w, e as usize - 1), b);
                }
            }
        }
        for (b, block) in blocks.iter().enumerate() {
            let mine: Vec<usize> = (0..w * h).filter(|&i| best[i].1 == b).collect();
            let ts: Vec<f64> = mine.iter().map(|&i| best[i].0).collect();
            let px: Vec<u64> = mine.iter().map(|&i| i as u64).collect();
            let c = block
                .shade_pixels(camera, (w, h), &px, &ts, &shading)
                .unwrap();
            for (k, &i) in mine.iter().enumerate() {
                late[4 * i..4 * i + 4].copy_from_slice(&c[4 * k..4 * k + 4]);
            }
        }
        assert!(
            late == rgba,
            "iso {iso}: shading the kept hits alone gives other colours"
        );
        for method in [Method::DEFAULT, Method::Dda] {
            let prepared = scene.prepare(method, iso).unwrap();
            let whole =
                render::render(&prepared, camera, w, h, &shading, &Control::default()).unwrap();
            let hits = whole.depth.iter().filter(|d| d.is_finite()).count();
            assert!(
                hits > w * h / 20,
                "iso {iso}: too few hits ({hits}) to test anything"
            );
            let differ = (0..w * h)
                .filter(|&i| depth[i].to_bits() != whole.depth[i].to_bits())
                .count();
            assert_eq!(differ, 0, "iso {iso}, {method:?}: {differ} depths differ");
            assert!(rgba == whole.rgba, "iso {iso}, {method:?}: colours differ");
        }
    }
}

/// A smooth u8 field whose surfaces fill most views: [`waves`] quantised to 0..255.
fn blobs(dims: [usize; 3]) -> Volume<u8> {
    let w = waves(dims);
    let g = Grid::new(dims, [1.0; 3], [0.0; 3]).unwrap();
    let s = w
        .samples()
        .iter()
        .map(|&v| (127.5 + 55.0 * v).clamp(0.0, 255.0) as u8)
        .collect();
    Volume::new(g, s).unwrap()
}

/// A smooth f32 field with spacing and origin that are not round numbers.
fn waves(dims: [usize; 3]) -> Volume<f32> {
    let g = Grid::new(dims, [0.7, 1.3, 0.9], [-3.1, 2.2, 0.4]).unwrap();
    let mut s = Vec::new();
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let (x, y, z) = (i as f32 * 0.37, j as f32 * 0.29, k as f32 * 0.41);
                s.push(x.sin() * y.cos() + (z * 0.8).sin() + 0.1 * (x * y).sin());
            }
        }
    }
    Volume::new(g, s).unwrap()
}

#[test]
fn uneven_blocks_perspective_match_the_whole_render() {
    let v = blobs([29, 23, 19]);
    let g = *v.grid();
    let blocks = blocks_of(&v, [&[5, 6, 17], &[11], &[2, 4, 13]]);
    let cam = Camera::orbit(
        &g,
        -60.0,
        35.0,
        None,
        Projection::Perspective { fov_deg: 30.0 },
    )
    .unwrap();
    check(v.into(), &blocks, &cam, &[120.0, 128.0, 136.0], (96, 80));
}

#[test]
fn float_field_on_an_odd_grid_matches() {
    let v = waves([26, 21, 17]);
    let g = *v.grid();
    let blocks = blocks_of(&v, [&[3, 13, 14], &[7, 9], &[8]]);
    let cam = Camera::orbit(
        &g,
        20.0,
        -25.0,
        None,
        Projection::Perspective { fov_deg: 40.0 },
    )
    .unwrap();
    check(v.into(), &blocks, &cam, &[0.3, -0.5, 1.1], (90, 70));
}

/// Orthographic rays along each axis, one per pixel through integer sample coordinates:
/// every ray lies in sample planes, among them the blocks' shared faces.
#[test]
fn rays_in_block_faces_match() {
    let n = 17;
    let v = blobs([n, n, n]);
    let blocks = blocks_of(&v, [&[4, 8, 9], &[6, 12], &[3, 10]]);
    let c = (n - 1) as f64 / 2.0;
    // 2 * (n - 1) pixels over a view of n - 1 units: pixel centres at c + (p + 0.5)/2 - (n-1)/2,
    // shifted by a quarter so they land on multiples of 1/2 (integers among them).
    let size = 2 * (n - 1);
    let half = 0.25;
    for (eye, up) in [
        ([c + half, c + half, -20.0], [0.0, 1.0, 0.0]),
        ([c + half, -20.0, c + half], [0.0, 0.0, 1.0]),
        ([40.0, c + half, c + half], [0.0, 0.0, 1.0]),
    ] {
        let target = eye.map(|e| if e == -20.0 || e == 40.0 { c } else { e });
        let cam = Camera::look_at(
            eye,
            target,
            up,
            Projection::Orthographic {
                height: (n - 1) as f64,
            },
        )
        .unwrap();
        // Check that some rays do lie on integer planes (even pixels land on integers).
        let r = cam.ray(8, 8, size, size);
        assert!(
            r.origin.iter().filter(|x| x.fract() == 0.0).count() >= 2,
            "{:?}",
            r.origin
        );
        check(
            v.clone().into(),
            &blocks,
            &cam,
            &[100.0, 128.0],
            (size, size),
        );
    }
}

/// Random interior cut planes along each axis (0 to 3 per axis, some one cell apart).
fn random_cuts(n: [usize; 3], rng: &mut common::Rng) -> [Vec<usize>; 3] {
    std::array::from_fn(|a| {
        let mut c: Vec<usize> = (0..rng.below(4)).map(|_| 1 + rng.below(n[a] - 2)).collect();
        c.sort_unstable();
        c.dedup();
        c
    })
}

/// The rays every block test traces on grid `g` cut at `cuts`: random rays, rays along
/// lattice faces and edges, rays starting inside, axis-parallel rays in the blocks' shared
/// faces and along their shared edges, and rays aimed at shared edges and corners.
fn test_rays(g: &Grid, cuts: &[Vec<usize>; 3], rng: &mut common::Rng) -> Vec<Ray> {
    let dims = g.dims;
    let mut rays: Vec<Ray> = (0..300).map(|_| common::random_ray(g, rng)).collect();
    rays.extend(common::face_and_edge_rays(g));
    rays.extend(common::inside_rays(g, rng, 100));
    // Axis-parallel rays in the blocks' shared faces and along their shared edges.
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for &u in cuts[b].iter().chain([&0]) {
            for &w in cuts[c].iter().chain([&(dims[c] - 1)]) {
                for off in [0.0, 0.5] {
                    let mut p = [0.0; 3];
                    p[a] = -1.0;
                    p[b] = u as f64;
                    p[c] = w as f64 + off;
                    let mut d = [0.0; 3];
                    d[a] = 1.0;
                    let o = g.index_to_world(p);
                    rays.push(Ray::new(o, d).unwrap());
                    let mut q = p;
                    q[a] = dims[a] as f64;
                    rays.push(Ray::new(g.index_to_world(q), [-d[0], -d[1], -d[2]]).unwrap());
                }
            }
        }
    }
    // Rays aimed at the blocks' shared edges and corners (two or three coordinates on
    // cut planes), from outside and from inside.
    for _ in 0..120 {
        let pick = |a: usize, rng: &mut common::Rng| -> f64 {
            if !cuts[a].is_empty() && rng.unit() < 0.8 {
                cuts[a][rng.below(cuts[a].len())] as f64
            } else {
                rng.range(0.0, (dims[a] - 1) as f64)
            }
        };
        let target = [pick(0, rng), pick(1, rng), pick(2, rng)];
        let from = common::random_ray(g, rng).origin;
        let t = g.index_to_world(target);
        if let Some(r) = Ray::new(from, [t[0] - from[0], t[1] - from[1], t[2] - from[2]]) {
            rays.push(r);
        }
    }
    rays
}

/// Every ray's first hit from the blocks' answers ([`window::first_hit`]) against the
/// whole volume's `dda` and default method, bit for bit, on random volumes (u8 noise,
/// masks with faces exactly at the threshold, smooth f32 with odd spacing), random block
/// splits, and random rays, rays along lattice faces and edges (in shared block faces),
/// and rays starting inside.
#[test]
fn random_rays_through_random_splits_match() {
    let mut rng = common::Rng(0x005e_ed14);
    let mut hits = 0;
    let mut rays_tested = 0;
    for case in 0..18 {
        let dims = [6 + rng.below(14), 6 + rng.below(14), 6 + rng.below(14)];
        let (volume, isos): (AnyVolume, Vec<f64>) = match case % 3 {
            0 => (common::noise_u8(dims, &mut rng), vec![100.0, 128.0, 200.0]),
            // Values 0/255: the threshold 255 is met exactly on whole faces.
            1 => (
                common::mask_u8(dims, &mut rng, 0.3),
                vec![127.5, 255.0, 0.0],
            ),
            _ => {
                let g = Grid::new(dims, [0.7, 1.3, 0.9], [-3.1, 2.2, 0.4]).unwrap();
                let v = AnyVolume::from_fn_f32(g, |i, j, k| {
                    let (x, y, z) = (i as f32 * 0.43, j as f32 * 0.31, k as f32 * 0.27);
                    x.sin() * y.cos() + (z * 0.8).sin()
                });
                (v, vec![0.2, -0.4, 0.9])
            }
        };
        let cuts = random_cuts(dims, &mut rng);
        let blocks =
            lipvol::with_volume!(&volume, v => blocks_of(v, [&cuts[0], &cuts[1], &cuts[2]]));
        let scene = Scene::new(volume).unwrap();
        let g = *scene.grid();
        let rays = test_rays(&g, &cuts, &mut rng);
        for &iso in &isos {
            let methods = [Method::Dda, Method::DEFAULT];
            let prepared: Vec<_> = methods
                .iter()
                .map(|&m| scene.prepare(m, iso).unwrap())
                .collect();
            for (r, ray) in rays.iter().enumerate() {
                let Some(iray) = IndexRay::new(&g, ray) else {
                    continue;
                };
                rays_tested += 1;
                let answers: Vec<_> = blocks
                    .iter()
                    .map(|b| b.trace_ray(&iray, iso).unwrap())
                    .collect();
                let got = window::first_hit(answers.iter().copied());
                // Exactly one block holds the ray's first cell.
                assert_eq!(
                    answers.iter().filter(|a| a.entry > 0).count(),
                    1,
                    "case {case} ray {r}"
                );
                for (m, p) in methods.iter().zip(&prepared) {
                    let want = p.first_hit(&iray, &mut RayLog::new());
                    assert_eq!(
                        got.map(f64::to_bits),
                        want.map(f64::to_bits),
                        "case {case} dims {dims:?} cuts {cuts:?} iso {iso} {m:?} ray {r} {ray:?}: blocks {got:?}, whole {want:?}"
                    );
                }
                hits += got.is_some() as usize;
            }
        }
    }
    assert!(
        hits > rays_tested / 5,
        "only {hits} of {rays_tested} rays hit"
    );
}

/// Cameras with the eye inside the volume (perspective, rays starting in every block)
/// and orthographic views whose rays start inside: the merged frame equals the whole
/// render, pixel for pixel.
#[test]
fn eye_inside_the_volume_matches() {
    let v = blobs([24, 20, 18]);
    let g = *v.grid();
    let blocks = blocks_of(&v, [&[7, 8, 15], &[10], &[4, 12]]);
    let c = g.centre();
    let cams = [
        Camera::look_at(
            c,
            [c[0] + 10.0, c[1] + 3.0, c[2] - 2.0],
            [0.0, 0.0, 1.0],
            Projection::Perspective { fov_deg: 90.0 },
        )
        .unwrap(),
        Camera::look_at(
            [7.0, 10.0, 4.0],
            [20.0, 0.0, 17.0],
            [0.0, 0.0, 1.0],
            Projection::Perspective { fov_deg: 120.0 },
        )
        .unwrap(),
        Camera::look_at(
            [c[0], c[1], 9.0],
            [c[0] + 1.0, c[1] + 0.5, 9.0],
            [0.0, 0.0, 1.0],
            Projection::Orthographic { height: 14.0 },
        )
        .unwrap(),
    ];
    for cam in &cams {
        check(
            v.clone().into(),
            &blocks,
            cam,
            &[110.0, 128.0, 140.0],
            (64, 48),
        );
    }
}

/// The union of the blocks' surface boxes is the box the whole hierarchy frames.
#[test]
fn blocks_frame_the_surface_box() {
    let mut rng = common::Rng(77);
    for case in 0..6 {
        let dims = [9 + rng.below(20), 9 + rng.below(20), 9 + rng.below(20)];
        let v = match common::mask_u8(dims, &mut rng, 0.002) {
            AnyVolume::U8(v) => v,
            _ => unreachable!(),
        };
        let cuts = random_cuts(dims, &mut rng);
        let blocks = blocks_of(&v, [&cuts[0], &cuts[1], &cuts[2]]);
        let scene = Scene::new(v.into()).unwrap();
        for iso in [0.0, 100.0, 255.0, 300.0] {
            let boxes: Vec<_> = blocks.iter().filter_map(|b| b.surface_cells(iso)).collect();
            let got = (!boxes.is_empty()).then(|| {
                let lo = [0, 1, 2].map(|a| boxes.iter().map(|b| b.0[a]).min().unwrap());
                let hi = [0, 1, 2].map(|a| boxes.iter().map(|b| b.1[a]).max().unwrap());
                lipvol::view::cell_box_to_world(scene.grid(), lo, hi)
            });
            assert_eq!(
                got,
                lipvol::view::surface_box(&scene, iso),
                "case {case} cuts {cuts:?} iso {iso}"
            );
        }
    }
}

/// What a block will hold, planned before its samples are read, is what it holds once
/// built (a cache bounded in bytes evicts by the plan); the build's peak is not less; the
/// footprint of a cell box, known without the block, is the block's.
#[test]
fn planned_block_memory_and_footprint_are_the_blocks() {
    let mut rng = common::Rng(91);
    for case in 0..6 {
        let dims = [9 + rng.below(30), 9 + rng.below(30), 9 + rng.below(30)];
        let cuts = random_cuts(dims, &mut rng);
        let u8s = blobs(dims);
        let f32s = waves(dims);
        let blocks = [
            blocks_of(&u8s, [&cuts[0], &cuts[1], &cuts[2]]),
            blocks_of(&f32s, [&cuts[0], &cuts[1], &cuts[2]]),
        ];
        let kinds = [
            (lipvol::DType::U8, *u8s.grid()),
            (lipvol::DType::F32, *f32s.grid()),
        ];
        let camera = Camera::orbit(
            u8s.grid(),
            30.0 + 40.0 * case as f64,
            20.0,
            None,
            Projection::Perspective { fov_deg: 30.0 },
        )
        .unwrap();
        for (bs, (dtype, grid)) in blocks.iter().zip(kinds) {
            for b in bs {
                let (lo, hi) = b.cells();
                let stored = b.stored_dims();
                let (held, peak, ranges) = window::block_memory_bytes(stored, dtype, lo, hi);
                assert_eq!(ranges, b.surface_ranges().memory_bytes() as u64);
                assert_eq!(
                    held,
                    b.memory_bytes() as u64,
                    "case {case} {dtype:?} {lo:?}..{hi:?}"
                );
                assert!(peak >= held, "case {case}: peak {peak} < held {held}");
                assert_eq!(
                    window::footprint(&grid, lo, hi, &camera, 64, 48),
                    b.footprint(&camera, 64, 48)
                );
            }
        }
    }
}

/// The whole walk's crossings of a composite, from the blocks' parts chained in ray
/// order: each block after the first walked from the exact state the one before it left
/// (`lipvol.dask`'s check settles on exactly this). Every ray's crossings (parameter and
/// iso-value, in order) equal the whole volume's crossings query bit for bit, for `dda`
/// and the default method, on the random volumes, splits and rays of the first-hit test
/// (masks whose values 0 and 255 are iso-values meet the surfaces exactly on whole
/// faces, shared ones among them). And where a block's own guess of its entry state acts
/// like the true one, its part is the same as when walked from the true one.
#[test]
fn composite_crossings_chained_through_blocks_match() {
    use lipvol::crossing::{AllCrossings, Segment};
    use lipvol::method::MethodOptions;
    let mut rng = common::Rng(0x00c0_4b05);
    let shading = Shading::default();
    let (mut crossings, mut face, mut guessed_wrong) = (0usize, 0usize, 0usize);
    for case in 0..12 {
        let dims = [6 + rng.below(12), 6 + rng.below(12), 6 + rng.below(12)];
        let (volume, isos): (AnyVolume, Vec<f64>) = match case % 3 {
            0 => (common::noise_u8(dims, &mut rng), vec![100.0, 128.0, 200.0]),
            1 => (
                common::mask_u8(dims, &mut rng, 0.3),
                vec![0.0, 127.5, 255.0],
            ),
            _ => {
                let g = Grid::new(dims, [0.7, 1.3, 0.9], [-3.1, 2.2, 0.4]).unwrap();
                let v = AnyVolume::from_fn_f32(g, |i, j, k| {
                    let (x, y, z) = (i as f32 * 0.43, j as f32 * 0.31, k as f32 * 0.27);
                    x.sin() * y.cos() + (z * 0.8).sin()
                });
                (v, vec![-0.4, 0.2, 0.9])
            }
        };
        let cuts = random_cuts(dims, &mut rng);
        let blocks =
            lipvol::with_volume!(&volume, v => blocks_of(v, [&cuts[0], &cuts[1], &cuts[2]]));
        let scene = Scene::new(volume).unwrap();
        let g = *scene.grid();
        let set = lipvol::IsoSet::new(&isos).unwrap();
        // Opacities too small to stop any walk: every crossing of the ray is compared.
        let styles: Vec<window::Style> = isos.iter().map(|_| (1e-9, [0.5; 3])).collect();
        let prepared: Vec<_> = [Method::Dda, Method::DEFAULT]
            .iter()
            .map(|&m| {
                scene
                    .prepare_set(m, &isos, &MethodOptions::default())
                    .unwrap()
            })
            .collect();
        for (r, ray) in test_rays(&g, &cuts, &mut rng).iter().enumerate() {
            let Some(iray) = IndexRay::new(&g, ray) else {
                continue;
            };
            let walk = |b: &Block, given: Option<&[window::IsoSide]>| {
                b.trace_crossings(&iray, ray.dir, &set, &styles, &shading, given)
            };
            let mut parts: Vec<(usize, window::BlockCrossings)> = blocks
                .iter()
                .enumerate()
                .map(|(i, b)| (i, walk(b, None)))
                .filter(|(_, p)| p.on)
                .collect();
            assert_eq!(
                parts.iter().filter(|(_, p)| p.holds_entry).count(),
                1,
                "case {case} ray {r}: one block holds the entry"
            );
            parts.sort_by(|a, b| {
                (!a.1.holds_entry, a.1.t_in, a.1.t_out)
                    .partial_cmp(&(!b.1.holds_entry, b.1.t_in, b.1.t_out))
                    .unwrap()
            });
            let mut got: Vec<(u64, usize)> = Vec::new();
            let mut state: Option<Vec<window::IsoSide>> = None;
            for (i, guess) in parts {
                let part = match &state {
                    None => guess,
                    Some(s) => {
                        let exact = walk(&blocks[i], Some(s));
                        let acts = |x: &[window::IsoSide]| -> Vec<(Option<bool>, f64)> {
                            x.iter()
                                .map(|&(side, last)| {
                                    (
                                        side,
                                        if last < exact.t_in {
                                            f64::NEG_INFINITY
                                        } else {
                                            last
                                        },
                                    )
                                })
                                .collect()
                        };
                        if acts(&guess.entry) == acts(s) {
                            assert_eq!(guess.crossings, exact.crossings, "case {case} ray {r}");
                            // A last crossing before this block acts as none after it too.
                            assert_eq!(acts(&guess.exit), acts(&exact.exit), "case {case} ray {r}");
                        } else {
                            guessed_wrong += 1;
                        }
                        exact
                    }
                };
                face += part
                    .crossings
                    .iter()
                    .filter(|c| c.t == part.t_in && !part.holds_entry)
                    .count();
                got.extend(part.crossings.iter().map(|c| (c.t.to_bits(), c.iso)));
                if part.stopped {
                    break;
                }
                state = Some(part.exit);
            }
            for p in &prepared {
                let mut all = AllCrossings::default();
                p.crossings(&iray, &Segment::WHOLE, &mut all, &mut RayLog::new())
                    .unwrap();
                let want: Vec<(u64, usize)> = all
                    .crossings
                    .iter()
                    .map(|c| (c.t.to_bits(), c.iso))
                    .collect();
                assert_eq!(
                    got, want,
                    "case {case} dims {dims:?} cuts {cuts:?} ray {r} {ray:?} ({})",
                    p.method
                );
            }
            crossings += got.len();
        }
    }
    assert!(crossings > 10_000, "only {crossings} crossings compared");
    assert!(face > 0, "no crossing met exactly on a shared face");
    assert!(
        guessed_wrong > 0,
        "no block guessed its entry state wrong: the chain went untested"
    );
}

/// `window::entry_bounds` bounds every hit a block reports where it does not hold the
/// ray's entry (the premise of `ChunkedRenderer`'s skip), and `render_depths_skipping`
/// traces exactly the pixels not skipped, as `render_depths` does, reporting nothing at
/// the others: random cuts, perspective views from outside and inside, orthographic
/// views through the sample planes (rays in shared faces), both sample types.
#[test]
fn entry_bounds_bound_the_hits_of_non_entry_blocks_and_skipping_traces_the_rest() {
    let mut rng = common::Rng(1414);
    let mut bounded = 0usize;
    for case in 0..6 {
        let dims = [9 + rng.below(22), 9 + rng.below(22), 9 + rng.below(22)];
        let cuts = random_cuts(dims, &mut rng);
        let (u8s, f32s) = (blobs(dims), waves(dims));
        let sets = [
            (
                blocks_of(&u8s, [&cuts[0], &cuts[1], &cuts[2]]),
                *u8s.grid(),
                127.0,
            ),
            (
                blocks_of(&f32s, [&cuts[0], &cuts[1], &cuts[2]]),
                *f32s.grid(),
                0.3,
            ),
        ];
        for (blocks, grid, iso) in &sets {
            let c =
                [0, 1, 2].map(|a| grid.origin[a] + grid.spacing[a] * (dims[a] - 1) as f64 / 2.0);
            let cams = [
                Camera::orbit(
                    grid,
                    40.0 * case as f64 - 70.0,
                    25.0,
                    None,
                    Projection::Perspective { fov_deg: 35.0 },
                )
                .unwrap(),
                Camera::look_at(
                    [c[0] + 0.3, c[1] - 0.2, c[2] + 0.1],
                    [c[0] + 5.0, c[1] + 3.0, c[2] - 2.0],
                    [0.0, 0.0, 1.0],
                    Projection::Perspective { fov_deg: 80.0 },
                )
                .unwrap(),
                Camera::look_at(
                    [c[0], c[1], c[2] - 60.0],
                    c,
                    [0.0, 1.0, 0.0],
                    Projection::Orthographic {
                        height: grid.spacing[1] * (dims[1] - 1) as f64,
                    },
                )
                .unwrap(),
            ];
            for cam in &cams {
                let (w, h) = (40, 34);
                for b in blocks {
                    let (lo, hi) = b.cells();
                    let frame = b.render_depths(cam, w, h, *iso).unwrap();
                    let Some((fp, bounds)) = window::entry_bounds(grid, lo, hi, cam, w, h) else {
                        assert_eq!(frame.w * frame.h, 0);
                        continue;
                    };
                    assert_eq!(fp, (frame.x0, frame.y0, frame.w, frame.h));
                    for (k, &bound) in bounds.iter().enumerate() {
                        if frame.entry[k] != 0 {
                            continue;
                        }
                        for s in 0..2 {
                            let t = frame.hit[s][k];
                            assert!(
                                t >= bound,
                                "case {case} block {lo:?}..{hi:?} pixel {k} side {s}: hit {t} < bound {bound}"
                            );
                            bounded += t.is_finite() as usize;
                        }
                    }
                    let skip: Vec<bool> = (0..bounds.len()).map(|_| rng.below(3) == 0).collect();
                    let part = b.render_depths_skipping(cam, w, h, *iso, &skip).unwrap();
                    for (k, &sk) in skip.iter().enumerate() {
                        if sk {
                            assert_eq!((part.entry[k], part.work[k]), (0, 0));
                            assert!(part.hit[0][k].is_infinite() && part.hit[1][k].is_infinite());
                        } else {
                            assert_eq!(part.entry[k], frame.entry[k]);
                            assert_eq!(part.work[k], frame.work[k]);
                            for s in 0..2 {
                                assert_eq!(part.hit[s][k].to_bits(), frame.hit[s][k].to_bits());
                            }
                        }
                    }
                    assert!(
                        b.render_depths_skipping(cam, w, h, *iso, &skip[1..])
                            .is_err()
                            || skip.is_empty()
                    );
                }
            }
        }
    }
    assert!(
        bounded > 1000,
        "only {bounded} hits of non-entry blocks checked"
    );
}
