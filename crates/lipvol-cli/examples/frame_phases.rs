//! Where an interactive frame's time goes, frame by frame: the `--suite interactive` orbit
//! and drag of one volume (36 frames 10 degrees apart, the threshold changing every frame,
//! `lipschitz+`, 512^2), each frame's `prepare` (the per-threshold build), the projection of
//! the culling boxes alone (`TileSpans::new`, timed apart on the calling thread), the
//! render, and the rays it traced, culled and hit; sorted by frame time at the end, so the
//! p95 frames (views and thresholds) can be read off. `REPEAT` renders per frame (the
//! minimum is kept: the load of a shared machine only adds), each on a scene of its own,
//! so that every one pays what a new threshold costs (the build and the cell masks the
//! render computes; before session 8 a repeat reused the first one's map and masks).
//!
//! ```text
//! cargo run --release -p lipvol-cli --example frame_phases -- VOLUME FROM TO [THREADS] [REPEAT] [FRAMES]
//! ```
//! `FRAMES` (e.g. `0,7,20`) renders only those frames of the orbit (for a callgrind run).
use std::time::Instant;

use lipvol::cull::TileSpans;
use lipvol::render::{self, Control};
use lipvol::{Method, Scene, Shading};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args
        .first()
        .expect("VOLUME FROM TO [THREADS] [REPEAT] [FRAMES]");
    let num = |i: usize, d: f64| args.get(i).map_or(d, |s| s.parse().expect("a number"));
    let (from, to) = (num(1, 30.0), num(2, 120.0));
    let threads = num(3, 2.0) as usize;
    let repeat = num(4, 1.0) as usize;
    let only: Option<Vec<usize>> = args
        .get(5)
        .map(|s| s.split(',').map(|f| f.parse().expect("a frame")).collect());
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .expect("thread pool");
    let volume = lipvol_io::read_volume(name, &lipvol_io::ReadOptions::default())
        .expect("a volume lipvol reads")
        .volume;
    let scene = Scene::new(volume.clone()).expect("scene");
    let grid = *scene.grid();
    let mut rows = Vec::new();
    println!(
        "{:>5} {:>6} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "frame",
        "iso",
        "az",
        "frame ms",
        "prep ms",
        "spans ms",
        "rend ms",
        "traced",
        "culled",
        "hits"
    );
    for frame in 0..lipvol::camera::DRAG_FRAMES {
        if only.as_ref().is_some_and(|o| !o.contains(&frame)) {
            continue;
        }
        let lipvol::camera::DragFrame {
            iso,
            azimuth: az,
            camera,
        } = lipvol::camera::drag_frame(&grid, from, to, frame, 35.0).expect("camera");
        let (mut best, mut prep, mut spans_ms, mut rend) = (f64::INFINITY, 0.0, 0.0, 0.0);
        let mut stats = lipvol::RenderStats::default();
        for r in 0..repeat {
            // A repeat on the same scene would find this threshold's leap map in the cache,
            // its cell masks already computed by the first render (7% of frame 0's
            // instructions before session 8): a fresh scene (built untimed) makes every
            // repeat the first frame after the change, as in `bench --suite interactive`.
            let fresh;
            let scene = if r == 0 {
                &scene
            } else {
                fresh = Scene::new(volume.clone()).expect("scene");
                &fresh
            };
            let start = Instant::now();
            let prepared = scene.prepare(Method::LipschitzPlus, iso).expect("prepare");
            let p = start.elapsed().as_secs_f64();
            let f = render::render(
                &prepared,
                &camera,
                512,
                512,
                &Shading::default(),
                &Control::default(),
            )
            .expect("render");
            let total = start.elapsed().as_secs_f64();
            let s0 = Instant::now();
            let spans = TileSpans::new(
                prepared.cull_boxes.as_ref().expect("boxes"),
                &grid,
                &camera,
                512,
                512,
            );
            let s = s0.elapsed().as_secs_f64();
            std::hint::black_box(spans);
            if total < best {
                (best, prep, spans_ms, rend) = (total, p, s, f.render_seconds);
                stats = f.stats;
            }
        }
        let row = (
            frame,
            iso,
            az,
            1e3 * best,
            1e3 * prep,
            1e3 * spans_ms,
            1e3 * rend,
            stats.rays_in_volume,
            stats.culled_rays,
            stats.hit_rays,
        );
        println!(
            "{:>5} {:>6.1} {:>6.0} {:>8.2} {:>8.3} {:>8.3} {:>8.2} {:>8} {:>8} {:>8}",
            row.0, row.1, row.2, row.3, row.4, row.5, row.6, row.7, row.8, row.9
        );
        rows.push(row);
    }
    rows.sort_by(|a, b| b.3.total_cmp(&a.3));
    let slow: Vec<String> = rows
        .iter()
        .take(4)
        .map(|r| format!("{} ({:.1} ms)", r.0, r.3))
        .collect();
    println!("slowest frames: {}", slow.join(", "));
}
