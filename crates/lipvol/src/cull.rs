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
//! active node's box of cells, grown by one cell on every side (not clipped to the
//! volume), is kept in index space ([`ActiveBoxes`]); the level is the finest one with at
//! most [`MAX_BOXES`] nodes, so that projecting them costs little next to the frame.
//!
//! **Per frame** ([`TileSpans::new`]), each padded box `P` is projected into the image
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
//! `delta = sigma_min(D) min_a s_a` from `P`'s faces (one cell). The ray passes through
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
//! `delta` (a cell) dwarfs the rounding of these formulas (relative `1e-15`), so the
//! argument survives floating point unless the eye is some `1e13` cells away.
//!
//! The padding is that margin and nothing else: in exact arithmetic the node boxes
//! themselves would do (a crossing lies in its node's closed box), so no test can tell
//! it is there; `tests/culling.rs` checks the rest (images and depths bit for bit with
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

use crate::camera::{Camera, Projection, dot, norm, sub};
use crate::crossing::IsoSet;
use crate::hierarchy::Hierarchy;
use crate::volume::Grid;

/// Tile side in pixels (a band of the render loop, [`crate::render::BAND`] rows, holds two
/// rows of tiles). 4 rather than 8 (session 7): on the lobster's interactive frames it
/// traces 4-7% fewer rays for 0.6 M more instructions of projection, -1 to -2.5% of the
/// frame's instructions (docs/PERFORMANCE.md, "the interactive frame").
pub const CULL_TILE: usize = 4;

/// The most nodes of the level whose active boxes are projected (the finest level with at
/// most this many nodes is used).
pub const MAX_BOXES: usize = 1 << 14;

/// The padded index-space boxes of the active nodes of one hierarchy level for an iso-set.
#[derive(Clone, Debug)]
pub struct ActiveBoxes {
    /// `(lo, hi)` corners in index coordinates, one cell outside the node's cells.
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
    pub fn of_level(hierarchy: &Hierarchy, k: usize, isos: &IsoSet) -> ActiveBoxes {
        let level = &hierarchy.levels[k];
        let (s, d, cd) = (level.shift, level.dims, hierarchy.cell_dims);
        let mut boxes = Vec::new();
        for i in 0..level.len() {
            let (lo, hi) = level.range(i);
            if !isos.any_in(lo, hi) {
                continue;
            }
            let n = [i % d[0], (i / d[0]) % d[1], i / (d[0] * d[1])];
            let lo = std::array::from_fn(|a| (n[a] << s) as f64 - 1.0);
            let hi = std::array::from_fn(|a| (((n[a] + 1) << s).min(cd[a])) as f64 + 1.0);
            boxes.push((lo, hi));
        }
        ActiveBoxes { boxes, shift: s }
    }

    /// How many boxes.
    pub fn len(&self) -> usize {
        self.boxes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }
}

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

    /// The smallest span holding both.
    #[inline(always)]
    fn hull(self, o: Span) -> Span {
        Span {
            t0: self.t0.min(o.t0),
            t1: self.t1.max(o.t1),
        }
    }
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
        let tiles_x = width.div_ceil(CULL_TILE);
        let tiles_y = height.div_ceil(CULL_TILE);
        let mut spans = vec![Span::EMPTY; tiles_x * tiles_y];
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
        for &(lo, hi) in &boxes.boxes {
            let mut rect = [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ];
            let mut bounded = true;
            let (mut depth_lo, mut depth_hi) = (f64::INFINITY, f64::NEG_INFINITY);
            let mut dist_hi: f64 = 0.0;
            for b in 0..8 {
                let p = [0, 1, 2].map(|a| if (b >> a) & 1 == 1 { hi[a] } else { lo[a] });
                let w = grid.index_to_world(p);
                let r = sub(w, camera.eye);
                let z = dot(r, camera.forward);
                depth_lo = depth_lo.min(z);
                depth_hi = depth_hi.max(z);
                dist_hi = dist_hi.max(norm(r));
                match camera.project(w, width, height) {
                    // A corner whose projection overflowed (a depth that underflows next
                    // to its lateral offset) bounds nothing: `min`/`max` would drop a NaN.
                    Some((fx, fy, _)) if fx.is_finite() && fy.is_finite() => {
                        rect = [
                            rect[0].min(fx),
                            rect[1].min(fy),
                            rect[2].max(fx),
                            rect[3].max(fy),
                        ];
                    }
                    _ => bounded = false,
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
                    t1: dist_hi,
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
