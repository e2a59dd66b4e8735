//! The Lipschitz octree: a max-pyramid of cell bounds (NOTES.md section 3, paper eq. 8).
//!
//! ```text
//! L_m(x, y, z) = max_{i,j,k in {0,1}} L_{m-1}(2x+i, 2y+j, 2z+k)
//! ```
//!
//! applied per component (the per-axis bounds `Lx, Ly, Lz`, the isotropic bound) and to the
//! value range (min of mins, max of maxes). Level `m` has `ceil(n_{m-1} / 2)` nodes per axis
//! (no padding); node `x` of a level of shift `s` covers cells `x*2^s .. min((x+1)*2^s, n)`,
//! so the node holding cell `c` is `c >> s`. Nothing here depends on the threshold: build
//! once, render any iso-value.
//!
//! **Which levels are stored.** The cell level is not stored: a traversal that reaches a
//! cell reads its 8 corners anyway and derives the cell's bounds from them
//! ([`CellBounds::from_corners`]). Stored levels start at [`DEFAULT_FIRST_SHIFT`] (nodes of
//! 4^3 cells) and go up to a single root; a traversal goes from the finest stored level
//! straight to the cells.
//!
//! **Compact storage.** Each level keeps three arrays — value ranges, per-axis bounds,
//! isotropic bounds — so a range-only test touches two or four bytes per node. The numbers
//! are kept in the volume's own precision where that is exact, rounded outward otherwise:
//!
//! | samples | range | per-axis bound | isotropic bound | bytes per node |
//! | --- | --- | --- | --- | --- |
//! | u8, i8 | u8 (i8 shifted by 128) | u8 (an edge difference fits) | u16, quantised upward | 7 |
//! | u16, i16 | u16 (i16 shifted by 32768) | u16 | u16, quantised upward | 12 |
//! | u32, i32, f32, f64 | f32, rounded outward | f32, rounded up | f32, rounded up | 24 |
//!
//! The quantised isotropic bound is `q * scale` with `scale = root / 65535` and
//! `q = ceil(L / scale)`: never below the true bound, at most `root / 65535` above it.

mod file;

use std::time::Instant;

use rayon::prelude::*;

use crate::bounds::{CellBounds, f32_down, f32_up, isotropic_bound};
use crate::crossing::IsoSet;
use crate::field::Field;
use crate::volume::{DType, Voxel};

pub use file::{HASH_CHUNK, INDEX_VERSION, samples_checksum};

/// Finest stored level: nodes of `2^2 = 4` cells per side.
pub const DEFAULT_FIRST_SHIFT: u32 = 2;

/// Bounds of one node, decoded (a box of up to `2^shift` cells per side).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Node {
    pub min: f32,
    pub max: f32,
    /// Index-space per-axis Lipschitz bounds (max edge difference along x, y, z).
    pub axis: [f32; 3],
    /// World-space isotropic bound: at least the max over the node's cells of each cell's
    /// own `sqrt(Gx^2 + Gy^2 + Gz^2)` (not computed from `axis`, which may mix cells).
    pub iso: f32,
}

impl Node {
    const EMPTY: Node = Node {
        min: f32::INFINITY,
        max: f32::NEG_INFINITY,
        axis: [0.0; 3],
        iso: 0.0,
    };

    #[inline(always)]
    pub fn may_contain(&self, iso: f64) -> bool {
        (self.min as f64) <= iso && iso <= (self.max as f64)
    }

    #[inline(always)]
    pub fn axis_f64(&self) -> [f64; 3] {
        [
            self.axis[0] as f64,
            self.axis[1] as f64,
            self.axis[2] as f64,
        ]
    }

    fn merge(&mut self, o: &Node) {
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
        for a in 0..3 {
            self.axis[a] = self.axis[a].max(o.axis[a]);
        }
        self.iso = self.iso.max(o.iso);
    }
}

/// A stored number type: u8, u16 or f32.
trait Code: Copy + Send + Sync + 'static {
    fn to_f64(self) -> f64;
}
impl Code for u8 {
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
}
impl Code for u16 {
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
}
impl Code for f32 {
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
}

/// One level's arrays in one encoding.
#[derive(Clone, Debug)]
struct Coded<R, B, I> {
    range: Vec<[R; 2]>,
    axis: Vec<[B; 3]>,
    iso: Vec<I>,
}

impl<R: Code, B: Code, I: Code> Coded<R, B, I> {
    fn bytes(&self) -> usize {
        self.range.len() * std::mem::size_of::<[R; 2]>()
            + self.axis.len() * std::mem::size_of::<[B; 3]>()
            + self.iso.len() * std::mem::size_of::<I>()
    }

    #[inline(always)]
    fn range(&self, i: usize, offset: f64) -> (f64, f64) {
        let r = self.range[i];
        (r[0].to_f64() + offset, r[1].to_f64() + offset)
    }

