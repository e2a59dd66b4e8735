//! `distance`: distance coding (Zuiderveld, Koning & Viergever 1992; paper section 2.1.3,
//! NOTES.md section 8), rebuilt for every threshold.
//!
//! For threshold `T` a cell is *occupied* when its corner range contains `T` (the exact
//! cell test's own inclusive test; NOTES.md section 2). The distance map stores, for every
//! cell `c`, the Chebyshev (L-infinity, chessboard) distance in cells to the nearest
//! occupied cell,
//!
//! ```text
//! D(c) = min over occupied q of max(|c_x - q_x|, |c_y - q_y|, |c_z - q_z|)
//! ```
//!
//! capped at 255 and stored as a `u8` per cell (255 means "at least 255").
//!
//! Zuiderveld et al. store a pseudo-Euclidean (chamfer) distance and leap that far along
//! the ray. The Chebyshev distance is used here because its empty region is a box of whole
//! cells, which the integer walker can leave exactly (below), where a Euclidean ball would
//! be left by a point step rounded back to a cell. It never exceeds the Euclidean
//! distance, but leaving the box (rather than stepping `k` cells) recovers much of the
//! difference on oblique rays, which cross the box corner to corner.
//!
//! **Transform: an exact two-pass chamfer.** `D` is the length of the shortest path of
//! 26-neighbour moves (each move changes every coordinate by -1, 0 or +1, and `D` such
//! moves reach any cell at Chebyshev distance `D`). The classic two raster passes with
//! unit weights (Rosenfeld & Pfaltz 1966, in 3-D with the 26-neighbourhood; Borgefors
//! 1984) compute it exactly:
//!
//! ```text
//! forward  (z, y, x ascending):  D(c) = min(D(c), D(c - m) + 1)  for the 13 moves m > 0
//! backward (z, y, x descending): D(c) = min(D(c), D(c + m) + 1)  for the same 13 moves
//! ```
//!
//! where `m > 0` means lexicographically positive in `(z, y, x)`, so that `c - m` is
//! finished before `c`. Why two passes suffice: a shortest path from an occupied `q` to `c`
//! can use, per axis, moves of one sign only, and its moves may then be taken in any
//! order without leaving the box spanned by `q` and `c`; taking all lexicographically
//! positive moves first, the forward pass carries the distance along the first part and
//! the backward pass along the rest. Each update is a path length, so no value falls
//! below the true distance. With saturating `u8` arithmetic every value is
//! `min(D, 255)`, since `min` and `+1` are monotone.
//!
//! The backward pass is the forward pass on the reversed array (reversing the linear
//! index reverses x, y and z at once). Within the forward pass, the 9 neighbours in the
//! previous plane are one 3 x 3 min-filter of that plane, the 3 in the previous row one
//! 3-wide min of that row (both vectorisable), leaving a sequential scan along x for the
//! last neighbour. The passes run on one thread: every plane depends on the previous one.
//!
//! **The build uses the separable form of the same distance** ([`super::chessboard`], the
//! leap map's transform): the occupancy and the exact 2-D distance of every plane in
//! parallel, then one sweep each way over the planes. It gives the chamfer's map bit for
//! bit (tested against [`DistanceMap::build_reference`], which keeps the chamfer above);
//! the chamfer stays as that oracle.
//!
//! **Traversal.** At a cell with distance `k > 0` every cell within Chebyshev distance
//! `k - 1` is empty, so the cube of side `2k - 1` cells centred on the current cell (clipped
//! to the grid) holds no surface. The ray is still inside that cube (it holds the current
//! cell, and a box is convex), so it leaps to the cube's exit: the walker leaves the box
//! with [`crate::traversal::Walker::leave_box`], the rule that leaves a node (the exit axes step
//! past the box by integer arithmetic, the others follow the point, kept inside the box and
//! never behind the old cell), so no cell is skipped that the ray crosses outside the box.
//! At distance 0 the cell is solved exactly (NOTES.md section 6) and left if it holds no
//! hit. Every cell the ray crosses is therefore either proven empty or tested exactly,
//! which is why the hits equal `dda`'s.
//!
//! Field samples: one per distance-map look-up position (each leap or cell step starts at
//! a new position and reads the map there, the method's unit of work as in Zuiderveld et
//! al.); the corners of a distance-0 cell are read at that same position and are not
//! counted again, nor is the first look-up at the entry, where the entry sample was taken.

use rayon::prelude::*;

use super::chessboard;
use super::levoy::RowOccupancy;
use super::tracker::Tracker;
use super::{Walk, Walker};
use crate::crossing::{Flow, IsoSet, Segment, Sink};
use crate::field::Field;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

