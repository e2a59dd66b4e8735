//! Frame-level culling: before a frame is traced, every 4 x 4-pixel tile gets an interval
//! `[t_near, t_far]` of the ray parameter outside which none of its primary rays can meet
//! a crossing of the prepared iso-set, or is found empty (no ray of it can). Empty tiles
//! get the background with no traversal; the other rays are cut to the interval before
//! their traversal starts. It only narrows a ray's interval, so it serves every exact
//! method alike (the render loop applies it; the sampling methods, which decide where to
//! look from point samples along the whole ray, are not culled).
//!
//! **The boxes.** For the iso-set `T_0 < ... < T_{n-1}`, a node of a hierarchy level is
//! *active* when its stored range `[lo, hi]` holds some `T_i` ([`IsoSet::any_in`]). Each
//! active node's box of cells, grown by [`BOX_PAD`] (a sixteenth of a cell) on every side
//! (not clipped to the volume), is kept in index space ([`ActiveBoxes`]); the level is the
//! finest one with at most [`MAX_BOXES`] nodes, so that projecting them costs little next
//! to the frame.
//!
//! **Per frame** ([`TileSpans::new`], the boxes in one part per thread, joined by hulls),
//! each padded box `P` is projected into the image
//! ([`Camera::project`] of its 8 world corners; the bounding rectangle of the projections)
//! and gives every tile its rectangle meets the parameter range `[t_lo(P), t_hi(P)]`:
//! perspective, `t_lo` a lower bound on the distance from the eye to `P` (per index axis
//! the gap between the eye and the box, scaled by [`Grid::bound_spacing`]: exact for
//! orthonormal axes, smaller for skewed ones, since `|D S v| >= sigma_min(D) |S v|`; and at
//! least the box's smallest depth) and `t_hi` the largest distance to a corner (a convex
//! function's maximum over a parallelepiped is at a corner); orthographic, `t = (x - eye) .
//! forward` is affine in `x`, so its extremes are at corners. A box whose corners are not
//! all in front of a perspective eye covers every tile (its projection is not bounded);
//! a box entirely behind the eye is dropped (rays go forward: `t > 0` means depth `> 0`).
//! A tile's interval is the union (hull) of those of the boxes meeting it.
//!
//! **Why it is conservative.** Let a primary ray of tile `K` (any sample position inside
//! its pixels: antialiasing samples too) meet its first crossing at `x* = x(t*)`. The
//! field equals some `T_i` at `x*`, so the cell holding `x*` has a corner range holding
//! `T_i`, and so has every node above it (the stored ranges are rounded outward and a
//! parent's range holds its children's): `x*` lies in the box `B` of an active node.
//! `B` lies inside its padded box `P` at a world distance of at least
//! `delta = BOX_PAD sigma_min(D) min_a s_a` from `P`'s faces. The ray passes through
//! `x* in P`, so `x*`'s projection — the ray's own image position — lies in `P`'s
//! projected rectangle, and `K` is one of `P`'s tiles: `K` is not empty, and
//! `t_near(K) <= t_lo(P) <= dist(eye, P) <= t* - delta`. In the same way the last crossing
//! `t**` of the ray has `t** <= t_far(K) - delta`. Every point of the ray in
//! `[t_min, t_near)` or `(t_far, t_max]` lies in no active box, where every cell's corner
//! range excludes every `T_i`; the field is continuous along the ray, so it stays on one
//! side of each `T_i` from the ray's entry to `t_near`. Starting the walk at `t_near`
//! therefore sees the same side of each value in its start sample, and every method's
//! crossings are the cells' exact solves over their own full segments
//! ([`crate::ray::IndexRay::box_interval`]), none of which is cut (every cell holding a
//! crossing lies more than `delta` inside `[t_near, t_far]`): the crossings, the image and
//! the depth are those of the whole ray, bit for bit. A ray whose entry lies exactly on a
//! surface has `t* = t_min`, so `t_near < t_min` and its start is unchanged. The margin
//! `delta` (a sixteenth of a cell) dwarfs the rounding of these formulas (relative
//! `1e-15` of the coordinates and distances), so the argument survives floating point
//! unless the eye or the grid's origin is some `1e12` cells away.
//!
//! The padding is that margin and nothing else: in exact arithmetic the node boxes
//! themselves would do (a crossing lies in its node's closed box), so no test can tell
//! it is there (before session 8 it was a whole cell, which grew a 4^3-cell node's
//! projected area 2.25-fold for no gain in safety); `tests/culling.rs` checks the rest (images and depths bit for bit with
//! and without culling for every exact method and integrator, on random and sheared
//! grids, eyes inside the volume and on its faces; every crossing inside its tile's
//! interval), and fails when the interval starts a cell late, ends a cell early, drops a
//! box that reaches behind the eye, shifts the tiles, or bounds the distance without
//! `sigma_min(D)`.
//!
//! What is not culled: secondary rays (shadow, occlusion: they start on surfaces anywhere
//! and go in any direction); caps, which are drawn where a clip plane meets the solid,
//! possibly deep inside it where no node is active (a tile's rays are still cut after
//! their caps test, never skipped); the explicit rays of [`crate::render::trace`], except
//! a batch that shares one origin or one direction, which `render.rs` culls through a
//! synthetic perspective or orthographic camera (`PinholeSpans`). Clip planes cut a ray before the interval does; both only narrow
//! it.

