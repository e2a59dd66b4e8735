//! A volume given as many files: a directory, or a glob pattern (`slices/img_*.tif`) in the
//! last component of a path. The files are listed in natural order: runs of digits compare
//! as numbers, so `img_2.tif` comes before `img_10.tif` (plain byte order would put it after).

use std::cmp::Ordering;
use std::path::{Path, PathBuf};

use crate::error::IoError;

/// Most files one directory or pattern may name.
pub(crate) const MAX_FILES: usize = 100_000;

/// Whether the last component of `path` holds glob characters (`*`, `?`) and the path itself
/// does not exist (a file may be named `a*b`).
pub(crate) fn is_pattern(path: &Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    name.contains(['*', '?']) && !path.exists()
}

/// Whether `path` names many files: a directory or a glob pattern.
pub(crate) fn is_many(path: &Path) -> bool {
    path.is_dir() || is_pattern(path)
}

/// The regular files `path` names (a directory's files, or those matching its pattern),
/// hidden files left out, in natural order.
pub(crate) fn list(path: &Path) -> Result<Vec<PathBuf>, IoError> {
    let (dir, pattern) = if path.is_dir() {
        (path.to_path_buf(), None)
    } else {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let pattern = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        (dir, Some(pattern))
    };
    let entries = std::fs::read_dir(&dir).map_err(|e| IoError::io(path, e))?;
    let mut files = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| IoError::io(path, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        if let Some(p) = &pattern
            && !glob_match(p.as_bytes(), name.as_bytes())
        {
            continue;
        }
        let p = entry.path();
        if p.is_file() {
            files.push(p);
        }
        if files.len() > MAX_FILES {
            return Err(IoError::format(
                path,
                format!("names more than {MAX_FILES} files"),
            ));
        }
    }
    files.sort_by(|a, b| natural_cmp(&a.to_string_lossy(), &b.to_string_lossy()));
    Ok(files)
}

/// `*` matches any run of characters, `?` one character; everything else itself.
pub(crate) fn glob_match(pattern: &[u8], name: &[u8]) -> bool {
    // Iterative matching with one backtrack point per `*` (linear in practice).
    let (mut p, mut n) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while n < name.len() {
        if p < pattern.len() && (pattern[p] == b'?' || pattern[p] == name[n]) {
            p += 1;
            n += 1;
        } else if p < pattern.len() && pattern[p] == b'*' {
            star = Some((p, n));
            p += 1;
        } else if let Some((sp, sn)) = star {
            p = sp + 1;
            n = sn + 1;
            star = Some((sp, sn + 1));
        } else {
            return false;
        }
    }
    pattern[p..].iter().all(|&c| c == b'*')
}

/// Natural order: digit runs compare by value (then by length, so `01` after `1`), other
/// runs by their bytes.
pub(crate) fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        if a[i].is_ascii_digit() && b[j].is_ascii_digit() {
            let si = i;
            while i < a.len() && a[i].is_ascii_digit() {
                i += 1;
            }
            let sj = j;
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
            let (da, db) = (&a[si..i], &b[sj..j]);
            let ta = &da[da.iter().position(|&c| c != b'0').unwrap_or(da.len())..];
            let tb = &db[db.iter().position(|&c| c != b'0').unwrap_or(db.len())..];
            let o = ta
                .len()
                .cmp(&tb.len())
                .then_with(|| ta.cmp(tb))
                .then_with(|| da.len().cmp(&db.len()));
            if o != Ordering::Equal {
                return o;
            }
        } else {
            if a[i] != b[j] {
                return a[i].cmp(&b[j]);
            }
            i += 1;
            j += 1;
        }
    }
    (a.len() - i).cmp(&(b.len() - j))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order() {
        let mut v = vec![
            "s10.tif", "s2.tif", "s1.tif", "s02.tif", "a.tif", "s100.tif",
        ];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(
            v,
            [
                "a.tif", "s1.tif", "s2.tif", "s02.tif", "s10.tif", "s100.tif"
            ]
        );
        assert_eq!(natural_cmp("x9y", "x10y"), Ordering::Less);
        assert_eq!(natural_cmp("x", "x1"), Ordering::Less);
    }

    #[test]
    fn globs() {
        assert!(glob_match(b"*.tif", b"a.tif"));
        assert!(glob_match(b"img_*.tif", b"img_001.tif"));
        assert!(!glob_match(b"img_*.tif", b"img_001.tiff"));
        assert!(glob_match(b"s?.dcm", b"s1.dcm"));
        assert!(!glob_match(b"s?.dcm", b"s12.dcm"));
        assert!(glob_match(b"*a*b*", b"xxaxxbxx"));
        assert!(glob_match(b"*", b""));
    }
}
