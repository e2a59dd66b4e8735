//! Times `lipschitz+`'s per-threshold build: the leap map (the build and, in the same run,
//! alternating with it, the build it replaced, `LeapMap::build_reference`; then one
//! octant's forward distances, which the first frame that needs them builds), the culling
//! boxes, and `Scene::prepare` as a whole (what `build_per_iso_ms` reports, before the
//! view's octants are added to it), over a slider drag of COUNT thresholds FROM -> TO, as
//! `lipvol bench --suite interactive` does.
//!
//! ```text
//! cargo run --release -p lipvol-cli --example leap_build -- [VOLUME [FROM TO [COUNT [DCOUNT]]]]
//! ```
//!
//! VOLUME is a file `lipvol` reads, or `blobsN` for the generated field of side N (the
//! default, `blobs512` from 120 to 200, is the suite's 512^3 volume).
//!
//! Then `distance`'s per-cell map over DCOUNT of the same thresholds (default 12, spread
//! over the drag; 0 skips it): `DistanceMap::build` (the separable transform the leap map uses) against the
//! chamfer build it replaced, `DistanceMap::build_reference`, alternating.
//!
//! Besides wall-clock times it prints each build's CPU time summed over the process's
//! threads (Linux: `/proc/self/task/*/schedstat`), which a loaded machine inflates far
//! less than the wall clock: on a busy machine it is the number to compare across runs.
use std::time::Instant;

use lipvol::cull::ActiveBoxes;
use lipvol::field::Field;
use lipvol::hierarchy::Hierarchy;
use lipvol::traversal::distance::DistanceMap;
use lipvol::traversal::leap::LeapMap;
use lipvol::{IsoSet, Method, generate, with_volume};

/// CPU nanoseconds run so far by all of the process's threads, where Linux tells.
fn cpu_ns() -> Option<u64> {
    let mut sum = 0;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let stat = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        sum += stat.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(sum)
}

/// Wall-clock and CPU milliseconds of `f`.
fn timed<R>(wall: &mut Vec<f64>, cpu: &mut Vec<f64>, f: impl FnOnce() -> R) -> R {
    let c = cpu_ns();
    let t = Instant::now();
    let r = f();
    wall.push(1e3 * t.elapsed().as_secs_f64());
    if let (Some(a), Some(b)) = (c, cpu_ns()) {
        cpu.push((b - a) as f64 / 1e6);
    }
    r
}

