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
    orientation: Option<[[f64; 3]; 3]>,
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
        orientation: loaded.read.orientation,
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
    if let Some(m) = info.orientation {
        println!(
            "orientation non-diagonal space directions (columns = axis directions), rendered axis-aligned:"
        );
        for row in m {
            println!(
                "            {:>10.5} {:>10.5} {:>10.5}",
                row[0], row[1], row[2]
            );
        }
    }
    for n in &info.notes {
        println!("note        {n}");
    }
    Ok(())
}