    #[inline(always)]
    fn axis(&self, i: usize) -> [f64; 3] {
        let a = self.axis[i];
        [a[0].to_f64(), a[1].to_f64(), a[2].to_f64()]
    }

    #[inline(always)]
    fn iso(&self, i: usize, scale: f64) -> f64 {
        self.iso[i].to_f64() * scale
    }
}

/// For integer codes `0..=max` decoded as `c + offset`, the pairs `(n_le, c_ge)` of the
/// iso-values that some code range can hold: `f(lo) <= t` exactly for `lo < n_le`, and
/// `t <= f(hi)` exactly for `hi >= c_ge` (so `1 <= n_le <= max + 1` and `c_ge <= max`).
fn code_bounds(isos: &IsoSet, offset: f64, max: u32) -> Vec<(u32, u32)> {
    let f = |c: u32| c as f64 + offset;
    // How many codes `0..=max` satisfy `pred`, true on a prefix of them.
    let count = |pred: &dyn Fn(u32) -> bool| {
        let (mut lo, mut hi) = (0u32, max + 1);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if pred(mid) { lo = mid + 1 } else { hi = mid }
        }
        lo
    };
    isos.values()
        .iter()
        .map(|&t| (count(&|c| f(c) <= t), count(&|c| f(c) < t)))
        .filter(|&(n_le, c_ge)| n_le > 0 && c_ge <= max)
        .collect()
}

/// `out[j] = 0` where `holds(&ranges[j])` for some test of `tests`, `0xff` elsewhere;
/// every byte written. One pass per test, each a loop the compiler vectorises.
#[inline(always)]
fn mark_held<R, F: Fn(&[R; 2]) -> bool>(
    ranges: &[[R; 2]],
    tests: impl Iterator<Item = F>,
    out: &mut [u8],
) {
    out.fill(0xff);
    for held in tests {
        for (o, r) in out.iter_mut().zip(ranges) {
            *o &= if held(r) { 0 } else { 0xff };
        }
    }
}

#[derive(Clone, Debug)]
enum Store {
    Byte(Coded<u8, u8, u16>),
    Short(Coded<u16, u16, u16>),
    Float(Coded<f32, f32, f32>),
}

/// Runs `$body` with `$c` bound to the level's coded arrays, whatever their encoding.
macro_rules! with_store {
    ($store:expr, $c:ident => $body:expr) => {
        match $store {
            Store::Byte($c) => $body,
            Store::Short($c) => $body,
            Store::Float($c) => $body,
        }
    };
}

/// How the numbers of a hierarchy are stored; see the module docs.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Encoding {
    kind: Kind,
    /// Added to a stored range value to get the sample value (signed types are shifted).
    offset: f64,
    /// Multiplied with a stored isotropic bound to get world units.
    iso_scale: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Byte,
    Short,
    Float,
}

impl Encoding {
    fn for_dtype(dtype: DType, root_iso: f32) -> Encoding {
        let quantised = |offset: f64, kind: Kind| Encoding {
            kind,
            offset,
            // The margin makes `65535 * scale >= root_iso` despite rounding.
            iso_scale: root_iso as f64 * (1.0 + 1e-9) / 65535.0,
        };
        match dtype {
            DType::U8 => quantised(0.0, Kind::Byte),
            DType::I8 => quantised(-128.0, Kind::Byte),
            DType::U16 => quantised(0.0, Kind::Short),
            DType::I16 => quantised(-32768.0, Kind::Short),
            _ => Encoding {
                kind: Kind::Float,
                offset: 0.0,
                iso_scale: 1.0,
            },
        }
    }

    /// `q` with `q * scale >= iso`, as small as possible.
    fn quantise_iso(&self, iso: f32) -> u16 {
        if self.iso_scale <= 0.0 || iso <= 0.0 {
            return 0;
        }
        let mut q = (iso as f64 / self.iso_scale).ceil().min(65535.0) as u32;
        while q < 65535 && (q as f64) * self.iso_scale < iso as f64 {
            q += 1;
        }
        q as u16
    }

    /// An empty store of this encoding with room for `len` nodes.
    fn empty_store(&self, len: usize) -> Store {
        fn coded<R, B, I>(len: usize, iso: usize) -> Coded<R, B, I> {
            Coded {
                range: Vec::with_capacity(len),
                axis: Vec::with_capacity(len),
                iso: Vec::with_capacity(iso),
            }
        }
        match self.kind {
            Kind::Byte => Store::Byte(coded(len, 0)),
            Kind::Short => Store::Short(coded(len, 0)),
            // Float isotropic bounds are stored as built: [`Partial::finish`] moves them in.
            Kind::Float => Store::Float(coded(len, 0)),
        }
    }

