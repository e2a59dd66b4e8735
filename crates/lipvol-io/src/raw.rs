//! Headerless raw volumes: the caller says the sizes, sample type and byte order, and the
//! file must hold exactly `header_skip + nx*ny*nz*size` bytes, x fastest.

use std::fs::File;
use std::io::{BufReader, Seek, SeekFrom};
use std::path::Path;

use lipvol::DType;

use crate::error::IoError;
use crate::mapped::{Spot, map_samples};
use crate::samples::{Endian, read_binary, with_dtype};
use crate::{
    ReadOptions, ReadVolume, finish_volume, finish_volume_store, limits, placement,
    short_read_error,
};

/// How to read a raw file, which says nothing about itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RawOptions {
    /// Samples along x, y, z (x fastest in the file).
    pub dims: [usize; 3],
    pub dtype: DType,
    pub endian: Endian,
    /// Bytes to skip at the start of the file (a foreign header).
    pub header_skip: usize,
}

impl RawOptions {
    /// Little-endian samples from the first byte on.
    pub fn new(dims: [usize; 3], dtype: DType) -> RawOptions {
        RawOptions {
            dims,
            dtype,
            endian: Endian::Little,
            header_skip: 0,
        }
    }
}

/// Reads a raw volume. Spacing and origin come from `opts` (default 1 and 0).
pub(crate) fn read(
    path: &Path,
    raw: &RawOptions,
    opts: &ReadOptions,
) -> Result<ReadVolume, IoError> {
    let sizes: Vec<u64> = raw.dims.iter().map(|&d| d as u64).collect();
    let layout = limits::check_volume(path, &sizes, raw.dtype.size(), opts.sample_limit())?;
    let (spacing, origin) = placement(path, [1.0; 3], [0.0; 3], opts)?;
    let file = File::open(path).map_err(|e| IoError::io(path, e))?;
    let found = file.metadata().map_err(|e| IoError::io(path, e))?.len();
    let skip = raw.header_skip as u64;
    let expected = skip
        .checked_add(layout.bytes)
        .ok_or_else(|| IoError::SizeOverflow {
            path: path.to_path_buf(),
            dims: sizes.clone(),
        })?;
    let [nx, ny, nz] = layout.dims;
    let what = || {
        format!(
            "raw options say {nx}x{ny}x{nz} {} after a {skip}-byte header skip",
            raw.dtype
        )
    };
    if found > expected {
        // Extra bytes are most often a header the options did not skip: say how many.
        let header = found - layout.bytes;
        return Err(IoError::Format {
            path: path.to_path_buf(),
            problem: format!(
                "{} ({expected} bytes) but the file holds {found} bytes, {} more: a {header}-byte header would explain it (--header-skip {header})",
                what(),
                found - expected
            ),
        });
    }
    if found != expected {
        return Err(IoError::DataSize {
            path: path.to_path_buf(),
            what: what(),
            expected,
            place: "the file holds".into(),
            found,
            unit: "bytes",
        });
    }
    let mut notes = Vec::new();
    let mut r = BufReader::with_capacity(1 << 16, file);
    r.seek(SeekFrom::Start(skip))
        .map_err(|e| IoError::io(path, e))?;
    let spot = Ok(Spot {
        file: path,
        offset: skip,
    });
    let volume = with_dtype!(raw.dtype, T => {
        if let Some(store) = map_samples::<T>(path, spot, layout.count, raw.endian, opts, &mut notes)? {
            finish_volume_store::<T>(path, layout.dims, (spacing, origin), None, store)?
        } else {
        let mut out = crate::samples::alloc::<T>(layout.count)
            .map_err(|s| short_read_error(path, s, &what(), layout.bytes, "bytes", "the file holds"))?;
        read_binary::<T>(&mut r, layout.count, raw.endian, &mut out)
            .map_err(|s| short_read_error(path, s, &what(), layout.bytes, "bytes", "the file holds"))?;
        finish_volume::<T>(path, layout.dims, (spacing, origin), None, out)?
        }
    });
    if raw.dtype.size() > 1 {
        notes.push(format!("{}-endian samples", raw.endian.name()));
    }
    Ok(ReadVolume {
        volume,
        frame: None,
        rescale: None,
        format: "raw",
        comments: Vec::new(),
        notes,
    })
}
