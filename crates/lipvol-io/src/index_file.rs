//! Saved hierarchy files (`lipvol index`): written atomically, read whole and checked
//! against the volume they are used with. The layout and its checks are the core's
//! ([`lipvol::hierarchy`], `hierarchy/file.rs`); this file adds the file system and the
//! file's name to every message.

use std::path::Path;

use lipvol::hierarchy::Hierarchy;
use lipvol::{AnyVolume, Scene};

use crate::atomic::write_atomically;
use crate::error::IoError;

/// Writes the scene's hierarchy to `path` (a temporary file renamed into place).
pub fn write_index(path: impl AsRef<Path>, scene: &Scene) -> Result<(), IoError> {
    write_atomically(path.as_ref(), |w| {
        let mut w = SyncingWriter { w, unsynced: 0 };
        scene.hierarchy().write_index(scene.volume(), &mut w)
    })
}

/// Written pages a write may leave dirty before it waits for them to reach the disk.
const SYNC_EVERY: u64 = 32 << 20;

/// Writes through to the file and syncs it every [`SYNC_EVERY`] bytes. An index is an
/// eighth of a `u8` volume; left to the kernel's write-back, its dirty pages would pile up
/// in page cache that cannot be evicted until written, on top of the hierarchy itself, and
/// under a memory limit (a container's, `--max-memory`'s demonstration) that gets the
/// process killed. Clean pages are evicted freely.
struct SyncingWriter<'a, 'f> {
    w: &'a mut std::io::BufWriter<&'f std::fs::File>,
    unsynced: u64,
}

impl std::io::Write for SyncingWriter<'_, '_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.w.write(buf)?;
        self.unsynced += n as u64;
        if self.unsynced >= SYNC_EVERY {
            self.w.flush()?;
            self.w.get_ref().sync_data()?;
            self.unsynced = 0;
        }
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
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
    // Mapped, not read: the file's bytes stay page cache (evictable) while the hierarchy is
    // decoded from them, so a load holds one copy of the hierarchy, not two.
    let file = std::fs::File::open(path).map_err(|e| IoError::io(path, e))?;
    let mapped_len = file.metadata().map_err(|e| IoError::io(path, e))?.len();
    if mapped_len != len {
        return Err(IoError::format(
            path,
            "the file changed while it was opened (its length differs); try again".to_string(),
        ));
    }
    if len == 0 {
        return Hierarchy::from_index_bytes(&[], volume)
            .map_err(|e| IoError::format(path, e.to_string()));
    }
    // SAFETY: the map is read only within this call, over a length checked on the same
    // handle; like a mapped volume (`mapped.rs`), a file cut short by another program
    // during these milliseconds is not defended against.
    let bytes = unsafe { memmap2::Mmap::map(&file) }.map_err(|e| IoError::io(path, e))?;
    Hierarchy::from_index_bytes(&bytes, volume).map_err(|e| IoError::format(path, e.to_string()))
}
