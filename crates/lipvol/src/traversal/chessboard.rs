//! The capped chessboard (Chebyshev) distance transform, separable and parallel: the one
//! transform behind both per-threshold maps, the leap map's over nodes
//! ([`super::leap::LeapMap::build`]) and `distance`'s over cells
//! ([`super::distance::DistanceMap::build`]).
//!
//! For a grid of `dims` points (x fastest) and a set of *active* points, it computes
//!
//! ```text
//! D(p) = min over active a of max(|p_x - a_x|, |p_y - a_y|, |p_z - a_z|)     (capped at CAP)
//! ```
//!
//! in three separable steps, each exact (proofs at [`plane_transform`], [`row_transform`]
//! and [`sweep_planes`]): the 1-D distance along every row, two sweeps over the rows of
//! every plane (2-D), two sweeps over the planes (3-D). The first two are independent per
//! plane and run in parallel, fused with the caller's occupancy test of that plane
//! ([`transform`]); the last is sequential over the planes but every step of it is a
//! vectorised pass over a whole plane. The result equals the sequential two-pass chamfer
//! [`super::distance::chessboard_transform`] bit for bit (tested here against the
//! definition and against it).

use rayon::prelude::*;

use super::distance::CAP;

/// Below this many points a map is built on the calling thread (`parallel` false): the
/// whole build is then well under a millisecond (the lobster's 85 k leap-map nodes:
/// 0.2 ms), less than waking the pool's threads for a parallel pass can cost on a busy
/// machine.
pub(crate) const PARALLEL_POINTS: usize = 1 << 18;

/// Points `[lo, hi)` per axis holding the active points of a part of the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ActiveBox {
    pub lo: [usize; 3],
    pub hi: [usize; 3],
}

impl ActiveBox {
    pub fn hull(self, o: ActiveBox) -> ActiveBox {
        ActiveBox {
            lo: std::array::from_fn(|a| self.lo[a].min(o.lo[a])),
            hi: std::array::from_fn(|a| self.hi[a].max(o.hi[a])),
        }
    }
}

/// Fills `d` (`dims` points, x fastest, every byte written: it may hold anything) with the
/// capped chessboard distance to the active points, and returns their bounding box
/// (`None` when none is active).
///
/// `occupancy(z, plane)` writes plane `z`: 0 at its active points, [`CAP`] at every other
/// one. It is called once per plane, from the pool's threads when `parallel` (each plane's
/// occupancy and 2-D transform then run on one thread, while the plane is in its cache).
pub(crate) fn transform(
    d: &mut [u8],
    dims: [usize; 3],
    occupancy: impl Fn(usize, &mut [u8]) + Sync,
    parallel: bool,
) -> Option<ActiveBox> {
    let plane = dims[0] * dims[1];
    debug_assert_eq!(d.len(), plane * dims[2]);
    if d.is_empty() {
        return None;
    }
    let one = |s: &mut Scratch, (z, p): (usize, &mut [u8])| {
        occupancy(z, p);
        plane_transform(p, [dims[0], dims[1]], z, s)
    };
    let boxes: Vec<Option<ActiveBox>> = if parallel {
        d.par_chunks_mut(plane)
            .enumerate()
            .map_init(|| Scratch::new(dims[0]), one)
            .collect()
    } else {
        let mut s = Scratch::new(dims[0]);
        d.chunks_mut(plane)
            .enumerate()
            .map(|zp| one(&mut s, zp))
            .collect()
    };
    sweep_planes(d, dims);
    boxes.into_iter().flatten().reduce(ActiveBox::hull)
}

/// [`transform`]'s first part alone: fills `d` with the occupancy (0 at the active points,
/// [`CAP`] elsewhere; `occupancy(z, plane)` as there, in parallel over the planes when
/// `parallel`) and returns the active points' box, without the distances (the leap map
/// keeps only the active bits and builds its forward distances per octant from them).
pub(crate) fn occupancy_box(
    d: &mut [u8],
    dims: [usize; 3],
    occupancy: impl Fn(usize, &mut [u8]) + Sync,
    parallel: bool,
) -> Option<ActiveBox> {
    let [nx, ny, _] = dims;
    let plane = nx * ny;
    if d.is_empty() {
        return None;
    }
    let one = |(z, p): (usize, &mut [u8])| {
        occupancy(z, p);
        // The plane's box: its rows holding a 0, and over them the columns (a min per
        // column, vectorised), as in `plane_transform`.
        let mut cols = vec![CAP; nx];
        let mut rows: Option<(usize, usize)> = None;
        for (y, row) in p.chunks(nx).enumerate() {
            if row.iter().fold(CAP, |m, &v| m.min(v)) != 0 {
                continue;
            }
            rows = Some(rows.map_or((y, y), |(a, _)| (a, y)));
            for (c, &v) in cols.iter_mut().zip(row) {
                *c = (*c).min(v);
            }
        }
        let (y0, y1) = rows?;
        let x0 = cols.iter().position(|&c| c == 0).unwrap_or(0);
        let x1 = cols.iter().rposition(|&c| c == 0).unwrap_or(0);
        Some(ActiveBox {
            lo: [x0, y0, z],
            hi: [x1 + 1, y1 + 1, z + 1],
        })
    };
    let boxes: Vec<Option<ActiveBox>> = if parallel {
        d.par_chunks_mut(plane).enumerate().map(one).collect()
    } else {
        d.chunks_mut(plane).enumerate().map(one).collect()
    };
    boxes.into_iter().flatten().reduce(ActiveBox::hull)
}

