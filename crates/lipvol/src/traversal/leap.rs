//! The per-threshold leap map: which nodes of the hierarchy's finest stored level (4^3
//! cells) may hold a crossing of the iso-set, and per octant of ray direction how far
//! ahead of each node no such node lies. It is derived from the threshold-independent
//! hierarchy, never from the samples, so building it reads 1/64 as many numbers as the
//! volume has cells.
//!
//! A node is *active* for a set `T_0 < ... < T_{n-1}` when its stored value range
//! `[lo, hi]` (rounded outward, over every corner of its cells) holds some `T_i` — the one
//! range test of [`IsoSet::any_in`]. The leaps below rest on the centred Chebyshev
//! distance of a node `m` to the active nodes (issue 10's first map kept it; it is no
//! longer stored),
//!
//! ```text
//! D(m) = min over active nodes a of max(|m_x - a_x|, |m_y - a_y|, |m_z - a_z|)
//! ```
//!
//! **Why a leap is safe.** If `D(m) = k > 0`, every node `a` with `|a - m|_inf <= k - 1`
//! is inactive: no value of the set lies in its range, so no cell of it has a corner range
//! holding one, and the trilinear field inside a cell stays within its corner range — no
//! crossing lies in any of those nodes. Their union is the box of nodes
//! `m - (k-1) ..= m + (k-1)` (clipped to the grid), a box of whole cells that holds the
//! walker's cell; [`super::Walker::leave_box`] leaves it exactly (the exit axes step past
//! the box by integer arithmetic), so every cell the ray crosses is either inside a box
//! proven empty or visited.
//!
//! **Forward (octant) leaps** (session 8, after Deakin & Knackstedt 2020). A ray's cell
//! coordinates never move backwards, so for a ray of direction signs `s` (per axis `+1` or
//! `-1`; a zero component takes `+1`, any sign being safe along an axis the ray does not
//! move along) the empty box only needs to reach forward. Per octant the map keeps
//!
//! ```text
//! F_s(m) = largest r >= 0 such that every node a with a_i in [m_i, m_i + s_i (r - 1)]
//!          (per axis) is inactive                    (0 when m is active; capped at 255)
//! ```
//!
//! ([`super::chessboard::forward_transform`], with its proof), capped at
//! [`OCTANT_CAP`] = 15 and stored as a nibble per node, and the walk leaves that forward
//! box of nodes in one move ([`super::Walker::leave_forward_box`]). The forward box holds
//! the walker's cell (its near faces are the faces of `m`) and lies inside the cube of
//! inactive nodes, so the argument above applies to it unchanged; so does it to the box
//! of side `min(F_s, 15)`, a part of it holding the same cell. It is never shorter than
//! the centred leap below the cap: the cube of nodes within `D(m) - 1` of `m` holds the
//! forward cube of side `D(m)`, so `F_s(m) >= D(m)` (and `F_s(m) = 0` exactly where
//! `D(m) = 0`); tested, and `min(F_s, 15) >= min(D, 15)`.
//!
//! An octant's map is built once per threshold: a frame builds the octants of its primary
//! rays before tracing them, side by side ([`LeapMap::prepare_octants`], from
//! `Camera::octants`), and any other ray (a shadow's, an explicit batch's) builds its own
//! octant's the first time it asks ([`LeapMap::forward`]); a view needs 1-2 octants (at
//! most 4 for an orbit camera outside the volume). The centred map `D` itself is not kept — its
//! zeros are the active nodes, which the cell masks' bits already hold, and the octant
//! maps are built from those bits.
//!
//! Cost and memory: the build per threshold is one parallel pass over the planes of node
//! ranges ([`super::chessboard::occupancy_box`]: the range test in integer codes, and each
//! plane's box of active nodes), of which the active bits are kept (3/16 byte per node
//! with their ranks); then half a byte per node (1/128 byte per cell, 0.8% of a `u8`
//! volume) for each octant built, by [`super::chessboard::forward_transform`] (a pass
//! per row, then vectorised passes per row and per plane), in the threshold's first frame.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use rayon::prelude::*;

use super::chessboard::{self, ActiveBox};
use super::distance::CAP;
#[cfg(test)]
use crate::cell::corner_range;
use crate::crossing::{IsoSet, Segment};
use crate::field::Field;
use crate::hierarchy::Hierarchy;
use crate::ray::IndexRay;
use crate::volume::Voxel;

/// The active finest-level nodes of a threshold set, and per octant of ray direction the
/// forward distances to them (a nibble per node, x fastest, built on first use).
#[derive(Clone, Debug)]
pub struct LeapMap {
    pub isos: IsoSet,
    /// log2 of the node side in cells.
    shift: u32,
    /// Nodes per axis.
    dims: [usize; 3],
    /// Cells per axis (the box a leap is clipped to).
    cell_dims: [i64; 3],
    /// `min(F_s, 15)` per octant `o` (bit `a` of `o` set where `s_a = -1`), two nodes a
    /// byte, built on first use.
    octants: [OnceLock<Octant>; 8],
    /// The box of cells `[lo, hi)` holding every active node, padded by one cell (see
    /// [`LeapMap::clip`]); `None` when no node is active.
    active_box: Option<([i64; 3], [i64; 3])>,
    /// Which cells of each active node may hold a crossing, found on a ray's first visit.
    masks: CellMasks,
    /// Wall-clock time of the build (the octants' maps not included: see
    /// [`LeapMap::octant_build_seconds`]).
    pub build_seconds: f64,
}

/// One octant's forward distances, and how long they took to build.
#[derive(Clone, Debug)]
struct Octant {
    dist: Vec<u8>,
    build_seconds: f64,
}

impl LeapMap {
    /// Builds the map for `isos` from the finest stored level of `hierarchy`.
    ///
    /// [`chessboard::occupancy_box`] with the range test of [`Level::holds_any`] as its
    /// occupancy: one parallel pass per plane of nodes finds the active nodes and the
    /// plane's box of them; the active bits of the cell masks come from those bytes in
    /// parallel. No distance is formed here: each octant's forward distances are built
    /// from the active bits when a ray first needs them ([`LeapMap::octant`]).
    ///
    /// [`Level::holds_any`]: crate::hierarchy::Level::holds_any The result equals [`LeapMap::build_reference`]'s bit for bit.
    pub fn build(hierarchy: &Hierarchy, isos: IsoSet) -> LeapMap {
        let start = Instant::now();
        let level = &hierarchy.levels[0];
        // Cell masks are 64 bits: one per cell of a 4^3-cell node.
        assert_eq!(
            level.shift, 2,
            "the leap map needs a hierarchy of 4^3-cell nodes"
        );
        // Every byte is written by the transform: a zeroed allocation (no fill pass; its
        // pages are first touched by the threads that write them).
        let mut dist = vec![0u8; level.len()];
        let parallel = level.len() >= chessboard::PARALLEL_POINTS;
        let nodes = chessboard::occupancy_box(
            &mut dist,
            level.dims,
            |z, out| level.holds_any(&isos, z * out.len(), out),
            parallel,
        );
        let active_box = nodes.map(|b| padded_cells(b, level.shift, hierarchy.cell_dims));
        let masks = CellMasks::from_zeros(&dist, parallel);
        LeapMap::assemble(hierarchy, isos, active_box, masks, start)
    }