    /// Appends the value ranges and per-axis bounds of `nodes` to `store` (of this
    /// encoding's kind). Neither depends on the isotropic scale, so they are stored as each
    /// batch of nodes is built; the isotropic bounds wait for the root ([`Partial`]).
    fn append_bounds(&self, store: &mut Store, nodes: &[Node]) {
        // Byte and short ranges/axis values are integers of the sample type, exact in f32.
        let int = |v: f32, off: f64| (v as f64 - off) as u32;
        let off = self.offset;
        // The integer encodings differ only in their code type.
        macro_rules! append_codes {
            ($c:expr, $code:ty) => {{
                $c.range.par_extend(
                    nodes
                        .par_iter()
                        .map(|n| [int(n.min, off) as $code, int(n.max, off) as $code]),
                );
                $c.axis
                    .par_extend(nodes.par_iter().map(|n| n.axis.map(|a| a as $code)));
            }};
        }
        match store {
            Store::Byte(c) => append_codes!(c, u8),
            Store::Short(c) => append_codes!(c, u16),
            Store::Float(c) => {
                c.range.par_extend(nodes.par_iter().map(|n| [n.min, n.max]));
                c.axis.par_extend(nodes.par_iter().map(|n| n.axis));
            }
        }
    }
}

/// A level while the pyramid is built: value ranges and per-axis bounds already stored
/// (their encoding depends on the sample type alone), isotropic bounds kept as built (f32)
/// until the root's — the quantisation scale — is known. A built node is never held in its
/// 24-byte form for more than one batch of z-slabs ([`build_level`]), so the build holds
/// the stored pyramid plus 4 bytes per node, not 24.
struct Partial {
    shift: u32,
    dims: [usize; 3],
    /// Ranges and per-axis bounds; the isotropic arrays are empty until [`Partial::finish`].
    store: Store,
    iso: Vec<f32>,
}

impl Partial {
    /// Node `i` as it was built. Exact: a stored range or per-axis bound of a byte or short
    /// encoding is an integer of the sample type (the built f32 was that integer), and a
    /// float encoding stores the built f32 itself.
    #[inline]
    fn node(&self, i: usize, offset: f64) -> Node {
        let (lo, hi) = with_store!(&self.store, c => c.range(i, offset));
        let a = with_store!(&self.store, c => c.axis(i));
        Node {
            min: lo as f32,
            max: hi as f32,
            axis: [a[0] as f32, a[1] as f32, a[2] as f32],
            iso: self.iso[i],
        }
    }

    /// The stored level, its isotropic bounds quantised with `encoding` (the root's scale).
    fn finish(self, encoding: Encoding) -> Level {
        let Partial {
            shift,
            dims,
            mut store,
            iso,
        } = self;
        match &mut store {
            Store::Byte(c) => c.iso = iso.par_iter().map(|&v| encoding.quantise_iso(v)).collect(),
            Store::Short(c) => c.iso = iso.par_iter().map(|&v| encoding.quantise_iso(v)).collect(),
            Store::Float(c) => c.iso = iso,
        }
        Level {
            shift,
            dims,
            store,
            encoding,
        }
    }
}

/// Built nodes held at once while a level is built (6 MiB): enough z-slabs per batch to
/// keep every core busy, few enough that the build's memory is the stored pyramid's.
const BATCH_NODES: usize = 1 << 18;

/// A level of `dims` nodes, built a batch of z-slabs at a time: `slab(z, out)` computes the
/// nodes of slab `z` (in parallel over the batch's slabs), and each batch's ranges and
/// bounds are stored before the next is built.
fn build_level(
    shift: u32,
    dims: [usize; 3],
    provisional: &Encoding,
    batch_nodes: usize,
    slab: impl Fn(usize, &mut [Node]) + Sync,
) -> Partial {
    let plane = dims[0] * dims[1];
    let len = plane * dims[2];
    let per_batch = (batch_nodes / plane.max(1))
        .max(2 * rayon::current_num_threads())
        .min(dims[2].max(1));
    let mut store = provisional.empty_store(len);
    let mut iso = Vec::with_capacity(len);
    let mut built = vec![Node::EMPTY; per_batch * plane];
    for z0 in (0..dims[2]).step_by(per_batch.max(1)) {
        let slabs = (dims[2] - z0).min(per_batch);
        let built = &mut built[..slabs * plane];
        built
            .par_chunks_mut(plane.max(1))
            .enumerate()
            .for_each(|(dz, out)| slab(z0 + dz, out));
        provisional.append_bounds(&mut store, built);
        iso.par_extend(built.par_iter().map(|n| n.iso));
    }
    Partial {
        shift,
        dims,
        store,
        iso,
    }
}

