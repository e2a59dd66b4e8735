//! A check of a DICOM file's declared lengths against its size, before `dicom-object` reads
//! it: the parser reserves and zero-fills each value's declared length before reading it,
//! so a few corrupt bytes declaring a 4 GB element cost 4 GB of memory (found by fuzzing).
//! No single value can be longer than the bytes that follow its header, so refusing every
//! declared length past the end of the file bounds each allocation by the file's size.
//!
//! The check must see the elements the reader will read, in the reader's grammar, or a
//! corrupt element it reads differently slips through (a hand-written walk of the data set
//! did: it stopped at VRs it did not know, where the reader takes them as `UN` with a 4-byte
//! length). So it walks with the reader's own pieces and skips every value unread:
//! - the file meta group as `FileMetaTable` reads it: after the 128-byte preamble and
//!   `DICM`, the group length `(0002,0000)`, then explicit-VR little-endian elements until
//!   that many bytes are consumed, whatever their group (checked by hand here, because the
//!   meta reader allocates its string values; then `FileMetaTable` itself parses it, for the
//!   transfer syntax and the data set's start);
//! - the data set with `dicom-parser`'s `LazyDataSetReader`, the token reader that shares
//!   the stateful decoder with `dicom-object`'s eager reader: every element, sequence, item
//!   and pixel fragment length it announces is checked before its value is skipped.
//!
//! Where the lazy reader stops with an error the file is refused: the eager reader does not
//! always stop at the same bytes (a fuzzed file with a broken item header got past it and
//! reserved 4 GB), so a data set that cannot be walked is not handed to it. What cannot be
//! decoded at all (an unknown or deflated transfer syntax) is left to the reader, which
//! refuses it by name.

use std::io::Cursor;

use dicom_object::FileMetaTable;
use dicom_parser::StatefulDecode;
use dicom_parser::dataset::LazyDataToken;
use dicom_parser::dataset::lazy_read::LazyDataSetReader;
use dicom_transfer_syntax_registry::{TransferSyntaxIndex, TransferSyntaxRegistry};

const UNDEFINED: u32 = 0xFFFF_FFFF;

/// The VRs whose explicit-VR header has a 2-byte length (PS3.5 7.1.2, as `dicom-encoding`
/// decodes them); every other pair of bytes, an unknown one included, has 2 reserved bytes
/// and a 4-byte length.
const SHORT_LENGTH_VRS: [&[u8; 2]; 21] = [
    b"AE", b"AS", b"AT", b"CS", b"DA", b"DS", b"DT", b"FL", b"FD", b"IS", b"LO", b"LT", b"PN",
    b"SH", b"SL", b"SS", b"ST", b"TM", b"UI", b"UL", b"US",
];

/// `Err(message)` when an element declares more bytes than follow it.
pub(crate) fn check(bytes: &[u8]) -> Result<(), String> {
    let Some(start) = meta_start(bytes) else {
        return Ok(());
    };
    check_meta(bytes, start)?;
    let mut source = Cursor::new(bytes);
    source.set_position(start as u64 - 4); // FileMetaTable reads the `DICM` itself
    let Ok(meta) = FileMetaTable::from_reader(&mut source) else {
        return Ok(());
    };
    let Some(syntax) = TransferSyntaxRegistry.get(meta.transfer_syntax()) else {
        return Ok(());
    };
    let Ok(mut reader) = LazyDataSetReader::new_with_ts(source, syntax) else {
        return Ok(());
    };
    let end = bytes.len() as u64;
    while let Some(token) = reader.advance() {
        // Where the lazy reader cannot follow the data set, the parser does not stop: it
        // reads on by other rules (a fuzzed file got past a broken item header this way and
        // reserved 4 GB for an OB value), so the file is refused here, not left to it.
        let token = token.map_err(|e| unreadable(&e))?;
        if let LazyDataToken::ElementHeader(h) = &token {
            check_binary_length(h)?;
        }
        let declared = match &token {
            LazyDataToken::ElementHeader(h) => Some((h.tag.0, h.tag.1, h.len.0)),
            LazyDataToken::SequenceStart { tag, len } => Some((tag.0, tag.1, len.0)),
            LazyDataToken::ItemStart { len } => Some((0xFFFE, 0xE000, len.0)),
            LazyDataToken::LazyValue { header, .. } => {
                Some((header.tag.0, header.tag.1, header.len.0))
            }
            LazyDataToken::LazyItemValue { len, .. } => Some((0xFFFE, 0xE000, *len)),
            _ => None,
        };
        let at = match &token {
            LazyDataToken::LazyValue { decoder, .. }
            | LazyDataToken::LazyItemValue { decoder, .. } => decoder.position(),
            _ => 0,
        };
        if let Some((group, elem, len)) = declared {
            // A value's bytes start at the decoder's position; a header's were announced
            // after it, so the position is no further than where its value starts.
            if len != UNDEFINED && u64::from(len) > end.saturating_sub(at) {
                return Err(too_long(group, elem, at, len, end.saturating_sub(at)));
            }
        }
        token.skip().map_err(|e| unreadable(&e))?;
    }
    Ok(())
}

