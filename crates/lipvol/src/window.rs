//! One block of a larger volume, rendered so that the blocks' results merge into the
//! whole volume's first-hit image bit for bit (`lipvol.dask` renders a Dask array this way).
//!
//! **Same ray, offset samples.** A block rendered as a volume of its own, with its origin
//! moved to its first sample, would trace `o' - k` instead of `o'`: `p(t) = o' + t d'`
//! then rounds at another magnitude, every cell's local coordinates change in the last
//! bits, and depths (even hits of grazing rays) differ. Here every ray is the *whole*
//! grid's [`IndexRay`] (same `o'`, `d'`, `1/d'`, `[t_min, t_max]`), cells are named by
//! their index in the whole grid, and only the sample reads subtract the block's integer
//! offset (an index, never a coordinate). So a cell of the block is solved from the same
//! corners, the same `box_interval` and the same entry point as in the whole-volume walk:
//! [`CellCubic`](crate::cell::CellCubic) and every crossing it gives are identical.
//!
//! **Which cells.** A block owns the cells `lo..hi` (half-open, whole-grid indices); the
//! blocks of a volume partition its cells, and neighbours share the samples on their common
//! face (the one-sample overlap), so the trilinear field is continuous and each cell's
//! corners are read by exactly one block. The block walks from `t_in` of its closed box
//! `[lo, hi]` (`box_interval`, the formula of every cell) to where the walker leaves it.
//! For a cell inside the box, clipping the ray to the box first changes neither end of the
//! cell's interval (`(k - o) / d` is monotone in `k`), so the block sees each cell's
//! segment exactly as the whole walk does. On an axis the ray does not move along, the
//! whole walk stays in cell `floor(o)` (clamped), so only the block holding that cell
//! walks the ray: a ray lying in a shared face is walked once, by the block the whole
//! walk uses. Cells are skipped when the block's hierarchy (built once over its stored
//! samples) proves their node holds no crossing; a skipped cell leaves the per-ray state
//! unchanged in the whole walk too (its range excludes `T`), and the walker moves by the
//! one boundary rule ([`Walker::leave_box`]) that every exact method uses.
//!
//! **Why the minimum over blocks is the first hit.** The first hit is the first point
//! where `F = f - T` leaves the side the ray started on at its entry into the volume
//! ([`crate::traversal`]'s tracker). Until that hit the state is only that side, so each
//! cell's answer depends on the cubic and the side alone. A block that does not hold the
//! entry does not know the side, so it walks with *both* sides given
//! ([`BlockRay::hit`]: first leaving of "below" and of "above"); the one block whose cells
//! hold the walker's first cell reads the start sample as the whole walk does and reports
//! the side ([`BlockRay::entry`]). For that side `s`, the cells of all blocks in ray order
//! are the whole walk's cells, each block's first reporting cell is the whole walk's first
//! reporting cell among its own, and crossings grow along the ray: so `min_B hit_B(s)` is
//! the whole walk's first hit. A hit on a shared face is reported by the cell before it
//! (its exit) or after it (its entry), whichever the whole walk reports it in, and both
//! blocks hold those cells; both may report it, and then with the same `t`.
//!
//! **Composites** ([`Block::trace_crossings`]). A composite needs every crossing of every
//! iso-value in order, each exactly once, and the crossings query's per-ray state is more
//! than a side: per iso-value the side *and* the last crossing `t_last` (a crossing at
//! `t <= t_last` is suppressed; a cell holding `t_last` is searched from the end of its
//! piece, without the entry test). That state changes only in solved cells, so at a
//! block's first cell it is exactly where the previous block's walk left it
//! ([`BlockCrossings::exit`]). A block walked from that state (`Tracker::with_states`)
//! solves each of its cells with the whole walk's cubic and the whole walk's state, so it
//! reports what the whole walk reports in its cells and nothing else. In particular a
//! crossing exactly on a shared face is counted once, by the block of the cell the whole
//! walk reports it in: in the cell before the face (its last piece end, `F = 0` there or a
//! sign change at `s_n`) it is that block's, and the next block, given `t_last = t` with
//! `t >= t_in` of its first cell, takes the branch that skips its entry test, as the whole
//! walk does; otherwise it is the entry test of the cell after the face, in the next block,
//! which sees the side the previous block left. The block holding the ray's first cell reads
//! the start sample (a value met exactly there is a crossing at `t_min`, as in
//! `Tracker::begin`). The others do not know their state until the block before them has
//! run: each first guesses it from the field at its entry point (right unless a surface
//! meets the face), and `lipvol.dask` chains the blocks in ray order and re-walks each whose
//! guess does not act like the previous block's exit (a `t_last` before the block's box
//! entry acts as none: every cell of the block starts at or after it). Blocks the ray only
//! touches (`t_in == t_out`) hold none of the whole walk's cells (see the code) and are off
//! the ray. `tests/window.rs` chains random splits and compares every ray's crossings with
//! the whole volume's query, bit for bit.
//!
//! **Colour.** The shading gradient at the hit (central differences at the 8 corners of
//! the cell holding it) reads samples up to two beyond the cell, so a block stores a halo
//! of two samples past its cells (clipped to the volume) and shades in whole-grid
//! coordinates with the whole grid's one-sided rule at the volume's faces: the colour of a
//! hit is the same in every block that finds it, and the same as the whole render's.

use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;

use crate::bounds::{f32_down, f32_up};
use crate::camera::Camera;
use crate::crossing::{Crossing, FirstHit, Flow, IsoSet, Sink};
use crate::error::{Error, Result};
use crate::field::{Field, smooth_gradient_of, trilinear, trilinear_gradient};
use crate::hierarchy::{DEFAULT_FIRST_SHIFT, Hierarchy};
use crate::ray::IndexRay;
use crate::shading::Shading;
use crate::stats::{RayLog, RenderStats};
use crate::traversal::Walker;
use crate::traversal::tracker::Tracker;
use crate::volume::{AnyVolume, Grid, Voxel};
use crate::with_volume;

/// Samples a block stores past its cells on every side (clipped to the volume): the
/// shading gradient reads two beyond the cell holding a hit.
pub const HALO: usize = 2;