    /// The map of finished parts, timed from `start`.
    fn assemble(
        hierarchy: &Hierarchy,
        isos: IsoSet,
        active_box: Option<([i64; 3], [i64; 3])>,
        masks: CellMasks,
        start: Instant,
    ) -> LeapMap {
        let cd = hierarchy.cell_dims;
        LeapMap {
            isos,
            shift: hierarchy.levels[0].shift,
            dims: hierarchy.levels[0].dims,
            cell_dims: [cd[0] as i64, cd[1] as i64, cd[2] as i64],
            octants: Default::default(),
            active_box,
            masks,
            build_seconds: start.elapsed().as_secs_f64(),
        }
    }

    /// The build before the separable transform (issue 10's first leap map, without its
    /// centred distances, which are no longer kept): the range test node by node in
    /// parallel, then the active box and the masks' bits, each sequential. Kept as the
    /// oracle [`LeapMap::build`] is tested against and for timing the two in one run
    /// (`examples/leap_build.rs`).
    #[doc(hidden)]
    pub fn build_reference(hierarchy: &Hierarchy, isos: IsoSet) -> LeapMap {
        let start = Instant::now();
        let level = &hierarchy.levels[0];
        assert_eq!(
            level.shift, 2,
            "the leap map needs a hierarchy of 4^3-cell nodes"
        );
        let dims = level.dims;
        let plane = dims[0] * dims[1];
        let mut dist = vec![CAP; level.len()];
        dist.par_chunks_mut(plane.max(1))
            .enumerate()
            .for_each(|(z, p)| {
                let base = z * plane;
                for (j, d) in p.iter_mut().enumerate() {
                    let (lo, hi) = level.range(base + j);
                    if isos.any_in(lo, hi) {
                        *d = 0;
                    }
                }
            });
        let active_box = padded_active_box(&dist, dims, level.shift, hierarchy.cell_dims);
        let masks = CellMasks::new(&dist);
        LeapMap::assemble(hierarchy, isos, active_box, masks, start)
    }

    /// `seg` cut to the part of the ray that can hold a crossing: the padded box of active
    /// nodes. The result may be empty (`t1 < t0`), and then the walk ends before its
    /// first sample.
    ///
    /// Why it is exact: outside the box no node is active, so no crossing lies there, and
    /// the field there differs from every `T_i` (a cell's corner range excludes them), so
    /// starting the walk later changes neither the crossings nor the sides. The one-cell
    /// pad keeps the rounded entry and exit parameters inside cells of inactive nodes, so
    /// a crossing on the box's own face is never cut off by rounding. A segment that starts
    /// on a surface keeps its start (it lies in an active cell already, and its side comes
    /// from that start); only its end is cut.
    #[inline]
    pub fn clip(&self, ray: &IndexRay, seg: &Segment) -> Segment {
        let Some((lo, hi)) = self.active_box else {
            return Segment {
                t1: f64::NEG_INFINITY,
                ..*seg
            };
        };
        let mut out = *seg;
        for a in 0..3 {
            // `box_interval` trusts the ray to be inside the box along an axis it does not
            // move along: check it here.
            if ray.d[a] == 0.0 && (ray.o[a] < lo[a] as f64 || ray.o[a] > hi[a] as f64) {
                out.t1 = f64::NEG_INFINITY;
                return out;
            }
        }
        let (t_in, t_out) = ray.box_interval(lo, hi);
        if t_in > t_out {
            out.t1 = f64::NEG_INFINITY;
            return out;
        }
        if seg.on_surface.is_none() {
            out.t0 = seg.t0.max(t_in);
        }
        out.t1 = seg.t1.min(t_out);
        out
    }

    /// log2 of the node side in cells.
    #[inline(always)]
    pub fn shift(&self) -> u32 {
        self.shift
    }

    /// Index of the node holding cell `c` (inside the grid) in the octants' maps.
    #[inline(always)]
    pub fn node_index(&self, c: [usize; 3]) -> usize {
        let s = self.shift;
        (c[0] >> s) + self.dims[0] * ((c[1] >> s) + self.dims[1] * (c[2] >> s))
    }

    /// Whether the node holding cell `c` (inside the grid) is active.
    #[inline]
    pub fn is_active(&self, c: [usize; 3]) -> bool {
        let i = self.node_index(c);
        self.masks.active[i >> 6] >> (i & 63) & 1 == 1
    }

    /// The octant of `ray`'s direction: bit `a` set where `d_a < 0` (a zero component
    /// takes `+1`).
    #[inline(always)]
    pub fn octant_of(ray: &IndexRay) -> usize {
        (ray.d[0] < 0.0) as usize
            | ((ray.d[1] < 0.0) as usize) << 1
            | ((ray.d[2] < 0.0) as usize) << 2
    }

    /// `min(F_s, 15)` of `ray`'s octant (module docs), packed two nodes a byte; read node
    /// [`LeapMap::node_index`]'s with [`LeapMap::step`]: 0 at the active nodes, else the
    /// side in nodes of a forward cube proven empty.
    #[inline]
    pub fn forward(&self, ray: &IndexRay) -> &[u8] {
        self.octant(LeapMap::octant_of(ray))
    }

    /// Node `i`'s value in a packed octant map ([`LeapMap::forward`]): the low nibble of
    /// byte `i / 2` for even `i`, the high one for odd.
    #[inline(always)]
    pub fn step(packed: &[u8], i: usize) -> u8 {
        (packed[i >> 1] >> ((i & 1) << 2)) & 0x0f
    }

    /// `min(F_s, 15)` of octant `o` (bit `a` set where `s_a = -1`), packed as in
    /// [`LeapMap::forward`], built on the first call.
    ///
    /// Built without holding a lock (two threads that both find it missing both build it;
    /// the bytes are the same, the first stored is kept): a build may run on the thread
    /// pool, and a pool thread waiting inside it could otherwise take up another ray of
    /// the same octant and wait on itself.
    pub fn octant(&self, o: usize) -> &[u8] {
        let cell = &self.octants[o & 7];
        if let Some(oct) = cell.get() {
            return &oct.dist;
        }
        let built = self.build_octant(o & 7);
        &cell.get_or_init(|| built).dist
    }