use rayon::prelude::*;

use crate::camera::{Camera, Projection, dot, sub};
use crate::crossing::IsoSet;
use crate::hierarchy::Hierarchy;
use crate::volume::Grid;

/// Tile side in pixels (a band of the render loop, [`crate::render::BAND`] rows, holds two
/// rows of tiles). 4 rather than 8 (session 7): on the lobster's interactive frames it
/// traces 4-7% fewer rays for 0.6 M more instructions of projection, -1 to -2.5% of the
/// frame's instructions (docs/PERFORMANCE.md, "the interactive frame").
pub const CULL_TILE: usize = 4;

/// The most nodes of the level whose active boxes are projected (the finest level with at
/// most this many nodes is used). 2^17 rather than 2^14 (session 8): the lobster's boxes
/// come from its 4^3-cell nodes instead of its 8^3-cell ones, which on the interactive
/// drag's first frames traces 13-14% fewer rays and starts the hit rays nearer their
/// surface, for more projection (docs/PERFORMANCE.md, "the lobster's slow interactive
/// frames"); a 512^3 volume gets 16^3-cell boxes instead of 32^3.
pub const MAX_BOXES: usize = 1 << 17;

/// The padded index-space boxes of the active nodes of one hierarchy level for an iso-set.
#[derive(Clone, Debug)]
pub struct ActiveBoxes {
    /// `(lo, hi)` corners in index coordinates, [`BOX_PAD`] outside the node's cells.
    boxes: Vec<([f64; 3], [f64; 3])>,
    /// log2 of the level's node side in cells.
    pub shift: u32,
}

impl ActiveBoxes {
    /// The active nodes of the finest stored level with at most [`MAX_BOXES`] nodes (the
    /// coarsest if none is that small).
    pub fn build(hierarchy: &Hierarchy, isos: &IsoSet) -> ActiveBoxes {
        let k = (0..hierarchy.levels.len())
            .find(|&k| hierarchy.levels[k].len() <= MAX_BOXES)
            .unwrap_or(hierarchy.levels.len() - 1);
        ActiveBoxes::of_level(hierarchy, k, isos)
    }

    /// The active nodes of level `k`.
    ///
    /// The range test runs a row of nodes at a time through [`Level::holds_any`] (the
    /// leap map's test: integer comparisons on the stored codes, vectorised; exactly
    /// `isos.any_in(level.range(i))`, tested in `traversal::leap`), then a box is made for
    /// each node it marks — [`ActiveBoxes::of_level_reference`]'s boxes in its order.
    ///
    /// [`Level::holds_any`]: crate::hierarchy::Level::holds_any
    pub fn of_level(hierarchy: &Hierarchy, k: usize, isos: &IsoSet) -> ActiveBoxes {
        let level = &hierarchy.levels[k];
        let (s, d, cd) = (level.shift, level.dims, hierarchy.cell_dims);
        let mut boxes = Vec::new();
        let mut held = vec![0u8; d[0]];
        for row in 0..d[1] * d[2] {
            level.holds_any(isos, row * d[0], &mut held);
            for (x, _) in held.iter().enumerate().filter(|(_, h)| **h == 0) {
                let n = [x, row % d[1], row / d[1]];
                boxes.push(node_box(n, s, cd));
            }
        }
        ActiveBoxes { boxes, shift: s }
    }