/// One block of a larger volume: its stored samples (cells plus halo), its hierarchy
/// (built once), and where it lies in the whole grid.
pub struct Block {
    whole: Grid,
    /// Whole-grid index of the first stored sample.
    stored_lo: [usize; 3],
    stored: AnyVolume,
    hierarchy: Hierarchy,
    /// The owned cells `lo..hi`, whole-grid indices.
    lo: [usize; 3],
    hi: [usize; 3],
    /// The partial node ranges that frame the surface ([`Block::surface_cells`]).
    surface: Arc<SurfaceRanges>,
}

/// A block's part of the whole grid's finest hierarchy nodes (shift
/// [`DEFAULT_FIRST_SHIFT`]): the ranges of their samples that belong to the block's owned
/// cells. Enough to frame the surface ([`SurfaceRanges::surface_cells`]) without the
/// block's samples, so a cache may keep it after dropping the block (an eighth of a byte
/// per cell).
#[derive(Clone, Debug)]
pub struct SurfaceRanges {
    /// The whole grid's cells per axis.
    cells: [usize; 3],
    /// The first node meeting the owned cells, and how many per axis.
    node_lo: [usize; 3],
    node_dims: [usize; 3],
    /// Per such node, the value range of its samples that belong to owned cells, rounded
    /// outward to f32 as the hierarchy stores ranges.
    ranges: Vec<[f32; 2]>,
}

impl SurfaceRanges {
    /// The box of whole-grid cells `(lo, hi)` (half-open) covered by the whole grid's
    /// finest hierarchy nodes that meet the block and whose range holds `iso`; `None`
    /// when none does. The union over the blocks of a volume is the index box that
    /// [`crate::view::surface_box`] frames: a node's range is the min/max of its samples,
    /// which is the min/max of the blocks' partial ranges (each holds the node's samples
    /// of one block's cells; the cells partition the node), and `f32_down`/`f32_up` are
    /// monotone, so they commute with that min/max. The partial ranges of one node
    /// overlap (neighbours share the samples of their common face), so `iso` lies in
    /// their union exactly when it lies in one of them.
    pub fn surface_cells(&self, iso: f64) -> Option<([usize; 3], [usize; 3])> {
        let shift = DEFAULT_FIRST_SHIFT;
        let [nx, ny, _] = self.node_dims;
        let cells = self.cells;
        let mut lo = [usize::MAX; 3];
        let mut hi = [0usize; 3];
        let mut any = false;
        for (i, r) in self.ranges.iter().enumerate() {
            if (r[0] as f64) <= iso && iso <= (r[1] as f64) {
                any = true;
                let n = [i % nx, (i / nx) % ny, i / (nx * ny)];
                for a in 0..3 {
                    let c = self.node_lo[a] + n[a];
                    lo[a] = lo[a].min(c << shift);
                    hi[a] = hi[a].max(((c + 1) << shift).min(cells[a]));
                }
            }
        }
        any.then_some((lo, hi))
    }

    /// Bytes held: 8 per node.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.ranges.as_slice())
    }
}

/// What one block found along one ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockRay {
    /// 0: the ray's first cell in the volume is not in this block; 1: it is, and the
    /// start sample is below `T`; 2: above. On the surface at the start, `hit` is the start
    /// for both sides.
    pub entry: u8,
    /// First crossing in this block for a ray that reached it below (`[0]`) or above
    /// (`[1]`) `T`; +inf for none, and for the side the ray does not start on in the
    /// block that holds its entry (that side is not walked there).
    pub hit: [f64; 2],
}

/// A block's part of a frame: the pixels of its screen footprint `x0..x0+w, y0..y0+h`.
#[derive(Clone, Debug)]
pub struct BlockFrame {
    pub x0: usize,
    pub y0: usize,
    pub w: usize,
    pub h: usize,
    /// Per pixel, [`BlockRay::entry`].
    pub entry: Vec<u8>,
    /// Per side, per pixel: the hit parameter (+inf for none).
    pub hit: [Vec<f64>; 2],
    /// Per side, per pixel: RGBA of the hit (the background where none).
    pub rgba: [Vec<u8>; 2],
    /// Cells whose corners this block read, per pixel.
    pub work: Vec<u32>,
    pub stats: RenderStats,
    pub render_seconds: f64,
}

impl Block {
    /// The block of `whole` owning cells `lo..hi`, whose stored samples (`stored`, on its
    /// own grid) start at whole-grid sample `stored_lo`. Checks that the stored samples
    /// cover the cells and lie in the volume, and that they are finite; builds the
    /// hierarchy.
    pub fn new(
        whole: Grid,
        stored_lo: [usize; 3],
        stored: AnyVolume,
        lo: [usize; 3],
        hi: [usize; 3],
    ) -> Result<Block> {
        let dims = stored.grid().dims;
        for a in 0..3 {
            let fits = stored_lo[a] + dims[a] <= whole.dims[a];
            let covers = stored_lo[a] <= lo[a] && hi[a] < stored_lo[a] + dims[a];
            if !(lo[a] < hi[a] && hi[a] < whole.dims[a] && fits && covers) {
                return Err(Error::Invalid(format!(
                    "block cells {lo:?}..{hi:?} from samples {dims:?} at {stored_lo:?} do not fit a volume of {:?} samples",
                    whole.dims
                )));
            }
        }
        if let Some((count, first)) = stored.non_finite() {
            return Err(Error::NonFinite { count, first });
        }
        let hierarchy = with_volume!(&stored, v => Hierarchy::build(&Field::new(v)));
        let shift = DEFAULT_FIRST_SHIFT;
        let node_lo = lo.map(|c| c >> shift);
        let node_dims = [0, 1, 2].map(|a| ((hi[a] - 1) >> shift) + 1 - node_lo[a]);
        let ranges = with_volume!(&stored, v => partial_node_ranges(
            &Field::new(v), stored_lo, lo, hi, node_lo, node_dims, shift
        ));
        let surface = Arc::new(SurfaceRanges {
            cells: whole.cell_dims(),
            node_lo,
            node_dims,
            ranges,
        });
        Ok(Block {
            whole,
            stored_lo,
            stored,
            hierarchy,
            lo,
            hi,
            surface,
        })
    }

