//! `lipvol convert IN OUT`: rewrites a volume in another format (chosen by OUT's extension
//! or `--to`), keeping its sample type, spacing and affine; the anatomical frame is turned
//! into the target's own (RAS for NIfTI, LPS for MetaImage).

use std::path::PathBuf;

use clap::Args;
use lipvol_io::Format;

use crate::error::CliError;
use crate::input::VolumeArgs;
use crate::output::check_writable;

#[derive(Args, Debug)]
pub struct ConvertArgs {
    #[command(flatten)]
    pub input: VolumeArgs,
    /// Output file: .nrrd, .nii, .nii.gz, .mha, .mhd or .npy (no spacing or affine).
    pub output: PathBuf,
    /// Write this format, whatever OUT's extension says.
    #[arg(long, value_parser = parse_writable, value_name = "FORMAT")]
    pub to: Option<Format>,
}

fn parse_writable(s: &str) -> Result<Format, String> {
    let writable: Vec<&str> = lipvol_io::FORMATS
        .iter()
        .filter(|f| f.format.writable())
        .map(|f| f.name)
        .collect();
    match Format::parse(s) {
        Some(f) if f.writable() => Ok(f),
        _ => Err(format!(
            "cannot write format '{s}' (use {})",
            writable.join(", ")
        )),
    }
}

pub fn run(a: ConvertArgs) -> Result<(), CliError> {
    if a.input.index.is_some() {
        return Err(CliError::input(
            "--index is for the commands that cast rays (render, trace, info, view), not convert",
        ));
    }
    let out = &a.output;
    let format = match a.to.or_else(|| Format::from_extension(out)) {
        Some(f) if f.writable() => f,
        Some(f) => {
            return Err(CliError::input(format!(
                "{}: lipvol does not write {} files",
                out.display(),
                f.name()
            )));
        }
        None => {
            return Err(CliError::input(format!(
                "{}: cannot tell the output format from the extension: use .nrrd, .nii, \
                 .nii.gz, .mha, .mhd or .npy, or --to FORMAT",
                out.display()
            )));
        }
    };
    check_writable(out)?;
    let loaded = a.input.load()?;
    if format == Format::Npy
        && (!loaded.volume().grid().is_axis_aligned() || loaded.volume().grid().spacing != [1.0; 3])
    {
        eprintln!(
            "lipvol: note: {}: .npy keeps no spacing, origin or axis directions",
            out.display()
        );
    }
    format.write(out, loaded.volume(), loaded.read.frame)?;
    Ok(())
}
