//! `lipvol info`: what a volume is and what its hierarchy costs.

use clap::Args;
use serde::Serialize;

use crate::error::CliError;
use crate::input::VolumeArgs;

#[derive(Args, Debug)]
pub struct InfoArgs {
    #[command(flatten)]
    pub input: VolumeArgs,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Info {
    file: String,
    format: &'static str,
    dims: [usize; 3],
    dtype: &'static str,
    spacing: [f64; 3],
    origin: [f64; 3],
    value_range: [f64; 2],
    volume_bytes: usize,
    levels: usize,
    hierarchy_bytes: usize,
    hierarchy_percent_of_volume: f64,
    hierarchy_build_ms: f64,
    /// The 4x4 index-to-world affine (row-major): `world = A (i, j, k, 1)`.
    affine: [[f64; 4]; 4],
    /// Whether the index axes are the world axes.
    axis_aligned: bool,
    /// The anatomical frame of the world coordinates (`RAS`, `LPS`), when the file states one.
    frame: Option<&'static str>,
    /// `[slope, intercept]` applied to the stored values, when not the identity.
    rescale: Option<[f64; 2]>,
    notes: Vec<String>,
}

pub fn run(a: InfoArgs) -> Result<(), CliError> {
    let loaded = a.input.load()?;
    let (scene, _) = loaded.scene()?;
    let v = loaded.volume();
    let g = v.grid();
    let (lo, hi) = v.value_range();
    let h = scene.hierarchy();
    let info = Info {
        file: loaded.name.clone(),
        format: loaded.read.format,
        dims: g.dims,
        dtype: v.dtype().name(),
        spacing: g.spacing,
        origin: g.origin,
        value_range: [lo, hi],
        volume_bytes: v.byte_size(),
        levels: h.level_count(),
        hierarchy_bytes: h.memory_bytes(),
        hierarchy_percent_of_volume: 100.0 * h.memory_bytes() as f64 / v.byte_size() as f64,
        hierarchy_build_ms: 1e3 * h.build_seconds,
        affine: g.affine(),
        axis_aligned: g.is_axis_aligned(),
        frame: loaded.read.frame,
        rescale: loaded.read.rescale.map(|(a, b)| [a, b]),
        notes: loaded.read.notes.clone(),
    };
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&info).expect("plain data")
        );
        return Ok(());
    }
    println!("file        {} ({})", info.file, info.format);
    println!(
        "dims        {} x {} x {} samples (x y z)",
        g.dims[0], g.dims[1], g.dims[2]
    );
    println!("type        {}", info.dtype);
    println!(
        "spacing     {} {} {}",
        g.spacing[0], g.spacing[1], g.spacing[2]
    );
    println!(
        "origin      {} {} {}",
        g.origin[0], g.origin[1], g.origin[2]
    );
    println!("value range {lo} .. {hi}");
    println!("volume      {} bytes", info.volume_bytes);
    println!(
        "hierarchy   {} levels (cells + {} stored), {} bytes = {:.1}% of the volume, built in {:.1} ms",
        info.levels,
        h.levels.len(),
        info.hierarchy_bytes,
        info.hierarchy_percent_of_volume,
        info.hierarchy_build_ms
    );
    println!(
        "affine      index (i, j, k) to world{}{}:",
        match info.frame {
            Some(f) => format!(" ({f})"),
            None => String::new(),
        },
        if info.axis_aligned {
            ""
        } else {
            ", oblique axes"
        }
    );
    for row in &info.affine[..3] {
        println!(
            "            {:>12.6} {:>12.6} {:>12.6} {:>12.6}",
            row[0], row[1], row[2], row[3]
        );
    }
    if let Some([a, b]) = info.rescale {
        println!("rescale     stored values x {a} + {b} (float32 in memory)");
    }
    for n in &info.notes {
        println!("note        {n}");
    }
    Ok(())
}