/// The memory of a hierarchy before it is built ([`Hierarchy::planned_memory`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlannedMemory {
    /// Bytes of the stored levels.
    pub stored_bytes: u64,
    /// The most the build holds at once (the samples not counted).
    pub build_peak_bytes: u64,
}

/// One stored level of the pyramid.
#[derive(Clone, Debug)]
pub struct Level {
    /// log2 of the node side in cells.
    pub shift: u32,
    /// Nodes per axis.
    pub dims: [usize; 3],
    store: Store,
    encoding: Encoding,
}

impl Level {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of the node holding cell `c` (each coordinate inside the cell grid).
    #[inline(always)]
    pub fn index_of_cell(&self, c: [usize; 3]) -> usize {
        let s = self.shift;
        (c[0] >> s) + self.dims[0] * ((c[1] >> s) + self.dims[1] * (c[2] >> s))
    }

    /// Value range `(min, max)` of node `i`, widened outward.
    #[inline(always)]
    pub fn range(&self, i: usize) -> (f64, f64) {
        let off = self.encoding.offset;
        with_store!(&self.store, c => c.range(i, off))
    }

    /// `out[j] = 0` where the range of node `start + j` holds a value of `isos`, `0xff`
    /// (the distance transforms' cap) where not: exactly `isos.any_in(self.range(start +
    /// j))`, for a run of nodes at once, in the form the leap map's transform starts from.
    ///
    /// For integer codes the decoded bound `f(c) = c + offset` (in f64, as
    /// [`Level::range`] computes it) does not decrease with the code `c`, so `f(lo) <= T`
    /// holds exactly for the codes below some `n_le(T)`, and `T <= f(hi)` exactly from some
    /// `c_ge(T)` on; both are found once per iso-value by bisection over the codes
    /// ([`code_bounds`]), and the test per node becomes two integer comparisons per
    /// iso-value, no decode. The two codes of a range are read as one little-endian word
    /// `w = lo + hi * 2^b` (`b` the code's bits), so that the loop is over whole words the
    /// compiler vectorises without taking pairs apart: `lo < n_le` is `w mod 2^b < n_le`
    /// and `hi >= c_ge` is `w >= c_ge * 2^b` (the low part is below `2^b`).
    pub fn holds_any(&self, isos: &IsoSet, start: usize, out: &mut [u8]) {
        let off = self.encoding.offset;
        let end = start + out.len();
        match &self.store {
            Store::Byte(c) => {
                let tests =
                    code_bounds(isos, off, u8::MAX as u32)
                        .into_iter()
                        .map(|(n_le, c_ge)| {
                            // n_le <= 256 and c_ge * 256 <= 65280: both fit a u16.
                            let (n_le, c_ge) = (n_le as u16, (c_ge as u16) << 8);
                            move |r: &[u8; 2]| {
                                let w = u16::from_le_bytes(*r);
                                ((w & 0xff) < n_le) & (w >= c_ge)
                            }
                        });
                mark_held(&c.range[start..end], tests, out)
            }
            Store::Short(c) => {
                let tests =
                    code_bounds(isos, off, u16::MAX as u32)
                        .into_iter()
                        .map(|(n_le, c_ge)| {
                            let c_ge = c_ge << 16;
                            move |r: &[u16; 2]| {
                                let w = u32::from(r[0]) | u32::from(r[1]) << 16;
                                ((w & 0xffff) < n_le) & (w >= c_ge)
                            }
                        });
                mark_held(&c.range[start..end], tests, out)
            }
            Store::Float(c) => {
                for (o, r) in out.iter_mut().zip(&c.range[start..end]) {
                    *o = if isos.any_in(r[0] as f64 + off, r[1] as f64 + off) {
                        0
                    } else {
                        0xff
                    };
                }
            }
        }
    }

    /// Whether the surface `f = iso` may pass through the node holding cell `c`.
    #[inline(always)]
    pub fn may_contain_cell(&self, c: [usize; 3], iso: f64) -> bool {
        let (lo, hi) = self.range(self.index_of_cell(c));
        lo <= iso && iso <= hi
    }

    /// Index-space per-axis bounds of node `i`.
    #[inline(always)]
    pub fn axis(&self, i: usize) -> [f64; 3] {
        with_store!(&self.store, c => c.axis(i))
    }

    /// World-space isotropic bound of node `i`.
    #[inline(always)]
    pub fn iso(&self, i: usize) -> f64 {
        let s = self.encoding.iso_scale;
        with_store!(&self.store, c => c.iso(i, s))
    }

    /// Node `i` decoded (every number rounded outward to f32).
    pub fn node_at(&self, i: usize) -> Node {
        let (lo, hi) = self.range(i);
        let a = self.axis(i);
        Node {
            min: f32_down(lo),
            max: f32_up(hi),
            axis: [f32_up(a[0]), f32_up(a[1]), f32_up(a[2])],
            iso: f32_up(self.iso(i)),
        }
    }

