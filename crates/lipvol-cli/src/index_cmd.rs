//! `lipvol index VOLUME -o FILE`: builds the threshold-independent hierarchy once and saves
//! it, so that later `render`, `trace`, `info` and `view` runs given `--index FILE` (and
//! Python's `Renderer(volume, index=FILE)`) load it instead of building it.
//!
//! With `--mmap` the build reads the mapped samples one z-slab of nodes at a time (the
//! hierarchy's own build order), so the process holds the hierarchy, not the samples:
//! a volume larger than the memory limit indexes within it.

use std::path::PathBuf;

use clap::Args;

use crate::error::CliError;
use crate::input::VolumeArgs;
use crate::output::check_writable;

#[derive(Args, Debug)]
pub struct IndexArgs {
    #[command(flatten)]
    pub input: VolumeArgs,
    /// Where to write the index.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Print nothing on success.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(a: IndexArgs) -> Result<(), CliError> {
    if a.input.index.is_some() {
        return Err(CliError::input(
            "lipvol index builds a hierarchy: --index (load one) does not apply",
        ));
    }
    check_writable(&a.output)?;
    let loaded = a.input.load()?;
    let (scene, seconds) = loaded.scene()?;
    lipvol_io::write_index(&a.output, &scene)?;
    if !a.quiet {
        let bytes = std::fs::metadata(&a.output).map(|m| m.len()).unwrap_or(0);
        println!(
            "wrote {} ({bytes} bytes): the hierarchy of {} built in {seconds:.3} s",
            a.output.display(),
            loaded.name
        );
    }
    Ok(())
}
