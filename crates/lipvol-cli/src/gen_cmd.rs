//! `lipvol gen`: synthetic volumes written as NRRD.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use lipvol::generate;

use crate::error::CliError;
use crate::output::check_writable;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Kind {
    /// The paper's sphere volume V = x^2 + y^2 + z^2, centred (float32).
    Sphere,
    /// A smooth random u8 field of blobs and shells (a CT-like stand-in for benchmarks).
    Blobs,
}

#[derive(Args, Debug)]
pub struct GenArgs {
    pub kind: Kind,
    /// Samples per axis.
    #[arg(long, default_value_t = 64)]
    pub size: usize,
    /// Seed for `blobs`.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output .nrrd.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Write raw (uncompressed) data instead of gzip.
    #[arg(long)]
    pub no_gzip: bool,
}

pub fn run(a: GenArgs) -> Result<(), CliError> {
    check_writable(&a.output)?;
    if !(2..=2048).contains(&a.size) {
        return Err(CliError::input(format!(
            "--size {} is out of range: a volume needs 2 to 2048 samples per axis",
            a.size
        )));
    }
    // Refuse before allocating: 4 bytes per sample for the sphere, 1 for blobs.
    let per_sample = if matches!(a.kind, Kind::Sphere) { 4 } else { 1 };
    let bytes = (a.size as u64).pow(3) * per_sample;
    let limit = lipvol_io::default_max_bytes();
    if bytes > limit {
        return Err(CliError::input(format!(
            "--size {}: the volume needs {bytes} bytes, more than the {limit} bytes of memory available",
            a.size
        )));
    }
    let v = match a.kind {
        Kind::Sphere => generate::sphere(a.size),
        Kind::Blobs => generate::blobs_u8([a.size; 3], a.seed),
    }
    .map_err(|e| CliError::core("--size", e))?;
    lipvol_io::write_nrrd(&a.output, &v, !a.no_gzip)?;
    Ok(())
}
