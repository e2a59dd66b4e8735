//! `macrocell`: what production CPU renderers do for iso-surfaces of structured volumes
//! (Open VKL's structured-volume interval and hit iterators; OpenVDB's
//! `VolumeRayIntersector`): one flat grid of value ranges over blocks of `8^3` cells, a
//! 3-D DDA over the blocks, and point sampling with root refinement inside the blocks that
//! may hold the surface. It is here as the practical reference the exact methods compete
//! with (NOTES.md section 8), not as an exact method.
//!
//! - **Grid** ([`MacrocellGrid`]): block `b` covers cells `8 b .. 8 b + 8` (clipped to the
//!   volume; no padding, NOTES.md section 3) and stores the min and max of the samples at
//!   their corners, rounded outward to f32, so its range contains every value of the
//!   trilinear field there (NOTES.md section 2). It does not depend on `T`: the
//!   [`crate::Scene`] builds it once, on first use, and reports that time by
//!   [`crate::Scene::macrocell_build_seconds`] rather than per threshold.
//! - **Skipping**: a block whose range excludes `T` is left to its exit
//!   ([`crate::traversal::Walker::leave_node`] with shift 3: the blocks are the walker's
//!   aligned nodes of 8 cells).
//! - **Sampling**: inside an active block the field is sampled at the block's entry, every
//!   [`MethodOptions::step`] cells of index-space distance (0.5 by default), and at the
//!   block's exit. A sample that has left the side of `T` the ray started on (equal counts
//!   as left) brackets a crossing with the previous sample; 20 bisection steps on the
//!   trilinear field shrink the bracket (to `step / 2^20` cells) and a last secant step
//!   inside it gives the hit. Because f is continuous and a skipped block never reaches
//!   `T`, the first sample of a block after a skip is always on the starting side, so
//!   brackets never need to span skipped space.
//!
//! Inexact, like `march`: two crossings between samples are missed, and the root is the
//! bisection's, not the exact cubic's (close to `dda`'s, not bitwise equal).
//!
//! Field samples: one per sampling point (block entries are not sampled again when the
//! previous sample was taken there); the bisection evaluations refine a root already found
//! and, like the exact cell test's cubic evaluations, are not counted. Block range look-ups
//! are not field samples.

use std::time::Instant;

use rayon::prelude::*;

use super::{Traversal, Unsupported, Walker};
use crate::bounds::{f32_down, f32_up};
use crate::cell::StartSide;
use crate::crossing::{Segment, Sink};
use crate::field::Field;
use crate::hierarchy::halve;
use crate::method::MethodOptions;
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

/// log2 of the block side in cells.
pub const BLOCK_SHIFT: u32 = 3;

/// Bisection steps of the root refinement.
pub const BISECTION_STEPS: u32 = 20;

/// Value ranges of `8^3`-cell blocks, x fastest.
#[derive(Clone, Debug)]
pub struct MacrocellGrid {
    /// Blocks per axis.
    pub dims: [usize; 3],
    /// `[min, max]` per block.
    ranges: Vec<[f32; 2]>,
    /// Wall-clock time of the build.
    pub build_seconds: f64,
}

impl MacrocellGrid {
    pub fn build<T: Voxel>(field: &Field<'_, T>) -> MacrocellGrid {
        let start = Instant::now();
        let cells = field.cell_dims();
        let dims = halve(cells, BLOCK_SHIFT);
        let side = 1usize << BLOCK_SHIFT;
        let plane = dims[0] * dims[1];
        let mut ranges = vec![[f32::INFINITY, f32::NEG_INFINITY]; plane * dims[2]];
        ranges
            .par_chunks_mut(plane)
            .enumerate()
            .for_each(|(bz, row)| {
                for by in 0..dims[1] {
                    for bx in 0..dims[0] {
                        // Samples at the corners of the block's cells: inclusive upper end.
                        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                        for k in bz * side..=((bz + 1) * side).min(cells[2]) {
                            for j in by * side..=((by + 1) * side).min(cells[1]) {
                                for i in bx * side..=((bx + 1) * side).min(cells[0]) {
                                    let v = field.at(i, j, k);
                                    lo = lo.min(v);
                                    hi = hi.max(v);
                                }
                            }
                        }
                        row[bx + dims[0] * by] = [f32_down(lo), f32_up(hi)];
                    }
                }
            });
        MacrocellGrid {
            dims,
            ranges,
            build_seconds: start.elapsed().as_secs_f64(),
        }
    }

