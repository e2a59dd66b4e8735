//! `lipvol info --memory`: what a render of this volume will hold, by part.
//!
//! - samples: the volume's bytes; resident when read, paged in from the file (and evictable)
//!   when memory-mapped;
//! - hierarchy: the stored levels' bytes (threshold-independent, built once or loaded);
//! - per-threshold structures, measured by building them for one iso-value: `levoy`'s
//!   occupancy pyramid (bits per node per level), `distance`'s map (one byte per cell),
//!   the default `lipschitz+`'s leap map (a nibble per 4^3-cell node for each octant of
//!   ray directions a view needs, counted here for one, plus 8 bytes per active node for
//!   its cell mask and a bit per node; the scene caches the newest maps up to
//!   `lipvol::scene::LEAP_CACHE_SHARE` of the volume's bytes); `lipschitz`, `minmax`,
//!   `global` and `dda` build none;
//!   `macrocell`'s block ranges are threshold-independent but built on first use;
//! - image buffers: 24 bytes per pixel while a render runs (RGBA, depth and work, per tile
//!   and in the assembled frame; `render.rs`), here for the default 512 x 512.

use lipvol::crossing::IsoSet;
use lipvol::field::Field;
use lipvol::scene::LEAP_CACHE_SHARE;
use lipvol::traversal::leap::LeapMap;
use lipvol::traversal::levoy::Occupancy;
use lipvol::{Scene, with_volume};
use serde::Serialize;

use lipvol::budget::image_part;

#[derive(Serialize)]
pub struct Memory {
    pub samples_bytes: u64,
    /// Whether the samples are a map of the file (paged in as rays read them).
    pub samples_mapped: bool,
    pub hierarchy_bytes: u64,
    /// The iso-value the per-threshold structures were built for.
    pub per_threshold_iso: f64,
    pub levoy_occupancy_bytes: u64,
    pub distance_map_bytes: u64,
    /// `lipschitz+`'s leap map for this iso-value with one octant's forward distances built
    /// (a view whose rays all go one way; each further octant its rays need adds
    /// `leap_octant_bytes`, at most 8 in all).
    pub leap_map_bytes: u64,
    /// One octant's forward distances: a nibble per 4^3-cell node.
    pub leap_octant_bytes: u64,
    /// The most the scene's cache of leap maps holds (one map, when that is larger).
    pub leap_cache_limit_bytes: u64,
    pub macrocell_bytes: u64,
    pub image_side: usize,
    pub image_bytes: u64,
    /// Samples (when read) + hierarchy + one leap map + image: what a default `lipschitz+`
    /// render holds.
    pub default_render_resident_bytes: u64,
    /// The most the hierarchy's build holds at once (samples not counted).
    pub hierarchy_build_peak_bytes: u64,
    /// `--max-memory`, when given.
    pub max_memory_bytes: Option<u64>,
    /// Whether a default render fits `--max-memory` (when given).
    pub default_render_fits: Option<bool>,
}

pub fn measure(scene: &Scene, mapped: bool, iso: f64, max_memory: Option<u64>) -> Memory {
    let v = scene.volume();
    let cells = v.grid().cell_dims();
    let levoy = IsoSet::new(&[iso])
        .map(|isos| with_volume!(v, v => Occupancy::build(&Field::new(v), isos).memory_bytes()))
        .unwrap_or(0) as u64;
    let side = lipvol::camera::DEFAULT_IMAGE_SIZE;
    let image_bytes = image_part((side, side)).1;
    let samples_bytes = v.byte_size() as u64;
    let hierarchy_bytes = scene.hierarchy().memory_bytes() as u64;
    let (leap, octant) = IsoSet::new(&[iso])
        .map(|isos| {
            let map = LeapMap::build(scene.hierarchy(), isos);
            (map.memory_bytes() + map.octant_bytes(), map.octant_bytes())
        })
        .unwrap_or((0, 0));
    let (leap, octant) = (leap as u64, octant as u64);
    let default_render_resident_bytes =
        if mapped { 0 } else { samples_bytes } + hierarchy_bytes + leap + image_bytes;
    Memory {
        samples_bytes,
        samples_mapped: mapped,
        hierarchy_bytes,
        per_threshold_iso: iso,
        levoy_occupancy_bytes: levoy,
        distance_map_bytes: (cells[0] * cells[1] * cells[2]) as u64,
        leap_map_bytes: leap,
        leap_octant_bytes: octant,
        leap_cache_limit_bytes: ((LEAP_CACHE_SHARE * samples_bytes as f64) as u64).max(leap),
        macrocell_bytes: scene.macrocells().memory_bytes() as u64,
        image_side: side,
        image_bytes,
        default_render_resident_bytes,
        hierarchy_build_peak_bytes: lipvol::hierarchy::Hierarchy::planned_memory(cells, v.dtype())
            .build_peak_bytes,
        max_memory_bytes: max_memory,
        default_render_fits: max_memory.map(|m| default_render_resident_bytes <= m),
    }
}

pub fn print(m: &Memory) {
    let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
    println!(
        "memory      samples {:.1} MiB ({}); hierarchy {:.1} MiB",
        mib(m.samples_bytes),
        if m.samples_mapped {
            "memory-mapped: paged in from the file as rays read them"
        } else {
            "read into memory"
        },
        mib(m.hierarchy_bytes)
    );
    println!(
        "            per threshold (built for iso {}): lipschitz+ (default) {:.2} MiB leap map (one octant of ray directions; {:.2} MiB per further octant; cached up to {:.1} MiB), levoy {:.1} MiB, distance {:.1} MiB; lipschitz, minmax, global, dda: none",
        m.per_threshold_iso,
        mib(m.leap_map_bytes),
        mib(m.leap_octant_bytes),
        mib(m.leap_cache_limit_bytes),
        mib(m.levoy_occupancy_bytes),
        mib(m.distance_map_bytes)
    );
    println!(
        "            macrocell blocks {:.1} MiB (on first use); image {}x{} {:.1} MiB (24 bytes per pixel)",
        mib(m.macrocell_bytes),
        m.image_side,
        m.image_side,
        mib(m.image_bytes)
    );
    println!(
        "            a default render holds {:.1} MiB resident{}; building the hierarchy holds {:.1} MiB",
        mib(m.default_render_resident_bytes),
        if m.samples_mapped {
            " plus the pages of the file it reads"
        } else {
            ""
        },
        mib(m.hierarchy_build_peak_bytes)
    );
    if let (Some(limit), Some(fits)) = (m.max_memory_bytes, m.default_render_fits) {
        println!(
            "            --max-memory {:.1} MiB: {}",
            mib(limit),
            if fits {
                "a default render fits"
            } else {
                "a default render does not fit"
            }
        );
    }
}