/// Largest stored distance.
pub const CAP: u8 = 255;

/// The per-threshold Chebyshev distance map, one byte per cell, x fastest.
#[derive(Clone, Debug)]
pub struct DistanceMap {
    pub isos: IsoSet,
    /// Cells per axis.
    pub dims: [usize; 3],
    dist: Vec<u8>,
}

impl DistanceMap {
    /// Builds the map of distances to the cells whose corner range contains a value of
    /// `isos`: the separable transform of [`super::chessboard`] (the leap map's), with the
    /// cells' occupancy, a plane at a time, as its input. Equal bit for bit to
    /// [`DistanceMap::build_reference`].
    pub fn build<T: Voxel>(field: &Field<'_, T>, isos: IsoSet) -> DistanceMap {
        let dims = field.cell_dims();
        // Every byte is written by the transform, so no fill pass.
        let mut dist = vec![0u8; dims[0] * dims[1] * dims[2]];
        let occupancy = |z: usize, p: &mut [u8]| {
            let mut occ = RowOccupancy::new(field.dims());
            for (y, row) in p.chunks_mut(dims[0]).enumerate() {
                occ.row(field, &isos, y, z);
                for (d, &o) in row.iter_mut().zip(&occ.occupied) {
                    *d = if o { 0 } else { CAP };
                }
            }
        };
        let parallel = dist.len() >= chessboard::PARALLEL_POINTS;
        chessboard::transform(&mut dist, dims, occupancy, parallel);
        DistanceMap { isos, dims, dist }
    }

    /// The build before the separable transform: the occupancy in parallel, then the
    /// sequential two-pass chamfer [`chessboard_transform`]. Kept as the oracle
    /// [`DistanceMap::build`] is tested against and for timing the two in one run
    /// (`examples/leap_build.rs`).
    #[doc(hidden)]
    pub fn build_reference<T: Voxel>(field: &Field<'_, T>, isos: IsoSet) -> DistanceMap {
        let dims = field.cell_dims();
        let plane = dims[0] * dims[1];
        let mut dist = vec![CAP; plane * dims[2]];
        // Occupancy: 0 where the cell may hold the surface.
        dist.par_chunks_mut(plane).enumerate().for_each_init(
            || RowOccupancy::new(field.dims()),
            |occ, (z, p)| {
                for (y, row) in p.chunks_mut(dims[0]).enumerate() {
                    occ.row(field, &isos, y, z);
                    for (d, &o) in row.iter_mut().zip(&occ.occupied) {
                        if o {
                            *d = 0;
                        }
                    }
                }
            },
        );
        chessboard_transform(&mut dist, dims);
        DistanceMap { isos, dims, dist }
    }

    /// Distance of cell `c` (inside the grid).
    #[inline(always)]
    pub fn get(&self, c: [usize; 3]) -> u8 {
        self.dist[c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])]
    }

    pub fn memory_bytes(&self) -> usize {
        self.dist.len()
    }
}

/// Turns `d` (0 at occupied cells, [`CAP`] elsewhere; x fastest, `dims` cells) into the
/// capped Chebyshev distance to the nearest 0, in place (the two-pass chamfer above): the
/// sequential oracle of the separable transform [`super::chessboard::transform`], which
/// both maps are built with.
pub fn chessboard_transform(d: &mut [u8], dims: [usize; 3]) {
    debug_assert_eq!(d.len(), dims[0] * dims[1] * dims[2]);
    if d.is_empty() {
        return;
    }
    let mut scratch = Scratch::new(dims);
    forward_pass(d, dims, &mut scratch);
    d.reverse();
    forward_pass(d, dims, &mut scratch);
    d.reverse();
}

/// Buffers of one pass: the min-filtered previous plane, one row, one filtered row.
struct Scratch {
    below: Vec<u8>,
    row: Vec<u8>,
    rows: Vec<u8>,
}

impl Scratch {
    fn new(dims: [usize; 3]) -> Scratch {
        Scratch {
            below: vec![CAP; dims[0] * dims[1]],
            row: vec![CAP; dims[0]],
            rows: vec![CAP; dims[0] * dims[1]],
        }
    }
}

/// `out[x] = min(src[x - 1], src[x], src[x + 1])` over the indices that exist.
#[inline]
fn min3(src: &[u8], out: &mut [u8]) {
    let n = src.len();
    out[0] = src[0].min(src[n.min(2) - 1]);
    for x in 1..n.saturating_sub(1) {
        out[x] = src[x - 1].min(src[x]).min(src[x + 1]);
    }
    if n > 1 {
        out[n - 1] = src[n - 2].min(src[n - 1]);
    }
}

