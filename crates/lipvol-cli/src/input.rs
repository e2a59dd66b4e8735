//! Reading the volume named on the command line: format options, placement overrides, and
//! the NaN policy, with every error naming the file.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use lipvol::budget::{MemoryBudget, OverBudget};
use lipvol::{AnyVolume, DType, Scene};
use lipvol_io::{Endian, Format, RawOptions, ReadOptions, ReadVolume};

use crate::args;
use crate::error::CliError;

#[derive(Args, Clone, Debug)]
pub struct VolumeArgs {
    /// Volume file: .nrrd, .nhdr, .nii, .nii.gz, .hdr/.img, .mha, .mhd, .npy, .vti, .tif
    /// (multi-page, OME-TIFF, BigTIFF), .dcm; a directory or quoted glob ('slices/*.tif') of
    /// TIFF slices or DICOM files; or raw data with --dims and --dtype.
    pub volume: PathBuf,
    /// Read the file as this format, whatever its extension and content say.
    #[arg(long, value_parser = parse_format, value_name = "FORMAT")]
    pub format: Option<Format>,
    /// DICOM: the series to read (its SeriesInstanceUID) when the files hold several.
    #[arg(long, value_name = "UID")]
    pub series: Option<String>,
    /// VTK ImageData: the point data array to read (default: the Scalars one, else the first).
    #[arg(long, value_name = "NAME")]
    pub array: Option<String>,
    /// Sample spacing sx,sy,sz in world units (overrides the file's).
    #[arg(long, value_parser = args::triple, value_name = "SX,SY,SZ")]
    pub spacing: Option<[f64; 3]>,
    /// World position of sample (0,0,0) (overrides the file's).
    #[arg(long, value_parser = args::triple, value_name = "X,Y,Z")]
    pub origin: Option<[f64; 3]>,
    /// Raw data: samples along x,y,z (x fastest in the file).
    #[arg(long, value_parser = args::dims, value_name = "NX,NY,NZ", help_heading = "Raw data")]
    pub dims: Option<[usize; 3]>,
    /// Raw data: sample type (uint8, int8, uint16, int16, uint32, int32, float32, float64).
    #[arg(long, value_parser = parse_dtype, help_heading = "Raw data")]
    pub dtype: Option<DType>,
    /// Raw data: byte order.
    #[arg(long, value_parser = ["little", "big"], default_value = "little", help_heading = "Raw data")]
    pub endian: String,
    /// Raw data: bytes to skip at the start of the file.
    #[arg(long, default_value_t = 0, help_heading = "Raw data")]
    pub header_skip: usize,
    /// Replace NaN/Inf samples by this value instead of refusing the volume.
    #[arg(long, value_parser = args::finite, value_name = "VALUE")]
    pub replace_nan: Option<f64>,
    /// Memory-map the samples instead of reading them (raw, .npy, raw NRRD, uncompressed
    /// NIfTI and MetaImage in the machine's byte order): opens without reading the file and
    /// is not held to the memory limit. The file must not change while lipvol runs.
    #[arg(long)]
    pub mmap: bool,
    /// A saved hierarchy of this volume (`lipvol index`), used instead of building one;
    /// refused when it does not belong to these samples.
    #[arg(long, value_name = "FILE")]
    pub index: Option<PathBuf>,
    /// The most memory lipvol may hold, e.g. 512M or 4G (binary units; default: the
    /// available memory). Samples read into memory, the hierarchy and its build, the image
    /// buffers and the cached leap maps count; samples mapped with --mmap are page cache
    /// the system evicts, and do not. Refused before anything large is allocated.
    #[arg(long, value_parser = args::byte_size, value_name = "SIZE")]
    pub max_memory: Option<u64>,
}

fn parse_format(s: &str) -> Result<Format, String> {
    Format::parse(s).ok_or_else(|| format!("unknown format '{s}' (use {})", Format::names()))
}

fn parse_dtype(s: &str) -> Result<DType, String> {
    DType::parse(s).ok_or_else(|| {
        format!("unknown sample type '{s}' (use uint8, int8, uint16, int16, uint32, int32, float32 or float64)")
    })
}

/// A volume read and checked, with what the file said.
pub struct Loaded {
    pub read: ReadVolume,
    pub name: String,
    /// `--index`: the saved hierarchy to load instead of building one.
    pub index: Option<PathBuf>,
    /// `--max-memory`: the budget every large allocation is checked against.
    pub max_memory: Option<u64>,
}

impl VolumeArgs {
    pub fn name(&self) -> String {
        self.volume.display().to_string()
    }

    fn read_options(&self) -> Result<ReadOptions, CliError> {
        let raw = match (self.dims, self.dtype) {
            (Some(dims), Some(dtype)) => Some(RawOptions {
                dims,
                dtype,
                endian: if self.endian == "big" {
                    Endian::Big
                } else {
                    Endian::Little
                },
                header_skip: self.header_skip,
            }),
            (None, None) => None,
            _ => {
                return Err(CliError::input(
                    "raw data needs both --dims NX,NY,NZ and --dtype TYPE",
                ));
            }
        };
        Ok(ReadOptions {
            format: self.format,
            raw,
            spacing: self.spacing,
            origin: self.origin,
            mmap: self.mmap,
            series: self.series.clone(),
            array: self.array.clone(),
            max_bytes: self.max_memory.unwrap_or_else(lipvol_io::default_max_bytes),
        })
    }