/// One thread's buffers of [`plane_transform`].
struct Scratch {
    rows: RowBuffers,
    cols: Vec<u8>,
}

impl Scratch {
    fn new(nx: usize) -> Scratch {
        Scratch {
            rows: RowBuffers::new(nx),
            cols: vec![CAP; nx],
        }
    }
}

/// One plane of [`transform`] (`z` its index): `p` holds the occupancy (0 active, [`CAP`]
/// not) and ends as the exact 2-D distance inside the plane; returns the plane's box of
/// active points.
///
/// **Rows.** In a row, the distance to the nearest active point is the exact 1-D
/// transform `D1(x) = min over active x' of |x - x'|` ([`row_transform`]).
///
/// **Rows to the plane.** Let `D2(x, y)` be the distance to the plane's active points,
/// `max(|x - x'|, |y - y'|)` minimised over them, and `F(x, y)` the same over the active
/// points of rows `y' <= y` only. A point of a row `y' < y` is at distance
/// `max(|x - x'|, y - y')` from `(x, y)`, and over the three neighbours `x + e`, `|e| <= 1`,
/// of `(x, y - 1)`
///
/// ```text
/// min_e max(|x + e - x'|, y - 1 - y') + 1 = max(max(|x - x'| - 1, 0), y - 1 - y') + 1
///                                        = max(|x - x'|, y - y')      (as y - y' >= 1)
/// ```
///
/// so `F(x, y) = min(D1(x, y), min_e F(x + e, y - 1) + 1)`, exactly. The backward sweep,
/// `B(y) = min(F(y), min_e B(x + e, y + 1) + 1)` run over `F` in place, ends as `D2`: it
/// is at most `F` and at most the same sweep over `D1` alone (which gives the distance to
/// the rows `y' >= y`, as above), so at most `D2`; and never below it, since `F >= D2` and
/// `D2` changes by at most 1 between neighbours. Every `+ 1` saturates at
/// [`CAP`], and `min(a, CAP)` commutes with `min` and with a saturating `+ 1`, so every
/// value is the distance capped at `CAP`. Every step is a pass over a whole row
/// (vectorised). A row without an active point is all `CAP` already, its `D1`; it is
/// found by its minimum (a vectorised reduction), and the box's x extent comes from the
/// minimum over the active rows, one scan per plane.
fn plane_transform(
    p: &mut [u8],
    [nx, ny]: [usize; 2],
    z: usize,
    s: &mut Scratch,
) -> Option<ActiveBox> {
    let cols = &mut s.cols[..];
    cols.fill(CAP);
    let mut rows: Option<(usize, usize)> = None;
    for (y, row) in p.chunks_mut(nx).enumerate() {
        if row.iter().fold(CAP, |m, &v| m.min(v)) != 0 {
            continue;
        }
        rows = Some(rows.map_or((y, y), |(a, _)| (a, y)));
        for (c, &v) in cols.iter_mut().zip(row.iter()) {
            *c = (*c).min(v);
        }
        row_transform(row, &mut s.rows);
    }
    // Nothing active in the plane: it stays CAP (no 2-D sweep can lower it).
    let (y0, y1) = rows?;
    let x0 = cols.iter().position(|&c| c == 0).unwrap_or(0);
    let x1 = cols.iter().rposition(|&c| c == 0).unwrap_or(0);
    for y in 1..ny {
        let (done, rest) = p.split_at_mut(y * nx);
        relax_row(&done[(y - 1) * nx..], &mut rest[..nx]);
    }
    for y in (0..ny.saturating_sub(1)).rev() {
        let (head, tail) = p.split_at_mut((y + 1) * nx);
        relax_row(&tail[..nx], &mut head[y * nx..]);
    }
    Some(ActiveBox {
        lo: [x0, y0, z],
        hi: [x1 + 1, y1 + 1, z + 1],
    })
}

