//! One interactive frame's work split by kind of ray, for a callgrind run: the
//! `--suite interactive` frame `FRAME` of a volume (`lipvol::camera::drag_frame`,
//! `lipschitz+`, 512^2, the threshold new), traced on the calling thread in passes that
//! are each a function of their own (`--dump-after=` them):
//!
//! 1. `first_pass`: every pixel's ray as the render casts it (culled to its tile's
//!    interval), on a fresh leap map, so it pays every cell mask the frame needs
//!    (`LeapMap::compute_mask`'s cost in this pass is the masks' share of the frame);
//! 2. `hit_pass`: the hit rays again (masks now known): their traversal alone;
//! 3. `miss_pass`: the traced miss rays again: their traversal alone;
//! 4. `shade_pass`: the hits' gradients and shading.
//!
//! It prints the rays of each kind and their samples, and, per miss ray, where along its
//! interval the walk ended (how many were cut to nothing by the active box).
//!
//! ```text
//! cargo run --release -p lipvol-cli --example frame_split -- VOLUME FROM TO FRAME
//! valgrind --tool=callgrind --dump-after='frame_split::first_pass' \
//!   --dump-after='frame_split::hit_pass' --dump-after='frame_split::miss_pass' \
//!   --dump-after='frame_split::shade_pass' target/release/examples/frame_split ...
//! ```
use lipvol::cull::TileSpans;
use lipvol::ray::{IndexRay, Ray};
use lipvol::render::cast_within;
use lipvol::scene::Prepared;
use lipvol::{Method, RenderStats, Scene, Shading};

const SIDE: usize = 512;

/// Each pixel's ray and its tile's span, in image order.
type Rays = Vec<(usize, Ray, lipvol::cull::Span)>;

#[inline(never)]
fn first_pass(p: &Prepared<'_>, rays: &Rays) -> (Vec<Option<(f64, IndexRay)>>, RenderStats) {
    let mut stats = RenderStats::default();
    let hits = rays
        .iter()
        .map(|(_, ray, span)| cast_within(p, ray, *span, &mut stats, None).0)
        .collect();
    (hits, stats)
}

#[inline(never)]
fn hit_pass(p: &Prepared<'_>, rays: &[&(usize, Ray, lipvol::cull::Span)]) -> RenderStats {
    let mut stats = RenderStats::default();
    for (_, ray, span) in rays {
        std::hint::black_box(cast_within(p, ray, *span, &mut stats, None));
    }
    stats
}

#[inline(never)]
fn miss_pass(p: &Prepared<'_>, rays: &[&(usize, Ray, lipvol::cull::Span)]) -> RenderStats {
    hit_pass(p, rays)
}

#[inline(never)]
fn shade_pass(p: &Prepared<'_>, hits: &[(f64, IndexRay, [f64; 3])]) -> u64 {
    let shading = Shading::default();
    let mut sum = 0u64;
    for (t, iray, dir) in hits {
        let c = shading.shade(p.gradient(iray.at(*t)), *dir);
        sum += c[0] as u64;
    }
    sum
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "VOLUME FROM TO FRAME";
    let name = args.first().expect(usage);
    let num = |i: usize| -> f64 { args.get(i).expect(usage).parse().expect("a number") };
    let (from, to, frame) = (num(1), num(2), num(3) as usize);
    let volume = lipvol_io::read_volume(name, &lipvol_io::ReadOptions::default())
        .expect("a volume lipvol reads")
        .volume;
    let scene = Scene::new(volume).expect("scene");
    let grid = *scene.grid();
    let f = lipvol::camera::drag_frame(&grid, from, to, frame, 35.0).expect("camera");
    let prepared = scene
        .prepare(Method::LipschitzPlus, f.iso)
        .expect("prepare");
    let spans = TileSpans::new(
        prepared.cull_boxes.as_ref().expect("boxes"),
        &grid,
        &f.camera,
        SIDE,
        SIDE,
    );
    let pixel_rays = f.camera.pixel_rays(SIDE, SIDE);
    let rays: Rays = (0..SIDE * SIDE)
        .map(|i| {
            let (x, y) = (i % SIDE, i / SIDE);
            (i, pixel_rays.ray(x, y), spans.span(x, y))
        })
        .collect();
    let (hits, all) = first_pass(&prepared, &rays);
    // Rays the pass traced: in the volume and not culled (a culled or outside ray has
    // `None` too, so tell them apart by tracing nothing for them).
    let traced = |r: &&(usize, Ray, lipvol::cull::Span)| {
        !r.2.is_empty()
            && IndexRay::new(&grid, &r.1).is_some_and(|i| i.narrowed(r.2.t0, r.2.t1).is_some())
    };
    let hit_rays: Vec<_> = rays.iter().filter(|r| hits[r.0].is_some()).collect();
    let miss_rays: Vec<_> = rays
        .iter()
        .filter(|r| hits[r.0].is_none())
        .filter(traced)
        .collect();
    let h = hit_pass(&prepared, &hit_rays);
    let m = miss_pass(&prepared, &miss_rays);
    let shaded: Vec<(f64, IndexRay, [f64; 3])> = rays
        .iter()
        .filter_map(|(i, ray, _)| hits[*i].map(|(t, ir)| (t, ir, ray.dir)))
        .collect();
    std::hint::black_box(shade_pass(&prepared, &shaded));
    println!(
        "frame {frame} iso {:.1} az {:.0}: traced {} (hit {}, miss {}), culled {}",
        f.iso, f.azimuth, all.rays_in_volume, all.hit_rays, all.miss_rays, all.culled_rays
    );
    println!(
        "samples: hit {} ({:.1}/ray), miss {} ({:.2}/ray); passes: hit {} rays, miss {} rays",
        all.samples_hit,
        all.samples_per_ray_hit(),
        all.samples_miss,
        all.samples_per_ray_miss(),
        h.rays_in_volume,
        m.rays_in_volume,
    );
    let zero = miss_rays
        .iter()
        .filter(|r| {
            let mut st = RenderStats::default();
            cast_within(&prepared, &r.1, r.2, &mut st, None);
            st.samples_miss == 0
        })
        .count();
    println!("miss rays with no sample (cut to nothing by the active box or leaps only): {zero}");
}