    /// Reads the volume and applies the NaN policy: refused unless `--replace-nan`.
    pub fn load(&self) -> Result<Loaded, CliError> {
        let loaded = self.load_keeping_nan()?;
        if let Some((count, first)) = loaded.read.volume.non_finite() {
            let mut e = CliError::core(&loaded.name, lipvol::Error::NonFinite { count, first });
            e.message.push_str(" (--replace-nan VALUE replaces them)");
            return Err(e);
        }
        Ok(loaded)
    }

    /// Reads the volume, replacing NaN/Inf samples only when `--replace-nan` asks (for
    /// `info`, which reports them rather than refusing).
    pub fn load_keeping_nan(&self) -> Result<Loaded, CliError> {
        let opts = self.read_options()?;
        let mut read = lipvol_io::read_volume(&self.volume, &opts).map_err(|e| {
            let too_large = matches!(e, lipvol_io::IoError::TooLarge { .. });
            let mut e = CliError::from(e);
            if too_large && !opts.mmap {
                e.message
                    .push_str(" (--mmap maps the samples instead of reading them)");
            }
            if too_large && self.max_memory.is_some() {
                e.message.push_str(" (the limit is --max-memory)");
            }
            e
        })?;
        let name = self.name();
        if let (Some((count, _)), Some(v)) = (read.volume.non_finite(), self.replace_nan) {
            read.volume = read.volume.replace_non_finite(v);
            read.notes
                .push(format!("replaced {count} NaN/Inf sample(s) by {v}"));
        }
        Ok(Loaded {
            read,
            name,
            index: self.index.clone(),
            max_memory: self.max_memory,
        })
    }
}

impl Loaded {
    pub fn volume(&self) -> &AnyVolume {
        &self.read.volume
    }

    /// Whether the samples are a map of the file (`--mmap` granted), not read into memory.
    pub fn samples_mapped(&self) -> bool {
        lipvol_io::mapped::samples_mapped(&self.read.notes)
    }

    /// `--max-memory` as a budget, when given.
    pub fn budget(&self) -> Option<MemoryBudget> {
        self.max_memory.map(|limit_bytes| MemoryBudget {
            limit_bytes,
            samples_mapped: self.samples_mapped(),
        })
    }

    /// The refusal of what does not fit `--max-memory`, naming the file.
    fn over_budget(&self, over: OverBudget) -> CliError {
        let hint = if self.samples_mapped() {
            ""
        } else {
            "; --mmap keeps the samples out of it where the file allows"
        };
        CliError::input(format!(
            "{}: {}{hint}",
            self.name,
            over.describe("--max-memory")
        ))
    }

    /// Runs `check` on the `--max-memory` budget, when one is given.
    fn within_budget<T>(
        &self,
        check: impl FnOnce(&MemoryBudget) -> Result<T, OverBudget>,
    ) -> Result<(), CliError> {
        match self.budget() {
            Some(b) => check(&b).map(|_| ()).map_err(|o| self.over_budget(o)),
            None => Ok(()),
        }
    }

    /// Checks a render of `width x height` against `--max-memory` (the samples, the
    /// hierarchy and the image buffers), and gives the cache of leap maps what is left.
    pub fn budget_render(&self, scene: &mut Scene, size: (usize, usize)) -> Result<(), CliError> {
        self.within_budget(|b| b.fit_render(scene, size))
    }

    /// Checks `extra` (named parts) against `--max-memory` beside the scene's samples and
    /// hierarchy.
    pub fn budget_with(
        &self,
        scene: &Scene,
        extra: &[(&'static str, u64)],
    ) -> Result<(), CliError> {
        self.within_budget(|b| b.check_with(scene, extra))
    }

    /// Checks a prepared threshold's structures (built, no ray cast yet) against
    /// `--max-memory` beside the scene and `extra` (a render's image buffers, a trace's
    /// rays).
    pub fn budget_prepared(
        &self,
        scene: &Scene,
        extra: &[(&'static str, u64)],
        prepared: &lipvol::Prepared<'_>,
    ) -> Result<(), CliError> {
        self.within_budget(|b| b.check_prepared(scene, extra, prepared))
    }

    /// Builds the scene (the threshold-independent hierarchy), or loads its hierarchy from
    /// `--index`, timing it; with `--max-memory`, checks first that the samples and the
    /// hierarchy (its build's peak, or the loaded one) fit.
    pub fn scene(&self) -> Result<(Scene, f64), CliError> {
        self.within_budget(|b| b.check_scene(&self.read.volume, self.index.is_some()))?;
        let start = Instant::now();
        let volume = self.read.volume.clone();
        let scene = match &self.index {
            None => Scene::new(volume).map_err(|e| CliError::core(&self.name, e))?,
            Some(path) => {
                let hierarchy = lipvol_io::read_index(path, &volume)?;
                Scene::with_hierarchy(volume, hierarchy)
                    .map_err(|e| CliError::core(&self.name, e))?
            }
        };
        Ok((scene, start.elapsed().as_secs_f64()))
    }
}