    /// [`ActiveBoxes::of_level`] node by node through [`Level::range`] and
    /// [`IsoSet::any_in`] (the form before session 8; the oracle it is tested against).
    ///
    /// [`Level::range`]: crate::hierarchy::Level::range
    #[doc(hidden)]
    pub fn of_level_reference(hierarchy: &Hierarchy, k: usize, isos: &IsoSet) -> ActiveBoxes {
        let level = &hierarchy.levels[k];
        let (s, d, cd) = (level.shift, level.dims, hierarchy.cell_dims);
        let mut boxes = Vec::new();
        for i in 0..level.len() {
            let (lo, hi) = level.range(i);
            if !isos.any_in(lo, hi) {
                continue;
            }
            let n = [i % d[0], (i / d[0]) % d[1], i / (d[0] * d[1])];
            boxes.push(node_box(n, s, cd));
        }
        ActiveBoxes { boxes, shift: s }
    }

    /// The padded boxes, `(lo, hi)` corners in index coordinates.
    pub fn boxes(&self) -> &[([f64; 3], [f64; 3])] {
        &self.boxes
    }

    /// How many boxes.
    pub fn len(&self) -> usize {
        self.boxes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }
}

/// How far each active box reaches outside its node's cells, in cells: the margin `delta`
/// of the module's proof against the rounding of the projection (exactly representable).
pub const BOX_PAD: f64 = 1.0 / 16.0;

/// Node `n`'s box of cells (of side `2^s`, cut at the grid's `cd` cells), grown by
/// [`BOX_PAD`] on every side.
#[inline]
fn node_box(n: [usize; 3], s: u32, cd: [usize; 3]) -> ([f64; 3], [f64; 3]) {
    let lo = std::array::from_fn(|a| (n[a] << s) as f64 - BOX_PAD);
    let hi = std::array::from_fn(|a| (((n[a] + 1) << s).min(cd[a])) as f64 + BOX_PAD);
    (lo, hi)
}

/// The fewest boxes per part when [`TileSpans::new`] projects in parallel (fewer boxes in
/// all: on the calling thread).
const PARALLEL_BOXES: usize = 1024;

/// A ray-parameter interval `[t0, t1]`; empty when `t0 > t1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    pub t0: f64,
    pub t1: f64,
}

impl Span {
    /// Every parameter: no culling.
    pub const ALL: Span = Span {
        t0: f64::NEG_INFINITY,
        t1: f64::INFINITY,
    };
    /// No parameter: a tile no ray of which meets a crossing.
    pub const EMPTY: Span = Span {
        t0: f64::INFINITY,
        t1: f64::NEG_INFINITY,
    };

    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.t0 > self.t1
    }

    /// The smallest span holding both (spans are never NaN: plain comparisons).
    #[inline(always)]
    fn hull(self, o: Span) -> Span {
        Span {
            t0: lesser(self.t0, o.t0),
            t1: greater(self.t1, o.t1),
        }
    }
}

/// `min(a, b)` for numbers that are not NaN (one `minsd`).
#[inline(always)]
fn lesser(a: f64, b: f64) -> f64 {
    if b < a { b } else { a }
}

/// `max(a, b)` for numbers that are not NaN (one `maxsd`).
#[inline(always)]
fn greater(a: f64, b: f64) -> f64 {
    if b > a { b } else { a }
}

/// The interval of every [`CULL_TILE`]-pixel tile of one frame.
#[derive(Clone, Debug)]
pub struct TileSpans {
    tiles_x: usize,
    spans: Vec<Span>,
}