    /// The node holding cell `c`, decoded.
    #[inline]
    pub fn node_of_cell(&self, c: [usize; 3]) -> Node {
        self.node_at(self.index_of_cell(c))
    }

    /// Node `(x, y, z)`, decoded.
    pub fn node(&self, x: usize, y: usize, z: usize) -> Node {
        self.node_at(x + self.dims[0] * (y + self.dims[1] * z))
    }

    pub fn memory_bytes(&self) -> usize {
        with_store!(&self.store, c => c.bytes())
    }
}

/// The threshold-independent pyramid of bounds over a volume's cells.
#[derive(Clone, Debug)]
pub struct Hierarchy {
    /// Cells per axis (`dims - 1`).
    pub cell_dims: [usize; 3],
    /// Stored levels, finest first; the last has one node.
    pub levels: Vec<Level>,
    /// Bounds of the whole volume (the root node, decoded).
    pub root: Node,
    /// Wall-clock time of the build.
    pub build_seconds: f64,
}

impl Hierarchy {
    /// Builds the pyramid with stored levels from [`DEFAULT_FIRST_SHIFT`] up.
    pub fn build<T: Voxel>(field: &Field<'_, T>) -> Hierarchy {
        Self::build_from(field, DEFAULT_FIRST_SHIFT)
    }

    /// Builds the pyramid whose finest stored level has nodes of `2^first_shift` cells
    /// (at least 1).
    pub fn build_from<T: Voxel>(field: &Field<'_, T>, first_shift: u32) -> Hierarchy {
        Self::build_batched(field, first_shift, BATCH_NODES)
    }

    /// [`Hierarchy::build_from`] holding at most about `batch_nodes` built nodes at once (the
    /// tests make batches small to cross batch boundaries on small volumes).
    fn build_batched<T: Voxel>(
        field: &Field<'_, T>,
        first_shift: u32,
        batch_nodes: usize,
    ) -> Hierarchy {
        let start = Instant::now();
        let cell_dims = field.cell_dims();
        let first_shift = first_shift.max(1);
        // Ranges and per-axis bounds are stored as each batch is built; only the
        // isotropic scale waits for the root (see [`Partial`]).
        let provisional = Encoding::for_dtype(T::DTYPE, 0.0);
        let mut built = vec![first_level(field, first_shift, &provisional, batch_nodes)];
        while let Some(child) = built.last().filter(|l| l.dims != [1, 1, 1]) {
            let parent = parent_level(child, &provisional, batch_nodes);
            built.push(parent);
        }
        let exact_root = built
            .last()
            .expect("at least one level")
            .node(0, provisional.offset);
        let encoding = Encoding::for_dtype(T::DTYPE, exact_root.iso);
        let levels: Vec<Level> = built.into_iter().map(|l| l.finish(encoding)).collect();
        let root = levels.last().expect("at least one level").node_at(0);
        Hierarchy {
            cell_dims,
            levels,
            root,
            build_seconds: start.elapsed().as_secs_f64(),
        }
    }

    /// What a hierarchy of a volume with `cell_dims` cells of type `dtype` will hold, known
    /// before it is built (for memory budgets): its stored bytes (equal to
    /// [`Hierarchy::memory_bytes`] once built) and the most [`Hierarchy::build`] holds at once:
    /// every level's stored ranges and per-axis bounds plus 4 bytes per node for the exact
    /// isotropic bounds, one level's quantised isotropic bounds while it is finished, and one
    /// batch of 24-byte built nodes.
    pub fn planned_memory(cell_dims: [usize; 3], dtype: DType) -> PlannedMemory {
        let enc = Encoding::for_dtype(dtype, 0.0);
        let (bounds, iso) = match enc.kind {
            Kind::Byte => (5, 2),
            Kind::Short => (10, 2),
            Kind::Float => (20, 4),
        };
        let mut dims = halve(cell_dims, DEFAULT_FIRST_SHIFT.max(1));
        let first_plane = dims[0] * dims[1];
        let first_slabs = dims[2];
        let (mut stored, mut building, mut largest) = (0u64, 0u64, 0u64);
        loop {
            let nodes = (dims[0] * dims[1] * dims[2]) as u64;
            stored += nodes * (bounds + iso);
            building += nodes * (bounds + 4);
            largest = largest.max(nodes);
            if dims == [1, 1, 1] {
                break;
            }
            dims = halve(dims, 1);
        }
        // A float encoding moves its f32 bounds in; the others quantise into a new array.
        let finishing = if enc.kind == Kind::Float {
            0
        } else {
            largest * iso
        };
        let per_batch = (BATCH_NODES / first_plane.max(1))
            .max(2 * rayon::current_num_threads())
            .min(first_slabs.max(1));
        let batch = (per_batch * first_plane * std::mem::size_of::<Node>()) as u64;
        PlannedMemory {
            stored_bytes: stored,
            build_peak_bytes: building + finishing + batch,
        }
    }

