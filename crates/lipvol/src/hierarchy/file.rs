//! Saved hierarchies: the threshold-independent pyramid written once and loaded in the
//! time it takes to read it, refused when it does not belong to the volume.
//!
//! Layout (version 1, every number little-endian):
//!
//! ```text
//! magic          8 bytes  "LIPVOLH\0"
//! version        u32      1
//! dtype          u32      position in DType::ALL of the samples' type
//! dims           3 x u64  samples along x, y, z
//! bound spacing  3 x f64  Grid::bound_spacing: what the world (isotropic) bounds divided by
//! samples hash   u64      samples_checksum of the volume the index was built from
//! encoding       u32 kind (0 byte, 1 short, 2 float), u32 zero, f64 offset, f64 iso scale
//! level count    u32, then per level:
//!   shift u32, dims 3 x u64, then the level's arrays as stored: ranges (2 per node),
//!   per-axis bounds (3 per node), isotropic bounds (1 per node), in the encoding's types
//! trailer        u64      xxh3-64 of every byte before it
//! ```
//!
//! A load checks, in order: the magic and version; the trailer (so a cut or damaged file is
//! refused before anything in it is believed); every size against the bytes left; the
//! dtype, dims and bound spacing against the volume's; the levels' shapes against the ones
//! a build would make (each level ceil-halves the last, down to one node); and the samples
//! hash against the volume's own, so an index of a volume that changed since is refused.
//!
//! **Why xxh3.** The hash only has to notice that the samples changed (a re-export, an edit,
//! another file of the same shape), not resist someone forging a collision, so a fast
//! non-cryptographic hash is the right tool: xxh3 (crate `xxhash-rust`, pure Rust, no
//! dependencies) runs at memory bandwidth, where BLAKE3's cryptographic strength costs
//! several times the CPU per byte without SIMD. The samples are hashed as their
//! little-endian bytes in chunks of [`HASH_CHUNK`] samples, in parallel, and the chunk
//! digests are hashed again: the same number on any machine and thread count.

use rayon::prelude::*;
use std::io::{self, Write};

use xxhash_rust::xxh3::{Xxh3, xxh3_64};

use super::{Coded, Encoding, Hierarchy, Kind, Level, Store, halve};
use crate::error::Error;
use crate::volume::{AnyVolume, DType, Voxel};
use crate::with_volume;

const MAGIC: &[u8; 8] = b"LIPVOLH\0";
/// The version this build writes and reads.
pub const INDEX_VERSION: u32 = 1;
/// Samples per hashed chunk (4 Mi samples: large enough to amortise a task, small enough
/// to spread over the cores of a typical volume).
pub const HASH_CHUNK: usize = 1 << 22;

/// The samples' checksum: xxh3-64 over the chunk digests of their little-endian bytes.
pub fn samples_checksum(volume: &AnyVolume) -> u64 {
    with_volume!(volume, v => checksum_of(v.samples()))
}

fn checksum_of<T: Voxel>(samples: &[T]) -> u64 {
    let digests: Vec<u8> = samples
        .par_chunks(HASH_CHUNK)
        .map(|chunk| {
            // In memory, a little-endian machine's samples are their little-endian bytes:
            // hashed where they lie, with no copy (a load then costs one read of them).
            if cfg!(target_endian = "little") {
                return xxh3_64(bytemuck::cast_slice(chunk)).to_le_bytes();
            }
            let mut bytes = Vec::with_capacity(chunk.len() * T::DTYPE.size());
            le_bytes(chunk, &mut bytes);
            xxh3_64(&bytes).to_le_bytes()
        })
        .collect::<Vec<[u8; 8]>>()
        .concat();
    xxh3_64(&digests)
}