/// The row's 1-D distance `D1(x) = min over active x' of |x - x'|` (capped), in place
/// from the occupancy (0 active, [`CAP`] not), by doubling steps over whole rows
/// (vectorised) instead of a sweep per point: after the steps with shifts `1, 2, ..., k`,
/// `v[x] = min(v[x], v[x - k] + k, v[x + k] + k)` each, `v[x]` is the least `|d|` with
/// `x + d` active over `|d| <= 2k - 1`, because every such `d` is a sum of distinct shifts
/// of one sign (its binary digits), reached through points between `x` and `x + d`, while
/// a path of mixed signs costs more than its offset. So once every value is at most the
/// radius `2k - 1` reached (or the radius spans the row), all are final.
///
/// Each step reads the previous step's values and writes the next ones into the other of
/// two buffers ([`RowBuffers`]), each the row between two pads of `n` bytes of [`CAP`]:
/// a neighbour past the row's end reads `CAP`, which a saturating `+ k` keeps at `CAP`,
/// so it never lowers a value, and every step is one loop over the whole row, without
/// branches or parts, with its maximum found in the same pass (vectorised).
fn row_transform(row: &mut [u8], bufs: &mut RowBuffers) {
    let n = row.len();
    let (mut k, mut radius) = (1usize, 0usize);
    let mut top = row.iter().fold(0, |m, &v| m.max(v));
    if radius + 1 >= n || top == 0 {
        return;
    }
    let RowBuffers { a, b } = bufs;
    a[n..2 * n].copy_from_slice(row);
    while radius + 1 < n && top as usize > radius {
        // A shift of 255 or more saturates whatever it adds to.
        let add = k.min(CAP as usize) as u8;
        let (c, l, r) = (&a[n..2 * n], &a[n - k..2 * n - k], &a[n + k..2 * n + k]);
        let d = &mut b[n..2 * n];
        top = 0;
        for i in 0..n {
            let v = c[i].min(l[i].min(r[i]).saturating_add(add));
            d[i] = v;
            top = top.max(v);
        }
        std::mem::swap(a, b);
        radius += k;
        k *= 2;
    }
    row.copy_from_slice(&a[n..2 * n]);
}

/// The two buffers of [`row_transform`]: `3 n` bytes each, the outer thirds [`CAP`]
/// (never written).
struct RowBuffers {
    a: Vec<u8>,
    b: Vec<u8>,
}

impl RowBuffers {
    fn new(n: usize) -> RowBuffers {
        RowBuffers {
            a: vec![CAP; 3 * n],
            b: vec![CAP; 3 * n],
        }
    }
}

/// `cur[x] = min(cur[x], min(src[x - 1], src[x], src[x + 1]) + 1)` over the indices that
/// exist, the `+ 1` saturating.
#[inline]
fn relax_row(src: &[u8], cur: &mut [u8]) {
    let n = src.len();
    debug_assert_eq!(cur.len(), n);
    if n == 1 {
        cur[0] = cur[0].min(src[0].saturating_add(1));
        return;
    }
    cur[0] = cur[0].min(src[0].min(src[1]).saturating_add(1));
    cur[n - 1] = cur[n - 1].min(src[n - 2].min(src[n - 1]).saturating_add(1));
    relax3(&mut cur[1..n - 1], &src[..n - 2], &src[1..n - 1], &src[2..]);
}

/// `c[i] = min(c[i], min(a[i], b[i], e[i]) + 1)`, saturating: indexed over slices of one
/// length, the form the compiler vectorises (`pminub`, `paddusb`).
#[inline(always)]
fn relax3(c: &mut [u8], a: &[u8], b: &[u8], e: &[u8]) {
    let n = c.len();
    let (a, b, e) = (&a[..n], &b[..n], &e[..n]);
    for i in 0..n {
        c[i] = c[i].min(a[i].min(b[i]).min(e[i]).saturating_add(1));
    }
}

/// `out[x] = min(src[x - 1], src[x], src[x + 1])` over the indices that exist.
#[inline]
fn min3_row(src: &[u8], out: &mut [u8]) {
    let n = src.len();
    if n == 1 {
        out[0] = src[0];
        return;
    }
    out[0] = src[0].min(src[1]);
    out[n - 1] = src[n - 2].min(src[n - 1]);
    let o = &mut out[1..n - 1];
    let m = o.len();
    let (a, b, e) = (&src[..m], &src[1..m + 1], &src[2..m + 2]);
    for i in 0..m {
        o[i] = a[i].min(b[i]).min(e[i]);
    }
}

