//! Helpers shared by the integration tests: temporary directories, test volumes, and
//! hand-built file bytes.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use lipvol::{AnyVolume, DType, Grid, Volume, Voxel};
use lipvol_io::IoError;

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A directory removed when dropped.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(name: &str) -> TempDir {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let p = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("lipvol-io-{name}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }

    pub fn dir(&self) -> &Path {
        &self.0
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    pub fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let p = self.path(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).unwrap();
        }
        std::fs::write(&p, bytes).unwrap();
        p
    }

    /// Names of the files in the directory.
    pub fn entries(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A test value for sample `n` of a volume of type `d`: covers the type's extremes, signs
/// and (for floats) fractions, all exactly representable.
pub fn test_value(d: DType, n: usize) -> f64 {
    let (lo, hi) = match d {
        DType::U8 => (0.0, 255.0),
        DType::I8 => (-128.0, 127.0),
        DType::U16 => (0.0, 65535.0),
        DType::I16 => (-32768.0, 32767.0),
        DType::U32 => (0.0, 4294967295.0),
        DType::I32 => (-2147483648.0, 2147483647.0),
        DType::F32 => (-3.0e38, 3.0e38),
        DType::F64 => (-1.0e300, 1.0e300),
    };
    match n {
        0 => lo,
        1 => hi,
        _ => {
            let m = ((n * 7919) % 1000) as f64;
            if d.is_float() {
                (m - 500.0) * 0.25 + 1.0 / 1024.0
            } else {
                (lo + (hi - lo) * m / 999.0).round()
            }
        }
    }
}

fn typed<T: Voxel>(grid: Grid, f: impl Fn(usize) -> f64) -> Volume<T> {
    let data: Vec<T> = (0..grid.sample_count())
        .map(|n| T::from_f64(f(n)))
        .collect();
    Volume::new(grid, data).unwrap()
}

/// A volume of type `d` whose sample `n` is `test_value(d, n)`.
pub fn test_volume(d: DType, dims: [usize; 3], spacing: [f64; 3], origin: [f64; 3]) -> AnyVolume {
    let g = Grid::new(dims, spacing, origin).unwrap();
    let f = |n| test_value(d, n);
    match d {
        DType::U8 => typed::<u8>(g, f).into(),
        DType::I8 => typed::<i8>(g, f).into(),
        DType::U16 => typed::<u16>(g, f).into(),
        DType::I16 => typed::<i16>(g, f).into(),
        DType::U32 => typed::<u32>(g, f).into(),
        DType::I32 => typed::<i32>(g, f).into(),
        DType::F32 => typed::<f32>(g, f).into(),
        DType::F64 => typed::<f64>(g, f).into(),
    }
}

/// The samples as f64 (exact for every type).
pub fn values(v: &AnyVolume) -> Vec<f64> {
    lipvol::with_volume!(v, v => v.samples().iter().map(|x| x.to_f64()).collect())
}

/// The bytes of `v` stored as type `d` in the given byte order.
pub fn encode(d: DType, v: f64, big: bool) -> Vec<u8> {
    macro_rules! e {
        ($t:ty) => {{
            let x = <$t as Voxel>::from_f64(v);
            if big {
                x.to_be_bytes().to_vec()
            } else {
                x.to_le_bytes().to_vec()
            }
        }};
    }
    match d {
        DType::U8 => e!(u8),
        DType::I8 => e!(i8),
        DType::U16 => e!(u16),
        DType::I16 => e!(i16),
        DType::U32 => e!(u32),
        DType::I32 => e!(i32),
        DType::F32 => e!(f32),
        DType::F64 => e!(f64),
    }
}

pub fn encode_all(d: DType, vals: &[f64], big: bool) -> Vec<u8> {
    vals.iter().flat_map(|&v| encode(d, v, big)).collect()
}

/// The NumPy type code (without byte order) of `d`.
pub fn npy_code(d: DType) -> &'static str {
    match d {
        DType::U8 => "u1",
        DType::I8 => "i1",
        DType::U16 => "u2",
        DType::I16 => "i2",
        DType::U32 => "u4",
        DType::I32 => "i4",
        DType::F32 => "f4",
        DType::F64 => "f8",
    }
}

/// A `.npy` file: magic, version, header length, dict padded to 64 bytes, data.
pub fn npy_bytes_v(major: u8, dict: &str, data: &[u8]) -> Vec<u8> {
    let prefix = if major == 1 { 10 } else { 12 };
    let unpadded = prefix + dict.len() + 1;
    let len = dict.len() + 1 + (64 - unpadded % 64) % 64;
    let mut out = b"\x93NUMPY".to_vec();
    out.extend_from_slice(&[major, 0]);
    if major == 1 {
        out.extend_from_slice(&(len as u16).to_le_bytes());
    } else {
        out.extend_from_slice(&(len as u32).to_le_bytes());
    }
    out.extend_from_slice(dict.as_bytes());
    out.resize(prefix + len - 1, b' ');
    out.push(b'\n');
    out.extend_from_slice(data);
    out
}

pub fn npy_dict(descr: &str, fortran: bool, shape: &str) -> String {
    format!(
        "{{'descr': '{descr}', 'fortran_order': {}, 'shape': {shape}, }}",
        if fortran { "True" } else { "False" }
    )
}

pub fn npy_bytes(descr: &str, fortran: bool, shape: &str, data: &[u8]) -> Vec<u8> {
    npy_bytes_v(1, &npy_dict(descr, fortran, shape), data)
}

/// Asserts that the error message starts with the file path.
pub fn names_file(e: &IoError, path: &Path) {
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{}: ", path.display())),
        "message does not start with the path: {msg}"
    );
    assert!(e.is_input_error(), "{msg}");
}

/// A refusal case: file name stem, file bytes, the expected error class, a message part.
pub type Case = (&'static str, Vec<u8>, fn(&IoError) -> bool, &'static str);