    /// Node side (log2, in cells) of level index `k`, where 0 is the cell level and `k > 0`
    /// the stored level `levels[k - 1]`: the numbering every traversal uses.
    #[inline(always)]
    pub fn shift(&self, k: usize) -> u32 {
        if k == 0 { 0 } else { self.levels[k - 1].shift }
    }

    /// Number of levels counting the (implicit) cell level.
    pub fn level_count(&self) -> usize {
        self.levels.len() + 1
    }

    /// Bytes of stored levels.
    pub fn memory_bytes(&self) -> usize {
        self.levels.iter().map(Level::memory_bytes).sum()
    }

    /// The node of stored level `level` holding cell `c`, decoded.
    pub fn node_at(&self, level: usize, c: [usize; 3]) -> Node {
        self.levels[level].node_of_cell(c)
    }

    /// Bounds over the whole volume.
    pub fn global_bounds(&self) -> CellBounds {
        CellBounds {
            min: self.root.min as f64,
            max: self.root.max as f64,
            axis: self.root.axis_f64(),
        }
    }

    /// The root's isotropic bound (world units): the global method's bound.
    pub fn global_isotropic(&self) -> f64 {
        self.root.iso as f64
    }
}

/// The arithmetic of the first-level build: f32 where it is exact (differences of 8- and
/// 16-bit integers), f64 otherwise.
trait Lane: Copy + Send + Sync + PartialOrd + std::ops::Sub<Output = Self> + 'static {
    fn of<T: Voxel>(v: T) -> Self;
    fn abs(self) -> Self;
    fn min(self, o: Self) -> Self;
    fn max(self, o: Self) -> Self;
    fn f64(self) -> f64;
}

impl Lane for f32 {
    #[inline(always)]
    fn of<T: Voxel>(v: T) -> f32 {
        v.to_f64() as f32
    }
    #[inline(always)]
    fn abs(self) -> f32 {
        f32::abs(self)
    }
    // Plain comparisons (samples are finite): they vectorise to one min/max instruction,
    // where `f32::min`'s NaN rule costs a compare and a blend.
    #[inline(always)]
    fn min(self, o: f32) -> f32 {
        if self < o { self } else { o }
    }
    #[inline(always)]
    fn max(self, o: f32) -> f32 {
        if self > o { self } else { o }
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self as f64
    }
}

impl Lane for f64 {
    #[inline(always)]
    fn of<T: Voxel>(v: T) -> f64 {
        v.to_f64()
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    // Plain comparisons (samples are finite): they vectorise to one min/max instruction,
    // where `f64::min`'s NaN rule costs a compare and a blend.
    #[inline(always)]
    fn min(self, o: f64) -> f64 {
        if self < o { self } else { o }
    }
    #[inline(always)]
    fn max(self, o: f64) -> f64 {
        if self > o { self } else { o }
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self
    }
}

/// Per-cell bounds along one row of cells, from the four sample rows around it.
struct CellRow<L> {
    min: Vec<L>,
    max: Vec<L>,
    axis: [Vec<L>; 3],
    iso: Vec<f64>,
    /// Scratch per sample column: min, max, y-edge and z-edge maxima.
    col: [Vec<L>; 4],
}

impl<L: Lane> CellRow<L> {
    fn new(n: usize, zero: L) -> CellRow<L> {
        CellRow {
            min: vec![zero; n],
            max: vec![zero; n],
            axis: [vec![zero; n], vec![zero; n], vec![zero; n]],
            iso: vec![0.0; n],
            col: [
                vec![zero; n + 1],
                vec![zero; n + 1],
                vec![zero; n + 1],
                vec![zero; n + 1],
            ],
        }
    }