    /// Builds the maps of the octants in the bit set `octants` not built yet, side by side
    /// on the thread pool (each build is itself parallel over a plane's rows only in part:
    /// two octants at once keep both cores busy). The same bytes [`LeapMap::octant`] would
    /// build on first use: a frame calls this before its rays ([`crate::render`]), so that
    /// the work is done in parallel and timed as the view's per-threshold work.
    pub fn prepare_octants(&self, octants: u8) {
        let todo: Vec<usize> = (0..8)
            .filter(|&o| octants >> o & 1 == 1 && self.octants[o].get().is_none())
            .collect();
        todo.par_iter().for_each(|&o| {
            self.octant(o);
        });
    }

    /// [`chessboard::forward_transform`] of the active bits for octant `o`, capped at
    /// [`OCTANT_CAP`] and packed two nodes a byte.
    fn build_octant(&self, o: usize) -> Octant {
        let start = Instant::now();
        let plane = self.dims[0] * self.dims[1];
        let n = plane * self.dims[2];
        let active = &self.masks.active;
        let parallel = n >= chessboard::PARALLEL_POINTS;
        let mut full = vec![0u8; n];
        chessboard::forward_transform(
            &mut full,
            self.dims,
            [o & 1 != 0, o & 2 != 0, o & 4 != 0],
            |z, out| expand_bits(active, z * plane, out),
            parallel,
            OCTANT_CAP,
        );
        let mut dist = vec![0u8; n.div_ceil(2)];
        let pack = |(d, f): (&mut [u8], &[u8])| {
            // Whole pairs by `chunks_exact` (a loop LLVM vectorises), then an odd last node.
            let pairs = f.chunks_exact(2);
            if let ([.., last], [odd]) = (&mut *d, pairs.remainder()) {
                *last = *odd;
            }
            for (b, pair) in d.iter_mut().zip(pairs) {
                *b = pair[0] | pair[1] << 4;
            }
        };
        if parallel {
            dist.par_chunks_mut(1 << 14)
                .zip(full.par_chunks(1 << 15))
                .for_each(pack);
        } else {
            pack((&mut dist, &full));
        }
        Octant {
            dist,
            build_seconds: start.elapsed().as_secs_f64(),
        }
    }

    /// Octants whose map has been built, and the seconds their builds took (summed).
    pub fn octant_build_seconds(&self) -> (usize, f64) {
        self.octants
            .iter()
            .filter_map(OnceLock::get)
            .fold((0, 0.0), |(k, t), o| (k + 1, t + o.build_seconds))
    }

    /// Bytes one octant's map takes once built (a nibble per node).
    pub fn octant_bytes(&self) -> usize {
        (self.dims[0] * self.dims[1] * self.dims[2]).div_ceil(2)
    }

    /// The cells of the active node holding cell `c` whose corner range holds a value of
    /// the set, as bits `x + 4 y + 16 z` of the node's local cell coordinates (a cell
    /// outside the grid is never set). Computed from the samples on the first call for
    /// the node and kept (any thread may compute it; all compute the same bits).
    ///
    /// A clear bit is exactly the tracker's own rejection of that cell (the same corner
    /// values, the same range test), so skipping the cell without reading it changes
    /// nothing but the work.
    #[inline]
    pub fn cell_mask<T: Voxel>(&self, field: &Field<'_, T>, c: [usize; 3]) -> u64 {
        let s = self.shift;
        let node = (c[0] >> s) + self.dims[0] * ((c[1] >> s) + self.dims[1] * (c[2] >> s));
        let slot = &self.masks.masks[self.masks.slot(node)];
        let m = slot.load(Ordering::Relaxed);
        if m != UNKNOWN {
            return m;
        }
        let m = self.compute_mask(field, [c[0] >> s << s, c[1] >> s << s, c[2] >> s << s]);
        slot.store(m, Ordering::Relaxed);
        m
    }

    /// The mask of the node whose first cell is `lo`: bit `x + 4 y + 16 z` set where the
    /// corner range of that cell holds a value of the set. Kept out of the walk's loop
    /// (a node's first visit in a frame pays it, every later one reads the stored bits).
    ///
    /// One value `t` (the slider's case): [`LeapMap::mask_one`]; several:
    /// [`LeapMap::mask_separable`]. An active node whose outward-rounded range holds a
    /// value no cell's corner range holds has no bit set; that mask is stored as "cell 0
    /// may hold it" (the exact solve then rejects it), keeping 0 free to mean "not
    /// computed yet".
    #[cold]
    #[inline(never)]
    fn compute_mask<T: Voxel>(&self, field: &Field<'_, T>, lo: [usize; 3]) -> u64 {
        let m = match self.isos.values() {
            &[t] => mask_one(field, lo, self.cell_dims, t),
            _ => self.mask_separable(field, lo),
        };
        if m == UNKNOWN { 1 } else { m }
    }

    /// [`LeapMap::compute_mask`] for any set, before the mapping of 0 to 1.
    ///
    /// The corner ranges of the node's (up to) 4^3 cells are formed separably from its
    /// (up to) 5^3 samples: the min and max of each pair along x, then of those pairs along
    /// y, then along z — 125 reads and about 250 min/max pairs in place of 64 x 8 reads and
    /// 64 x 7 pairs. It is exact: a min or max of a set of numbers (never NaN here) is one
    /// of its elements whatever the grouping (only which of +0 and -0 is kept can depend on
    /// the order, and the range test compares, where they are equal), so every cell's
    /// `(lo, hi)` is that of [`corner_range`] and so is its bit (tested against
    /// [`LeapMap::compute_mask_direct`], the cell-by-cell form).
    fn mask_separable<T: Voxel>(&self, field: &Field<'_, T>, lo: [usize; 3]) -> u64 {
        let cd = self.cell_dims;
        // Cells of this node per axis (the grid may end inside it).
        let n = [0, 1, 2].map(|a| (cd[a] as usize - lo[a]).min(4));
        // Samples x + 5 y + 25 z of the node's lattice block.
        let mut v = [0.0f64; 125];
        for z in 0..=n[2] {
            for y in 0..=n[1] {
                let row = &field.row(lo[1] + y, lo[2] + z)[lo[0]..=lo[0] + n[0]];
                for (x, s) in row.iter().enumerate() {
                    v[x + 5 * y + 25 * z] = s.to_f64();
                }
            }
        }
        // As `corner_range` compares (one `minsd`/`maxsd` each; no NaN to care for).
        let min2 = |a: f64, b: f64| if b < a { b } else { a };
        let max2 = |a: f64, b: f64| if b > a { b } else { a };
        let (mut mn, mut mx) = ([0.0f64; 125], [0.0f64; 125]);
        // Along x: pairs (x, x + 1), stored at x.
        for z in 0..=n[2] {
            for y in 0..=n[1] {
                for x in 0..n[0] {
                    let i = x + 5 * y + 25 * z;
                    mn[i] = min2(v[i], v[i + 1]);
                    mx[i] = max2(v[i], v[i + 1]);
                }
            }
        }
        // Along y, in place: entry (x, y, z) then covers the cells' 4 corners at that z.
        for z in 0..=n[2] {
            for y in 0..n[1] {
                for x in 0..n[0] {
                    let i = x + 5 * y + 25 * z;
                    mn[i] = min2(mn[i], mn[i + 5]);
                    mx[i] = max2(mx[i], mx[i + 5]);
                }
            }
        }
        // Along z, in place: entry (x, y, z) then covers cell (x, y, z)'s 8 corners.
        for z in 0..n[2] {
            for y in 0..n[1] {
                for x in 0..n[0] {
                    let i = x + 5 * y + 25 * z;
                    mn[i] = min2(mn[i], mn[i + 25]);
                    mx[i] = max2(mx[i], mx[i + 25]);
                }
            }
        }
        let mut m = 0u64;
        for z in 0..n[2] {
            for y in 0..n[1] {
                for x in 0..n[0] {
                    let i = x + 5 * y + 25 * z;
                    if self.isos.any_in(mn[i], mx[i]) {
                        m |= 1 << (x + 4 * y + 16 * z);
                    }
                }
            }
        }
        m
    }

