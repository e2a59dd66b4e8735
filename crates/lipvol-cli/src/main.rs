//! `lipvol`: a thin command line over the `lipvol` library and `lipvol-io`.
//!
//! Each subcommand lives in its own module; this file only parses arguments and turns
//! errors into messages and exit codes: 2 for bad input or usage, 1 for anything else.

mod args;
mod bench_cmd;
mod bench_interactive;
mod convert_cmd;
mod error;
mod gen_cmd;
mod info;
mod input;
mod look_args;
mod output;
mod progress;
mod render_cmd;
mod surface;
mod trace_cmd;
mod view_cmd;

use clap::{Parser, Subcommand};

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
}

// Parsed once per process: the size difference between variants costs nothing worth boxing.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Render the iso-surface to a PNG image.
    Render(render_cmd::RenderArgs),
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
    /// Explore thresholds live in the browser: serve a page with frames from this renderer.
    View(view_cmd::ViewArgs),
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Render(a) => render_cmd::run(a),
        Command::Trace(a) => trace_cmd::run(a),
        Command::Info(a) => info::run(a),
        Command::Gen(a) => gen_cmd::run(a),
        Command::Bench(a) => bench_cmd::run(a),
        Command::View(a) => view_cmd::run(a),
        Command::Convert(a) => convert_cmd::run(a),
    }
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = run(cli) {
        eprintln!("lipvol: error: {}", e.message);
        std::process::exit(e.code);
    }
}