/// Planes to the volume: `d` holds every plane's 2-D distance `D2` ([`plane_transform`])
/// and ends as the capped 3-D chessboard distance to the active points.
///
/// The argument of [`plane_transform`] one dimension up: over the nine neighbours
/// `(x + e, y + f)`, `|e|, |f| <= 1`, of a point of plane `z - 1`, a point `(x', y', z')`
/// with `z' < z` is at `min max(|x + e - x'|, |y + f - y'|, z - 1 - z') + 1 =
/// max(|x - x'|, |y - y'|, z - z')`, so with `F` the distance to the points of planes
/// `z' <= z`, `F(z) = min(D2(z), min3x3(F(z - 1)) + 1)`; the backward sweep over `F` adds
/// the planes `z' > z`. Each step is a 3 x 3 min-filter of the previous plane (rows
/// first, then across rows) and a min: passes over whole rows.
fn sweep_planes(d: &mut [u8], dims: [usize; 3]) {
    let [nx, ny, nz] = dims;
    let plane = nx * ny;
    if plane == 0 {
        return;
    }
    let mut rows = vec![CAP; plane];
    // One step: `cur = min(cur, min3x3(src) + 1)`, each part as long runs over the plane.
    let step = |src: &[u8], cur: &mut [u8], rows: &mut [u8]| {
        // The 3-min along x of the whole plane as one run; its ends of every row mixed in
        // the neighbouring row's end, so they are redone.
        if nx == 1 {
            rows.copy_from_slice(src);
        } else {
            min3_row(src, rows);
            for y in 0..ny {
                let (a, b) = (y * nx, y * nx + nx - 1);
                rows[a] = src[a].min(src[a + 1]);
                rows[b] = src[b - 1].min(src[b]);
            }
        }
        // Across rows: the inner rows as one run, the first and last (whose missing
        // neighbour row is replaced by their own) apart.
        if ny == 1 {
            relax3(cur, rows, rows, rows);
            return;
        }
        let last = plane - nx;
        relax3(&mut cur[..nx], &rows[..nx], &rows[..nx], &rows[nx..2 * nx]);
        relax3(
            &mut cur[last..],
            &rows[last - nx..last],
            &rows[last..],
            &rows[last..],
        );
        if ny > 2 {
            relax3(
                &mut cur[nx..last],
                &rows[..last - nx],
                &rows[nx..last],
                &rows[2 * nx..],
            );
        }
    };
    for z in 1..nz {
        let (done, rest) = d.split_at_mut(z * plane);
        step(&done[(z - 1) * plane..], &mut rest[..plane], &mut rows);
    }
    for z in (0..nz.saturating_sub(1)).rev() {
        let (head, tail) = d.split_at_mut((z + 1) * plane);
        step(&tail[..plane], &mut head[z * plane..], &mut rows);
    }
}