/// Appends the little-endian bytes of the samples in their own type (exact: every sample
/// type converts to f64 and back without loss).
fn le_bytes<T: Voxel>(chunk: &[T], out: &mut Vec<u8>) {
    macro_rules! put {
        ($t:ty) => {
            out.extend(chunk.iter().flat_map(|v| (v.to_f64() as $t).to_le_bytes()))
        };
    }
    match T::DTYPE {
        DType::U8 => put!(u8),
        DType::I8 => put!(i8),
        DType::U16 => put!(u16),
        DType::I16 => put!(i16),
        DType::U32 => put!(u32),
        DType::I32 => put!(i32),
        DType::F32 => put!(f32),
        DType::F64 => put!(f64),
    }
}

/// Little-endian numbers of the stored kinds.
trait Le: Copy + Sized {
    const SIZE: usize;
    fn put(self, out: &mut Vec<u8>);
    fn get(b: &[u8]) -> Self;
}

macro_rules! le {
    ($t:ty) => {
        impl Le for $t {
            const SIZE: usize = std::mem::size_of::<$t>();
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn get(b: &[u8]) -> Self {
                <$t>::from_le_bytes(b.try_into().expect("sized by the caller"))
            }
        }
    };
}
le!(u8);
le!(u16);
le!(u32);
le!(u64);
le!(f32);
le!(f64);

/// An index on its way out: hashed for the trailer and written a piece at a time, so
/// writing one never holds a second copy of the hierarchy.
struct Out<'a> {
    w: &'a mut dyn Write,
    hash: Xxh3,
    buf: Vec<u8>,
}

impl Out<'_> {
    /// Bytes gathered before they are hashed and written.
    const PIECE: usize = 1 << 20;

    fn flush(&mut self) -> io::Result<()> {
        self.hash.update(&self.buf);
        self.w.write_all(&self.buf)?;
        self.buf.clear();
        Ok(())
    }

    fn flush_if_full(&mut self) -> io::Result<()> {
        if self.buf.len() >= Self::PIECE {
            self.flush()
        } else {
            Ok(())
        }
    }
}

fn put_coded<R: Le, B: Le, I: Le>(c: &Coded<R, B, I>, out: &mut Out) -> io::Result<()> {
    const RUN: usize = 1 << 14;
    for run in c.range.chunks(RUN) {
        for r in run {
            r[0].put(&mut out.buf);
            r[1].put(&mut out.buf);
        }
        out.flush_if_full()?;
    }
    for run in c.axis.chunks(RUN) {
        for a in run {
            a.iter().for_each(|v| v.put(&mut out.buf));
        }
        out.flush_if_full()?;
    }
    for run in c.iso.chunks(RUN) {
        for &i in run {
            i.put(&mut out.buf);
        }
        out.flush_if_full()?;
    }
    Ok(())
}

/// What an index must match: read from the volume it is used with.
struct Identity {
    dtype: DType,
    dims: [usize; 3],
    bound_spacing: [f64; 3],
}

impl Identity {
    fn of(volume: &AnyVolume) -> Identity {
        Identity {
            dtype: volume.dtype(),
            dims: volume.grid().dims,
            bound_spacing: volume.grid().bound_spacing(),
        }
    }
}