/// Where the file meta group starts (after `DICM`), if the bytes are a DICOM file.
fn meta_start(bytes: &[u8]) -> Option<usize> {
    if bytes.get(128..132) == Some(b"DICM") {
        Some(132)
    } else {
        (bytes.get(..4) == Some(b"DICM")).then_some(4)
    }
}

/// The meta group's lengths, walked as `FileMetaTable` reads them.
fn check_meta(bytes: &[u8], start: usize) -> Result<(), String> {
    let Some((len, header)) = explicit_header(bytes, start)? else {
        return Ok(());
    };
    let Some(group_length) = u32_at(bytes, start + header) else {
        return Ok(());
    };
    if len != 4 {
        return Ok(()); // refused by the meta reader before it reads anything else
    }
    let mut at = start + header + 4;
    let mut consumed = 0u64;
    while consumed < u64::from(group_length) {
        let Some((len, header)) = explicit_header(bytes, at)? else {
            return Ok(());
        };
        if len == UNDEFINED {
            return Ok(()); // refused by the meta reader
        }
        at += header + len as usize;
        consumed += (header + len as usize) as u64;
    }
    Ok(())
}

/// `(value length, header bytes)` of the explicit-VR little-endian element at `at`; `None`
/// at the end of the bytes; `Err` when the length runs past the end.
fn explicit_header(bytes: &[u8], at: usize) -> Result<Option<(u32, usize)>, String> {
    let (Some(group), Some(elem)) = (u16_at(bytes, at), u16_at(bytes, at + 2)) else {
        return Ok(None);
    };
    let (len, header) = if group == 0xFFFE {
        (u32_at(bytes, at + 4), 8)
    } else {
        let Some(vr) = bytes.get(at + 4..at + 6) else {
            return Ok(None);
        };
        if SHORT_LENGTH_VRS.iter().any(|v| v[..] == *vr) {
            (u16_at(bytes, at + 6).map(u32::from), 8)
        } else {
            (u32_at(bytes, at + 8), 12)
        }
    };
    let Some(len) = len else {
        return Ok(None);
    };
    let left = bytes.len().saturating_sub(at + header) as u64;
    if len != UNDEFINED && u64::from(len) > left {
        return Err(too_long(group, elem, (at + header) as u64, len, left));
    }
    Ok(Some((len, header)))
}

/// A binary value (PS3.5 6.2: `US`, `FL`, `OW`, ...) holds whole numbers of its element
/// size. The eager reader reads `len / size` numbers and leaves the remainder unread, where
/// the lazy walk skips `len` bytes: from there on the two read different elements (a fuzzed
/// `US` of 105 bytes left the reader one byte short, and it then took sample bytes for a
/// 3.7 GB `OB`). Such a length is refused.
fn check_binary_length(h: &dicom_core::DataElementHeader) -> Result<(), String> {
    use dicom_core::VR;
    let size = match h.vr {
        VR::US | VR::SS | VR::OW => 2,
        VR::UL | VR::SL | VR::FL | VR::AT | VR::OF | VR::OL => 4,
        VR::FD | VR::SV | VR::UV | VR::OD | VR::OV => 8,
        _ => return Ok(()),
    };
    let len = h.len.0;
    if len != UNDEFINED && !len.is_multiple_of(size) {
        return Err(format!(
            "element ({:04X},{:04X}) of VR {} declares {len} bytes, not a whole number of its \
             {size}-byte values",
            h.tag.0,
            h.tag.1,
            h.vr.to_string()
        ));
    }
    Ok(())
}

fn unreadable(e: &dyn std::fmt::Display) -> String {
    format!("its data set cannot be followed to its end ({e}), so its lengths cannot be checked")
}

fn too_long(group: u16, elem: u16, at: u64, len: u32, left: u64) -> String {
    format!(
        "element ({group:04X},{elem:04X}) declares {len} bytes at byte {at}, but only {left} \
         follow (a corrupt or cut-off file)"
    )
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}