    /// The box of whole-grid cells this block's nodes holding `iso` cover
    /// ([`SurfaceRanges::surface_cells`]).
    pub fn surface_cells(&self, iso: f64) -> Option<([usize; 3], [usize; 3])> {
        self.surface.surface_cells(iso)
    }

    /// The partial node ranges (shared: keeping them does not keep the samples).
    pub fn surface_ranges(&self) -> Arc<SurfaceRanges> {
        self.surface.clone()
    }

    /// The owned cells `(lo, hi)`, whole-grid indices, half-open.
    pub fn cells(&self) -> ([usize; 3], [usize; 3]) {
        (self.lo, self.hi)
    }

    /// How many samples the block stores along each axis (cells, overlap and halo).
    pub fn stored_dims(&self) -> [usize; 3] {
        self.stored.grid().dims
    }

    pub fn hierarchy(&self) -> &Hierarchy {
        &self.hierarchy
    }

    /// Bytes held: the stored samples, the hierarchy and the partial node ranges (8 bytes
    /// per finest node: an eighth of a byte per cell, as much as the hierarchy of a u8
    /// volume, so a memory bound must count them; [`block_memory_bytes`] before a build).
    pub fn memory_bytes(&self) -> usize {
        self.stored.byte_size() + self.hierarchy.memory_bytes() + self.surface.memory_bytes()
    }

    /// The pixels whose rays may meet the block's box ([`footprint`]).
    pub fn footprint(
        &self,
        camera: &Camera,
        width: usize,
        height: usize,
    ) -> Option<(usize, usize, usize, usize)> {
        footprint(&self.whole, self.lo, self.hi, camera, width, height)
    }

    /// Renders the block's footprint for threshold `iso` with the headlight `shading`.
    pub fn render(
        &self,
        camera: &Camera,
        width: usize,
        height: usize,
        iso: f64,
        shading: &Shading,
    ) -> Result<BlockFrame> {
        shading.check()?;
        self.render_with(camera, width, height, iso, Some(shading), None)
    }

    /// [`Block::render`] without colours (`rgba` left empty): the depths and sides alone,
    /// for a merge that shades only the hit each pixel keeps ([`Block::shade_pixels`]).
    pub fn render_depths(
        &self,
        camera: &Camera,
        width: usize,
        height: usize,
        iso: f64,
    ) -> Result<BlockFrame> {
        self.render_with(camera, width, height, iso, None, None)
    }

    /// [`Block::render_depths`] tracing only the footprint pixels where `skip` (row-major
    /// over the footprint, `w * h`) is false; a skipped pixel reports what a block missing
    /// the ray does (entry 0, no hit on either side, no work). A merge may skip a pixel
    /// whose merged hit on the entry side is already `<=` [`entry_bounds`] (see there for
    /// why that leaves the merged first hit and its owner unchanged).
    pub fn render_depths_skipping(
        &self,
        camera: &Camera,
        width: usize,
        height: usize,
        iso: f64,
        skip: &[bool],
    ) -> Result<BlockFrame> {
        let (_, _, w, h) = self
            .footprint(camera, width, height)
            .unwrap_or((0, 0, 0, 0));
        if skip.len() != w * h {
            return Err(Error::Invalid(format!(
                "render_depths_skipping: {} skip flags for a {w} x {h} footprint",
                skip.len()
            )));
        }
        self.render_with(camera, width, height, iso, None, Some(skip))
    }

    /// The colours of hits at parameters `ts` of the rays through pixels `pixels`
    /// (row-major indices into the `width x height` image), RGBA per pixel: exactly what
    /// [`Block::render`] gives for those hits (the same ray, the same whole-grid gradient
    /// at `IndexRay::at(t)`). Each `t` must be a hit this block reported for that pixel.
    pub fn shade_pixels(
        &self,
        camera: &Camera,
        (width, height): (usize, usize),
        pixels: &[u64],
        ts: &[f64],
        shading: &Shading,
    ) -> Result<Vec<u8>> {
        crate::render::check_image_size(width, height)?;
        shading.check()?;
        let n = (width * height) as u64;
        if pixels.len() != ts.len()
            || pixels.iter().any(|&p| p >= n)
            || ts.iter().any(|t| !t.is_finite())
        {
            return Err(Error::Invalid(format!(
                "shade_pixels: {} pixels (each below {n}) and {} finite hit parameters",
                pixels.len(),
                ts.len()
            )));
        }
        let out: Vec<[u8; 4]> = with_volume!(&self.stored, v => {
            let field = Field::new(v);
            pixels
                .par_iter()
                .zip(ts.par_iter())
                .map(|(&p, &t)| {
                    let (px, py) = ((p % width as u64) as usize, (p / width as u64) as usize);
                    let ray = camera.ray(px, py, width, height);
                    match IndexRay::new(&self.whole, &ray) {
                        Some(iray) => shading.shade(self.gradient(&field, iray.at(t)), ray.dir),
                        None => shading.background,
                    }
                })
                .collect()
        });
        Ok(out.concat())
    }

    fn render_with(
        &self,
        camera: &Camera,
        width: usize,
        height: usize,
        iso: f64,
        shading: Option<&Shading>,
        skip: Option<&[bool]>,
    ) -> Result<BlockFrame> {
        crate::render::check_image_size(width, height)?;
        let isos = IsoSet::single(iso)?;
        let start = Instant::now();
        let (x0, y0, w, h) = self
            .footprint(camera, width, height)
            .unwrap_or((0, 0, 0, 0));
        let rows: Vec<_> = (y0..y0 + h)
            .into_par_iter()
            .map(|py| with_volume!(&self.stored, v => self.render_row(&Field::new(v), camera, (width, height), py, (x0, w), &isos, shading, skip.map(|s| &s[(py - y0) * w..(py - y0 + 1) * w]))))
            .collect();
        let mut frame = BlockFrame {
            x0,
            y0,
            w,
            h,
            entry: Vec::with_capacity(w * h),
            hit: [Vec::with_capacity(w * h), Vec::with_capacity(w * h)],
            rgba: [Vec::with_capacity(4 * w * h), Vec::with_capacity(4 * w * h)],
            work: Vec::with_capacity(w * h),
            stats: RenderStats::default(),
            render_seconds: 0.0,
        };
        for row in rows {
            frame.entry.extend(row.entry);
            for s in 0..2 {
                frame.hit[s].extend(&row.hit[s]);
                frame.rgba[s].extend(&row.rgba[s]);
            }
            frame.work.extend(row.work);
            frame.stats.merge(&row.stats);
        }
        frame.render_seconds = start.elapsed().as_secs_f64();
        Ok(frame)
    }