    /// [`LeapMap::compute_mask`] cell by cell, through [`corner_range`] (the oracle it is
    /// tested against).
    #[cfg(test)]
    fn compute_mask_direct<T: Voxel>(&self, field: &Field<'_, T>, lo: [usize; 3]) -> u64 {
        let cd = self.cell_dims;
        let mut m = 0u64;
        for z in lo[2]..(lo[2] + 4).min(cd[2] as usize) {
            for y in lo[1]..(lo[1] + 4).min(cd[1] as usize) {
                for x in lo[0]..(lo[0] + 4).min(cd[0] as usize) {
                    let (a, b) = corner_range(&field.corners([x, y, z]));
                    if self.isos.any_in(a, b) {
                        m |= 1 << ((x - lo[0]) + 4 * (y - lo[1]) + 16 * (z - lo[2]));
                    }
                }
            }
        }
        if m == UNKNOWN { 1 } else { m }
    }

    /// Bytes held now: the cell masks and active bits, and the octants built so far (so
    /// a map grows by [`LeapMap::octant_bytes`] with each octant its rays first need).
    pub fn memory_bytes(&self) -> usize {
        let octants = self.octants.iter().filter_map(OnceLock::get);
        self.masks.memory_bytes() + octants.map(|o| o.dist.len()).sum::<usize>()
    }
}

/// The cell mask of the node whose first cell is `lo` for the one value `t`, bit
/// `x + 4 y + 16 z` set where the cell's corner range `[lo, hi]` holds `t`, from two bits
/// per sample in place of a range per cell.
///
/// The samples are finite (`Scene::new` refuses others), so `lo <= t` exactly when not
/// every corner is `> t`, and `t <= hi` exactly when not every corner is `< t`: the cell's
/// bit is `!(all 8 corners below t) & !(all 8 above t)`, which is [`IsoSet::any_in`]'s
/// `lo <= t && t <= hi` for a one-value set (the same comparisons, so also at ties and for
/// either zero). Per row `(y, z)` of the node's (up to) 5 x 5 x 5 samples, `below` and
/// `above` hold bit `x` for sample `x`; a cell row's "all below" is the AND of its four
/// sample rows `(y..=y+1, z..=z+1)` with itself shifted by one (samples `x` and `x + 1`),
/// four cells at a time. 125 reads and compares and 16 x 8 word operations in place of
/// the separable form's 250 min/max pairs and 64 range tests (tested against both
/// [`LeapMap::mask_separable`] and [`LeapMap::compute_mask_direct`]).
#[inline]
fn mask_one<T: Voxel>(field: &Field<'_, T>, lo: [usize; 3], cell_dims: [i64; 3], t: f64) -> u64 {
    // Cells of this node per axis (the grid may end inside it).
    let n = [0, 1, 2].map(|a| (cell_dims[a] as usize - lo[a]).min(4));
    let bits = |row: &[T]| {
        row.iter().enumerate().fold((0u32, 0u32), |(b, a), (x, s)| {
            let v = s.to_f64();
            (b | (((v < t) as u32) << x), a | (((v > t) as u32) << x))
        })
    };
    // Sample rows y + 5 z; rows past the grid's end stay 0 and are never read below.
    let (mut below, mut above) = ([0u32; 25], [0u32; 25]);
    for z in 0..=n[2] {
        for y in 0..=n[1] {
            let row = field.row(lo[1] + y, lo[2] + z);
            // A whole node's 5 samples as a constant-length slice (unrolled), else the
            // grid's last ones.
            let (b, a) = if n[0] == 4 {
                bits(&row[lo[0]..lo[0] + 5])
            } else {
                bits(&row[lo[0]..=lo[0] + n[0]])
            };
            below[y + 5 * z] = b;
            above[y + 5 * z] = a;
        }
    }
    let xs = (1u32 << n[0]) - 1;
    let mut m = 0u64;
    for z in 0..n[2] {
        for y in 0..n[1] {
            let i = y + 5 * z;
            let b = below[i] & below[i + 1] & below[i + 5] & below[i + 6];
            let a = above[i] & above[i + 1] & above[i + 5] & above[i + 6];
            let cells = !((b & (b >> 1)) | (a & (a >> 1))) & xs;
            m |= u64::from(cells) << (4 * y + 16 * z);
        }
    }
    m
}

/// Bit `i` set where byte `i` of `c` (at most 64 bytes) is 0, eight bytes at a time: in
/// each byte, `(b & 0x7f) + 0x7f` has its high bit set when the low seven bits are not
/// all 0 (no carry leaves the byte), so `!(that | b | 0x7f)` keeps exactly the high bits
/// of the zero bytes; the multiply moves bit `8 j + 7` (shifted down to `8 j`) to bit
/// `56 + j` (the magic has bits `56 - 7 j`; no two products share a bit, so no carries).
/// Whole words of eight bytes are read as they lie (no copy), a shorter tail padded with
/// nonzero bytes.
#[inline]
fn zero_bits(c: &[u8]) -> u64 {
    const LOW7: u64 = 0x7f7f_7f7f_7f7f_7f7f;
    let bits = |x: u64| {
        let y = !(((x & LOW7).wrapping_add(LOW7)) | x | LOW7);
        (y >> 7).wrapping_mul(0x0102_0408_1020_4080) >> 56
    };
    let words = c.chunks_exact(8);
    let tail = words.remainder();
    let mut m = 0u64;
    let mut k = 0;
    for w in words {
        m |= bits(u64::from_le_bytes(w.try_into().unwrap_or([0xff; 8]))) << (8 * k);
        k += 1;
    }
    if !tail.is_empty() {
        let mut b = [0xffu8; 8];
        b[..tail.len()].copy_from_slice(tail);
        m |= bits(u64::from_le_bytes(b)) << (8 * k);
    }
    m
}

/// The largest forward distance an octant's map stores (a nibble per node). A leap over
/// `min(F_s, 15)` nodes a side leaves a part of the forward box proven empty that holds
/// the walker's cell, so it is as exact as the whole box; it is shorter only where
/// `F_s > 15` (60 cells a side ahead of the ray).
pub const OCTANT_CAP: u8 = 15;