impl TileSpans {
    /// The tiles of a `width x height` frame of `camera` over `boxes` (on `grid`).
    pub fn new(
        boxes: &ActiveBoxes,
        grid: &Grid,
        camera: &Camera,
        width: usize,
        height: usize,
    ) -> TileSpans {
        // One part per thread (each part's spans cost a fill and a join), none under
        // `PARALLEL_BOXES` boxes.
        let part = (boxes.boxes.len())
            .div_ceil(rayon::current_num_threads())
            .max(PARALLEL_BOXES);
        TileSpans::in_parts(boxes, grid, camera, (width, height), part)
    }

    /// [`TileSpans::new`] with the boxes projected in parts of `part` boxes (all of them
    /// on the calling thread when that is all).
    fn in_parts(
        boxes: &ActiveBoxes,
        grid: &Grid,
        camera: &Camera,
        (width, height): (usize, usize),
        part: usize,
    ) -> TileSpans {
        let tiles_x = width.div_ceil(CULL_TILE);
        let tiles_y = height.div_ceil(CULL_TILE);
        // The eye in index coordinates (as `IndexRay::new` moves an origin).
        let rel = [0, 1, 2].map(|a| camera.eye[a] - grid.origin[a]);
        let rel = if grid.is_axis_aligned() {
            rel
        } else {
            crate::affine::mul(grid.inverse_direction(), rel)
        };
        let eye = [0, 1, 2].map(|a| rel[a] / grid.spacing[a]);
        let bs = grid.bound_spacing();
        let perspective = matches!(camera.projection, Projection::Perspective { .. });
        let tile = CULL_TILE as f64;
        // An index point's offset from the eye is affine in the point:
        //   r(p) = (origin - eye) + sum_a p_a e_a,   e_a = s_a D[., a]
        // (the world step of one index unit along axis a). A box's 8 corners take `lo_a`
        // or `hi_a` on each axis, so their offsets are sums of one of two terms per axis:
        // 18 products and 42 sums per box in place of 8 `index_to_world`s and `project`s. The
        // rounding alone differs from `Grid::index_to_world(p) - eye` (a few ulps of the world
        // coordinates), which the margin of every box absorbs (module docs).
        let d = grid.direction();
        let e: [[f64; 3]; 3] = [0, 1, 2].map(|a| [0, 1, 2].map(|k| d[k][a] * grid.spacing[a]));
        let r0 = sub(grid.origin, camera.eye);
        let aspect = width as f64 / height as f64;
        // `Camera::project`'s divisors: `x = (r . right) / (z h aspect)`, `y = (r . up) / (z
        // h)` (perspective, `h = tan(fov / 2)`), or half the view's width and height.
        let (sx, sy) = match camera.projection {
            Projection::Perspective { .. } => (camera.tan_half() * aspect, camera.tan_half()),
            Projection::Orthographic { height: view } => (0.5 * view * aspect, 0.5 * view),
        };
        let (forward, right, up) = (camera.forward, camera.right, camera.up);
        // Projects the boxes of `part`, each widening the spans of the tiles it meets. A
        // `move` closure of plain numbers (copies, not references to the frame's locals:
        // with references it took 2 M instructions more on frame 0, 0.8% of the frame).
        let fill = move |spans: &mut [Span], part: &[([f64; 3], [f64; 3])]| {
            for &(lo, hi) in part {
                // Offsets of the corners `b` (bit `a` set: `hi` on axis `a`), built up axis by
                // axis: `corner[b]` for the first `a` axes' bits of `b`.
                let mut corner = [[0.0f64; 3]; 8];
                corner[0] = r0;
                for a in 0..3 {
                    let (l, h) = (e[a].map(|v| v * lo[a]), e[a].map(|v| v * hi[a]));
                    for b in (0..1 << a).rev() {
                        let base = corner[b];
                        corner[b | 1 << a] = [0, 1, 2].map(|k| base[k] + h[k]);
                        corner[b] = [0, 1, 2].map(|k| base[k] + l[k]);
                    }
                }
                let mut rect = [
                    f64::INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::NEG_INFINITY,
                ];
                let mut bounded = true;
                let (mut depth_lo, mut depth_hi) = (f64::INFINITY, f64::NEG_INFINITY);
                // Plain comparisons for the extremes (`f64::min`'s NaN rule costs a compare and
                // a blend each): nothing here is NaN (finite corners, eye and camera axes; a
                // projection is used only when finite). The farthest corner by its squared
                // distance, one square root per box (`sqrt` is monotone and correctly rounded,
                // so that is the largest of the eight `norm`s, bit for bit).
                let mut dist2_hi: f64 = 0.0;
                for r in corner {
                    let z = dot(r, forward);
                    depth_lo = lesser(depth_lo, z);
                    depth_hi = greater(depth_hi, z);
                    dist2_hi = greater(dist2_hi, dot(r, r));
                    // `Camera::project` of the corner: `None` behind a perspective eye.
                    let (x, y) = if perspective {
                        if z.is_nan() || z <= 0.0 {
                            bounded = false;
                            continue;
                        }
                        (dot(r, right) / (z * sx), dot(r, up) / (z * sy))
                    } else {
                        (dot(r, right) / sx, dot(r, up) / sy)
                    };
                    let (fx, fy) = (
                        0.5 * (x + 1.0) * width as f64,
                        0.5 * (1.0 - y) * height as f64,
                    );
                    // A corner whose projection overflowed (a depth that underflows next to its
                    // lateral offset) bounds nothing: `min`/`max` would drop a NaN.
                    if fx.is_finite() && fy.is_finite() {
                        rect = [
                            lesser(rect[0], fx),
                            lesser(rect[1], fy),
                            greater(rect[2], fx),
                            greater(rect[3], fy),
                        ];
                    } else {
                        bounded = false;
                    }
                }
                let span = if perspective {
                    if depth_hi <= 0.0 {
                        continue; // entirely behind the eye: no ray reaches it
                    }
                    let gap2: f64 = (0..3)
                        .map(|a| {
                            let g = (lo[a] - eye[a]).max(eye[a] - hi[a]).max(0.0) * bs[a];
                            g * g
                        })
                        .sum();
                    Span {
                        t0: gap2.sqrt().max(depth_lo),
                        t1: dist2_hi.sqrt(),
                    }
                } else {
                    Span {
                        t0: depth_lo,
                        t1: depth_hi,
                    }
                };
                let (x0, y0, x1, y1) = if bounded {
                    if rect[2] < 0.0
                        || rect[3] < 0.0
                        || rect[0] > width as f64
                        || rect[1] > height as f64
                    {
                        continue; // projects outside the image
                    }
                    let cell = |v: f64, n: usize| ((v / tile).floor().max(0.0) as usize).min(n - 1);
                    (
                        cell(rect[0], tiles_x),
                        cell(rect[1], tiles_y),
                        cell(rect[2], tiles_x),
                        cell(rect[3], tiles_y),
                    )
                } else {
                    (0, 0, tiles_x - 1, tiles_y - 1)
                };
                for ty in y0..=y1 {
                    let row = &mut spans[ty * tiles_x..(ty + 1) * tiles_x];
                    for s in &mut row[x0..=x1] {
                        *s = s.hull(span);
                    }
                }
            }
        };
        // The hull of spans is exact and does not depend on the order (a min and a max), so
        // the boxes may be projected in parallel, each part into spans of its own, and the
        // parts joined by hulls: the same spans, bit for bit. (On one thread this ran
        // before the first band while the other thread waited: 1.5-2x its cost in frame
        // time on 2 threads.)
        let n = tiles_x * tiles_y;
        let spans = if boxes.boxes.len() <= part {
            let mut spans = vec![Span::EMPTY; n];
            fill(&mut spans, &boxes.boxes);
            spans
        } else {
            boxes
                .boxes
                .par_chunks(part)
                .map(|part| {
                    let mut spans = vec![Span::EMPTY; n];
                    fill(&mut spans, part);
                    spans
                })
                .reduce_with(|mut a, b| {
                    for (x, y) in a.iter_mut().zip(&b) {
                        *x = x.hull(*y);
                    }
                    a
                })
                .unwrap_or_else(|| vec![Span::EMPTY; n])
        };
        TileSpans { tiles_x, spans }
    }

