//! `lipvol`: a thin command line over the `lipvol` library and `lipvol-io`.
//!
//! Each subcommand lives in its own module; this file only parses arguments and turns
//! errors into messages and exit codes: 2 for bad input or usage, 1 for anything else.

mod animate_cmd;
mod args;
mod bench_cmd;
mod bench_interactive;
mod clip_color_args;
mod convert_cmd;
mod error;
mod gen_cmd;
mod index_cmd;
mod info;
mod input;
mod look_args;
mod memory;
mod output;
mod progress;
mod render_cmd;
mod scene;
mod shading_args;
mod surface;
mod trace_cmd;
mod view_cmd;

use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

use crate::error::CliError;

#[derive(Parser)]
#[command(
    name = "lipvol",
    version,
    about = "Exact, fast iso-surface ray casting of scalar volumes (Lipschitz octree)",
    long_about = "Renders the iso-surface f(x) = T of a scalar volume (NRRD, NIfTI, MetaImage, NumPy .npy, raw) \
                  by ray casting. One threshold-independent pass builds an octree of Lipschitz \
                  bounds; any threshold then renders with nothing rebuilt, and every method \
                  finds the same first hit as the exact cell-by-cell reference."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Worker threads for rendering, tracing and building (default: one per core).
    #[arg(long, global = true, allow_hyphen_values = true, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=4096))]
    threads: Option<u16>,
}

// Parsed once per process: the size difference between variants costs nothing worth boxing.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Render the iso-surface to a PNG or JPEG image.
    Render(render_cmd::RenderArgs),
    /// Write a turntable or a threshold sweep as GIF, animated PNG or numbered PNGs.
    Animate(animate_cmd::AnimateArgs),
    /// Cast explicit rays from a .npy file and write the first-hit distances.
    Trace(trace_cmd::TraceArgs),
    /// Print a volume's size, type, spacing, value range and hierarchy.
    Info(info::InfoArgs),
    /// Generate synthetic volumes (the paper's spheres, smooth test fields).
    Gen(gen_cmd::GenArgs),
    /// Rewrite a volume in another format, keeping type, spacing and affine.
    Convert(convert_cmd::ConvertArgs),
    /// Time every method on the same rays: volumes x thresholds x views.
    Bench(bench_cmd::BenchArgs),
    /// Build a volume's hierarchy once and save it (`--index FILE` then loads it).
    Index(index_cmd::IndexArgs),
    /// Explore thresholds live in the browser: serve a page with frames from this renderer.
    View(view_cmd::ViewArgs),
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Render(a) => render_cmd::run(a),
        Command::Trace(a) => trace_cmd::run(a),
        Command::Animate(a) => animate_cmd::run(a),
        Command::Info(a) => info::run(a),
        Command::Gen(a) => gen_cmd::run(a),
        Command::Bench(a) => bench_cmd::run(a),
        Command::View(a) => view_cmd::run(a),
        Command::Convert(a) => convert_cmd::run(a),
        Command::Index(a) => index_cmd::run(a),
    }
}

/// Sizes rayon's global pool, which every command (and the viewer's frames) runs on,
/// before anything uses it.
fn set_threads(n: Option<u16>) -> Result<(), CliError> {
    let Some(n) = n else { return Ok(()) };
    rayon::ThreadPoolBuilder::new()
        .num_threads(n as usize)
        .build_global()
        .map_err(|e| CliError::failure(format!("cannot start {n} threads: {e}")))
}

/// Parses the command line with the `--scene` file's options spliced in; a refusal of a
/// value that came from the file says so.
fn parse() -> Cli {
    let fail = |e: CliError| -> ! {
        eprintln!("lipvol: error: {}", e.message);
        std::process::exit(e.code);
    };
    let expanded =
        scene::expand(std::env::args_os().collect(), Cli::command()).unwrap_or_else(|e| fail(e));
    let parsed = Cli::command()
        .try_get_matches_from(&expanded.argv)
        .and_then(|m| Cli::from_arg_matches(&m));
    match parsed {
        Ok(cli) => cli,
        Err(e) => {
            let Some(file) = expanded.file.filter(|_| {
                !matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion)
            }) else {
                e.exit()
            };
            let _ = e.print();
            // The option clap names looks like `--ao <N[,RADIUS]>`.
            let culprit = match e.get(ContextKind::InvalidArg) {
                Some(ContextValue::String(s)) => s
                    .trim_start_matches('-')
                    .split([' ', '='])
                    .next()
                    .map(str::to_string),
                _ => None,
            };
            match culprit.filter(|c| expanded.keys.contains(c)) {
                Some(key) => eprintln!(
                    "note: a value of '--{key}' came from the scene file '{}', key '{key}'",
                    file.display()
                ),
                None => eprintln!(
                    "note: options were also read from the scene file '{}'",
                    file.display()
                ),
            }
            std::process::exit(2);
        }
    }
}

fn main() {
    let cli = parse();
    if let Err(e) = set_threads(cli.threads).and_then(|()| run(cli)) {
        eprintln!("lipvol: error: {}", e.message);
        std::process::exit(e.code);
    }
}