/// `out[j] = 0` where bit `base + j` of `bits` is set, [`CAP`] where it is clear: eight
/// bytes at a time from a table of the 256 byte patterns (an unaligned head and tail bit
/// by bit).
fn expand_bits(bits: &[u64], base: usize, out: &mut [u8]) {
    const TABLE: [u64; 256] = {
        let mut t = [0u64; 256];
        let mut b = 0;
        while b < 256 {
            let mut k = 0;
            while k < 8 {
                if b >> k & 1 == 0 {
                    t[b] |= 0xff << (8 * k);
                }
                k += 1;
            }
            b += 1;
        }
        t
    };
    let bit = |i: usize| bits[i >> 6] >> (i & 63) & 1 == 1;
    let len = out.len();
    let head = ((8 - base % 8) % 8).min(len);
    let (h, rest) = out.split_at_mut(head);
    for (j, v) in h.iter_mut().enumerate() {
        *v = if bit(base + j) { 0 } else { CAP };
    }
    let start = base + head;
    let mut chunks = rest.chunks_exact_mut(8);
    for (k, c) in (&mut chunks).enumerate() {
        let i = start + 8 * k;
        let byte = (bits[i >> 6] >> (i & 63)) & 0xff;
        c.copy_from_slice(&TABLE[byte as usize].to_le_bytes());
    }
    let tail = chunks.into_remainder();
    let t0 = base + len - tail.len();
    for (j, v) in tail.iter_mut().enumerate() {
        *v = if bit(t0 + j) { 0 } else { CAP };
    }
}

/// "Not computed yet" in [`CellMasks`].
const UNKNOWN: u64 = 0;

/// One 64-bit cell mask per active node, addressed by the node's rank among the active
/// nodes (a bit per node, and the count of active nodes before every 64): 8 bytes per
/// active node plus 3/16 byte per node, in place of 8 bytes per node.
#[derive(Debug)]
struct CellMasks {
    active: Vec<u64>,
    ranks: Vec<u32>,
    masks: Vec<AtomicU64>,
}

impl CellMasks {
    /// `dist` before the transform: 0 at the active nodes.
    fn new(dist: &[u8]) -> CellMasks {
        let mut active = vec![0u64; dist.len().div_ceil(64)];
        for (i, &d) in dist.iter().enumerate() {
            if d == 0 {
                active[i >> 6] |= 1 << (i & 63);
            }
        }
        CellMasks::with_bits(active)
    }

    /// The same from the finished map (0 exactly at the active nodes), the bits in
    /// parallel.
    fn from_zeros(dist: &[u8], parallel: bool) -> CellMasks {
        let mut active = vec![0u64; dist.len().div_ceil(64)];
        let bits = |(words, d): (&mut [u64], &[u8])| {
            for (w, c) in words.iter_mut().zip(d.chunks(64)) {
                *w = zero_bits(c);
            }
        };
        if !parallel {
            bits((&mut active, dist));
        } else {
            active
                .par_chunks_mut(1024)
                .zip(dist.par_chunks(64 * 1024))
                .for_each(bits);
        }
        CellMasks::with_bits(active)
    }

    fn with_bits(active: Vec<u64>) -> CellMasks {
        let mut ranks = Vec::with_capacity(active.len());
        let mut n = 0u32;
        for w in &active {
            ranks.push(n);
            n += w.count_ones();
        }
        CellMasks {
            active,
            ranks,
            // A zeroed allocation turned into atomics in place (same size and alignment:
            // the standard library's in-place collect), not one constructor call each.
            masks: vec![UNKNOWN; n as usize]
                .into_iter()
                .map(AtomicU64::new)
                .collect(),
        }
    }

    /// Index of active node `node`'s mask.
    #[inline(always)]
    fn slot(&self, node: usize) -> usize {
        let (w, b) = (node >> 6, node & 63);
        debug_assert!(self.active[w] >> b & 1 == 1, "node {node} is not active");
        self.ranks[w] as usize + (self.active[w] & ((1u64 << b) - 1)).count_ones() as usize
    }

    fn memory_bytes(&self) -> usize {
        8 * self.active.len() + 4 * self.ranks.len() + 8 * self.masks.len()
    }
}

impl Clone for CellMasks {
    fn clone(&self) -> CellMasks {
        CellMasks {
            active: self.active.clone(),
            ranks: self.ranks.clone(),
            masks: self
                .masks
                .iter()
                .map(|m| AtomicU64::new(m.load(Ordering::Relaxed)))
                .collect(),
        }
    }
}

/// The cell box `[lo, hi)` of the nodes with distance 0, grown by one cell on every side
/// and clipped to the grid.
fn padded_active_box(
    dist: &[u8],
    dims: [usize; 3],
    shift: u32,
    cell_dims: [usize; 3],
) -> Option<([i64; 3], [i64; 3])> {
    let mut lo = [usize::MAX; 3];
    let mut hi = [0usize; 3];
    let mut any = false;
    for (i, &d) in dist.iter().enumerate() {
        if d == 0 {
            let n = [
                i % dims[0],
                (i / dims[0]) % dims[1],
                i / (dims[0] * dims[1]),
            ];
            for a in 0..3 {
                lo[a] = lo[a].min(n[a]);
                hi[a] = hi[a].max(n[a] + 1);
            }
            any = true;
        }
    }
    any.then(|| {
        let mut l = [0i64; 3];
        let mut h = [0i64; 3];
        for a in 0..3 {
            l[a] = ((lo[a] << shift) as i64 - 1).max(0);
            h[a] = (((hi[a] << shift) + 1).min(cell_dims[a])) as i64;
        }
        (l, h)
    })
}

/// The cells of the nodes `b` grown by one cell on every side, clipped to the grid (what
/// [`LeapMap::clip`] needs; see there).
fn padded_cells(b: ActiveBox, shift: u32, cell_dims: [usize; 3]) -> ([i64; 3], [i64; 3]) {
    let mut l = [0i64; 3];
    let mut h = [0i64; 3];
    for a in 0..3 {
        l[a] = ((b.lo[a] << shift) as i64 - 1).max(0);
        h[a] = (((b.hi[a] << shift) + 1).min(cell_dims[a])) as i64;
    }
    (l, h)
}

/// Octants the cache reserves room for in its newest map: a view's rays take 1-2 (2 in
/// every view of the bench's orbit), an orbit camera outside the volume at most 4.
pub const RESERVED_OCTANTS: usize = 2;

/// The leap maps of the iso-sets used last, kept by a scene so that returning to a
/// threshold (a slider dragged back, the next frame of an orbit) rebuilds nothing. The
/// bytes held are bounded: at most `budget_bytes` of maps (but always the newest one),
/// dropping the least recently used first.
#[derive(Debug)]
pub struct LeapCache {
    maps: Mutex<Vec<Arc<LeapMap>>>,
    budget_bytes: usize,
}

