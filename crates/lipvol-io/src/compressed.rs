//! Compressed streams are read to their end. A gzip member ends in a CRC-32 and the length of
//! its data, a zlib stream in an Adler-32; the decoders check them only when they reach the
//! end, and a reader that stops after the last sample it needs never gets there, so a stream
//! whose trailer is cut off or wrong would be taken as sound. [`finish`] reads on.

use std::io::{self, BufRead, Read};

use flate2::bufread::GzDecoder;
use std::path::Path;

use crate::error::IoError;

/// Reads `r` to its end, checking its trailer; returns how many decompressed bytes followed
/// the data (which the caller notes or refuses). Errors name `what` (`the gzip data`).
pub(crate) fn finish(path: &Path, r: &mut impl Read, what: &str) -> Result<u64, IoError> {
    match io::copy(r, &mut io::sink()) {
        Ok(extra) => Ok(extra),
        Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => Err(IoError::format(
            path,
            format!("{what} is cut off: its end (checksum and length trailer) is missing"),
        )),
        Err(e) if crate::samples::is_data_error(&e) => Err(IoError::format(
            path,
            format!("{what} is corrupt at its end (checksum or length trailer): {e}"),
        )),
        Err(e) => Err(IoError::io(path, e)),
    }
}

/// The concatenated members of a gzip stream, each checked to its trailer, stopping at the
/// first bytes after a member that do not start another (trailing bytes, which some
/// writers leave: [`GzMembers::trailing`] says whether there were any).
pub(crate) struct GzMembers<R: BufRead> {
    dec: Option<GzDecoder<R>>,
    trailing: bool,
}

impl<R: BufRead> GzMembers<R> {
    pub(crate) fn new(r: R) -> Self {
        GzMembers {
            dec: Some(GzDecoder::new(r)),
            trailing: false,
        }
    }

    /// Whether bytes that are not gzip followed the last member.
    pub(crate) fn trailing(&self) -> bool {
        self.trailing
    }
}

impl<R: BufRead> Read for GzMembers<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        loop {
            let Some(dec) = self.dec.as_mut() else {
                return Ok(0);
            };
            let n = dec.read(buf)?;
            if n > 0 || buf.is_empty() {
                return Ok(n);
            }
            // The member ended with its trailer checked; another may follow.
            let mut inner = self.dec.take().expect("present").into_inner();
            let head = inner.fill_buf()?;
            if head.first() == Some(&0x1f) && head.get(1).is_none_or(|&b| b == 0x8b) {
                self.dec = Some(GzDecoder::new(inner));
            } else {
                self.trailing = !head.is_empty();
                return Ok(0);
            }
        }
    }
}