    /// Whether the block holding cell `c` may hold the surface (inclusive range test).
    #[inline(always)]
    pub fn may_contain(&self, c: [usize; 3], iso: f64) -> bool {
        let (x, y, z) = (
            c[0] >> BLOCK_SHIFT,
            c[1] >> BLOCK_SHIFT,
            c[2] >> BLOCK_SHIFT,
        );
        let [lo, hi] = self.ranges[x + self.dims[0] * (y + self.dims[1] * z)];
        (lo as f64) <= iso && iso <= (hi as f64)
    }

    pub fn memory_bytes(&self) -> usize {
        self.ranges.len() * std::mem::size_of::<[f32; 2]>()
    }
}

pub struct Macrocell<'a, T: Voxel> {
    field: Field<'a, T>,
    grid: &'a MacrocellGrid,
    iso: f64,
    step: f64,
}

impl<'a, T: Voxel> Macrocell<'a, T> {
    pub fn new(
        field: Field<'a, T>,
        grid: &'a MacrocellGrid,
        iso: f64,
        options: &MethodOptions,
    ) -> Self {
        Macrocell {
            field,
            grid,
            iso,
            step: options.step.max(MethodOptions::MIN_STEP),
        }
    }

    /// `f - iso` at ray parameter `t`.
    #[inline(always)]
    fn gap(&self, ray: &IndexRay, t: f64) -> f64 {
        self.field.value(ray.at(t)) - self.iso
    }

    /// Bisection on `[a, b]` (`fa` on the starting side, `fb` across), then one secant step
    /// inside the final bracket.
    fn refine(
        &self,
        ray: &IndexRay,
        side: StartSide,
        mut a: f64,
        mut fa: f64,
        mut b: f64,
        mut fb: f64,
    ) -> f64 {
        for _ in 0..BISECTION_STEPS {
            let m = 0.5 * (a + b);
            let fm = self.gap(ray, m);
            if side.crossed(fm) {
                b = m;
                fb = fm;
            } else {
                a = m;
                fa = fm;
            }
        }
        let denom = fa - fb;
        if denom != 0.0 {
            (a + (b - a) * (fa / denom)).clamp(a, b)
        } else {
            b
        }
    }
}

impl<T: Voxel> Traversal for Macrocell<'_, T> {
    /// A sampling method answers first hits only.
    fn crossings(
        &self,
        _: &IndexRay,
        _: &Segment,
        _: &mut dyn Sink,
        _: &mut RayLog,
    ) -> Result<(), Unsupported> {
        Err(Unsupported)
    }

    fn first_hit(&self, ray: &IndexRay, log: &mut RayLog) -> Option<f64> {
        let mut w = Walker::start(ray, self.field.cell_dims());
        let f0 = self.gap(ray, ray.t_min);
        log.sample(ray.t_min);
        let side = match StartSide::of(f0, 0.0) {
            Some(s) => s,
            None => return Some(ray.t_min),
        };
        let dt = self.step / ray.cells_per_t;
        // The last sample.
        let (mut ta, mut fa) = (ray.t_min, f0);
        loop {
            if self.grid.may_contain(w.cell_usize(), self.iso) {
                let (t0, t1) = (w.t(), w.node_exit(ray, BLOCK_SHIFT));
                let mut j = 0u64;
                loop {
                    let t = if j == 0 {
                        t0
                    } else {
                        (t0 + j as f64 * dt).min(t1)
                    };
                    j += 1;
                    if t > ta {
                        let f = self.gap(ray, t);
                        log.sample(t);
                        if side.crossed(f) {
                            return Some(self.refine(ray, side, ta, fa, t, f));
                        }
                        ta = t;
                        fa = f;
                    }
                    if t >= t1 {
                        break;
                    }
                }
            }
            if !w.leave_node(ray, BLOCK_SHIFT) {
                if ta < ray.t_max {
                    log.exit(ray.t_max);
                }
                return None;
            }
        }
    }
}