    #[allow(clippy::too_many_arguments)]
    fn render_row<T: Voxel>(
        &self,
        field: &Field<'_, T>,
        camera: &Camera,
        (width, height): (usize, usize),
        py: usize,
        (x0, w): (usize, usize),
        isos: &IsoSet,
        shading: Option<&Shading>,
        skip: Option<&[bool]>,
    ) -> Row {
        let mut row = Row::default();
        for px in x0..x0 + w {
            if skip.is_some_and(|s| s[px - x0]) {
                // What a block the ray misses reports (`trace`'s `none`); shading is
                // never asked with `skip` (`render_depths_skipping`).
                row.entry.push(0);
                for s in 0..2 {
                    row.hit[s].push(f64::INFINITY);
                }
                row.work.push(0);
                continue;
            }
            let ray = camera.ray(px, py, width, height);
            let mut log = RayLog::new();
            let found = IndexRay::new(&self.whole, &ray)
                .map(|iray| (self.trace(field, &iray, isos, &mut log), iray));
            let (entry, hit) = found.map_or((0, [f64::INFINITY; 2]), |(r, _)| (r.entry, r.hit));
            row.entry.push(entry);
            for s in 0..2 {
                row.hit[s].push(hit[s]);
                let Some(shading) = shading else {
                    continue;
                };
                let px = match found {
                    Some((_, iray)) if hit[s].is_finite() => {
                        shading.shade(self.gradient(field, iray.at(hit[s])), ray.dir)
                    }
                    _ => shading.background,
                };
                row.rgba[s].extend_from_slice(&px);
            }
            row.work.push(log.samples);
            let any = hit.iter().any(|t| t.is_finite());
            row.stats.add(
                &log,
                found.is_some(),
                any,
                found.map_or(0.0, |(_, r)| r.cells_per_t),
            );
        }
        row
    }

    /// The whole-grid cell box of the level-`k` node holding stored cell `local` (clipped
    /// to the stored cells): what a walk leaves in one move when that node holds no crossing.
    fn node_box(&self, local: [usize; 3], k: usize) -> ([i64; 3], [i64; 3]) {
        let shift = self.hierarchy.levels[k].shift;
        let stored_cells = self.stored.grid().cell_dims();
        let (mut lo, mut hi) = ([0; 3], [0; 3]);
        for a in 0..3 {
            let s = self.stored_lo[a] as i64;
            let l = ((local[a] as i64) >> shift) << shift;
            lo[a] = s + l;
            hi[a] = s + (l + (1 << shift)).min(stored_cells[a] as i64);
        }
        (lo, hi)
    }

    /// The 8 corners of whole-grid cell `c` (inside the stored samples).
    #[inline(always)]
    fn corners<T: Voxel>(&self, field: &Field<'_, T>, c: [i64; 3]) -> [f64; 8] {
        let s = self.stored_lo;
        field.corners([
            c[0] as usize - s[0],
            c[1] as usize - s[1],
            c[2] as usize - s[2],
        ])
    }

    /// The world shading gradient at whole-grid index point `p`, as
    /// [`crate::Prepared::gradient`] gives it on the whole volume.
    fn gradient<T: Voxel>(&self, field: &Field<'_, T>, p: [f64; 3]) -> [f64; 3] {
        let s = self.stored_lo;
        let at = |i: usize, j: usize, k: usize| field.at(i - s[0], j - s[1], k - s[2]);
        let g = smooth_gradient_of(at, self.whole.dims, self.whole.spacing, p);
        self.whole.gradient_to_world(g)
    }

    /// This block's answer for one ray of the whole grid (see the module notes); merge
    /// the blocks' answers with [`first_hit`].
    pub fn trace_ray(&self, ray: &IndexRay, iso: f64) -> Result<BlockRay> {
        let isos = IsoSet::single(iso)?;
        Ok(
            with_volume!(&self.stored, v => self.trace(&Field::new(v), ray, &isos, &mut RayLog::new())),
        )
    }