    /// Bounds of the cells between sample rows `r00 = V[.., j, k]`, `r10 = V[.., j+1, k]`,
    /// `r01 = V[.., j, k+1]`, `r11 = V[.., j+1, k+1]` — the same numbers as
    /// [`CellBounds::from_corners`] per cell, in loops the compiler can vectorise.
    fn compute(&mut self, r00: &[L], r10: &[L], r01: &[L], r11: &[L], inv_s: [f64; 3]) {
        let n = self.min.len();
        let (r00, r10, r01, r11) = (&r00[..n + 1], &r10[..n + 1], &r01[..n + 1], &r11[..n + 1]);
        // Per sample column i (the four samples at x = i): their min and max, and the y- and
        // z-edge differences; a cell takes the larger of its two columns.
        let [col_min, col_max, col_y, col_z] = &mut self.col;
        for i in 0..=n {
            let (a, b, c, d) = (r00[i], r10[i], r01[i], r11[i]);
            col_min[i] = a.min(b).min(c.min(d));
            col_max[i] = a.max(b).max(c.max(d));
        }
        for i in 0..=n {
            let (a, b, c, d) = (r00[i], r10[i], r01[i], r11[i]);
            col_y[i] = (b - a).abs().max((d - c).abs());
            col_z[i] = (c - a).abs().max((d - b).abs());
        }
        let [col_min, col_max, col_y, col_z] = &self.col;
        for i in 0..n {
            self.min[i] = col_min[i].min(col_min[i + 1]);
            self.max[i] = col_max[i].max(col_max[i + 1]);
            let dx = |r: &[L]| (r[i + 1] - r[i]).abs();
            self.axis[0][i] = dx(r00).max(dx(r10)).max(dx(r01).max(dx(r11)));
            self.axis[1][i] = col_y[i].max(col_y[i + 1]);
            self.axis[2][i] = col_z[i].max(col_z[i + 1]);
        }
        for i in 0..n {
            let axis = [
                self.axis[0][i].f64(),
                self.axis[1][i].f64(),
                self.axis[2][i].f64(),
            ];
            self.iso[i] = isotropic_bound(axis, inv_s);
        }
    }
}

/// Exact (f64) node accumulator for the first level.
#[derive(Clone, Copy)]
struct Acc {
    min: f64,
    max: f64,
    axis: [f64; 3],
    iso: f64,
}

impl Acc {
    const EMPTY: Acc = Acc {
        min: f64::INFINITY,
        max: f64::NEG_INFINITY,
        axis: [0.0; 3],
        iso: 0.0,
    };

    /// The node, every number rounded outward to f32.
    fn node(&self) -> Node {
        Node {
            min: f32_down(self.min),
            max: f32_up(self.max),
            axis: [
                f32_up(self.axis[0]),
                f32_up(self.axis[1]),
                f32_up(self.axis[2]),
            ],
            iso: f32_up(self.iso),
        }
    }
}

/// The finest stored level, straight from the samples.
fn first_level<T: Voxel>(
    field: &Field<'_, T>,
    shift: u32,
    provisional: &Encoding,
    batch: usize,
) -> Partial {
    match T::DTYPE {
        DType::U8 | DType::I8 | DType::U16 | DType::I16 => {
            first_level_in::<T, f32>(field, shift, provisional, batch)
        }
        _ => first_level_in::<T, f64>(field, shift, provisional, batch),
    }
}

/// [`first_level`] computing in `L`: one z-slab of nodes per task, sample rows read in
/// memory order and converted once.
fn first_level_in<T: Voxel, L: Lane>(
    field: &Field<'_, T>,
    shift: u32,
    provisional: &Encoding,
    batch: usize,
) -> Partial {
    let cells = field.cell_dims();
    let inv_s = {
        let s = field.spacing();
        [1.0 / s[0], 1.0 / s[1], 1.0 / s[2]]
    };
    let dims = halve(cells, shift);
    let side = 1usize << shift;
    let zero = L::of(field.row(0, 0)[0]);
    build_level(shift, dims, provisional, batch, |z, out| {
        let row = |j: usize, k: usize, buf: &mut Vec<L>| {
            buf.clear();
            buf.extend(field.row(j, k).iter().map(|&v| L::of(v)));
        };
        let nx = field.dims()[0];
        let (mut r00, mut r10, mut r01, mut r11) = (
            Vec::with_capacity(nx),
            Vec::with_capacity(nx),
            Vec::with_capacity(nx),
            Vec::with_capacity(nx),
        );
        let mut cell_row = CellRow::new(cells[0], zero);
        let mut acc = vec![Acc::EMPTY; out.len()];
        for ck in (z * side)..((z + 1) * side).min(cells[2]) {
            row(0, ck, &mut r00);
            row(0, ck + 1, &mut r01);
            for cj in 0..cells[1] {
                row(cj + 1, ck, &mut r10);
                row(cj + 1, ck + 1, &mut r11);
                cell_row.compute(&r00, &r10, &r01, &r11, inv_s);
                let node_row = &mut acc[(cj >> shift) * dims[0]..][..dims[0]];
                for (x, a) in node_row.iter_mut().enumerate() {
                    let cs = (x * side)..((x + 1) * side).min(cells[0]);
                    let fold = |v: &[L], init: L, f: fn(L, L) -> L| {
                        v[cs.clone()].iter().fold(init, |m, &y| f(m, y))
                    };
                    a.min = a
                        .min
                        .min(fold(&cell_row.min, cell_row.min[cs.start], L::min).f64());
                    a.max = a
                        .max
                        .max(fold(&cell_row.max, cell_row.max[cs.start], L::max).f64());
                    for d in 0..3 {
                        a.axis[d] = a.axis[d]
                            .max(fold(&cell_row.axis[d], cell_row.axis[d][cs.start], L::max).f64());
                    }
                    a.iso = cell_row.iso[cs.clone()]
                        .iter()
                        .fold(a.iso, |m, &y| m.max(y));
                }
                std::mem::swap(&mut r00, &mut r10);
                std::mem::swap(&mut r01, &mut r11);
            }
        }
        for (o, a) in out.iter_mut().zip(&acc) {
            *o = a.node();
        }
    })
}

/// A level from its children: each node the merge of up to 2 x 2 x 2 children.
fn parent_level(child: &Partial, provisional: &Encoding, batch: usize) -> Partial {
    let child_dims = child.dims;
    let dims = halve(child_dims, 1);
    let at = |x: usize, y: usize, z: usize| {
        child.node(
            x + child_dims[0] * (y + child_dims[1] * z),
            provisional.offset,
        )
    };
    build_level(child.shift + 1, dims, provisional, batch, |z, row| {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                let mut n = Node::EMPTY;
                for cz in (2 * z)..(2 * z + 2).min(child_dims[2]) {
                    for cy in (2 * y)..(2 * y + 2).min(child_dims[1]) {
                        for cx in (2 * x)..(2 * x + 2).min(child_dims[0]) {
                            n.merge(&at(cx, cy, cz));
                        }
                    }
                }
                row[x + dims[0] * y] = n;
            }
        }
    })
}