impl LeapCache {
    /// A cache holding at most `budget_bytes` of maps (and never fewer than one map).
    pub fn new(budget_bytes: usize) -> LeapCache {
        LeapCache {
            maps: Mutex::new(Vec::new()),
            budget_bytes,
        }
    }

    /// The map of `isos`: the cached one, or one built now (and cached).
    ///
    /// A map grows after it is cached (each octant its rays first need), so the budget is
    /// enforced on every call, hit or miss, with the newest map counted at no less than
    /// [`RESERVED_OCTANTS`] octants ([`LeapCache::counted`]): the older maps are dropped
    /// before the frame that builds the newest one's octants, not after it. Only a view
    /// needing more octants than that can take the cache past its budget, by the extra
    /// octants of the newest map, until the next call.
    pub fn get_or_build(&self, hierarchy: &Hierarchy, isos: &IsoSet) -> Arc<LeapMap> {
        {
            let mut maps = self.lock();
            if let Some(i) = maps.iter().position(|m| &m.isos == isos) {
                let m = maps.remove(i);
                maps.push(m.clone());
                self.trim(&mut maps);
                return m;
            }
        }
        // Built without the lock: another thread may build the same map meanwhile, which
        // costs time but not correctness (both are equal).
        let map = Arc::new(LeapMap::build(hierarchy, isos.clone()));
        let mut maps = self.lock();
        if !maps.iter().any(|m| &m.isos == isos) {
            maps.push(map.clone());
        }
        self.trim(&mut maps);
        map
    }

    /// Drops the least recently used maps while the bytes counted exceed the budget
    /// (never the newest).
    fn trim(&self, maps: &mut Vec<Arc<LeapMap>>) {
        while maps.len() > 1 && LeapCache::counted(maps) > self.budget_bytes {
            maps.remove(0);
        }
    }

    /// The bytes the budget counts: every map as held now, the newest (last) at least as
    /// it will be with [`RESERVED_OCTANTS`] octants built.
    fn counted(maps: &[Arc<LeapMap>]) -> usize {
        let n = maps.len();
        maps.iter()
            .enumerate()
            .map(|(i, m)| {
                let now = m.memory_bytes();
                if i + 1 == n {
                    now.max(m.masks.memory_bytes() + RESERVED_OCTANTS * m.octant_bytes())
                } else {
                    now
                }
            })
            .sum()
    }

    /// The bytes the budget counts now: [`LeapCache::usage`]'s, with the newest map's
    /// reserved octants (what its frames will hold once they have built them).
    pub fn counted_bytes(&self) -> usize {
        LeapCache::counted(&self.lock())
    }