impl Hierarchy {
    /// The index file of this hierarchy, built from `volume`.
    pub fn to_index_bytes(&self, volume: &AnyVolume) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(self.memory_bytes() + 256);
        self.write_index(volume, &mut bytes)
            .expect("writing to a Vec cannot fail");
        bytes
    }

    /// Writes the index file of this hierarchy, built from `volume`, to `w`: the bytes of
    /// [`Hierarchy::to_index_bytes`], a megabyte at a time.
    pub fn write_index(&self, volume: &AnyVolume, w: &mut dyn Write) -> io::Result<()> {
        let id = Identity::of(volume);
        let mut sink = Out {
            w,
            hash: Xxh3::new(),
            buf: Vec::with_capacity(Out::PIECE + (1 << 16)),
        };
        let out = &mut sink.buf;
        out.extend_from_slice(MAGIC);
        INDEX_VERSION.put(out);
        let code = DType::ALL
            .iter()
            .position(|&d| d == id.dtype)
            .expect("listed") as u32;
        code.put(out);
        id.dims.iter().for_each(|&n| (n as u64).put(out));
        id.bound_spacing.iter().for_each(|&s| s.put(out));
        samples_checksum(volume).put(out);
        let enc = self.levels[0].encoding;
        let kind: u32 = match enc.kind {
            Kind::Byte => 0,
            Kind::Short => 1,
            Kind::Float => 2,
        };
        kind.put(out);
        0u32.put(out);
        enc.offset.put(out);
        enc.iso_scale.put(out);
        (self.levels.len() as u32).put(out);
        for level in &self.levels {
            level.shift.put(&mut sink.buf);
            level
                .dims
                .iter()
                .for_each(|&n| (n as u64).put(&mut sink.buf));
            match &level.store {
                Store::Byte(c) => put_coded(c, &mut sink)?,
                Store::Short(c) => put_coded(c, &mut sink)?,
                Store::Float(c) => put_coded(c, &mut sink)?,
            }
        }
        sink.flush()?;
        let sum = sink.hash.digest();
        sink.w.write_all(&sum.to_le_bytes())
    }

    /// Loads an index written by [`Hierarchy::to_index_bytes`] for `volume`; refused (with
    /// what does not match) when it is damaged or belongs to other samples. `build_seconds`
    /// is the time the load took.
    pub fn from_index_bytes(bytes: &[u8], volume: &AnyVolume) -> Result<Hierarchy, Error> {
        let start = std::time::Instant::now();
        let bad = |m: String| Error::Invalid(format!("not a usable hierarchy index: {m}"));
        if bytes.len() < MAGIC.len() + 4 || &bytes[..8] != MAGIC {
            return Err(bad("it does not start with a lipvol index header".into()));
        }
        let mut r = Reader { b: bytes, at: 8 };
        let version: u32 = r.get().map_err(&bad)?;
        if version != INDEX_VERSION {
            return Err(bad(format!(
                "it is index version {version}; this lipvol reads version {INDEX_VERSION} (write it again with `lipvol index`)"
            )));
        }
        if bytes.len() < 8 + 4 + 8 {
            return Err(bad("it is cut short".into()));
        }
        let (body, trailer) = bytes.split_at(bytes.len() - 8);
        if xxh3_64(body) != u64::get(trailer) {
            return Err(bad(
                "its checksum does not match its contents (the file is cut short or damaged)"
                    .into(),
            ));
        }
        let mut r = Reader { b: body, at: 12 };
        let want = Identity::of(volume);
        let code: u32 = r.get().map_err(&bad)?;
        let dtype = *DType::ALL
            .get(code as usize)
            .ok_or_else(|| bad(format!("unknown sample type code {code}")))?;
        let mut dims = [0usize; 3];
        for d in &mut dims {
            *d = usize::try_from(r.get::<u64>().map_err(&bad)?).map_err(|_| bad("size".into()))?;
        }
        let mut spacing = [0.0; 3];
        for s in &mut spacing {
            *s = r.get().map_err(&bad)?;
        }
        if dtype != want.dtype || dims != want.dims {
            return Err(bad(format!(
                "it was built for {}x{}x{} {dtype} samples, the volume has {}x{}x{} {}",
                dims[0], dims[1], dims[2], want.dims[0], want.dims[1], want.dims[2], want.dtype
            )));
        }
        if spacing != want.bound_spacing {
            return Err(bad(format!(
                "it was built for spacing {spacing:?}, the volume's bounds use {:?} (a different spacing or axis directions)",
                want.bound_spacing
            )));
        }
        let hash: u64 = r.get().map_err(&bad)?;
        let kind = match r.get::<u32>().map_err(&bad)? {
            0 => Kind::Byte,
            1 => Kind::Short,
            2 => Kind::Float,
            k => return Err(bad(format!("unknown encoding {k}"))),
        };
        let _zero: u32 = r.get().map_err(&bad)?;
        let offset: f64 = r.get().map_err(&bad)?;
        let iso_scale: f64 = r.get().map_err(&bad)?;
        let encoding = Encoding {
            kind,
            offset,
            iso_scale,
        };
        let expected = Encoding::for_dtype(dtype, 0.0);
        if expected.kind != kind || expected.offset != offset || !iso_scale.is_finite() {
            return Err(bad("its encoding does not fit its sample type".into()));
        }
        let count: u32 = r.get().map_err(&bad)?;
        let cell_dims = [dims[0] - 1, dims[1] - 1, dims[2] - 1];
        let mut levels = Vec::with_capacity(count as usize);
        let mut shift_dims: Option<(u32, [usize; 3])> = None;
        for _ in 0..count.min(64) {
            let shift: u32 = r.get().map_err(&bad)?;
            let mut ldims = [0usize; 3];
            for d in &mut ldims {
                *d = r.get::<u64>().map_err(&bad)? as usize;
            }
            let ok = match shift_dims {
                None => (1..32).contains(&shift) && ldims == halve(cell_dims, shift),
                Some((s, d)) => shift == s + 1 && ldims == halve(d, 1),
            };
            if !ok {
                return Err(bad(format!(
                    "level {} has shift {shift} and {ldims:?} nodes, which no build of these dimensions makes",
                    levels.len()
                )));
            }
            shift_dims = Some((shift, ldims));
            let n = ldims[0] * ldims[1] * ldims[2];
            let store = match kind {
                Kind::Byte => Store::Byte(r.coded::<u8, u8, u16>(n).map_err(&bad)?),
                Kind::Short => Store::Short(r.coded::<u16, u16, u16>(n).map_err(&bad)?),
                Kind::Float => Store::Float(r.coded::<f32, f32, f32>(n).map_err(&bad)?),
            };
            levels.push(Level {
                shift,
                dims: ldims,
                store,
                encoding,
            });
        }
        if levels.len() != count as usize || shift_dims.map(|(_, d)| d) != Some([1, 1, 1]) {
            return Err(bad("its levels do not end in a single root node".into()));
        }
        if r.at != body.len() {
            return Err(bad(format!(
                "{} bytes follow the last level",
                body.len() - r.at
            )));
        }
        if hash != samples_checksum(volume) {
            return Err(bad(
                "the volume's samples changed since the index was written (their checksum differs); write it again with `lipvol index`"
                    .into(),
            ));
        }
        let root = levels.last().expect("checked non-empty").node_at(0);
        Ok(Hierarchy {
            cell_dims,
            levels,
            root,
            build_seconds: start.elapsed().as_secs_f64(),
        })
    }
}

