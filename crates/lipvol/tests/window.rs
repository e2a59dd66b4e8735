//! Blocks of a volume (`lipvol::window`), rendered apart and merged by minimum depth, give
//! the whole volume's render bit for bit: depth and colour, for uneven blocks, blocks two
//! cells wide, rays lying in the blocks' shared faces, several thresholds and sample types.
//! The oracle is `render::render` of the whole volume (the default method and `dda`).

use lipvol::render::{self, Control};
use lipvol::window::{Block, BlockFrame, HALO};
use lipvol::{AnyVolume, Camera, Grid, Method, Projection, Scene, Shading, Volume, Voxel};

/// Cuts `v` at the sample planes `cuts[a]` (interior indices, ascending) into blocks that
/// share their face samples, each stored with its halo.
fn blocks_of<T: Voxel>(v: &Volume<T>, cuts: [&[usize]; 3]) -> Vec<Block>
where
    Volume<T>: Into<AnyVolume>,
{
    let g = v.grid().clone();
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
                out.push(Block::new(g.clone(), s_lo, stored, lo, hi).unwrap());
            }
        }
    }
    out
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
    let mut rgba: Vec<u8> = bg.iter().copied().cycle().take(4 * width * height).collect();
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
        for method in [Method::DEFAULT, Method::Dda] {
            let prepared = scene.prepare(method, iso).unwrap();
            let whole = render::render(&prepared, camera, w, h, &shading, &Control::default()).unwrap();
            let hits = whole.depth.iter().filter(|d| d.is_finite()).count();
            assert!(hits > w * h / 20, "iso {iso}: too few hits ({hits}) to test anything");
            let differ = (0..w * h)
                .filter(|&i| depth[i].to_bits() != whole.depth[i].to_bits())
                .count();
            assert_eq!(differ, 0, "iso {iso}, {method:?}: {differ} depths differ");
            assert!(rgba == whole.rgba, "iso {iso}, {method:?}: colours differ");
        }
    }
}

fn blobs(dims: [usize; 3]) -> Volume<u8> {
    match lipvol::generate::blobs_u8(dims, 7).unwrap() {
        AnyVolume::U8(v) => v,
        _ => unreachable!(),
    }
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
    let g = v.grid().clone();
    let blocks = blocks_of(&v, [&[5, 6, 17], &[11], &[2, 4, 13]]);
    let cam = Camera::orbit(&g, -60.0, 35.0, None, Projection::Perspective { fov_deg: 30.0 }).unwrap();
    check(v.into(), &blocks, &cam, &[60.0, 128.0, 190.0], (96, 80));
}

#[test]
fn float_field_on_an_odd_grid_matches() {
    let v = waves([26, 21, 17]);
    let g = v.grid().clone();
    let blocks = blocks_of(&v, [&[3, 13, 14], &[7, 9], &[8]]);
    let cam = Camera::orbit(&g, 20.0, -25.0, None, Projection::Perspective { fov_deg: 40.0 }).unwrap();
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
        let cam = Camera::look_at(eye, target, up, Projection::Orthographic { height: (n - 1) as f64 }).unwrap();
        // Check that some rays do lie on integer planes.
        let r = cam.ray(7, 7, size, size);
        assert!(r.origin.iter().filter(|x| x.fract() == 0.0).count() >= 2, "{:?}", r.origin);
        check(v.clone().into(), &blocks, &cam, &[100.0, 128.0], (size, size));
    }
}