    /// The interval of the tile holding pixel `(px, py)`.
    #[inline(always)]
    pub fn span(&self, px: usize, py: usize) -> Span {
        self.spans[(py / CULL_TILE) * self.tiles_x + px / CULL_TILE]
    }

    /// How many tiles are empty, out of how many.
    pub fn empty_tiles(&self) -> (usize, usize) {
        (
            self.spans.iter().filter(|s| s.is_empty()).count(),
            self.spans.len(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Field;
    use crate::volume::{Grid, Volume, Voxel};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// The row-wise range test gives the node-by-node boxes, in the same order, on
        /// every level, for every sample type the hierarchy codes differently, with
        /// thresholds at sample values (the ranges' ends) and between them.
        #[test]
        fn boxes_equal_the_reference(
            dims in [2usize..=30, 2usize..=30, 2usize..=30],
            seed in any::<u64>(),
            dtype in 0usize..5,
            picks in prop::collection::vec((any::<prop::sample::Index>(), -1.0f64..1.0), 1..4),
        ) {
            let (vals, set) = crate::traversal::leap::fixtures::rising_noise(dims, seed, dtype, &picks);
            let grid = Grid::new(dims, [1.0; 3], [0.0; 3]).unwrap();
            fn check<T: Voxel>(grid: Grid, vals: &[f64], set: &IsoSet) -> Result<(), TestCaseError> {
                let data: Vec<T> = vals.iter().map(|&v| T::from_f64(v)).collect();
                let v = Volume::new(grid, data).unwrap();
                let h = Hierarchy::build(&Field::new(&v));
                for k in 0..h.levels.len() {
                    let a = ActiveBoxes::of_level(&h, k, set);
                    let b = ActiveBoxes::of_level_reference(&h, k, set);
                    prop_assert_eq!(a.shift, b.shift);
                    prop_assert_eq!(a.boxes(), b.boxes(), "level {}", k);
                }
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

        /// Projecting the boxes in parts and joining them gives the spans of one pass,
        /// bit for bit, whatever the parts (perspective and orthographic, eyes inside and
        /// outside the volume, a rotated grid).
        #[test]
        fn parts_join_to_the_spans_of_one_pass(
            seed in any::<u64>(),
            part in 1usize..40,
            eye in prop::array::uniform3(-30.0f64..50.0),
            target in prop::array::uniform3(0.0f64..20.0),
            ortho in any::<bool>(),
            rotated in any::<bool>(),
            side in 5usize..70,
        ) {
            let dims = [21usize, 17, 13];
            let mut r = seed | 1;
            let data: Vec<u8> = (0..dims[0] * dims[1] * dims[2])
                .map(|_| {
                    r ^= r << 13;
                    r ^= r >> 7;
                    r ^= r << 17;
                    (r % 50) as u8
                })
                .collect();
            let grid = if rotated {
                let (c, s) = (0.6f64, 0.8f64);
                Grid::new(dims, [1.0, 1.5, 0.7], [-3.0, 2.0, 1.0])
                    .unwrap()
                    .with_direction([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
                    .unwrap()
            } else {
                Grid::new(dims, [1.0, 1.5, 0.7], [-3.0, 2.0, 1.0]).unwrap()
            };
            let v = Volume::new(grid, data).unwrap();
            let h = Hierarchy::build(&Field::new(&v));
            let boxes = ActiveBoxes::of_level(&h, 0, &IsoSet::one(47.5));
            prop_assume!(boxes.len() > 1);
            let projection = if ortho {
                Projection::Orthographic { height: 25.0 }
            } else {
                Projection::Perspective { fov_deg: 40.0 }
            };
            let Ok(camera) = Camera::look_at(eye, target, [0.0, 0.0, 1.0], projection) else {
                return Ok(());
            };
            let size = (side, side + 3);
            let one = TileSpans::in_parts(&boxes, &grid, &camera, size, boxes.len());
            let parts = TileSpans::in_parts(&boxes, &grid, &camera, size, part);
            let bits = |t: &TileSpans| t.spans.iter().map(|s| (s.t0.to_bits(), s.t1.to_bits())).collect::<Vec<_>>();
            prop_assert_eq!(bits(&one), bits(&parts));
        }
    }
}