/// A cursor over the checked body; every read is bounds-checked.
struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or_else(|| {
                format!(
                    "it ends at byte {} where {n} more bytes were expected",
                    self.b.len()
                )
            })?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn get<T: Le>(&mut self) -> Result<T, String> {
        Ok(T::get(self.take(T::SIZE)?))
    }

    fn coded<R: Le, B: Le, I: Le>(&mut self, n: usize) -> Result<Coded<R, B, I>, String> {
        let per = 2 * R::SIZE + 3 * B::SIZE + I::SIZE;
        let need = n
            .checked_mul(per)
            .ok_or_else(|| "a level size overflows".to_string())?;
        // Check the whole level fits before allocating for it.
        if self.b.len() - self.at < need {
            return Err(format!(
                "a level of {n} nodes needs {need} bytes but {} are left",
                self.b.len() - self.at
            ));
        }
        let b = self.take(2 * R::SIZE * n)?;
        let range = b
            .chunks_exact(2 * R::SIZE)
            .map(|c| [R::get(&c[..R::SIZE]), R::get(&c[R::SIZE..])])
            .collect();
        let b = self.take(3 * B::SIZE * n)?;
        let axis = b
            .chunks_exact(3 * B::SIZE)
            .map(|c| {
                [
                    B::get(&c[..B::SIZE]),
                    B::get(&c[B::SIZE..2 * B::SIZE]),
                    B::get(&c[2 * B::SIZE..]),
                ]
            })
            .collect();
        let b = self.take(I::SIZE * n)?;
        let iso = b.chunks_exact(I::SIZE).map(I::get).collect();
        Ok(Coded { range, axis, iso })
    }
}