    fn trace<T: Voxel>(
        &self,
        field: &Field<'_, T>,
        ray: &IndexRay,
        isos: &IsoSet,
        log: &mut RayLog,
    ) -> BlockRay {
        let none = BlockRay {
            entry: 0,
            hit: [f64::INFINITY; 2],
        };
        let cells = self.whole.cell_dims();
        let lo = self.lo.map(|v| v as i64);
        let hi = self.hi.map(|v| v as i64);
        let inside = |c: [i64; 3]| (0..3).all(|a| lo[a] <= c[a] && c[a] < hi[a]);
        // On an axis the ray does not move along, the whole walk stays in the cell
        // `cell_at` names; only the block holding it walks the ray.
        let first = ray.cell_at(ray.t_min, cells);
        if (0..3).any(|a| ray.d[a] == 0.0 && !(lo[a] <= first[a] && first[a] < hi[a])) {
            return none;
        }
        let mut entry = 0;
        if inside(first) {
            // The whole walk's start sample (`Probe::read` on the first cell).
            let corners = self.corners(field, first);
            let p = ray.at(ray.t_min);
            let local = [0, 1, 2].map(|a| p[a] - first[a] as f64);
            let value = trilinear(&corners, local);
            log.sample(ray.t_min);
            if value == isos.values()[0] {
                return BlockRay {
                    entry: 1,
                    hit: [ray.t_min; 2],
                };
            }
            entry = if value > isos.values()[0] { 2 } else { 1 };
        }
        let (t_in, t_out) = ray.box_interval(lo, hi);
        if t_in > t_out {
            return BlockRay { entry, ..none };
        }
        let mut w = Walker::start_in(ray, t_in, lo, hi, cells);
        let mut sinks = [FirstHit::default(), FirstHit::default()];
        let [below, above] = &mut sinks;
        let mut trackers = [
            Tracker::on_side(isos, false, ray.t_min, ray.t_max, below),
            Tracker::on_side(isos, true, ray.t_min, ray.t_max, above),
        ];
        // The block holding the entry knows the side: the other side's answer is never
        // read (the merge takes the side from this block), so it is neither walked nor
        // shaded.
        let mut done = match entry {
            1 => [false, true],
            2 => [true, false],
            _ => [false, false],
        };
        let levels = &self.hierarchy.levels;
        let s = self.stored_lo.map(|v| v as i64);
        let iso = isos.values()[0];
        loop {
            let c = w.cell();
            let local = [0, 1, 2].map(|a| (c[a] - s[a]) as usize);
            let empty_level = (0..levels.len())
                .take_while(|&k| !levels[k].may_contain_cell(local, iso))
                .last();
            let moved = match empty_level {
                None => {
                    let corners = self.corners(field, c);
                    log.sample(w.t());
                    for k in 0..2 {
                        if !done[k] && trackers[k].solve_cell(ray, c, &corners) == Flow::Stop {
                            done[k] = true;
                        }
                    }
                    if done[0] && done[1] {
                        break;
                    }
                    w.leave_box(ray, c, [c[0] + 1, c[1] + 1, c[2] + 1])
                }
                Some(k) => {
                    // The largest node around `c` that holds no crossing.
                    let (nlo, nhi) = self.node_box(local, k);
                    w.leave_box(ray, nlo, nhi)
                }
            };
            if !moved || !inside(w.cell()) {
                break;
            }
        }
        log.exit(t_out);
        let hit = sinks.map(|s| s.hit.map_or(f64::INFINITY, |c| c.t));
        BlockRay { entry, hit }
    }
}

/// The pixels whose rays may meet the whole-grid cell box `lo..hi` (a block's
/// [`Block::footprint`], known before its samples are read): the bounding rectangle of its
/// corners' projections, one pixel wider each side (the whole image when a corner is
/// not in front of a perspective eye). `None` when it is off the image.
pub fn footprint(
    whole: &Grid,
    lo: [usize; 3],
    hi: [usize; 3],
    camera: &Camera,
    width: usize,
    height: usize,
) -> Option<(usize, usize, usize, usize)> {
    let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for corner in 0..8 {
        let pick = |a: usize| (if corner >> a & 1 == 1 { hi[a] } else { lo[a] }) as f64;
        let world = whole.index_to_world([pick(0), pick(1), pick(2)]);
        let Some((fx, fy, _)) = camera.project(world, width, height) else {
            return Some((0, 0, width, height));
        };
        (x_lo, x_hi, y_lo, y_hi) = (x_lo.min(fx), x_hi.max(fx), y_lo.min(fy), y_hi.max(fy));
    }
    // Pixel p's ray passes through p + 0.5; keep every p within a pixel of the box.
    let span = |lo: f64, hi: f64, n: usize| -> Option<(usize, usize)> {
        let a = (lo - 1.5).floor().max(0.0);
        let b = (hi + 0.5).ceil().min(n as f64);
        (a.is_finite() && b.is_finite() && a < b).then_some((a as usize, b as usize))
    };
    let (x0, x1) = span(x_lo, x_hi, width)?;
    let (y0, y1) = span(y_lo, y_hi, height)?;
    Some((x0, y0, x1 - x0, y1 - y0))
}

/// Pixels `(x0, y0, w, h)` of an image: a block's footprint.
pub type PixelRect = (usize, usize, usize, usize);

/// Per pixel of the block box `lo..hi`'s [`footprint`] (row-major, `w * h`, with the
/// footprint itself): a lower bound on every hit a block owning those cells reports for
/// that pixel's ray *unless it holds the ray's entry* — the closed box's entry `t_in`
/// (`IndexRay::box_interval`), `+inf` where the block reports nothing (the whole grid's
/// ray misses the volume, or the ray misses the box). Known before the block is read.
///
/// **Why it bounds the hits.** A block not holding the walker's first cell reports only
/// crossings found by [`Block::trace`]'s walk, and every one lies in a cell `c` inside
/// the box, at `t_in(c) + s` with `s >= 0` (`solve_iso`: the cell's entry, the segment
/// start `t0 >= t_in(c)`, or `t_in(c)` plus a refined offset in the cell's pieces). The
/// cell's entry is `max(t_min, near_a(c))` over the moving axes and the box's is
/// `max(t_min, near_a(box))`; `near_a = (k - o_a) / d_a` for the face `k` of the slab
/// nearer the eye, and the rounded `(k - o) * (1/d)` is monotone in `k`, so the cell's
/// slab lies in the box's and `near_a(c) >= near_a(box)` after rounding too. Hence every
/// reported `t >= t_in(c) >= t_in(box)`. The block holding the first cell may also
/// report the start sample's hit at `t_min`, below `t_in(box)`: so the bound holds only
/// for the other blocks, and a merge uses it only at pixels whose entry side is known
/// (then the entry block, the only one reporting it, has been merged already).
///
/// **Why a merge may skip those pixels.** Let `t*` be the merged hit on the entry side
/// `s` after some blocks, and `t* <= t_in(box)`. This block's `hit(s) >= t_in(box) >= t*`,
/// and the merge (`lipvol.dask._fold`) replaces the hit and its owner only for a strictly
/// nearer one, so merging this block changes neither — ties `hit(s) == t*` included: the
/// first block to reach `t*` stays the owner, in either path. Its `entry` is 0, so the
/// entry side is unchanged too. By induction over the merge order the entry, the entry
/// side's hit and its owner (hence the colour the owner gives) are those of the merge
/// without skipping, in any order; only the other side's hit, which nothing reads, and
/// the work counts differ.
pub fn entry_bounds(
    whole: &Grid,
    lo: [usize; 3],
    hi: [usize; 3],
    camera: &Camera,
    width: usize,
    height: usize,
) -> Option<(PixelRect, Vec<f64>)> {
    let (x0, y0, w, h) = footprint(whole, lo, hi, camera, width, height)?;
    let blo = lo.map(|v| v as i64);
    let bhi = hi.map(|v| v as i64);
    let bounds: Vec<f64> = (y0..y0 + h)
        .into_par_iter()
        .flat_map_iter(|py| {
            (x0..x0 + w).map(move |px| {
                let ray = camera.ray(px, py, width, height);
                match IndexRay::new(whole, &ray) {
                    Some(iray) => {
                        let (t_in, t_out) = iray.box_interval(blo, bhi);
                        if t_in > t_out { f64::INFINITY } else { t_in }
                    }
                    None => f64::INFINITY,
                }
            })
        })
        .collect();
    Some(((x0, y0, w, h), bounds))
}

