//! Does the tile scheduler leave a core idle at the end of a frame? Renders the
//! `--suite interactive` orbit of one volume (36 frames, the threshold changing every frame,
//! `lipschitz+`, 512^2) and records, through the render's progress hook (called on the
//! worker thread as each 32 x 32 tile finishes), when each thread finished its last tile.
//! Per frame: the *imbalance*, `sum over threads of (last tile end - that thread's last
//! tile end)` as a share of `threads x frame wall time` (a core idle while the other
//! finishes tiles), and the *serial tail*, `frame end - last tile end` as a share of the
//! wall time (the frame assembled from its tiles on the calling thread; both cores wait).
//! On a loaded machine a thread the system deschedules also shows as imbalance.
//!
//! ```text
//! cargo run --release -p lipvol-cli --example tile_balance -- VOLUME FROM TO [THREADS]
//! ```
use std::sync::Mutex;
use std::time::Instant;

use lipvol::render::{self, Control};
use lipvol::{Method, Scene, Shading};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().expect("VOLUME FROM TO [THREADS]");
    let num = |i: usize, d: f64| args.get(i).map_or(d, |s| s.parse().expect("a number"));
    let (from, to) = (num(1, 30.0), num(2, 120.0));
    let threads = num(3, 2.0) as usize;
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .expect("thread pool");
    let volume = lipvol_io::read_volume(name, &lipvol_io::ReadOptions::default())
        .expect("a volume lipvol reads")
        .volume;
    let scene = Scene::new(volume).expect("scene");
    let grid = *scene.grid();
    let (mut idle_shares, mut tail_shares, mut wall_ms) = (Vec::new(), Vec::new(), Vec::new());
    for frame in 0..lipvol::camera::DRAG_FRAMES {
        let lipvol::camera::DragFrame { iso, camera, .. } =
            lipvol::camera::drag_frame(&grid, from, to, frame, 35.0).expect("camera");
        let prepared = scene.prepare(Method::LipschitzPlus, iso).expect("prepare");
        let last: Mutex<Vec<Option<Instant>>> = Mutex::new(vec![None; threads + 1]);
        let progress = |_: usize, _: usize| {
            let i = rayon::current_thread_index().unwrap_or(threads);
            last.lock().unwrap()[i] = Some(Instant::now());
        };
        let control = Control {
            progress: Some(&progress),
            ..Control::default()
        };
        let start = Instant::now();
        render::render(&prepared, &camera, 512, 512, &Shading::default(), &control)
            .expect("render");
        let end = Instant::now();
        let wall = (end - start).as_secs_f64();
        let last = last.lock().unwrap();
        let ends: Vec<Instant> = last[..threads].iter().map(|t| t.unwrap_or(start)).collect();
        let last_end = *ends.iter().max().expect("threads");
        let idle: f64 = ends.iter().map(|&t| (last_end - t).as_secs_f64()).sum();
        idle_shares.push(idle / (threads as f64 * wall));
        tail_shares.push((end - last_end).as_secs_f64() / wall);
        wall_ms.push(1e3 * wall);
    }
    let p50 = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let max = idle_shares.iter().cloned().fold(0.0, f64::max);
    println!(
        "{name}: {threads} threads, render p50 {:.1} ms; imbalance (share of threads x wall): p50 {:.1}%, max {:.1}%; serial tail p50 {:.1}%",
        p50(&mut wall_ms),
        100.0 * p50(&mut idle_shares),
        100.0 * max,
        100.0 * p50(&mut tail_shares)
    );
}