fn p50(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("blobs512", String::as_str);
    let num = |i: usize, default: f64| {
        args.get(i).map_or(default, |s| {
            s.parse().expect("FROM, TO and COUNT are numbers")
        })
    };
    let (from, to) = (num(1, 120.0), num(2, 200.0));
    let count = (num(3, 36.0) as usize).max(2);
    let volume = match name.strip_prefix("blobs") {
        Some(side) => {
            let side: usize = side
                .parse()
                .expect("blobsN: N a number of samples per axis");
            generate::blobs_u8([side; 3], 2).expect("blobs")
        }
        None => {
            lipvol_io::read_volume(name, &lipvol_io::ReadOptions::default())
                .expect("a volume lipvol reads")
                .volume
        }
    };
    let t = Instant::now();
    let hierarchy = with_volume!(&volume, v => Hierarchy::build(&Field::new(v)));
    println!(
        "{name}: hierarchy {:.0} ms, {} finest nodes, rayon threads {}",
        1e3 * t.elapsed().as_secs_f64(),
        hierarchy.levels[0].len(),
        rayon::current_num_threads()
    );
    let isos: Vec<f64> = (0..count)
        .map(|i| from + (to - from) * i as f64 / (count - 1) as f64)
        .collect();
    let (mut new_ms, mut ref_ms, mut box_ms) = (Vec::new(), Vec::new(), Vec::new());
    let (mut new_cpu, mut ref_cpu) = (Vec::new(), Vec::new());
    let (mut oct_ms, mut oct_cpu) = (Vec::new(), Vec::new());
    for (i, &iso) in isos.iter().enumerate() {
        let set = IsoSet::one(iso);
        // The old build and the new one alternate, so that both see the same load.
        let old = timed(&mut ref_ms, &mut ref_cpu, || {
            LeapMap::build_reference(&hierarchy, set.clone())
        });
        let map = timed(&mut new_ms, &mut new_cpu, || {
            LeapMap::build(&hierarchy, set.clone())
        });
        assert_eq!(map.memory_bytes(), old.memory_bytes());
        // One octant's forward distances (what the first frame of a view pays per octant
        // its rays need), a different octant each threshold.
        let f = timed(&mut oct_ms, &mut oct_cpu, || map.octant(i % 8).len());
        assert_eq!(f, map.octant_bytes());
        std::hint::black_box((&map, &old));
        let t = Instant::now();
        let boxes = ActiveBoxes::build(&hierarchy, &set);
        box_ms.push(1e3 * t.elapsed().as_secs_f64());
        std::hint::black_box(&boxes);
    }
    let (mut dnew, mut dref, mut dnew_cpu, mut dref_cpu) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let dcount = num(4, 12.0) as usize;
    let step = isos.len().div_ceil(dcount.max(1));
    with_volume!(&volume, v => {
        let field = Field::new(v);
        for &iso in isos.iter().step_by(step).take(dcount) {
            let set = IsoSet::one(iso);
            let old = timed(&mut dref, &mut dref_cpu, || DistanceMap::build_reference(&field, set.clone()));
            let new = timed(&mut dnew, &mut dnew_cpu, || DistanceMap::build(&field, set.clone()));
            assert_eq!(new.memory_bytes(), old.memory_bytes());
            std::hint::black_box((&new, &old));
        }
    });
    let scene = lipvol::Scene::with_hierarchy(volume, hierarchy).expect("scene");
    let mut prep_ms = Vec::new();
    for &iso in &isos {
        let p = scene.prepare(Method::LipschitzPlus, iso).expect("prepare");
        prep_ms.push(1e3 * p.build_seconds);
    }
    let (r, n) = (p50(&mut ref_ms), p50(&mut new_ms));
    let (rc, nc) = (p50(&mut ref_cpu), p50(&mut new_cpu));
    println!(
        "p50 (min) ms over {count} thresholds {from}..{to}: build_reference {r:.2} ({:.2}), build {n:.2} ({:.2}), ratio {:.2}; ActiveBoxes::build {:.2}; prepare (build_per_iso_ms) {:.2} ({:.2})",
        ref_ms[0],
        new_ms[0],
        n / r,
        p50(&mut box_ms),
        p50(&mut prep_ms),
        prep_ms[0],
    );
    println!(
        "one octant's forward map (built on first use, in the first frame): p50 (min) {:.2} ({:.2}) ms wall, {:.2} ({:.2}) ms CPU",
        p50(&mut oct_ms.clone()),
        oct_ms.iter().copied().fold(f64::INFINITY, f64::min),
        p50(&mut oct_cpu.clone()),
        oct_cpu.iter().copied().fold(f64::INFINITY, f64::min),
    );
    println!(
        "CPU ms (all threads) p50 (min): build_reference {rc:.2} ({:.2}), build {nc:.2} ({:.2}), ratio {:.2}",
        ref_cpu.first().copied().unwrap_or(f64::NAN),
        new_cpu.first().copied().unwrap_or(f64::NAN),
        nc / rc,
    );
    let (r, n, rc, nc) = (
        p50(&mut dref),
        p50(&mut dnew),
        p50(&mut dref_cpu),
        p50(&mut dnew_cpu),
    );
    println!(
        "distance map, p50 over {} thresholds: build_reference {r:.2} ms ({rc:.2} CPU), build {n:.2} ms ({nc:.2} CPU), ratio {:.2} ({:.2} CPU)",
        dnew.len(),
        n / r,
        nc / rc,
    );
}