/// Fills `d` (`dims` points, x fastest, every byte written) with the capped *forward*
/// chessboard distance of the octant of signs `s` (`s_a = -1` where `neg[a]`, else `+1`):
///
/// ```text
/// F_s(m) = min over active a with s_a (a_a - m_a) >= 0 on every axis of max_a s_a (a_a - m_a)
/// ```
///
/// (capped at [`CAP`]; `CAP` when no active point lies in the forward orthant of `m`).
/// Equivalently, `F_s(m)` is the largest `r >= 0` such that the cube of points `a` with
/// `a_a` in `[m_a, m_a + s_a (r - 1)]` on every axis holds no active point: that cube is
/// exactly the forward orthant's points at forward distance `<= r - 1`. (So the "largest
/// empty cube" recurrence `F(m) = active(m) ? 0 : 1 + min over e in {0,1}^3 \ {0} of
/// F(m + s.e)` gives the same numbers — the cube of side `r` at `m` is `m` and the seven
/// cubes of side `r - 1` at the `m + s.e` — and is the oracle the tests compare with.)
///
/// `occupancy(z, plane)` writes plane `z`: 0 at its active points, [`CAP`] elsewhere.
/// Every value is exact up to `cap` (the result is `min(F_s, cap)`, `1 <= cap <= CAP`):
/// the leap map keeps a nibble per node (`cap = 15`), so its rows need only the doubling
/// steps up to a radius of 15.
///
/// **Separable, as [`transform`].** Write `u_a = s_a (a_a - m_a) >= 0` for an active `a`
/// of the forward orthant. (1) *Rows:* `D1(x) = min(occ(x), D1(x + s_x) + 1)` is the
/// distance to the nearest active point ahead in the row (a sequential scan against
/// `s_x`; done by doubling steps over the whole row, vectorised: after the steps with
/// shifts `1, 2, ..., k`, `v[x] = min over 0 <= j <= 2k - 1 of v0[x + j s_x] + j`, since
/// every such `j` is a sum of distinct shifts, so once `2k - 1 >= cap` (or spans the row)
/// every `D1 <= cap` is exact and every larger one is above `cap`). (2) *Rows to the plane:* for a point `a` of a row beyond `y` (`u_y >= 1`),
/// `max(u_x, u_y) = 1 + max(u_x - [u_x >= 1], u_y - 1)`, its forward distance from
/// `(x + s_x [u_x >= 1], y + s_y)`, whose forward quadrant holds it; and every point of
/// the quadrants of `(x, y + s_y)` and `(x + s_x, y + s_y)` lies in that of `(x, y)` at a
/// distance at most one more. So `F2(x, y) = min(D1(x, y), 1 + min(F2(x, y + s_y),
/// F2(x + s_x, y + s_y)))`, each row a vectorised pass over the finished row behind it.
/// (3) *Planes:* the same one dimension up, over the four points `(x + e_x, y + e_y, z +
/// s_z)`, `e_a` in `{0, s_a}`: `F(z) = min(F2(z), 1 + min of those four in F(z + s_z))`, a
/// pass over the whole plane per plane, sequential against `s_z`. A neighbour off the grid
/// has no active point ahead (distance `CAP`, which the saturating `+ 1` keeps), so it is
/// left out. Capping: a value whose distance is at most `cap` is formed from terms of which
/// the least is exact (each of (2) and (3) takes a `min` of exact-or-larger terms, and a
/// term whose true value is at most `cap` is exact by induction), and one whose distance
/// is above `cap` stays above it (every stored value is at least its true one, or at
/// least `cap + 1`); so `min(., cap)` of the result, taken last, is `min(F_s, cap)`. With
/// `cap = CAP` that is the saturating arithmetic of [`transform`].
pub(crate) fn forward_transform(
    d: &mut [u8],
    dims: [usize; 3],
    neg: [bool; 3],
    occupancy: impl Fn(usize, &mut [u8]) + Sync,
    parallel: bool,
    cap: u8,
) {
    debug_assert!(cap >= 1);
    let [nx, ny, nz] = dims;
    let plane = nx * ny;
    debug_assert_eq!(d.len(), plane * nz);
    if d.is_empty() {
        return;
    }
    // Steps (1) and (2), independent per plane.
    let one = |tmp: &mut Vec<u8>, (z, p): (usize, &mut [u8])| {
        occupancy(z, p);
        let mut any = false;
        for row in p.chunks_mut(nx) {
            // A row without an active point stays CAP, its `D1`.
            if row.iter().fold(CAP, |m, &v| m.min(v)) != 0 {
                continue;
            }
            any = true;
            let mut k = 1usize;
            while k < nx && k <= cap as usize {
                // v[x] = min(v[x], v[x + k s_x] + k), from a copy of the row (so that
                // the loop is a zip of two slices, vectorised).
                tmp.clear();
                tmp.extend_from_slice(row);
                let add = k.min(CAP as usize) as u8;
                if neg[0] {
                    for (v, &a) in row[k..].iter_mut().zip(&tmp[..nx - k]) {
                        *v = (*v).min(a.saturating_add(add));
                    }
                } else {
                    for (v, &a) in row[..nx - k].iter_mut().zip(&tmp[k..]) {
                        *v = (*v).min(a.saturating_add(add));
                    }
                }
                k *= 2;
            }
        }
        // A plane without an active point stays CAP (no step of (2) can lower it).
        if !any {
            return;
        }
        if neg[1] {
            for y in 1..ny {
                let (done, rest) = p.split_at_mut(y * nx);
                forward_relax(&mut rest[..nx], &done[(y - 1) * nx..], neg[0]);
            }
        } else {
            for y in (0..ny.saturating_sub(1)).rev() {
                let (head, tail) = p.split_at_mut((y + 1) * nx);
                forward_relax(&mut head[y * nx..], &tail[..nx], neg[0]);
            }
        }
    };
    if parallel {
        d.par_chunks_mut(plane)
            .enumerate()
            .for_each_init(|| Vec::with_capacity(nx), one);
    } else {
        let mut tmp = Vec::with_capacity(nx);
        d.chunks_mut(plane)
            .enumerate()
            .for_each(|zp| one(&mut tmp, zp));
    }
    // Step (3): plane `z` from the finished plane `z + s_z`.
    let mut rows = vec![CAP; nx];
    let step = |src: &[u8], cur: &mut [u8], rows: &mut [u8]| {
        for y in 0..ny {
            let a = &src[y * nx..(y + 1) * nx];
            let next = if neg[1] {
                y.checked_sub(1)
            } else {
                Some(y + 1).filter(|&v| v < ny)
            };
            match next {
                Some(yn) => {
                    let b = &src[yn * nx..(yn + 1) * nx];
                    for ((r, &u), &v) in rows.iter_mut().zip(a).zip(b) {
                        *r = u.min(v);
                    }
                }
                None => rows.copy_from_slice(a),
            }
            forward_relax(&mut cur[y * nx..(y + 1) * nx], rows, neg[0]);
        }
    };
    if neg[2] {
        for z in 1..nz {
            let (done, rest) = d.split_at_mut(z * plane);
            step(&done[(z - 1) * plane..], &mut rest[..plane], &mut rows);
        }
    } else {
        for z in (0..nz.saturating_sub(1)).rev() {
            let (head, tail) = d.split_at_mut((z + 1) * plane);
            step(&tail[..plane], &mut head[z * plane..], &mut rows);
        }
    }
    if cap < CAP {
        for v in d.iter_mut() {
            *v = (*v).min(cap);
        }
    }
}

