//! Checks on sizes taken from a file, done before anything is allocated: exactly three
//! axes, at least two samples each, no overflow, and no more bytes than the memory limit.

use std::path::Path;

use crate::error::IoError;

/// Used when `/proc/meminfo` cannot be read: 16 GiB.
pub const FALLBACK_MAX_BYTES: u64 = 16 << 30;

/// The default limit on the bytes one read may allocate for samples: the available memory
/// (`MemAvailable` in `/proc/meminfo`), or [`FALLBACK_MAX_BYTES`] where that is unknown.
pub fn default_max_bytes() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| mem_available(&text))
        .unwrap_or(FALLBACK_MAX_BYTES)
}

/// `MemAvailable` in bytes from the text of `/proc/meminfo`.
fn mem_available(meminfo: &str) -> Option<u64> {
    let rest = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))?;
    let mut parts = rest.split_whitespace();
    let n: u64 = parts.next()?.parse().ok()?;
    let unit = match parts.next() {
        Some("kB") | Some("KB") | Some("kb") => 1024,
        None => 1,
        Some(_) => return None,
    };
    n.checked_mul(unit)
}

/// Checked dimensions of a volume: `[nx, ny, nz]` and the sample count.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Layout {
    pub dims: [usize; 3],
    pub count: usize,
    pub bytes: u64,
}

/// Checks sizes `[nx, ny, nz]` (as the file gave them) for a sample of `sample_size` bytes
/// against `max_bytes`.
pub(crate) fn check_volume(
    path: &Path,
    sizes: &[u64],
    sample_size: usize,
    max_bytes: u64,
) -> Result<Layout, IoError> {
    if sizes.len() != 3 {
        return Err(IoError::Dimensions {
            path: path.to_path_buf(),
            found: sizes.len(),
            shape: sizes.to_vec(),
        });
    }
    for (axis, &n) in sizes.iter().enumerate() {
        if n < 2 {
            return Err(IoError::AxisTooSmall {
                path: path.to_path_buf(),
                axis,
                size: n,
            });
        }
    }
    let (count, bytes) = check_count(path, sizes, sample_size, max_bytes)?;
    let mut dims = [0usize; 3];
    for (d, &s) in dims.iter_mut().zip(sizes) {
        // Each size is at most the (checked) count, so it fits.
        *d = s as usize;
    }
    Ok(Layout { dims, count, bytes })
}

/// Checks the element count and byte size of an array of any shape: `(count, bytes)`.
pub(crate) fn check_count(
    path: &Path,
    sizes: &[u64],
    sample_size: usize,
    max_bytes: u64,
) -> Result<(usize, u64), IoError> {
    let overflow = || IoError::SizeOverflow {
        path: path.to_path_buf(),
        dims: sizes.to_vec(),
    };
    let count = sizes
        .iter()
        .try_fold(1u64, |acc, &n| acc.checked_mul(n))
        .ok_or_else(overflow)?;
    let bytes = count
        .checked_mul(sample_size as u64)
        .filter(|&b| b <= isize::MAX as u64)
        .ok_or_else(overflow)?;
    let count = usize::try_from(count).map_err(|_| overflow())?;
    if bytes > max_bytes {
        return Err(IoError::TooLarge {
            path: path.to_path_buf(),
            bytes,
            limit: max_bytes,
        });
    }
    Ok((count, bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meminfo() {
        let text = "MemTotal:       16000000 kB\nMemFree:  100 kB\nMemAvailable:    8000000 kB\n";
        assert_eq!(mem_available(text), Some(8_000_000 * 1024));
        assert_eq!(mem_available("MemTotal: 5 kB\n"), None);
        assert!(default_max_bytes() > 0);
    }

    #[test]
    fn checks() {
        let p = Path::new("v.raw");
        let l = check_volume(p, &[3, 4, 5], 2, 1000).unwrap();
        assert_eq!((l.dims, l.count, l.bytes), ([3, 4, 5], 60, 120));
        assert!(matches!(
            check_volume(p, &[3, 4], 2, 1000),
            Err(IoError::Dimensions { found: 2, .. })
        ));
        assert!(matches!(
            check_volume(p, &[3, 1, 5], 2, 1000),
            Err(IoError::AxisTooSmall {
                axis: 1,
                size: 1,
                ..
            })
        ));
        assert!(matches!(
            check_volume(p, &[1 << 32, 1 << 32, 2], 1, u64::MAX),
            Err(IoError::SizeOverflow { .. })
        ));
        assert!(matches!(
            check_volume(p, &[1 << 30, 1 << 30, 2], 8, u64::MAX),
            Err(IoError::SizeOverflow { .. })
        ));
        assert!(matches!(
            check_volume(p, &[10, 10, 10], 8, 7999),
            Err(IoError::TooLarge {
                bytes: 8000,
                limit: 7999,
                ..
            })
        ));
    }
}