/// The forward raster pass: each cell from its 13 lexicographically smaller neighbours.
fn forward_pass(d: &mut [u8], dims: [usize; 3], sc: &mut Scratch) {
    let [nx, ny, _] = dims;
    let plane = nx * ny;
    sc.below.fill(CAP);
    for cur in d.chunks_mut(plane) {
        for y in 0..ny {
            let (done, rest) = cur.split_at_mut(y * nx);
            let row = &mut rest[..nx];
            // The previous row's three neighbours, then the previous plane's nine.
            if y > 0 {
                min3(&done[(y - 1) * nx..], &mut sc.row);
            } else {
                sc.row.fill(CAP);
            }
            let below = &sc.below[y * nx..(y + 1) * nx];
            for (m, &b) in sc.row.iter_mut().zip(below) {
                *m = (*m).min(b).saturating_add(1);
            }
            // The neighbour before it in the row: sequential.
            let mut left = CAP;
            for (v, &m) in row.iter_mut().zip(&sc.row) {
                *v = (*v).min(m).min(left.saturating_add(1));
                left = *v;
            }
        }
        // 3 x 3 min-filter of this (finished) plane, for the next one.
        for (src, out) in cur.chunks(nx).zip(sc.rows.chunks_mut(nx)) {
            min3(src, out);
        }
        for y in 0..ny {
            let out = &mut sc.below[y * nx..(y + 1) * nx];
            out.copy_from_slice(&sc.rows[y * nx..(y + 1) * nx]);
            if y > 0 {
                for (o, &r) in out.iter_mut().zip(&sc.rows[(y - 1) * nx..y * nx]) {
                    *o = (*o).min(r);
                }
            }
            if y + 1 < ny {
                for (o, &r) in out.iter_mut().zip(&sc.rows[(y + 1) * nx..(y + 2) * nx]) {
                    *o = (*o).min(r);
                }
            }
        }
    }
}

pub struct Distance<'a, T: Voxel> {
    field: Field<'a, T>,
    map: DistanceMap,
}

impl<'a, T: Voxel> Distance<'a, T> {
    /// Builds the distance map for `iso` (the per-threshold cost).
    pub fn new(field: Field<'a, T>, iso: f64) -> Self {
        Distance::with_isos(field, IsoSet::one(iso))
    }

    /// Builds the distance map for a set of iso-values.
    pub fn with_isos(field: Field<'a, T>, isos: IsoSet) -> Self {
        Distance {
            map: DistanceMap::build(&field, isos),
            field,
        }
    }

    pub fn map(&self) -> &DistanceMap {
        &self.map
    }
}