    /// Maps held now, and their bytes.
    pub fn usage(&self) -> (usize, usize) {
        let maps = self.lock();
        (maps.len(), maps.iter().map(|m| m.memory_bytes()).sum())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<Arc<LeapMap>>> {
        // A panic while holding the lock leaves the list valid (pushes and removes only).
        self.maps.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// Test volumes shared by the range-test proptests of this file and of `crate::cull`.
#[cfg(test)]
pub(crate) mod fixtures {
    use crate::crossing::IsoSet;
    use proptest::sample::Index;

    /// Samples of a `dims` grid rising in z with noise (so that some thresholds leave
    /// whole regions inactive), scaled and shifted into the range of sample type `dtype`
    /// (0-4; negative for the signed ones), and the thresholds `picks` chooses: sample
    /// values (the ranges' ends themselves) and values between them.
    pub(crate) fn rising_noise(
        dims: [usize; 3],
        seed: u64,
        dtype: usize,
        picks: &[(Index, f64)],
    ) -> (Vec<f64>, IsoSet) {
        let mut r = seed | 1;
        let n = dims[0] * dims[1] * dims[2];
        let (scale, shift) = [
            (1.0, 0.0),
            (1.0, -100.0),
            (400.0, 7.0),
            (300.0, -20000.0),
            (0.37, -3.1),
        ][dtype];
        let vals: Vec<f64> = (0..n)
            .map(|i| {
                r ^= r << 13;
                r ^= r >> 7;
                r ^= r << 17;
                (((i / (dims[0] * dims[1])) as u64 * 3 + r % 8) as f64) * scale + shift
            })
            .collect();
        let mut isos: Vec<f64> = picks
            .iter()
            .map(|(ix, frac)| {
                let v = vals[ix.index(n)];
                if *frac > 0.3 { v } else { v + frac * scale }
            })
            .collect();
        isos.sort_by(f64::total_cmp);
        isos.dedup();
        (vals, IsoSet::new(&isos).unwrap())
    }
}

#[cfg(test)]
mod tests {
    use super::super::chessboard::tests::{forward_brute_force, occupancy};
    use super::super::distance::chessboard_transform;
    use super::*;
    use crate::field::Field;
    use crate::volume::{Grid, Volume, Voxel};

    use proptest::prelude::*;

    /// A packed octant map's values, one per node.
    fn unpack(packed: &[u8], n: usize) -> Vec<u8> {
        (0..n).map(|i| LeapMap::step(packed, i)).collect()
    }

    /// The old build's input: 0 at the active nodes, CAP elsewhere.
    fn old_input(occ: &[bool]) -> Vec<u8> {
        occ.iter().map(|&o| if o { 0 } else { CAP }).collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// The active bits from the finished map, on one thread and in parallel, are the
        /// active nodes' (any grid, empty and full ones included).
        #[test]
        fn active_bits_come_from_the_finished_map((dims, occ) in occupancy()) {
            let mut d = old_input(&occ);
            chessboard_transform(&mut d, dims);
            let want = CellMasks::new(&old_input(&occ)).active;
            prop_assert_eq!(&CellMasks::from_zeros(&d, true).active, &want);
            prop_assert_eq!(&CellMasks::from_zeros(&d, false).active, &want);
        }

        /// The build equals the reference build bit for bit: distances, the padded active
        /// box, the active bits and ranks of the masks; and the hierarchy's run test
        /// (`Level::holds_any`, its integer form for the integer codes) is `any_in` on
        /// every node of every level. Every sample type the hierarchy codes differently.
        #[test]
        fn build_equals_the_reference(
            dims in [2usize..=40, 2usize..=40, 2usize..=40],
            seed in any::<u64>(),
            dtype in 0usize..5,
            picks in prop::collection::vec((any::<prop::sample::Index>(), -1.0f64..1.0), 1..4),
        ) {
            let (vals, set) = fixtures::rising_noise(dims, seed, dtype, &picks);
            let grid = Grid::new(dims, [1.0; 3], [0.0; 3]).unwrap();
            fn check<T: Voxel>(grid: Grid, vals: &[f64], set: &IsoSet) -> Result<(), TestCaseError> {
                let data: Vec<T> = vals.iter().map(|&v| T::from_f64(v)).collect();
                let v = Volume::new(grid, data).unwrap();
                let h = Hierarchy::build(&Field::new(&v));
                for level in &h.levels {
                    // Garbage first: every byte must be written.
                    let mut got = vec![7u8; level.len()];
                    level.holds_any(set, 0, &mut got);
                    for (i, &g) in got.iter().enumerate() {
                        let (lo, hi) = level.range(i);
                        let want = if set.any_in(lo, hi) { 0 } else { CAP };
                        prop_assert_eq!(g, want, "node {} range {:?}", i, (lo, hi));
                    }
                }
                let a = LeapMap::build(&h, set.clone());
                let b = LeapMap::build_reference(&h, set.clone());
                prop_assert_eq!(a.active_box, b.active_box);
                prop_assert_eq!(&a.masks.active, &b.masks.active);
                prop_assert_eq!(&a.masks.ranks, &b.masks.ranks);
                prop_assert_eq!(a.masks.masks.len(), b.masks.masks.len());
                prop_assert_eq!(a.memory_bytes(), b.memory_bytes());
                // Every octant's map is the forward distance of the finest level's active
                // nodes by its definition (capped), and the map grows by a nibble per node each.
                let level = &h.levels[0];
                let occ: Vec<bool> = (0..level.len())
                    .map(|i| {
                        let (lo, hi) = level.range(i);
                        set.any_in(lo, hi)
                    })
                    .collect();
                let bare = a.memory_bytes();
                for o in 0..8 {
                    let neg = [o & 1 != 0, o & 2 != 0, o & 4 != 0];
                    let want: Vec<u8> = forward_brute_force(&occ, level.dims, neg)
                        .iter()
                        .map(|&v| v.min(OCTANT_CAP))
                        .collect();
                    prop_assert_eq!(unpack(a.octant(o), occ.len()), want);
                    prop_assert_eq!(a.memory_bytes(), bare + (o + 1) * a.octant_bytes());
                }
                prop_assert_eq!(a.octant_build_seconds().0, 8);
                Ok(())
            }
            match dtype {
                0 => check::<u8>(grid, &vals, &set)?,
                1 => check::<i8>(grid, &vals, &set)?,
                2 => check::<u16>(grid, &vals, &set)?,
                3 => check::<i16>(grid, &vals, &set)?,
                _ => check::<f32>(grid, &vals, &set)?,
            }
        }
    }

    proptest! {
        /// The table expansion of the active bits against the bit-by-bit one, at every
        /// alignment and length.
        #[test]
        fn expand_bits_is_bit_by_bit(
            bits in prop::collection::vec(any::<u64>(), 1..5),
            base in 0usize..64,
            len in 0usize..190,
        ) {
            let len = len.min(64 * bits.len() - base);
            let mut out = vec![7u8; len];
            expand_bits(&bits, base, &mut out);
            for (j, &v) in out.iter().enumerate() {
                let i = base + j;
                prop_assert_eq!(v, if bits[i >> 6] >> (i & 63) & 1 == 1 { 0 } else { CAP });
            }
        }

        /// The bit trick against the obvious loop.
        #[test]
        fn zero_bits_marks_the_zero_bytes(
            c in prop::collection::vec(prop_oneof![Just(0u8), any::<u8>()], 0..=64),
        ) {
            let want = c.iter().enumerate().fold(0u64, |m, (i, &v)| m | ((v == 0) as u64) << i);
            prop_assert_eq!(zero_bits(&c), want);
        }
    }

    /// The map against its definition, recomputed by brute force from the node ranges.
    #[test]
    fn distances_match_the_definition() {
        let dims = [23usize, 17, 14];
        let n = dims[0] * dims[1] * dims[2];
        let data: Vec<f32> = (0..n)
            .map(|i| {
                let (x, y, z) = (
                    i % dims[0],
                    (i / dims[0]) % dims[1],
                    i / (dims[0] * dims[1]),
                );
                ((x * 7 + y * 3) % 11) as f32 + if z > 9 { 40.0 } else { 0.0 }
            })
            .collect();
        let v = Volume::new(Grid::new(dims, [1.0; 3], [0.0; 3]).unwrap(), data).unwrap();
        let field = Field::new(&v);
        let h = Hierarchy::build(&field);
        for iso in [-1.0, 3.5, 10.0, 44.0, 45.5, 60.0] {
            let map = LeapMap::build(&h, IsoSet::one(iso));
            let level = &h.levels[0];
            let nd = level.dims;
            let active: Vec<[usize; 3]> = (0..level.len())
                .filter(|&i| {
                    let (lo, hi) = level.range(i);
                    lo <= iso && iso <= hi
                })
                .map(|i| [i % nd[0], (i / nd[0]) % nd[1], i / (nd[0] * nd[1])])
                .collect();
            for z in 0..nd[2] {
                for y in 0..nd[1] {
                    for x in 0..nd[0] {
                        let want = active
                            .iter()
                            .map(|a| a[0].abs_diff(x).max(a[1].abs_diff(y)).max(a[2].abs_diff(z)))
                            .min()
                            .unwrap_or(255)
                            .min(255);
                        let cell = [x << 2, y << 2, z << 2];
                        assert_eq!(map.is_active(cell), want == 0, "iso {iso} node {x},{y},{z}");
                        // Each octant's forward distance, by its definition (the nearest
                        // active node of the forward orthant), never below the centred one.
                        for o in 0..8 {
                            let s = [o & 1, o & 2, o & 4].map(|b| if b != 0 { -1i64 } else { 1 });
                            let m = [x as i64, y as i64, z as i64];
                            let fwd = active
                                .iter()
                                .filter_map(|a| {
                                    let u = [0, 1, 2].map(|k| s[k] * (a[k] as i64 - m[k]));
                                    u.iter().all(|&v| v >= 0).then(|| u[0].max(u[1]).max(u[2]))
                                })
                                .min()
                                .unwrap_or(255)
                                .min(OCTANT_CAP as i64);
                            let got = LeapMap::step(map.octant(o), map.node_index(cell));
                            assert_eq!(got as i64, fwd, "iso {iso} octant {o} node {x},{y},{z}");
                            assert!(got as usize >= want.min(15), "iso {iso} octant {o}: F < D");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn cache_reuses_maps_and_bounds_its_bytes() {
        let v = Volume::new(
            Grid::new([33, 33, 33], [1.0; 3], [0.0; 3]).unwrap(),
            (0..33u32 * 33 * 33).map(|i| (i % 200) as u8).collect(),
        )
        .unwrap();
        let h = Hierarchy::build(&Field::new(&v));
        let size = |t: f64| LeapMap::build(&h, IsoSet::one(t)).memory_bytes();
        let (s10, s20, s30) = (size(10.0), size(20.0), size(30.0));
        let oct = LeapMap::build(&h, IsoSet::one(10.0)).octant_bytes();
        let reserve = RESERVED_OCTANTS * oct;
        // Room for the two newest maps (the newest with its reserved octants), not for
        // all three.
        let cache = LeapCache::new(s20 + s30 + reserve);
        assert!(s10 + s20 + s30 > s20 + s30 + reserve);
        let a = cache.get_or_build(&h, &IsoSet::one(10.0));
        let b = cache.get_or_build(&h, &IsoSet::one(10.0));
        assert!(Arc::ptr_eq(&a, &b));
        cache.get_or_build(&h, &IsoSet::one(20.0));
        cache.get_or_build(&h, &IsoSet::one(30.0));
        assert_eq!(cache.usage(), (2, s20 + s30));
        // 10 was the least recently used: dropped, so asking again builds a new map.
        let c = cache.get_or_build(&h, &IsoSet::one(10.0));
        assert!(!Arc::ptr_eq(&a, &c));
        // Octants built after caching count at the next call, a hit included: with the
        // newest map's octants built, the older map no longer fits and is dropped.
        let cache = LeapCache::new(s20 + s30 + reserve);
        cache.get_or_build(&h, &IsoSet::one(20.0));
        let m30 = cache.get_or_build(&h, &IsoSet::one(30.0));
        assert_eq!(cache.usage().0, 2);
        for o in 0..4 {
            m30.octant(o);
        }
        cache.get_or_build(&h, &IsoSet::one(30.0));
        assert_eq!(cache.usage(), (1, s30 + 4 * oct));
        // A budget below one map still keeps the newest.
        let tiny = LeapCache::new(0);
        tiny.get_or_build(&h, &IsoSet::one(10.0));
        assert_eq!(tiny.usage(), (1, s10));
    }

    /// Every active node's mask against the corner-range test of each of its cells.
    #[test]
    fn cell_masks_match_the_corner_ranges() {
        let dims = [19usize, 14, 11];
        let n = dims[0] * dims[1] * dims[2];
        let data: Vec<f32> = (0..n).map(|i| ((i * 7919) % 101) as f32 * 0.5).collect();
        let v = Volume::new(Grid::new(dims, [1.0; 3], [0.0; 3]).unwrap(), data).unwrap();
        let field = Field::new(&v);
        let h = Hierarchy::build(&field);
        let cd = field.cell_dims();
        for isos in [vec![3.25], vec![10.0, 40.0], vec![49.9]] {
            let set = IsoSet::new(&isos).unwrap();
            let map = LeapMap::build(&h, set.clone());
            let mut checked = 0;
            for z in 0..cd[2] {
                for y in 0..cd[1] {
                    for x in 0..cd[0] {
                        let c = [x, y, z];
                        if !map.is_active(c) {
                            continue;
                        }
                        let (lo, hi) = corner_range(&field.corners(c));
                        let bit = (x & 3) + 4 * (y & 3) + 16 * (z & 3);
                        let set_bit = map.cell_mask(&field, c) >> bit & 1 == 1;
                        assert_eq!(set_bit, set.any_in(lo, hi), "isos {isos:?} cell {c:?}");
                        checked += 1;
                    }
                }
            }
            assert!(checked > 0, "no active cell for {isos:?}");
        }
    }

    proptest! {
        /// The separable mask build equals the cell-by-cell one on random volumes of every
        /// size class (grids ending inside a node), signed zeros and ties included, for one
        /// and for several iso-values.
        #[test]
        fn separable_masks_equal_the_direct_ones(
            dims in (2usize..12, 2usize..12, 2usize..12),
            seed in any::<u64>(),
            isos in prop_oneof![
                (0i32..8).prop_map(|a| vec![f64::from(a) * 0.5]),
                (0i32..4, 4i32..8).prop_map(|(a, b)| vec![f64::from(a) * 0.5, f64::from(b) * 0.5]),
                Just(vec![0.0]),
            ],
        ) {
            let dims = [dims.0, dims.1, dims.2];
            let n = dims[0] * dims[1] * dims[2];
            let mut x = seed | 1;
            // Half-integers 0..4 and both zeros, so corner values tie with each other and
            // with the iso-values.
            let data: Vec<f32> = (0..n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    match x % 10 {
                        0 => -0.0,
                        k => (k % 8) as f32 * 0.5,
                    }
                })
                .collect();
            let v = Volume::new(Grid::new(dims, [1.0; 3], [0.0; 3]).unwrap(), data).unwrap();
            let field = Field::new(&v);
            let h = Hierarchy::build(&field);
            let map = LeapMap::build(&h, IsoSet::new(&isos).unwrap());
            let cd = field.cell_dims();
            for z in (0..cd[2]).step_by(4) {
                for y in (0..cd[1]).step_by(4) {
                    for x in (0..cd[0]).step_by(4) {
                        let lo = [x, y, z];
                        let direct = map.compute_mask_direct(&field, lo);
                        prop_assert_eq!(map.compute_mask(&field, lo), direct, "node at {:?}", lo);
                        // Both forms, whichever `compute_mask` chose (0 is stored as 1).
                        let sep = map.mask_separable(&field, lo);
                        prop_assert_eq!(if sep == 0 { 1 } else { sep }, direct, "node at {:?}", lo);
                        if let &[t] = map.isos.values() {
                            prop_assert_eq!(mask_one(&field, lo, map.cell_dims, t), sep, "node at {:?}", lo);
                        }
                    }
                }
            }
        }
    }

    /// Nothing active: no cell mask, every octant at the cap, and the map's bytes grow by
    /// an octant's only when a ray of that octant asks for it.
    #[test]
    fn octants_are_built_on_first_use() {
        let v = Volume::new(
            Grid::new([10, 9, 30], [1.0; 3], [0.0; 3]).unwrap(),
            vec![0u8; 10 * 9 * 30],
        )
        .unwrap();
        let h = Hierarchy::build(&Field::new(&v));
        let map = LeapMap::build(&h, IsoSet::one(100.0));
        assert!(!map.is_active([0, 0, 0]));
        let bare = map.memory_bytes();
        assert_eq!(map.octant_build_seconds().0, 0);
        let ray = IndexRay::new(
            v.grid(),
            &crate::ray::Ray::new([-1.0, 5.0, 3.0], [1.0, -0.5, 0.0]).unwrap(),
        )
        .unwrap();
        // x moves up, y down, z not at all (taken as +1): octant 0b010.
        assert_eq!(LeapMap::octant_of(&ray), 2);
        let n = 3 * 2 * 8;
        assert!(
            unpack(map.forward(&ray), n)
                .iter()
                .all(|&d| d == OCTANT_CAP)
        );
        assert_eq!(map.octant_bytes(), n / 2);
        assert_eq!(map.memory_bytes(), bare + map.octant_bytes());
        assert_eq!(map.octant_build_seconds().0, 1);
        // The same octant again: nothing new.
        map.octant(2);
        assert_eq!(map.memory_bytes(), bare + map.octant_bytes());
    }
}
