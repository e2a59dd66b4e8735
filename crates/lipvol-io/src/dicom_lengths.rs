//! A check of a DICOM file's element lengths against its size, before `dicom-object` reads
//! it: the parser reserves and zero-fills each value's declared length before reading it,
//! so a few corrupt bytes declaring a 4 GB element cost 4 GB of memory (found by fuzzing).
//!
//! The walk: after the 128-byte preamble and `DICM`, the file meta group (group 0002, always
//! explicit VR little endian), then the data set in its transfer syntax: implicit VR little
//! endian, explicit VR little or big endian (every other syntax but deflate encodes its data
//! set as explicit VR little endian). Each element is a tag, a VR (explicit syntaxes; the
//! VRs OB, OW, OF, OD, OL, OV, SQ, SV, UC, UN, UR, UT, UV have 2 reserved bytes and a
//! 4-byte length, the others a 2-byte length) and a length; items and delimiters (group
//! FFFE) have a 4-byte length and no VR. Undefined lengths (FFFFFFFF) open a sequence or an
//! encapsulated pixel data whose items follow; other values are skipped. Any declared
//! length past the end of the file is refused. A walk that meets what it does not know
//! (an odd VR, a deflated data set) stops and leaves the rest to the parser.

const UNDEFINED: u32 = 0xFFFF_FFFF;

/// `Err(message)` when an element declares more bytes than follow it.
pub(crate) fn check(bytes: &[u8]) -> Result<(), String> {
    let start = if bytes.get(128..132) == Some(b"DICM") {
        132
    } else if bytes.get(..4) == Some(b"DICM") {
        4
    } else {
        return Ok(());
    };
    let mut w = Walk {
        b: bytes,
        at: start,
        explicit: true,
        big: false,
        encapsulated: false,
    };
    // The meta group, then the data set from the first element of another group.
    let mut syntax = String::new();
    loop {
        let Some(group) = w.u16_at(w.at) else {
            return Ok(());
        };
        if group != 0x0002 {
            break;
        }
        let elem = w.u16_at(w.at + 2).unwrap_or(0);
        let Some((len, header)) = w.header()? else {
            return Ok(());
        };
        if elem == 0x0010 && len != UNDEFINED {
            let v = &bytes[w.at + header..w.at + header + len as usize];
            syntax = String::from_utf8_lossy(v)
                .trim_matches(['\0', ' '])
                .to_string();
        }
        w.at += header + if len == UNDEFINED { 0 } else { len as usize };
    }
    match syntax.as_str() {
        "1.2.840.10008.1.2" => w.explicit = false,
        "1.2.840.10008.1.2.2" => w.big = true,
        s if s.ends_with(".99") => return Ok(()), // deflated: lengths are inside the zlib data
        _ => {}
    }
    while w.at < bytes.len() {
        let Some((len, header)) = w.header()? else {
            return Ok(());
        };
        let tag = (w.u16_at(w.at).unwrap_or(0), w.u16_at(w.at + 2).unwrap_or(0));
        w.at += header;
        match (tag, len) {
            ((0x7FE0, 0x0010), UNDEFINED) => w.encapsulated = true,
            ((0xFFFE, 0xE0DD), _) => w.encapsulated = false,
            // Items of a sequence hold elements: walk into them. Fragments of encapsulated
            // pixel data hold bytes: skip them.
            ((0xFFFE, 0xE000), l) if !w.encapsulated || l == UNDEFINED => {}
            (_, UNDEFINED) => {}
            (_, l) => w.at += l as usize,
        }
    }
    Ok(())
}

struct Walk<'a> {
    b: &'a [u8],
    at: usize,
    explicit: bool,
    big: bool,
    encapsulated: bool,
}

impl Walk<'_> {
    fn u16_at(&self, at: usize) -> Option<u16> {
        let s: [u8; 2] = self.b.get(at..at + 2)?.try_into().ok()?;
        Some(if self.big {
            u16::from_be_bytes(s)
        } else {
            u16::from_le_bytes(s)
        })
    }

    fn u32_at(&self, at: usize) -> Option<u32> {
        let s: [u8; 4] = self.b.get(at..at + 4)?.try_into().ok()?;
        Some(if self.big {
            u32::from_be_bytes(s)
        } else {
            u32::from_le_bytes(s)
        })
    }

    /// `(value length, header bytes)` of the element at `self.at`, `None` when the walk
    /// cannot go on, `Err` when the length runs past the end.
    fn header(&self) -> Result<Option<(u32, usize)>, String> {
        let at = self.at;
        let (Some(group), Some(elem)) = (self.u16_at(at), self.u16_at(at + 2)) else {
            return Ok(None);
        };
        let (len, header) = if group == 0xFFFE || !self.explicit {
            match self.u32_at(at + 4) {
                Some(l) => (l, 8),
                None => return Ok(None),
            }
        } else {
            let Some(vr) = self.b.get(at + 4..at + 6) else {
                return Ok(None);
            };
            if !vr.iter().all(u8::is_ascii_uppercase) {
                return Ok(None);
            }
            let long = matches!(
                vr,
                b"OB"
                    | b"OW"
                    | b"OF"
                    | b"OD"
                    | b"OL"
                    | b"OV"
                    | b"SQ"
                    | b"SV"
                    | b"UC"
                    | b"UN"
                    | b"UR"
                    | b"UT"
                    | b"UV"
            );
            if long {
                match self.u32_at(at + 8) {
                    Some(l) => (l, 12),
                    None => return Ok(None),
                }
            } else {
                match self.u16_at(at + 6) {
                    Some(l) => (l as u32, 8),
                    None => return Ok(None),
                }
            }
        };
        let left = self.b.len().saturating_sub(at + header);
        if len != UNDEFINED && len as usize > left {
            return Err(format!(
                "element ({group:04X},{elem:04X}) at byte {at} declares {len} bytes, but only \
                 {left} follow it (a corrupt or cut-off file)"
            ));
        }
        Ok(Some((len, header)))
    }
}
