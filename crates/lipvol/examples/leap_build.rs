//! Times the per-threshold build of `lipschitz+` (the leap map, the culling boxes, and
//! `Scene::prepare` as a whole) on the 512^3 generated field of
//! `lipvol bench --suite interactive` (blobs512), over the same slider drag 120 -> 200.
//!
//! `cargo run --release -p lipvol --example leap_build [-- SIDE [COUNT]]`
use std::time::Instant;

use lipvol::cull::ActiveBoxes;
use lipvol::field::Field;
use lipvol::hierarchy::Hierarchy;
use lipvol::traversal::leap::LeapMap;
use lipvol::{IsoSet, Method, generate, with_volume};

fn p50(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let side: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("SIDE: a number of samples per axis"))
        .unwrap_or(512);
    let volume = generate::blobs_u8([side; 3], 2).expect("blobs");
    let t = Instant::now();
    let hierarchy = with_volume!(&volume, v => Hierarchy::build(&Field::new(v)));
    println!(
        "blobs{side}: hierarchy {:.0} ms, {} finest nodes",
        1e3 * t.elapsed().as_secs_f64(),
        hierarchy.levels[0].len()
    );
    let count: usize = std::env::args()
        .nth(2)
        .map(|s| {
            s.parse()
                .expect("COUNT: a number of thresholds, at least 2")
        })
        .unwrap_or(36);
    let isos: Vec<f64> = (0..count)
        .map(|i| 120.0 + 80.0 * i as f64 / (count - 1) as f64)
        .collect();
    let (mut map_ms, mut ref_ms, mut box_ms) = (Vec::new(), Vec::new(), Vec::new());
    for &iso in &isos {
        let set = IsoSet::one(iso);
        // The old build and the new one alternate, so that both see the same load.
        let t = Instant::now();
        let old = LeapMap::build_reference(&hierarchy, set.clone());
        ref_ms.push(1e3 * t.elapsed().as_secs_f64());
        std::hint::black_box(&old);
        drop(old);
        let t = Instant::now();
        let map = LeapMap::build(&hierarchy, set.clone());
        map_ms.push(1e3 * t.elapsed().as_secs_f64());
        std::hint::black_box(&map);
        let t = Instant::now();
        let boxes = ActiveBoxes::build(&hierarchy, &set);
        box_ms.push(1e3 * t.elapsed().as_secs_f64());
        std::hint::black_box(&boxes);
    }
    let scene = lipvol::Scene::new(volume).expect("scene");
    let mut prep_ms = Vec::new();
    for &iso in &isos {
        let p = scene.prepare(Method::LipschitzPlus, iso).expect("prepare");
        prep_ms.push(1e3 * p.build_seconds);
    }
    println!(
        "p50 ms over {} thresholds (min): LeapMap::build_reference {:.2} ({:.2}), LeapMap::build {:.2} ({:.2}), ActiveBoxes::build {:.2}, prepare (build_per_iso_ms) {:.2}",
        isos.len(),
        p50(&mut ref_ms),
        ref_ms[0],
        p50(&mut map_ms),
        map_ms[0],
        p50(&mut box_ms),
        p50(&mut prep_ms)
    );
}
