//! `lipvol trace`: explicit rays in, first-hit distances out (for verification and scripts),
//! or with `--all-crossings` every crossing of a set of iso-values.
//!
//! With `--clip-plane`/`--clip-box` each ray is cut to the kept region before its
//! traversal, exactly as `render` cuts its primary rays ([`render::trace_rows_clipped`]), so a
//! first hit here is `render --depth`'s value for the pixel whose ray it is. Caps are not
//! hits of the iso-value and are not reported.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;
use lipvol::clip::Clip;
use lipvol::render::{self, Control};

use crate::clip_color_args;
use crate::error::CliError;
use crate::input::VolumeArgs;
use crate::output::{check_extension, check_writable, write_json};
use crate::surface::{SurfaceArgs, iso_label, warn_if_missed};

#[derive(Args, Debug)]
pub struct TraceArgs {
    #[command(flatten)]
    pub input: VolumeArgs,
    #[command(flatten)]
    #[allow(dead_code)] // read by scene::expand before clap parses
    pub scene: crate::scene::SceneArgs,
    #[command(flatten)]
    pub surface: SurfaceArgs,
    /// Rays: .npy of shape (N, 6), float32 or float64 (integer dtypes are read exactly, as
    /// float64; bool is refused): origin xyz then direction xyz (world coordinates;
    /// directions need not be unit length).
    #[arg(long)]
    pub rays: PathBuf,
    /// Output, .npy or .csv by its extension (others are refused): for each ray the
    /// distance t along the unit direction to the first hit (of any of the iso-values),
    /// +inf (`inf` in CSV) for a miss: .npy shape (N,), CSV columns `ray,t`. With
    /// --all-crossings, every crossing: .npy shape (M, 4), rows [ray index, t, iso index,
    /// direction], CSV columns `ray,t,iso_index,direction`; sorted by ray then t (iso index
    /// into the iso-values sorted ascending; direction +1 rising above the value, -1
    /// falling below).
    #[arg(long)]
    pub out: PathBuf,
    /// Write every crossing of every iso-value, not only the first hit (exact methods).
    #[arg(long)]
    pub all_crossings: bool,
    /// Clip plane NX,NY,NZ,D: keeps the world points x with n.x <= D (repeatable); each
    /// ray is cut to the kept part, as `render --clip-plane` cuts its rays.
    #[arg(long = "clip-plane", value_parser = clip_color_args::plane, allow_hyphen_values = true, value_name = "NX,NY,NZ,D")]
    pub clip_planes: Vec<([f64; 3], f64)>,
    /// Clip box X0,Y0,Z0,X1,Y1,Z1 in world coordinates: keeps the inside (as `render
    /// --clip-box`).
    #[arg(long = "clip-box", value_parser = clip_color_args::clip_box, allow_hyphen_values = true, value_name = "X0,Y0,Z0,X1,Y1,Z1")]
    pub clip_box: Option<([f64; 3], [f64; 3])>,
    /// Element type of the output (CSV: the precision its numbers are printed with).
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
    check_extension(&a.out, &["npy", "csv"], "trace output")?;
    if let Some(p) = &a.stats {
        check_writable(p)?;
    }
    // The rays are read first; with --max-memory they are held to it too.
    let ray_limit = a
        .input
        .max_memory
        .unwrap_or_else(lipvol_io::default_max_bytes);
    let (shape, values) = lipvol_io::npy::read_npy_array_f64_limited(&a.rays, ray_limit)?;
    let rays_name = a.rays.display().to_string();
    if shape.len() != 2 || shape[1] != 6 {
        return Err(CliError::input(format!(
            "{rays_name}: rays must have shape (N, 6) (origin xyz, direction xyz), found {shape:?}"
        )));
    }
    // Read in place from the file's values and checked in parallel (no rows or `Ray`s
    // copied out); the shape was checked above, so the rows fit.
    let rays = render::RayRows::interleaved(&values)
        .ok_or_else(|| {
            CliError::input(format!(
                "{rays_name}: rays must have shape (N, 6) (origin xyz, direction xyz)"
            ))
        })?
        .check()
        .map_err(|e| CliError::core(&rays_name, e))?;
    let clip = clip_of(&a)?;
    let loaded = a.input.load()?;
    let isos = a
        .surface
        .resolve_isos(loaded.volume(), &loaded.name, a.quiet, &[])?;
    let (scene, build_once) = loaded.scene()?;
    // The rays as read and, for first hits, one distance per ray.
    let ray_bytes = (values.len() * std::mem::size_of::<f64>()) as u64;
    let result_bytes = if a.all_crossings { 0 } else { ray_bytes / 6 };
    let held = [("rays", ray_bytes), ("distances", result_bytes)];
    loaded.budget_with(&scene, &held)?;
    let prepared = a.surface.prepare(&scene, &isos)?;
    loaded.budget_prepared(&scene, &held, &prepared)?;
    let start = std::time::Instant::now();
    let control = Control {
        no_culling: a.surface.no_culling(),
        ..Control::default()
    };
    let core = |e| CliError::core(&loaded.name, e);
    let (values, shape, stats) = if a.all_crossings {
        let (found, stats) =
            render::trace_crossings_rows_clipped(&prepared, &rays, &clip, &control)
                .map_err(core)?;
        let rows: Vec<f64> = found
            .iter()
            .flat_map(|(r, c)| [*r as f64, c.t, c.iso as f64, c.direction()])
            .collect();
        (rows, vec![found.len(), 4], stats)
    } else {
        let (t, stats) =
            render::trace_rows_clipped(&prepared, &rays, &clip, &control).map_err(core)?;
        let n = t.len();
        (t, vec![n], stats)
    };
    let trace_ms = 1e3 * start.elapsed().as_secs_f64();
    warn_if_missed(&stats, &isos, loaded.volume());
    let float32 = a.out_dtype == "float32";
    if is_csv(&a.out) {
        write_trace_csv(&a.out, a.all_crossings, &values, float32)?;
    } else if float32 {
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

/// The kept region of `--clip-plane`/`--clip-box` (empty without them).
fn clip_of(a: &TraceArgs) -> Result<Clip, CliError> {
    let mut clip = Clip::none();
    for (i, &(n, d)) in a.clip_planes.iter().enumerate() {
        clip.add_plane(n, d)
            .map_err(|e| CliError::core(&format!("--clip-plane #{}", i + 1), e))?;
    }
    if let Some((lo, hi)) = a.clip_box {
        clip.add_box(lo, hi)
            .map_err(|e| CliError::core("--clip-box", e))?;
    }
    Ok(clip)
}

/// One iso-value as a number (as before), several as the sorted list the iso indices
/// refer to.
fn iso_json(isos: &lipvol::IsoSet) -> serde_json::Value {
    match isos.values() {
        [one] => serde_json::json!(one),
        many => serde_json::json!(many),
    }
}

fn is_csv(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

/// The trace as CSV with a header row: `ray,t` per ray (first hits) or
/// `ray,t,iso_index,direction` per crossing. Indices and directions are integers; `t` is
/// the shortest decimal that reads back as the same float64 (or float32), `inf` for a miss
/// (as NumPy's `loadtxt` and pandas read it).
fn write_trace_csv(
    path: &Path,
    all_crossings: bool,
    values: &[f64],
    float32: bool,
) -> Result<(), CliError> {
    let t = |x: f64| {
        if float32 {
            format!("{}", x as f32)
        } else {
            format!("{x}")
        }
    };
    lipvol_io::write_atomically(path, |w| {
        if all_crossings {
            writeln!(w, "ray,t,iso_index,direction")?;
            for r in values.chunks_exact(4) {
                writeln!(
                    w,
                    "{},{},{},{}",
                    r[0] as u64,
                    t(r[1]),
                    r[2] as u64,
                    r[3] as i64
                )?;
            }
        } else {
            writeln!(w, "ray,t")?;
            for (i, &x) in values.iter().enumerate() {
                writeln!(w, "{i},{}", t(x))?;
            }
        }
        Ok(())
    })?;
    Ok(())
}
