//! Memory-mapped samples: a volume whose samples stay in the file and page in as rays read
//! them, so opening a volume costs its header, not its size.
//!
//! A reader that has parsed its header knows where the samples are (a file and a byte
//! offset), how many there are and their byte order. When [`ReadOptions::mmap`] asks for it,
//! the reader hands that to [`map_samples`], which maps exactly those bytes and lends them as
//! `&[T]` through [`lipvol::SampleStore`]: the field, the hierarchy and every traversal see
//! the same slice type as for a `Vec<T>`, so nothing downstream knows or pays for the
//! difference.
//!
//! A map can only be lent as `&[T]` when the file's bytes *are* native `T`s:
//! - the byte order must be the machine's (a big-endian file on a little-endian machine
//!   would need every sample swapped), and
//! - the samples must start at an offset that is a multiple of `align_of::<T>()` (the map
//!   itself starts on a page boundary, so the offset decides the alignment).
//!
//! Otherwise (and for compressed, text, scaled, reordered or split data) the reader reads
//! the samples into memory as usual, the memory limit applies again, and a note says why
//! the map was declined, so `lipvol info` shows it.
//!
//! Truncation: reading a mapped page past the end of the file raises SIGBUS, which no
//! `Result` can catch. The file's length is therefore checked on the very handle that is
//! mapped, before mapping, and a file too short for its samples is refused with the same
//! message a read would give. A file truncated or rewritten by another program *while* it is
//! mapped is outside what a map can defend against (the samples change or the process
//! faults); that is why mapping is asked for (`--mmap`, `mmap=True`), not the default.

use std::fs::File;
use std::marker::PhantomData;
use std::path::Path;
use std::sync::Arc;

use lipvol::Voxel;
use lipvol::volume::SampleStore;
use memmap2::{Mmap, MmapOptions};

use crate::ReadOptions;
use crate::error::IoError;
use crate::samples::{Endian, Sample};

/// How a reader's notes begin when the samples were mapped (`lipvol info` prints it).
pub const MAPPED_NOTE: &str = "samples memory-mapped";

/// Whether a read's `notes` say its samples are a map of the file, not read into memory.
pub fn samples_mapped(notes: &[String]) -> bool {
    notes.iter().any(|n| n.starts_with(MAPPED_NOTE))
}

/// The samples of a volume as a read-only map of part of a file.
pub struct MappedSamples<T> {
    map: Mmap,
    count: usize,
    _type: PhantomData<T>,
}

impl<T: Voxel> SampleStore<T> for MappedSamples<T> {
    #[inline(always)]
    fn samples(&self) -> &[T] {
        // SAFETY: `map_samples` checked, before building `self`, that the map holds
        // `count * size_of::<T>()` bytes and starts at an address aligned for `T`; every
        // bit pattern is a valid value of the sample types (integers and IEEE floats), and
        // the map lives as long as `self`.
        unsafe { std::slice::from_raw_parts(self.map.as_ptr().cast::<T>(), self.count) }
    }
}

/// Where a reader found its samples: one file, from a byte offset on.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Spot<'a> {
    pub file: &'a Path,
    pub offset: u64,
}

/// Maps `count` samples of type `T` at `spot` when `opts.mmap` asks for it.
///
/// `spot` is `Err(reason)` when the reader's data cannot be mapped at all (gzip, text,
/// several files...). Returns `Ok(None)` when the caller must read the samples itself: not
/// asked, or declined (a note says why, and the read is held to `opts.max_bytes`, which the
/// header check skipped for a mapped open, see [`ReadOptions::sample_limit`]). `path` is the
/// file the user named, for messages.
pub(crate) fn map_samples<T: Sample>(
    path: &Path,
    spot: Result<Spot<'_>, &str>,
    count: usize,
    endian: Endian,
    opts: &ReadOptions,
    notes: &mut Vec<String>,
) -> Result<Option<Arc<dyn SampleStore<T>>>, IoError> {
    if !opts.mmap {
        return Ok(None);
    }
    let bytes = count as u64 * T::SIZE as u64;
    let declined = |reason: &str, notes: &mut Vec<String>| {
        if bytes > opts.max_bytes {
            return Err(IoError::TooLarge {
                path: path.to_path_buf(),
                bytes,
                limit: opts.max_bytes,
            });
        }
        notes.push(format!("not memory-mapped ({reason}): read into memory"));
        Ok(None)
    };
    let spot = match spot {
        Ok(s) => s,
        Err(reason) => return declined(reason, notes),
    };
    if T::SIZE > 1 && endian != Endian::native() {
        let reason = format!(
            "{}-endian samples on a {}-endian machine",
            endian.name(),
            Endian::native().name()
        );
        return declined(&reason, notes);
    }
    let align = std::mem::align_of::<T>() as u64;
    if !spot.offset.is_multiple_of(align) {
        let reason = format!(
            "the samples start at byte {}, not a multiple of {align}, the alignment of {}",
            spot.offset,
            T::DTYPE
        );
        return declined(&reason, notes);
    }
    let file = File::open(spot.file).map_err(|e| IoError::io(path, e))?;
    // The length of the handle that is mapped: a shorter file would fault later.
    let len = file.metadata().map_err(|e| IoError::io(path, e))?.len();
    let have = len.saturating_sub(spot.offset);
    if have < bytes {
        return Err(IoError::DataSize {
            path: path.to_path_buf(),
            what: format!(
                "{count} {} samples at byte {} of {} (refused before mapping: a map past the end of a file faults)",
                T::DTYPE,
                spot.offset,
                spot.file.display()
            ),
            expected: bytes,
            place: "the file holds".into(),
            found: have,
            unit: "bytes",
        });
    }
    let len = usize::try_from(bytes).map_err(|_| IoError::SizeOverflow {
        path: path.to_path_buf(),
        dims: vec![count as u64],
    })?;
    // SAFETY: the map is read-only; the module notes state what happens if another process
    // changes the file while it is mapped, which is why mapping is opt-in.
    let map = unsafe { MmapOptions::new().offset(spot.offset).len(len).map(&file) }
        .map_err(|e| IoError::io(path, e))?;
    if !(map.as_ptr() as usize).is_multiple_of(align as usize) {
        // Only if the OS mapped at an address that is not page-aligned: read instead.
        return declined("the map is not aligned for the sample type", notes);
    }
    notes.push(format!(
        "{MAPPED_NOTE} from {} ({bytes} bytes at offset {})",
        spot.file.display(),
        spot.offset
    ));
    Ok(Some(Arc::new(MappedSamples::<T> {
        map,
        count,
        _type: PhantomData,
    })))
}