/// `cur[x] = min(cur[x], min(src[x], src[x + s]) + 1)` (`s = -1` when `neg`, else `+1`;
/// `src[x + s]` left out where it does not exist), the `+ 1` saturating: one pass of
/// [`relax3`] over the row and its end apart.
#[inline]
fn forward_relax(cur: &mut [u8], src: &[u8], neg: bool) {
    let n = src.len();
    debug_assert_eq!(cur.len(), n);
    if neg {
        cur[0] = cur[0].min(src[0].saturating_add(1));
        relax3(&mut cur[1..], &src[1..], &src[..n - 1], &src[..n - 1]);
    } else {
        cur[n - 1] = cur[n - 1].min(src[n - 1].saturating_add(1));
        relax3(&mut cur[..n - 1], &src[..n - 1], &src[1..], &src[1..]);
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::super::distance::chessboard_transform;
    use super::*;

    use proptest::prelude::*;

    /// The capped chessboard distance by its definition.
    fn brute_force(occ: &[bool], dims: [usize; 3]) -> Vec<u8> {
        let at = |i: usize| {
            [
                i % dims[0],
                (i / dims[0]) % dims[1],
                i / (dims[0] * dims[1]),
            ]
        };
        let active: Vec<[usize; 3]> = (0..occ.len()).filter(|&i| occ[i]).map(at).collect();
        (0..occ.len())
            .map(|i| {
                let c = at(i);
                active
                    .iter()
                    .map(|q| (0..3).map(|a| c[a].abs_diff(q[a])).max().unwrap())
                    .min()
                    .unwrap_or(255)
                    .min(255) as u8
            })
            .collect()
    }

    /// The transform of an occupancy grid, starting from a buffer of garbage (every byte
    /// must be written), and its box.
    pub(crate) fn separable(
        occ: &[bool],
        dims: [usize; 3],
        parallel: bool,
    ) -> (Vec<u8>, Option<ActiveBox>) {
        let plane = dims[0] * dims[1];
        let mut d = vec![7u8; occ.len()];
        let b = transform(
            &mut d,
            dims,
            |z, out| {
                for (o, &a) in out.iter_mut().zip(&occ[z * plane..]) {
                    *o = if a { 0 } else { CAP };
                }
            },
            parallel,
        );
        (d, b)
    }

    /// Random grids of 1-20 nodes per axis, empty, full, sparse or any share active.
    pub(crate) fn occupancy() -> impl Strategy<Value = ([usize; 3], Vec<bool>)> {
        (
            [1usize..=20, 1usize..=20, 1usize..=20],
            prop_oneof![Just(0u32), Just(100), 1u32..5, 0u32..=100],
            any::<u64>(),
        )
            .prop_map(|(dims, percent, seed)| {
                let mut r = seed | 1;
                let occ = (0..dims[0] * dims[1] * dims[2])
                    .map(|_| {
                        r ^= r << 13;
                        r ^= r >> 7;
                        r ^= r << 17;
                        (r % 100) < percent as u64
                    })
                    .collect();
                (dims, occ)
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// The separable transform is the chessboard distance, capped, on any grid
        /// (empty and full ones included), on one thread and in parallel, the same as the
        /// sequential chamfer, and its box is the active points' box.
        #[test]
        fn separable_transform_is_the_chessboard_distance((dims, occ) in occupancy()) {
            let (d, b) = separable(&occ, dims, false);
            prop_assert_eq!(&d, &brute_force(&occ, dims));
            let (dp, bp) = separable(&occ, dims, true);
            prop_assert_eq!(&dp, &d);
            prop_assert_eq!(bp, b);
            let mut old: Vec<u8> = occ.iter().map(|&o| if o { 0 } else { CAP }).collect();
            chessboard_transform(&mut old, dims);
            prop_assert_eq!(&d, &old);
            let want = (0..occ.len()).filter(|&i| occ[i]).fold(None, |b: Option<ActiveBox>, i| {
                let n = [i % dims[0], (i / dims[0]) % dims[1], i / (dims[0] * dims[1])];
                let nb = ActiveBox { lo: n, hi: n.map(|v| v + 1) };
                Some(b.map_or(nb, |o| o.hull(nb)))
            });
            prop_assert_eq!(b, want);
            // The occupancy and box alone.
            let plane = dims[0] * dims[1];
            for parallel in [false, true] {
                let mut o = vec![7u8; occ.len()];
                let ob = occupancy_box(&mut o, dims, |z, out| {
                    for (v, &a) in out.iter_mut().zip(&occ[z * plane..]) {
                        *v = if a { 0 } else { CAP };
                    }
                }, parallel);
                prop_assert_eq!(ob, want);
                let want_o: Vec<u8> = occ.iter().map(|&a| if a { 0 } else { CAP }).collect();
                prop_assert_eq!(&o, &want_o);
            }
        }
    }

    /// The forward distance of octant `neg` by its definition: the largest `r` whose
    /// cube `[m, m + s (r - 1)]` (per axis, clipped to the grid) holds no active point,
    /// found by growing `r` one step at a time (capped at 255; once the cube reaches the
    /// grid's faces on every axis it cannot take in more points). Slow: small grids only.
    pub(crate) fn forward_cube_brute_force(
        occ: &[bool],
        dims: [usize; 3],
        neg: [bool; 3],
    ) -> Vec<u8> {
        let idx = |c: [usize; 3]| c[0] + dims[0] * (c[1] + dims[1] * c[2]);
        (0..occ.len())
            .map(|i| {
                let m = [
                    i % dims[0],
                    (i / dims[0]) % dims[1],
                    i / (dims[0] * dims[1]),
                ];
                let mut r = 0usize;
                // Does the cube of side r + 1 hold an active point?
                'grow: while r < 255 {
                    let span = |a: usize| {
                        if neg[a] {
                            m[a].saturating_sub(r)..=m[a]
                        } else {
                            m[a]..=(m[a] + r).min(dims[a] - 1)
                        }
                    };
                    for z in span(2) {
                        for y in span(1) {
                            for x in span(0) {
                                if occ[idx([x, y, z])] {
                                    break 'grow;
                                }
                            }
                        }
                    }
                    let whole = (0..3).all(|a| {
                        if neg[a] {
                            m[a] <= r
                        } else {
                            m[a] + r >= dims[a] - 1
                        }
                    });
                    r = if whole { 255 } else { r + 1 };
                }
                r as u8
            })
            .collect()
    }

    /// The same as the nearest active point of the forward orthant (`F_s`'s first form):
    /// `min max_a s_a (a_a - m_a)` over the active `a` with every term `>= 0`.
    pub(crate) fn forward_brute_force(occ: &[bool], dims: [usize; 3], neg: [bool; 3]) -> Vec<u8> {
        let at = |i: usize| {
            [
                i % dims[0],
                (i / dims[0]) % dims[1],
                i / (dims[0] * dims[1]),
            ]
        };
        let active: Vec<[usize; 3]> = (0..occ.len()).filter(|&i| occ[i]).map(at).collect();
        (0..occ.len())
            .map(|i| {
                let m = at(i);
                active
                    .iter()
                    .filter_map(|q| {
                        (0..3)
                            .map(|a| {
                                if neg[a] {
                                    m[a].checked_sub(q[a])
                                } else {
                                    q[a].checked_sub(m[a])
                                }
                            })
                            .try_fold(0usize, |acc, u| u.map(|u| acc.max(u)))
                    })
                    .min()
                    .unwrap_or(255)
                    .min(255) as u8
            })
            .collect()
    }

    /// The forward transform of an occupancy grid from a buffer of garbage.
    pub(crate) fn forward(
        occ: &[bool],
        dims: [usize; 3],
        neg: [bool; 3],
        parallel: bool,
    ) -> Vec<u8> {
        forward_capped(occ, dims, neg, parallel, CAP)
    }

    pub(crate) fn forward_capped(
        occ: &[bool],
        dims: [usize; 3],
        neg: [bool; 3],
        parallel: bool,
        cap: u8,
    ) -> Vec<u8> {
        let plane = dims[0] * dims[1];
        let mut d = vec![7u8; occ.len()];
        forward_transform(
            &mut d,
            dims,
            neg,
            |z, out| {
                for (o, &a) in out.iter_mut().zip(&occ[z * plane..]) {
                    *o = if a { 0 } else { CAP };
                }
            },
            parallel,
            cap,
        );
        d
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// The separable forward transform is the largest empty forward cube of its
        /// definition, in every octant, on one thread and in parallel (empty and full
        /// grids, sides of 1 included); and it is never below the centred distance `D`
        /// (the centred cube of radius `D - 1` holds the forward cube of side `D`), and 0
        /// exactly where `D` is.
        #[test]
        fn forward_transform_is_the_largest_empty_forward_cube((dims, occ) in occupancy()) {
            let centred = brute_force(&occ, dims);
            for o in 0..8 {
                let neg = [o & 1 != 0, o & 2 != 0, o & 4 != 0];
                let f = forward(&occ, dims, neg, false);
                prop_assert_eq!(&f, &forward_brute_force(&occ, dims, neg), "octant {:?}", neg);
                if occ.len() <= 1000 {
                    prop_assert_eq!(&f, &forward_cube_brute_force(&occ, dims, neg), "octant {:?}", neg);
                }
                prop_assert_eq!(&forward(&occ, dims, neg, true), &f);
                for (i, (&a, &b)) in f.iter().zip(&centred).enumerate() {
                    prop_assert!(a >= b, "point {}: forward {} < centred {}", i, a, b);
                    prop_assert_eq!(a == 0, b == 0);
                }
                // Capped (the leap map's nibbles, and small caps whose doubling stops
                // short of the row): exactly `min(F, cap)`.
                for cap in [15u8, 1, 2, 3, 5] {
                    let want: Vec<u8> = f.iter().map(|&v| v.min(cap)).collect();
                    prop_assert_eq!(&forward_capped(&occ, dims, neg, o % 2 == 0, cap), &want, "cap {}", cap);
                }
            }
        }
    }

    /// Forward distances past the cap, and the largest-empty-cube recurrence on a grid
    /// too large for the brute force: the transform against the seven-neighbour DP.
    #[test]
    fn forward_transform_saturates_and_is_the_cube_recurrence() {
        let dims = [270usize, 3, 262];
        let n = dims[0] * dims[1] * dims[2];
        let mut occ = vec![false; n];
        for c in [[3usize, 1, 2], [269, 2, 140], [200, 0, 261]] {
            occ[c[0] + dims[0] * (c[1] + dims[1] * c[2])] = true;
        }
        for o in 0..8 {
            let neg = [o & 1 != 0, o & 2 != 0, o & 4 != 0];
            let f = forward(&occ, dims, neg, true);
            // The recurrence, visiting points against the direction on every axis.
            let mut g = vec![0u8; n];
            let order = |a: usize| -> Vec<usize> {
                if neg[a] {
                    (0..dims[a]).collect()
                } else {
                    (0..dims[a]).rev().collect()
                }
            };
            for &z in &order(2) {
                for &y in &order(1) {
                    for &x in &order(0) {
                        let i = x + dims[0] * (y + dims[1] * z);
                        if occ[i] {
                            continue;
                        }
                        let mut m = CAP;
                        for e in 1..8usize {
                            let c = [x, y, z];
                            let mut q = [0usize; 3];
                            let mut inside = true;
                            for a in 0..3 {
                                let step = (e >> a) & 1;
                                let v = if neg[a] {
                                    c[a].checked_sub(step)
                                } else {
                                    Some(c[a] + step)
                                };
                                match v.filter(|&v| v < dims[a]) {
                                    Some(v) => q[a] = v,
                                    None => inside = false,
                                }
                            }
                            if inside {
                                m = m.min(g[q[0] + dims[0] * (q[1] + dims[1] * q[2])]);
                            }
                        }
                        g[i] = m.saturating_add(1);
                    }
                }
            }
            assert_eq!(f, g, "octant {neg:?}");
            assert!(
                f.contains(&255) && f.iter().any(|&v| v > 200 && v < 255),
                "octant {neg:?}"
            );
        }
    }

    /// Distances past the cap, along each axis and across planes.
    #[test]
    fn separable_transform_saturates_at_the_cap() {
        for dims in [[600usize, 1, 1], [1, 600, 1], [1, 1, 600], [300, 2, 300]] {
            let n = dims[0] * dims[1] * dims[2];
            let mut occ = vec![false; n];
            occ[0] = true;
            let (d, _) = separable(&occ, dims, true);
            for (i, &v) in d.iter().enumerate() {
                let c = [
                    i % dims[0],
                    (i / dims[0]) % dims[1],
                    i / (dims[0] * dims[1]),
                ];
                assert_eq!(
                    v as usize,
                    c[0].max(c[1]).max(c[2]).min(255),
                    "{dims:?} {c:?}"
                );
            }
        }
        let dims = [270usize, 5, 265];
        let mut occ = vec![false; dims[0] * dims[1] * dims[2]];
        for c in [[3usize, 1, 2], [269, 4, 140]] {
            occ[c[0] + dims[0] * (c[1] + dims[1] * c[2])] = true;
        }
        let (d, _) = separable(&occ, dims, true);
        let mut old: Vec<u8> = occ.iter().map(|&o| if o { 0 } else { CAP }).collect();
        chessboard_transform(&mut old, dims);
        assert_eq!(d, old);
        assert!(d.contains(&255) && d.iter().any(|&v| v > 200 && v < 255));
    }
}
