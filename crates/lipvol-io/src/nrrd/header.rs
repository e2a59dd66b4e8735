//! The header's lines: read up to the blank line that ends it, bounded in length, with
//! comments and `key:=value` lines set apart.

use super::*;

/// Longest header line accepted, in bytes.
pub(super) const MAX_LINE: u64 = 1 << 20;
/// Largest header accepted, in bytes.
pub(super) const MAX_HEADER: u64 = 16 << 20;

/// Reads one line (with its `\n`) of at most `MAX_LINE` bytes; `Ok(None)` at the end.
pub(super) fn next_line(
    path: &Path,
    r: &mut impl BufRead,
    buf: &mut Vec<u8>,
) -> Result<Option<usize>, IoError> {
    buf.clear();
    let n = r
        .by_ref()
        .take(MAX_LINE)
        .read_until(b'\n', buf)
        .map_err(|e| IoError::io(path, e))?;
    if n == 0 {
        return Ok(None);
    }
    if n as u64 == MAX_LINE && buf.last() != Some(&b'\n') {
        return Err(IoError::format(
            path,
            format!("a header line is longer than {MAX_LINE} bytes: this is not a NRRD header"),
        ));
    }
    Ok(Some(n))
}

pub(super) fn strip_eol(buf: &[u8]) -> String {
    let mut s = buf;
    while let [rest @ .., b'\n' | b'\r'] = s {
        s = rest;
    }
    String::from_utf8_lossy(s).into_owned()
}

/// Lowercase, single spaces: `Space  Directions` -> `space directions`.
pub(super) fn normalize(name: &str) -> String {
    name.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .to_ascii_lowercase()
}

pub(super) fn read_lines(path: &Path, r: &mut impl BufRead) -> Result<HeaderLines, IoError> {
    let mut buf = Vec::new();
    let Some(first_len) = next_line(path, r, &mut buf)? else {
        return Err(IoError::format(path, "the file is empty"));
    };
    let first = strip_eol(&buf);
    let magic = first.trim_end();
    if !buf.starts_with(b"NRRD") {
        return Err(IoError::format(
            path,
            "not a NRRD file: it does not start with the magic NRRD000N",
        ));
    }
    let version_ok = magic.len() == 8
        && magic.starts_with("NRRD000")
        && matches!(magic.as_bytes()[7], b'1'..=b'5');
    if !version_ok {
        let shown: String = magic.chars().take(20).collect();
        return Err(IoError::unsupported(
            path,
            format!(
                "unknown NRRD magic '{}' (lipvol reads NRRD0001 to NRRD0005)",
                shown.escape_default()
            ),
        ));
    }
    let mut out = HeaderLines::default();
    let mut offset = first_len as u64;
    let mut line_no = 1;
    let mut list_mode = false;
    loop {
        if offset > MAX_HEADER {
            return Err(IoError::format(
                path,
                format!("the header goes on past {MAX_HEADER} bytes without a blank line"),
            ));
        }
        let Some(n) = next_line(path, r, &mut buf)? else {
            break;
        };
        offset += n as u64;
        line_no += 1;
        let line = strip_eol(&buf);
        if line.is_empty() {
            out.data_offset = Some(offset);
            break;
        }
        if list_mode {
            out.list_files.push(line.trim().to_string());
            continue;
        }
        if let Some(c) = line.strip_prefix('#') {
            out.comments
                .push(c.strip_prefix(' ').unwrap_or(c).to_string());
            continue;
        }
        let kv = line.find(":=");
        // `name: value`, leniently also `name:value`; a `:=` before that makes a key/value.
        let field = line.find(": ").or_else(|| line.find(':'));
        match (kv, field) {
            (Some(k), f) if f.is_none_or(|f| k <= f) => continue,
            (_, Some(f)) => {
                let name = normalize(&line[..f]);
                let name = match name.as_str() {
                    "datafile" => "data file".to_string(),
                    "centerings" => "centers".to_string(),
                    _ => name,
                };
                let value = line[f + 1..].trim().to_string();
                if name == "data file" && value.split_whitespace().next() == Some("LIST") {
                    list_mode = true;
                }
                out.fields.push((name, value, line_no));
            }
            _ => {
                let shown: String = line.chars().take(60).collect();
                return Err(IoError::format(
                    path,
                    format!(
                        "header line {line_no} is not a field ('name: value'), a key/value \
                         ('key:=value') or a comment: '{}'",
                        shown.escape_default()
                    ),
                ));
            }
        }
    }
    Ok(out)
}
