//! `lipvol trace`: explicit rays in, first-hit distances out (for verification and scripts),
//! or with `--all-crossings` every crossing of a set of iso-values.

use std::path::PathBuf;

use clap::Args;
use lipvol::render::{self, Control};

use crate::error::CliError;
use crate::input::VolumeArgs;
use crate::output::{check_extension, check_writable, write_json};
use crate::surface::{SurfaceArgs, iso_label, warn_if_missed};

#[derive(Args, Debug)]
pub struct TraceArgs {
    #[command(flatten)]
    pub input: VolumeArgs,
    #[command(flatten)]
    pub surface: SurfaceArgs,
    /// Rays: .npy of shape (N, 6), float32 or float64: origin xyz then direction xyz (world
    /// coordinates; directions need not be unit length).
    #[arg(long)]
    pub rays: PathBuf,
    /// Output .npy (the name must end in .npy) of shape (N,): distance t along the unit
    /// direction to the first hit (of any of the iso-values), +inf for a miss. With
    /// --all-crossings: shape (M, 4), rows [ray index, t, iso index, direction], sorted by
    /// ray then t (iso index into the iso-values sorted ascending; direction +1 rising above
    /// the value, -1 falling below).
    #[arg(long)]
    pub out: PathBuf,
    /// Write every crossing of every iso-value, not only the first hit (exact methods).
    #[arg(long)]
    pub all_crossings: bool,
    /// Element type of the output.
    #[arg(long, value_parser = ["float64", "float32"], default_value = "float64")]
    pub out_dtype: String,
    /// Also write statistics as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// No summary line.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(a: TraceArgs) -> Result<(), CliError> {
    a.surface.check_given(&[])?;
    check_writable(&a.out)?;
    check_extension(&a.out, &["npy"], "the distances")?;
    if let Some(p) = &a.stats {
        check_writable(p)?;
    }
    let (shape, values) = lipvol_io::read_npy_array_f64(&a.rays)?;
    let rays_name = a.rays.display().to_string();
    if shape.len() != 2 || shape[1] != 6 {
        return Err(CliError::input(format!(
            "{rays_name}: rays must have shape (N, 6) (origin xyz, direction xyz), found {shape:?}"
        )));
    }
    let rows: Vec<[f64; 6]> = values
        .chunks_exact(6)
        .map(|c| [c[0], c[1], c[2], c[3], c[4], c[5]])
        .collect();
    let rays = render::rays_from_rows(&rows).map_err(|e| CliError::core(&rays_name, e))?;
    let loaded = a.input.load()?;
    let isos = a
        .surface
        .resolve_isos(loaded.volume(), &loaded.name, a.quiet, &[])?;
    let (scene, build_once) = loaded.scene()?;
    let prepared = a.surface.prepare(&scene, &isos)?;
    let start = std::time::Instant::now();
    let control = Control::default();
    let core = |e| CliError::core(&loaded.name, e);
    let (values, shape, stats) = if a.all_crossings {
        let (found, stats) = render::trace_crossings(&prepared, &rays, &control).map_err(core)?;
        let rows: Vec<f64> = found
            .iter()
            .flat_map(|(r, c)| [*r as f64, c.t, c.iso as f64, c.direction()])
            .collect();
        (rows, vec![found.len(), 4], stats)
    } else {
        let (t, stats) = render::trace(&prepared, &rays, &control).map_err(core)?;
        let n = t.len();
        (t, vec![n], stats)
    };
    let trace_ms = 1e3 * start.elapsed().as_secs_f64();
    warn_if_missed(&stats, &isos, loaded.volume());
    if a.out_dtype == "float32" {
        let v32: Vec<f32> = values.iter().map(|&x| x as f32).collect();
        lipvol_io::write_npy_f32(&a.out, &shape, &v32)?;
    } else {
        lipvol_io::write_npy_f64(&a.out, &shape, &values)?;
    }
    if let Some(p) = &a.stats {
        write_json(
            p,
            &serde_json::json!({
                "volume": loaded.name,
                "dims": scene.grid().dims,
                "iso": iso_json(&prepared.isos),
                "method": a.surface.method.name(),
                "build_once_ms": 1e3 * build_once,
                "build_per_iso_ms": 1e3 * prepared.build_seconds,
                "trace_ms": trace_ms,
                "threads": rayon::current_num_threads(),
                "stats": stats.summary(),
            }),
        )?;
    }
    if !a.quiet {
        eprintln!(
            "{}: {} iso {}: {}",
            a.out.display(),
            a.surface.method,
            iso_label(&isos),
            stats.line()
        );
    }
    Ok(())
}

/// One iso-value as a number (as before), several as the sorted list the iso indices
/// refer to.
fn iso_json(isos: &lipvol::IsoSet) -> serde_json::Value {
    match isos.values() {
        [one] => serde_json::json!(one),
        many => serde_json::json!(many),
    }
}