/// A key ordering blocks nearest first for `camera`: for a perspective eye the distance
/// from the eye to the box `lo..hi`'s world corners' bounding box (0 inside it), for an
/// orthographic one the least depth of its corners along the view direction. Only the
/// order of a merge depends on it, never its result (see [`entry_bounds`]).
pub fn near_key(whole: &Grid, lo: [usize; 3], hi: [usize; 3], camera: &Camera) -> f64 {
    let mut bmin = [f64::INFINITY; 3];
    let mut bmax = [f64::NEG_INFINITY; 3];
    let mut depth = f64::INFINITY;
    for corner in 0..8 {
        let pick = |a: usize| (if corner >> a & 1 == 1 { hi[a] } else { lo[a] }) as f64;
        let p = whole.index_to_world([pick(0), pick(1), pick(2)]);
        for a in 0..3 {
            bmin[a] = bmin[a].min(p[a]);
            bmax[a] = bmax[a].max(p[a]);
        }
        depth = depth.min(
            (0..3)
                .map(|a| (p[a] - camera.eye[a]) * camera.forward[a])
                .sum(),
        );
    }
    match camera.projection {
        crate::camera::Projection::Orthographic { .. } => depth,
        _ => (0..3)
            .map(|a| {
                let d = (bmin[a] - camera.eye[a])
                    .max(camera.eye[a] - bmax[a])
                    .max(0.0);
                d * d
            })
            .sum::<f64>()
            .sqrt(),
    }
}

/// What a block owning cells `lo..hi` and storing `stored_dims` samples of `dtype` will
/// hold, known before its samples are read (a cache bounded in bytes plans with it):
/// `(held, peak, ranges)`, where `held` is [`Block::memory_bytes`] once built (the
/// samples, the hierarchy's stored levels, 8 bytes per partial node range), `peak` the
/// most [`Block::new`] holds at once (the samples, the hierarchy build's peak, the ranges)
/// and `ranges` its [`SurfaceRanges::memory_bytes`].
pub fn block_memory_bytes(
    stored_dims: [usize; 3],
    dtype: crate::volume::DType,
    lo: [usize; 3],
    hi: [usize; 3],
) -> (u64, u64, u64) {
    let samples = stored_dims.iter().map(|&n| n as u64).product::<u64>() * dtype.size() as u64;
    let cells = stored_dims.map(|n| n.saturating_sub(1).max(1));
    let planned = Hierarchy::planned_memory(cells, dtype);
    let shift = DEFAULT_FIRST_SHIFT;
    let nodes: u64 = (0..3)
        .map(|a| (((hi[a].max(1) - 1) >> shift) + 1 - (lo[a] >> shift)) as u64)
        .product();
    let ranges = nodes * std::mem::size_of::<[f32; 2]>() as u64;
    (
        samples + planned.stored_bytes + ranges,
        samples + planned.build_peak_bytes + ranges,
        ranges,
    )
}

/// The crossings query's state for one iso-value at a point of a ray, as
/// `Tracker::states` hands it on: the side (`Some(true)` above; `None` until known after
/// an on-surface start) and the last crossing (crossings are reported only after it).
pub type IsoSide = (Option<bool>, f64);

/// The local opacity at which a block stops gathering a composite's crossings. Every
/// crossing the whole walk composites lies before the point where *its* opacity reaches
/// [`crate::integrator::OPAQUE`]; along one ray it has composited at least this block's
/// crossings so far, on top of an opacity `A_in >= 0`, so in exact arithmetic its
/// `1 - A = (1 - A_in) prod (1 - a_k) <= 1 - A_local`. The margin (0.995 against 0.99)
/// dwarfs the rounding of a few dozen steps (relative 1e-16 each), so once the block's
/// own opacity is past it the whole walk has stopped at or before this crossing: the
/// crossings after it are never read.
pub const STOP_LOCAL: f64 = 0.995;

/// One crossing of a composite, shaded: its parameter, iso index and linear colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadedCrossing {
    pub t: f64,
    pub iso: usize,
    pub rgb: [f64; 3],
}

/// What one block found along one ray for a composite ([`Block::trace_crossings`]).
#[derive(Clone, Debug, PartialEq)]
pub struct BlockCrossings {
    /// Whether the whole walk passes through this block's cells; when false nothing else
    /// is meaningful (the ray misses the box, or lies in a plane the whole walk walks in
    /// another block: see the module notes).
    pub on: bool,
    /// Whether the ray's first cell in the volume is here (the entry state is then the
    /// whole walk's, read from the start sample).
    pub holds_entry: bool,
    /// The ray's parameter interval in the block's closed box. The blocks' cells
    /// partition the volume's and a ray's cells come in ray order, so the segments of
    /// the blocks on a ray are disjoint intervals, met in the order of `(t_in, t_out)`.
    pub t_in: f64,
    pub t_out: f64,
    /// The state the walk started with: the start sample's (`holds_entry`), the one given,
    /// or (neither) a guess from the field at the block's entry point, to be checked
    /// against the previous block's `exit`.
    pub entry: Vec<IsoSide>,
    /// The state where the walk left the block (meaningless when `stopped`).
    pub exit: Vec<IsoSide>,
    /// The walk stopped inside the block (the local opacity reached [`STOP_LOCAL`], or
    /// the ray ended): no later block's crossings count on this ray.
    pub stopped: bool,
    /// The crossings, in the whole walk's order, each shaded as the whole render shades it.
    pub crossings: Vec<ShadedCrossing>,
}