/// `ceil(n / 2^shift)` per axis.
pub fn halve(n: [usize; 3], shift: u32) -> [usize; 3] {
    let side = 1usize << shift;
    [
        n[0].div_ceil(side),
        n[1].div_ceil(side),
        n[2].div_ceil(side),
    ]
}

pub fn inv(s: [f64; 3]) -> [f64; 3] {
    [1.0 / s[0], 1.0 / s[1], 1.0 / s[2]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::{Grid, Volume};
    use proptest::prelude::*;

    /// Every level's shape and every node, decoded, of two hierarchies.
    fn same(a: &Hierarchy, b: &Hierarchy) -> bool {
        a.cell_dims == b.cell_dims
            && a.levels.len() == b.levels.len()
            && a.levels.iter().zip(&b.levels).all(|(x, y)| {
                x.shift == y.shift
                    && x.dims == y.dims
                    && x.encoding == y.encoding
                    && (0..x.len()).all(|i| x.node_at(i) == y.node_at(i))
            })
            && a.root == b.root
    }

    fn check<T: Voxel>(dims: [usize; 3], spacing: [f64; 3], samples: Vec<T>) {
        let grid = Grid::new(dims, spacing, [0.0; 3]).unwrap();
        let v = Volume::new(grid, samples).unwrap();
        let field = Field::new(&v);
        let whole = Hierarchy::build_batched(&field, DEFAULT_FIRST_SHIFT, usize::MAX / 2);
        // One built node per batch: the fewest slabs a batch may hold (two per thread).
        let batched = Hierarchy::build_batched(&field, DEFAULT_FIRST_SHIFT, 1);
        assert!(
            same(&whole, &batched),
            "batches changed the hierarchy of {dims:?}"
        );
        let planned = Hierarchy::planned_memory(v.grid().cell_dims(), T::DTYPE);
        assert_eq!(
            planned.stored_bytes,
            whole.memory_bytes() as u64,
            "{dims:?}"
        );
        assert!(planned.build_peak_bytes > planned.stored_bytes);
        // And the root's isotropic bound, which the quantisation scale comes from, is the
        // largest of the first level's (nothing is lost on the way up).
        let first = &whole.levels[0];
        let top = (0..first.len())
            .map(|i| first.node_at(i).iso)
            .fold(0.0f32, f32::max);
        assert!(
            whole.root.iso >= top,
            "root {} below a node's {top}",
            whole.root.iso
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// A hierarchy built a few z-slabs at a time (bounded memory) equals one built with
        /// every node at once, for each stored encoding (byte, short, float).
        #[test]
        fn batches_do_not_change_the_hierarchy(
            nx in 2usize..30, ny in 2usize..30, nz in 2usize..60,
            sx in 0.3f64..3.0, seed in any::<u64>(),
        ) {
            let n = nx * ny * nz;
            let mut x = seed | 1;
            let mut next = move || { x ^= x << 13; x ^= x >> 7; x ^= x << 17; x };
            let dims = [nx, ny, nz];
            let spacing = [sx, 1.0, 0.7];
            check::<u8>(dims, spacing, (0..n).map(|_| next() as u8).collect());
            check::<i16>(dims, spacing, (0..n).map(|_| (next() % 4000) as i16 - 2000).collect());
            check::<f32>(dims, spacing, (0..n).map(|_| (next() % 100_000) as f32 * 0.013 - 600.0).collect());
        }
    }
}
