//! The samples: skips, then raw, gzip or ascii data from one or more files.

use super::*;

/// Skips one line; returns the bytes skipped, or `None` at the end of the data.
pub(super) fn skip_line(r: &mut impl BufRead) -> io::Result<Option<u64>> {
    let mut n = 0u64;
    loop {
        let buf = match r.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if buf.is_empty() {
            return Ok(None);
        }
        match buf.iter().position(|&b| b == b'\n') {
            Some(p) => {
                r.consume(p + 1);
                return Ok(Some(n + p as u64 + 1));
            }
            None => {
                let len = buf.len();
                r.consume(len);
                n += len as u64;
            }
        }
    }
}

/// Reads and discards `n` bytes; returns how many there were.
pub(super) fn skip_bytes(r: &mut impl Read, n: u64) -> io::Result<u64> {
    io::copy(&mut r.take(n), &mut io::sink())
}

pub(super) fn read_data<T: Sample>(
    path: &Path,
    h: &Header,
    count: usize,
    notes: &mut Vec<String>,
) -> Result<Vec<T>, IoError> {
    let [nx, ny, nz] = h.sizes;
    let sources: Vec<(PathBuf, u64, bool)> = match &h.data {
        DataFiles::Attached(off) => vec![(path.to_path_buf(), *off, false)],
        DataFiles::Detached(files) => files.iter().map(|f| (f.clone(), 0, true)).collect(),
    };
    let nfiles = sources.len();
    let what = if nfiles == 1 {
        format!("header says {nx}x{ny}x{nz} {}", h.dtype)
    } else {
        format!(
            "header says {nx}x{ny}x{nz} {}, one part in each of {nfiles} data files",
            h.dtype
        )
    };
    // `per_file` divides the checked total count, so it fits in usize.
    let per_file = h.per_file as usize;
    let per_bytes = h.per_file * T::SIZE as u64;
    let mut out = samples::alloc::<T>(count)
        .map_err(|s| short_read_error(path, s, &what, per_bytes, "bytes", ""))?;
    for (file_path, start, detached) in &sources {
        let place = if *detached {
            format!("data file {} holds", file_path.display())
        } else {
            "the data holds".to_string()
        };
        let file = File::open(file_path).map_err(|e| {
            if *detached && e.kind() == io::ErrorKind::NotFound {
                IoError::MissingDataFile {
                    path: path.to_path_buf(),
                    data_file: file_path.clone(),
                }
            } else {
                data_io(path, file_path, e)
            }
        })?;
        let len = file
            .metadata()
            .map_err(|e| data_io(path, file_path, e))?
            .len();
        let mut r = BufReader::with_capacity(1 << 16, file);
        r.seek(SeekFrom::Start(*start))
            .map_err(|e| data_io(path, file_path, e))?;
        let mut pos = *start;
        for done in 0..h.line_skip {
            match skip_line(&mut r).map_err(|e| data_io(path, file_path, e))? {
                Some(n) => pos += n,
                None => {
                    return Err(IoError::format(
                        path,
                        format!(
                            "line skip {} passes the end of the data ({place} only {done} lines)",
                            h.line_skip
                        ),
                    ));
                }
            }
        }
        let size_error = |found: u64| IoError::DataSize {
            path: path.to_path_buf(),
            what: what.clone(),
            expected: per_bytes,
            place: place.clone(),
            found,
            unit: "bytes",
        };
        let fail =
            |s: ShortRead, place: &str| short_read_error(path, s, &what, per_bytes, "bytes", place);
        match h.encoding {
            Encoding::Raw => {
                let have = len.saturating_sub(pos);
                if h.byte_skip == -1 {
                    if have < per_bytes {
                        return Err(size_error(have));
                    }
                    r.seek(SeekFrom::Start(len - per_bytes))
                        .map_err(|e| data_io(path, file_path, e))?;
                } else {
                    let skip = h.byte_skip as u64;
                    let have = have.saturating_sub(skip);
                    if have < per_bytes {
                        return Err(IoError::DataSize {
                            path: path.to_path_buf(),
                            what: if skip > 0 {
                                format!("{what} after a byte skip of {skip}")
                            } else {
                                what.clone()
                            },
                            expected: per_bytes,
                            place: place.clone(),
                            found: have,
                            unit: "bytes",
                        });
                    }
                    if have > per_bytes {
                        notes.push(format!(
                            "{} bytes after the data ignored{}",
                            have - per_bytes,
                            if *detached {
                                format!(" in {}", file_path.display())
                            } else {
                                String::new()
                            }
                        ));
                    }
                    r.seek(SeekFrom::Start(pos + skip))
                        .map_err(|e| data_io(path, file_path, e))?;
                }
                read_binary::<T>(&mut r, per_file, h.endian, &mut out)
                    .map_err(|s| fail(s, &place))?;
            }
            Encoding::Gzip => {
                let mut dec = crate::compressed::GzMembers::new(r);
                let skip = h.byte_skip as u64;
                if skip > 0 {
                    let skipped =
                        skip_bytes(&mut dec, skip).map_err(|e| gzip_error(path, file_path, e))?;
                    if skipped < skip {
                        return Err(IoError::format(
                            path,
                            format!(
                                "byte skip {skip} passes the end of the gzip data ({skipped} bytes)"
                            ),
                        ));
                    }
                }
                read_binary::<T>(&mut dec, per_file, h.endian, &mut out).map_err(|s| match s {
                    ShortRead::End {
                        cause: Some(e),
                        found,
                    } if e.kind() == io::ErrorKind::InvalidInput && found == 0 => {
                        gzip_error(path, file_path, e)
                    }
                    s => fail(s, "the gzip data expands to only"),
                })?;
                let extra = crate::compressed::finish(path, &mut dec, "the gzip data")?;
                if extra > 0 {
                    notes.push(format!(
                        "{extra} bytes after the data in the gzip stream ignored"
                    ));
                }
                if dec.trailing() {
                    notes.push("bytes after the gzip stream ignored".into());
                }
            }
            Encoding::Ascii => {
                let skip = h.byte_skip as u64;
                if skip > 0 {
                    let skipped =
                        skip_bytes(&mut r, skip).map_err(|e| data_io(path, file_path, e))?;
                    if skipped < skip {
                        return Err(size_error(0));
                    }
                }
                read_text::<T>(&mut r, per_file, &mut out).map_err(|s| {
                    short_read_error(
                        path,
                        s,
                        &what,
                        h.per_file,
                        "values",
                        &format!("{place} only"),
                    )
                })?;
            }
        }
    }
    Ok(out)
}

/// An OS error on data file `file` of header `path`: the message names both, the kind is kept.
pub(super) fn data_io(path: &Path, file: &Path, e: io::Error) -> IoError {
    if file == path {
        IoError::io(path, e)
    } else {
        IoError::io(
            path,
            io::Error::new(e.kind(), format!("data file {}: {e}", file.display())),
        )
    }
}

/// A gzip stream that could not even start.
pub(super) fn gzip_error(path: &Path, file: &Path, e: io::Error) -> IoError {
    if samples::is_data_error(&e) {
        IoError::format(path, format!("the data is not valid gzip: {e}"))
    } else {
        data_io(path, file, e)
    }
}