/// A composite's per-surface style, by iso index of the set: opacity and linear colour.
pub type Style = (f64, [f64; 3]);

/// Gathers a block's crossings, shaded, and its local opacity.
struct Gather<'a, 'f, T: Voxel> {
    block: &'a Block,
    field: &'a Field<'f, T>,
    ray: &'a IndexRay,
    dir: [f64; 3],
    styles: &'a [Style],
    shading: &'a Shading,
    alpha: f64,
    stopped: bool,
    out: Vec<ShadedCrossing>,
}

impl<T: Voxel> Sink for Gather<'_, '_, T> {
    fn crossing(&mut self, c: Crossing) -> Flow {
        let (a, base) = self.styles[c.iso];
        // What `Look::shade` gives a headlight composite: the whole grid's gradient at
        // the crossing, Blinn-Phong with the surface's colour.
        let grad = self.block.gradient(self.field, self.ray.at(c.t));
        let rgb = self.shading.shade_linear(grad, self.dir, base);
        self.out.push(ShadedCrossing {
            t: c.t,
            iso: c.iso,
            rgb,
        });
        self.alpha += (1.0 - self.alpha) * a;
        if self.alpha >= STOP_LOCAL {
            self.stopped = true;
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
}

impl Block {
    /// Samples a block walked for a composite, per ray of `pixels` (row-major indices
    /// into the `width x height` image): its crossings of `isos`, shaded with `styles`
    /// (by iso index) under the headlight `shading`, and the state at its ends
    /// ([`Block::trace_crossings`]); `given[i]` is the entry state of ray `i` when known.
    #[allow(clippy::too_many_arguments)]
    pub fn render_crossings(
        &self,
        camera: &Camera,
        (width, height): (usize, usize),
        pixels: &[u64],
        isos: &IsoSet,
        styles: &[Style],
        shading: &Shading,
        given: Option<&[Vec<IsoSide>]>,
    ) -> Result<Vec<(BlockCrossings, u32)>> {
        crate::render::check_image_size(width, height)?;
        shading.check()?;
        let n = (width * height) as u64;
        if styles.len() != isos.len()
            || pixels.iter().any(|&p| p >= n)
            || given
                .is_some_and(|g| g.len() != pixels.len() || g.iter().any(|s| s.len() != isos.len()))
        {
            return Err(Error::Invalid(format!(
                "render_crossings: {} pixels (each below {n}), a style per iso-value ({} for {}), and an entry state per pixel and iso-value",
                pixels.len(),
                styles.len(),
                isos.len()
            )));
        }
        Ok(with_volume!(&self.stored, v => {
            let field = Field::new(v);
            pixels
                .par_iter()
                .enumerate()
                .map(|(i, &p)| {
                    let (px, py) = ((p % width as u64) as usize, (p / width as u64) as usize);
                    let ray = camera.ray(px, py, width, height);
                    let mut log = RayLog::new();
                    let found = match IndexRay::new(&self.whole, &ray) {
                        Some(iray) => self.trace_crossings_with(
                            &field,
                            &iray,
                            ray.dir,
                            isos,
                            styles,
                            shading,
                            given.map(|g| &g[i][..]),
                            &mut log,
                        ),
                        None => BlockCrossings::off(),
                    };
                    (found, log.samples)
                })
                .collect()
        }))
    }

    /// This block's part of a composite along one ray of the whole grid (world direction
    /// `dir`): see [`Block::render_crossings`].
    #[allow(clippy::too_many_arguments)]
    pub fn trace_crossings(
        &self,
        ray: &IndexRay,
        dir: [f64; 3],
        isos: &IsoSet,
        styles: &[Style],
        shading: &Shading,
        given: Option<&[IsoSide]>,
    ) -> BlockCrossings {
        with_volume!(&self.stored, v => self.trace_crossings_with(
            &Field::new(v), ray, dir, isos, styles, shading, given, &mut RayLog::new()
        ))
    }

    /// The composite walk (see the module notes, *Composites*).
    #[allow(clippy::too_many_arguments)]
    fn trace_crossings_with<T: Voxel>(
        &self,
        field: &Field<'_, T>,
        ray: &IndexRay,
        dir: [f64; 3],
        isos: &IsoSet,
        styles: &[Style],
        shading: &Shading,
        given: Option<&[IsoSide]>,
        log: &mut RayLog,
    ) -> BlockCrossings {
        let cells = self.whole.cell_dims();
        let lo = self.lo.map(|v| v as i64);
        let hi = self.hi.map(|v| v as i64);
        let inside = |c: [i64; 3]| (0..3).all(|a| lo[a] <= c[a] && c[a] < hi[a]);
        let first = ray.cell_at(ray.t_min, cells);
        if (0..3).any(|a| ray.d[a] == 0.0 && !(lo[a] <= first[a] && first[a] < hi[a])) {
            return BlockCrossings::off();
        }
        let holds_entry = inside(first);
        let (t_in, t_out) = ray.box_interval(lo, hi);
        // A block the ray only touches (`t_in == t_out`: through an edge or corner of its
        // box, or at the ray's end) holds none of the whole walk's cells: where two axes'
        // faces are met at one `t`, [`Walker::leave_box`] steps both at once (its exit
        // and this box's entry are the same formula, `(k - o) / d`), so the cell between
        // is never solved. Walking it here would solve a cell the whole walk skips and
        // could report a crossing twice.
        if !holds_entry && t_in >= t_out {
            return BlockCrossings::off();
        }
        let mut sink = Gather {
            block: self,
            field,
            ray,
            dir,
            styles,
            shading,
            alpha: 0.0,
            stopped: false,
            out: Vec::new(),
        };
        let values = isos.values();
        let mut w = Walker::start_in(ray, t_in, lo, hi, cells);
        // The entry state. In the block holding the ray's first cell it is
        // `Tracker::begin`'s: the start sample fixes each side, and a value met exactly
        // there is a crossing at `t_min` in the direction the field moves.
        let entry: Vec<IsoSide> = if holds_entry {
            let corners = self.corners(field, first);
            let p = ray.at(ray.t_min);
            let local = [0, 1, 2].map(|a| p[a] - first[a] as f64);
            let value = trilinear(&corners, local);
            log.sample(ray.t_min);
            let mut entry = Vec::with_capacity(values.len());
            for (i, &iso) in values.iter().enumerate() {
                if value != iso {
                    entry.push((Some(value > iso), f64::NEG_INFINITY));
                } else {
                    entry.push((None, ray.t_min));
                    if sink.stopped {
                        continue;
                    }
                    let g = trilinear_gradient(&corners, local);
                    let slope = g[0] * ray.d[0] + g[1] * ray.d[1] + g[2] * ray.d[2];
                    let c = Crossing {
                        t: ray.t_min,
                        iso: i,
                        rising: slope >= 0.0,
                    };
                    sink.crossing(c);
                }
            }
            entry
        } else if let Some(g) = given {
            g.to_vec()
        } else {
            // A guess, checked by the merge against the previous block's exit: the side
            // of the field at the block's entry point (read in the block's first cell).
            let c = w.cell();
            let corners = self.corners(field, c);
            let p = ray.at(w.t());
            let local = [0, 1, 2].map(|a| p[a] - c[a] as f64);
            let value = trilinear(&corners, local);
            values
                .iter()
                .map(|&iso| (Some(value > iso), f64::NEG_INFINITY))
                .collect()
        };
        let mut result = BlockCrossings {
            on: true,
            holds_entry,
            t_in,
            t_out,
            entry: entry.clone(),
            exit: entry.clone(),
            stopped: sink.stopped,
            crossings: Vec::new(),
        };
        if sink.stopped || (holds_entry && t_in > t_out) {
            result.stopped = sink.stopped;
            result.crossings = sink.out;
            return result;
        }
        let mut ended = false;
        let exit = {
            let mut tracker = Tracker::with_states(isos, &entry, ray.t_min, ray.t_max, &mut sink);
            let levels = &self.hierarchy.levels;
            let s = self.stored_lo.map(|v| v as i64);
            loop {
                let c = w.cell();
                let local = [0, 1, 2].map(|a| (c[a] - s[a]) as usize);
                let empty_level = (0..levels.len())
                    .take_while(|&k| {
                        let (a, b) = levels[k].range(levels[k].index_of_cell(local));
                        !isos.any_in(a, b)
                    })
                    .last();
                let moved = match empty_level {
                    None => {
                        let corners = self.corners(field, c);
                        log.sample(w.t());
                        if tracker.solve_cell(ray, c, &corners) == Flow::Stop {
                            ended = true;
                            break;
                        }
                        w.leave_box(ray, c, [c[0] + 1, c[1] + 1, c[2] + 1])
                    }
                    Some(k) => {
                        let (nlo, nhi) = self.node_box(local, k);
                        w.leave_box(ray, nlo, nhi)
                    }
                };
                if !moved {
                    ended = true;
                    break;
                }
                if !inside(w.cell()) {
                    break;
                }
            }
            tracker.states()
        };
        log.exit(t_out);
        result.exit = exit;
        // The sink stopped, the segment ended in a cell, or the ray left the volume: no
        // later block has anything for this ray.
        result.stopped = sink.stopped || ended;
        result.crossings = sink.out;
        result
    }
}

impl BlockCrossings {
    fn off() -> BlockCrossings {
        BlockCrossings {
            on: false,
            holds_entry: false,
            t_in: f64::INFINITY,
            t_out: f64::INFINITY,
            entry: Vec::new(),
            exit: Vec::new(),
            stopped: false,
            crossings: Vec::new(),
        }
    }
}

/// The whole volume's first hit from every block's answer for one ray: the side comes
/// from the block holding the ray's entry (the largest `entry`; the others report 0),
/// the hit is the least of the blocks' hits for that side. `None` for a miss (or when no
/// block held the entry: the ray misses the volume). The order of the answers does not
/// matter, so a tree reduction may combine them in any grouping.
pub fn first_hit(answers: impl IntoIterator<Item = BlockRay>) -> Option<f64> {
    let mut entry = 0;
    let mut hit = [f64::INFINITY; 2];
    for a in answers {
        entry = entry.max(a.entry);
        for s in 0..2 {
            hit[s] = hit[s].min(a.hit[s]);
        }
    }
    let t = hit[(entry.max(1) - 1) as usize];
    (entry > 0 && t.is_finite()).then_some(t)
}

/// Per whole-grid node of shift `shift` from `node_lo` (`node_dims` of them), the range of
/// the samples of the owned cells `lo..hi` that lie in the node, rounded outward to f32.
fn partial_node_ranges<T: Voxel>(
    field: &Field<'_, T>,
    stored_lo: [usize; 3],
    lo: [usize; 3],
    hi: [usize; 3],
    node_lo: [usize; 3],
    node_dims: [usize; 3],
    shift: u32,
) -> Vec<[f32; 2]> {
    let [nx, ny, nz] = node_dims;
    let s = stored_lo;
    (0..nz)
        .into_par_iter()
        .flat_map_iter(|z| (0..ny).flat_map(move |y| (0..nx).map(move |x| [x, y, z])))
        .map(|n| {
            // The node's cells among the owned ones, and their corner samples (inclusive).
            let span = |a: usize| {
                let c0 = (node_lo[a] + n[a]) << shift;
                (c0.max(lo[a]), (c0 + (1 << shift)).min(hi[a]))
            };
            let ((i0, i1), (j0, j1), (k0, k1)) = (span(0), span(1), span(2));
            let (mut mn, mut mx) = (f64::INFINITY, f64::NEG_INFINITY);
            for k in k0..=k1 {
                for j in j0..=j1 {
                    for i in i0..=i1 {
                        let v = field.at(i - s[0], j - s[1], k - s[2]);
                        mn = mn.min(v);
                        mx = mx.max(v);
                    }
                }
            }
            [f32_down(mn), f32_up(mx)]
        })
        .collect()
}

#[derive(Default)]
struct Row {
    entry: Vec<u8>,
    hit: [Vec<f64>; 2],
    rgba: [Vec<u8>; 2],
    work: Vec<u32>,
    stats: RenderStats,
}