impl<T: Voxel> Walk for Distance<'_, T> {
    fn held_bytes(&self) -> usize {
        self.map.memory_bytes()
    }

    fn walk<S: Sink + ?Sized>(
        &self,
        ray: &IndexRay,
        seg: &Segment,
        sink: &mut S,
        log: &mut RayLog,
    ) {
        let dims = self.map.dims;
        let mut w = Walker::start_at(ray, seg.t0, dims);
        let Some((mut q, first)) =
            Tracker::begin(&self.field, ray, &w, &self.map.isos, seg, sink, log)
        else {
            return;
        };
        // Corners read by the start sample, valid until the walker moves.
        let mut entry = Some(first);
        loop {
            let k = self.map.get(w.cell_usize());
            let moved = if k == 0 {
                let corners = match entry {
                    Some(p) => p.corners,
                    None => self.field.corners(w.cell_usize()),
                };
                if q.solve_cell(ray, w.cell(), &corners) == Flow::Stop {
                    return;
                }
                w.leave_node(ray, 0)
            } else {
                // The empty cube of side 2k - 1 around the cell, clipped to the grid.
                let r = k as i64 - 1;
                let c = w.cell();
                let mut lo = [0i64; 3];
                let mut hi = [0i64; 3];
                for a in 0..3 {
                    lo[a] = (c[a] - r).max(0);
                    hi[a] = (c[a] + r + 1).min(dims[a] as i64);
                }
                w.leave_box(ray, lo, hi)
            };
            if !moved || q.past_end(w.t()) {
                log.exit(q.end());
                return;
            }
            entry = None;
            log.sample(w.t());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::{Grid, Volume};

    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// The separable build equals the chamfer's bit for bit, on volumes rising in z
        /// with noise (so that thresholds leave whole regions unoccupied), for sets of one
        /// to three thresholds at sample values and between them, on integer and float
        /// samples; grids past 2^18 cells take the parallel path.
        #[test]
        fn build_equals_the_reference(
            dims in [2usize..=30, 2usize..=30, 2usize..=30],
            big in prop::bool::weighted(0.05),
            seed in any::<u64>(),
            float in any::<bool>(),
            picks in prop::collection::vec((any::<prop::sample::Index>(), -1.0f64..1.0), 1..4),
        ) {
            let dims = if big { [70, 64, 60] } else { dims };
            let mut r = seed | 1;
            let n = dims[0] * dims[1] * dims[2];
            let vals: Vec<f64> = (0..n)
                .map(|i| {
                    r ^= r << 13;
                    r ^= r >> 7;
                    r ^= r << 17;
                    ((i / (dims[0] * dims[1])) * 3 + (r % 8) as usize) as f64
                })
                .collect();
            let mut isos: Vec<f64> = picks
                .iter()
                .map(|(ix, frac)| {
                    let v = vals[ix.index(n)];
                    if *frac > 0.3 { v } else { v + frac }
                })
                .collect();
            isos.sort_by(f64::total_cmp);
            isos.dedup();
            let set = IsoSet::new(&isos).unwrap();
            let grid = Grid::new(dims, [1.0; 3], [0.0; 3]).unwrap();
            let (a, b) = if float {
                let v = Volume::new(grid, vals.iter().map(|&x| x as f32 * 0.37).collect()).unwrap();
                let set = IsoSet::new(&isos.iter().map(|t| t * 0.37).collect::<Vec<_>>()).unwrap();
                let f = Field::new(&v);
                (DistanceMap::build(&f, set.clone()), DistanceMap::build_reference(&f, set))
            } else {
                let v = Volume::new(grid, vals.iter().map(|&x| x as u16).collect()).unwrap();
                let f = Field::new(&v);
                (DistanceMap::build(&f, set.clone()), DistanceMap::build_reference(&f, set))
            };
            prop_assert_eq!(a.dims, b.dims);
            prop_assert!(a.dist == b.dist, "maps differ");
        }
    }

    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
    }

    #[test]
    fn transform_matches_brute_force() {
        let mut rng = Rng(77);
        for case in 0..400 {
            let dims = [
                1 + (rng.next() % 12) as usize,
                1 + (rng.next() % 9) as usize,
                1 + (rng.next() % 10) as usize,
            ];
            let n = dims[0] * dims[1] * dims[2];
            let density = [0u64, 1, 3, 10, 40][case % 5];
            let occ: Vec<bool> = (0..n).map(|_| rng.next() % 100 < density).collect();
            let mut d: Vec<u8> = occ.iter().map(|&o| if o { 0 } else { CAP }).collect();
            chessboard_transform(&mut d, dims);
            let at = |i: usize| {
                [
                    i % dims[0],
                    (i / dims[0]) % dims[1],
                    i / (dims[0] * dims[1]),
                ]
            };
            for (i, &got) in d.iter().enumerate() {
                let c = at(i);
                let want = (0..n)
                    .filter(|&j| occ[j])
                    .map(|j| {
                        let q = at(j);
                        (0..3).map(|a| c[a].abs_diff(q[a])).max().unwrap()
                    })
                    .min()
                    .unwrap_or(255)
                    .min(255);
                assert_eq!(got as usize, want, "dims {dims:?} cell {c:?}");
            }
        }
    }

    #[test]
    fn cap_is_exact_far_from_few_occupied_cells() {
        let dims = [270usize, 5, 265];
        let occupied = [[3usize, 1, 2], [269, 4, 140]];
        let n = dims[0] * dims[1] * dims[2];
        let idx = |c: [usize; 3]| c[0] + dims[0] * (c[1] + dims[1] * c[2]);
        let mut d = vec![CAP; n];
        for c in occupied {
            d[idx(c)] = 0;
        }
        chessboard_transform(&mut d, dims);
        for z in 0..dims[2] {
            for y in 0..dims[1] {
                for x in 0..dims[0] {
                    let c = [x, y, z];
                    let want = occupied
                        .iter()
                        .map(|q| (0..3).map(|a| c[a].abs_diff(q[a])).max().unwrap())
                        .min()
                        .unwrap()
                        .min(255);
                    assert_eq!(d[idx(c)] as usize, want, "cell {c:?}");
                }
            }
        }
    }

    #[test]
    fn cap_is_exact_on_long_rows() {
        // One occupied cell at the start of a 600-cell row: distances saturate at 255.
        let mut d = vec![CAP; 600];
        d[0] = 0;
        chessboard_transform(&mut d, [600, 1, 1]);
        for (x, &v) in d.iter().enumerate() {
            assert_eq!(v as usize, x.min(255));
        }
        let mut d = vec![CAP; 600];
        d[0] = 0;
        chessboard_transform(&mut d, [1, 1, 600]);
        for (z, &v) in d.iter().enumerate() {
            assert_eq!(v as usize, z.min(255));
        }
    }
}
