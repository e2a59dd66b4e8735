//! A minimal NRRD reader written for the tests, sharing nothing with `lipvol_io::nrrd`:
//! the attached header (`key: value` lines up to a blank line), `raw` or `gzip` data
//! (decompressed with flate2's `GzDecoder` directly), the fixed set of types the project
//! writes, and x-fastest sample order. It checks what it needs and panics otherwise: it
//! is an oracle for well-formed files, not a second parser of bad ones.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

pub struct Nrrd {
    pub fields: HashMap<String, String>,
    pub comments: Vec<String>,
    pub sizes: [usize; 3],
    pub spacings: Option<[f64; 3]>,
    pub type_name: String,
    /// Every sample, converted to f64 (exact for every type here).
    pub values: Vec<f64>,
}

pub fn read(path: &Path) -> Nrrd {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.starts_with(b"NRRD000"),
        "{}: not NRRD",
        path.display()
    );
    // The header ends at the first empty line.
    let end = bytes
        .windows(2)
        .position(|w| w == b"\n\n")
        .expect("header end")
        + 2;
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    let mut fields = HashMap::new();
    let mut comments = Vec::new();
    for line in header.lines().skip(1) {
        if let Some(c) = line.strip_prefix('#') {
            comments.push(c.trim().to_string());
        } else if let Some((k, v)) = line.split_once(": ") {
            fields.insert(k.trim().to_lowercase(), v.trim().to_string());
        } else if let Some((k, v)) = line.split_once(":=") {
            fields.insert(format!("kv:{}", k.trim()), v.trim().to_string());
        }
    }
    assert_eq!(fields["dimension"], "3");
    let nums = |k: &str| -> Vec<f64> {
        fields[k]
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let s = nums("sizes");
    let sizes = [s[0] as usize, s[1] as usize, s[2] as usize];
    let spacings = fields.get("spacings").map(|_| {
        let v = nums("spacings");
        [v[0], v[1], v[2]]
    });
    let data = &bytes[end..];
    let raw = match fields["encoding"].as_str() {
        "raw" => data.to_vec(),
        "gzip" | "gz" => {
            let mut out = Vec::new();
            flate2::read::GzDecoder::new(data)
                .read_to_end(&mut out)
                .unwrap();
            out
        }
        e => panic!("encoding {e} not handled by the test reader"),
    };
    let type_name = fields["type"].clone();
    let big = fields.get("endian").map(|e| e == "big").unwrap_or(false);
    macro_rules! conv {
        ($t:ty) => {{
            const N: usize = std::mem::size_of::<$t>();
            raw.chunks_exact(N)
                .map(|c| {
                    let a: [u8; N] = c.try_into().unwrap();
                    (if big {
                        <$t>::from_be_bytes(a)
                    } else {
                        <$t>::from_le_bytes(a)
                    }) as f64
                })
                .collect::<Vec<f64>>()
        }};
    }
    let values = match type_name.as_str() {
        "uint8" | "uchar" | "unsigned char" => conv!(u8),
        "int8" | "signed char" => conv!(i8),
        "uint16" | "ushort" | "unsigned short" => conv!(u16),
        "int16" | "short" => conv!(i16),
        "uint32" | "uint" | "unsigned int" => conv!(u32),
        "int32" | "int" => conv!(i32),
        "float" => conv!(f32),
        "double" => conv!(f64),
        t => panic!("type {t} not handled by the test reader"),
    };
    assert_eq!(
        values.len(),
        sizes[0] * sizes[1] * sizes[2],
        "{}",
        path.display()
    );
    Nrrd {
        fields,
        comments,
        sizes,
        spacings,
        type_name,
        values,
    }
}
