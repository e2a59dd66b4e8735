//! Saved hierarchy files (`lipvol index`): written atomically, read whole and checked
//! against the volume they are used with. The layout and its checks are the core's
//! ([`lipvol::hierarchy`], `hierarchy/file.rs`); this file adds the file system and the
//! file's name to every message.

use std::io::Write;
use std::path::Path;

use lipvol::hierarchy::Hierarchy;
use lipvol::{AnyVolume, Scene};

use crate::atomic::write_atomically;
use crate::error::IoError;

/// Writes the scene's hierarchy to `path` (a temporary file renamed into place).
pub fn write_index(path: impl AsRef<Path>, scene: &Scene) -> Result<(), IoError> {
    let bytes = scene.hierarchy().to_index_bytes(scene.volume());
    write_atomically(path.as_ref(), |w| w.write_all(&bytes))
}

/// Reads the index at `path` for `volume`; a file that is damaged, cut short, of another
/// version or built from other samples is refused with a message naming it.
pub fn read_index(path: impl AsRef<Path>, volume: &AnyVolume) -> Result<Hierarchy, IoError> {
    let path = path.as_ref();
    let len = std::fs::metadata(path)
        .map_err(|e| IoError::io(path, e))?
        .len();
    // A hierarchy holds at most 24 bytes per 4^3 cells and a small header: a file much
    // larger than the samples themselves is not one, and is refused before reading it.
    let limit = (volume.byte_size() as u64)
        .saturating_mul(2)
        .saturating_add(1 << 20);
    if len > limit {
        return Err(IoError::format(
            path,
            format!(
                "not a usable hierarchy index: it holds {len} bytes, more than an index of this volume can ({limit})"
            ),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| IoError::io(path, e))?;
    Hierarchy::from_index_bytes(&bytes, volume).map_err(|e| IoError::format(path, e.to_string()))
}
