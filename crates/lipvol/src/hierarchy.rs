//! The Lipschitz octree: a max-pyramid of cell bounds (NOTES.md section 3, paper eq. 8).
//!
//! ```text
//! L_m(x, y, z) = max_{i,j,k in {0,1}} L_{m-1}(2x+i, 2y+j, 2z+k)
//! ```
//!
//! applied per component (the per-axis bounds `Lx, Ly, Lz`, the isotropic bound) and to the
//! value range (min of mins, max of maxes). Level `m` has `ceil(n_{m-1} / 2)` nodes per axis
//! (no padding); node `x` of level `m` covers cells `x*2^m .. min((x+1)*2^m, n_cells)`, so
//! the node holding cell `c` is `c >> m`. Nothing here depends on the threshold: build once,
//! render any iso-value.
//!
//! Level 0 (single cells) is not stored: a traversal that reaches a cell reads its 8
//! corners anyway and derives the cell's bounds from them ([`CellBounds::from_corners`]).
//! The stored levels start at `first_shift` (1 by default) and go up to a single root node.
//!
//! Every stored number is rounded outward to f32 (ranges widened, bounds raised), so a
//! stored bound is never smaller than the true one.

use std::time::Instant;

use rayon::prelude::*;

use crate::bounds::{CellBounds, f32_down, f32_up, isotropic_bound};
use crate::field::Field;
use crate::volume::Voxel;

/// Bounds of one node: a box of up to `2^m` cells per side.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C)]
pub struct Node {
    pub min: f32,
    pub max: f32,
    /// Index-space per-axis Lipschitz bounds (max edge difference along x, y, z).
    pub axis: [f32; 3],
    /// World-space isotropic bound: the max over the node's cells of each cell's own
    /// `sqrt(Gx^2 + Gy^2 + Gz^2)` (not computed from `axis`, which may mix cells).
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

    fn from_cell(b: &CellBounds, inv_spacing: [f64; 3]) -> Node {
        Node {
            min: f32_down(b.min),
            max: f32_up(b.max),
            axis: [f32_up(b.axis[0]), f32_up(b.axis[1]), f32_up(b.axis[2])],
            iso: f32_up(b.isotropic(inv_spacing)),
        }
    }
}

/// One stored level of the pyramid.
#[derive(Clone, Debug)]
pub struct Level {
    /// log2 of the node side in cells.
    pub shift: u32,
    /// Nodes per axis.
    pub dims: [usize; 3],
    pub nodes: Vec<Node>,
}

impl Level {
    /// The node holding cell `c` (each coordinate inside the cell grid).
    #[inline(always)]
    pub fn node_of_cell(&self, c: [usize; 3]) -> &Node {
        let s = self.shift;
        let (x, y, z) = (c[0] >> s, c[1] >> s, c[2] >> s);
        &self.nodes[x + self.dims[0] * (y + self.dims[1] * z)]
    }

    #[inline(always)]
    pub fn node(&self, x: usize, y: usize, z: usize) -> &Node {
        &self.nodes[x + self.dims[0] * (y + self.dims[1] * z)]
    }
}

/// The threshold-independent pyramid of bounds over a volume's cells.
#[derive(Clone, Debug)]
pub struct Hierarchy {
    /// Cells per axis (`dims - 1`).
    pub cell_dims: [usize; 3],
    /// Stored levels, finest first; the last has one node.
    pub levels: Vec<Level>,
    /// Bounds of the whole volume (equal to the root node, also for a single-cell volume).
    pub root: Node,
    /// Wall-clock time of the build.
    pub build_seconds: f64,
}

impl Hierarchy {
    /// Builds the pyramid with stored levels from `2^1`-cell nodes up.
    pub fn build<T: Voxel>(field: &Field<'_, T>) -> Hierarchy {
        Self::build_from(field, 1)
    }

    /// Builds the pyramid whose finest stored level has nodes of `2^first_shift` cells.
    pub fn build_from<T: Voxel>(field: &Field<'_, T>, first_shift: u32) -> Hierarchy {
        let start = Instant::now();
        let cell_dims = field.cell_dims();
        let inv_spacing = inv(field.spacing());
        let first_shift = first_shift.max(1);
        let mut levels = Vec::new();

        let dims = halve(cell_dims, first_shift);
        let plane = dims[0] * dims[1];
        let mut nodes = vec![Node::EMPTY; plane * dims[2]];
        nodes
            .par_chunks_mut(plane)
            .enumerate()
            .for_each(|(z, row)| {
                let side = 1usize << first_shift;
                for y in 0..dims[1] {
                    for x in 0..dims[0] {
                        let mut n = Node::EMPTY;
                        for ck in (z * side)..((z + 1) * side).min(cell_dims[2]) {
                            for cj in (y * side)..((y + 1) * side).min(cell_dims[1]) {
                                for ci in (x * side)..((x + 1) * side).min(cell_dims[0]) {
                                    let b = CellBounds::from_corners(&field.corners([ci, cj, ck]));
                                    n.merge(&Node::from_cell(&b, inv_spacing));
                                }
                            }
                        }
                        row[x + dims[0] * y] = n;
                    }
                }
            });
        levels.push(Level {
            shift: first_shift,
            dims,
            nodes,
        });

        while levels.last().map(|l| l.dims != [1, 1, 1]).unwrap_or(false) {
            let child = levels.last().expect("non-empty");
            let dims = halve(child.dims, 1);
            let plane = dims[0] * dims[1];
            let mut nodes = vec![Node::EMPTY; plane * dims[2]];
            nodes
                .par_chunks_mut(plane)
                .enumerate()
                .for_each(|(z, row)| {
                    for y in 0..dims[1] {
                        for x in 0..dims[0] {
                            let mut n = Node::EMPTY;
                            for cz in (2 * z)..(2 * z + 2).min(child.dims[2]) {
                                for cy in (2 * y)..(2 * y + 2).min(child.dims[1]) {
                                    for cx in (2 * x)..(2 * x + 2).min(child.dims[0]) {
                                        n.merge(child.node(cx, cy, cz));
                                    }
                                }
                            }
                            row[x + dims[0] * y] = n;
                        }
                    }
                });
            let shift = child.shift + 1;
            levels.push(Level { shift, dims, nodes });
        }
        let root = levels.last().expect("at least one level").nodes[0];
        Hierarchy {
            cell_dims,
            levels,
            root,
            build_seconds: start.elapsed().as_secs_f64(),
        }
    }

    /// Number of levels counting the (implicit) cell level.
    pub fn level_count(&self) -> usize {
        self.levels.len() + 1
    }

    /// Bytes of stored nodes.
    pub fn memory_bytes(&self) -> usize {
        self.levels
            .iter()
            .map(|l| l.nodes.len() * std::mem::size_of::<Node>())
            .sum()
    }

    /// The finest stored level whose node holding cell `c` has bounds `(range, axis)`;
    /// convenience for tests.
    pub fn node_at(&self, level: usize, c: [usize; 3]) -> &Node {
        self.levels[level].node_of_cell(c)
    }

    /// Bounds over the whole volume from first principles (the global method's bound).
    pub fn global_bounds(&self) -> CellBounds {
        CellBounds {
            min: self.root.min as f64,
            max: self.root.max as f64,
            axis: self.root.axis_f64(),
        }
    }

    /// The root's isotropic bound (world units).
    pub fn global_isotropic(&self) -> f64 {
        self.root.iso as f64
    }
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

/// The isotropic bound recomputed from per-axis index-space bounds; exposed for tests.
pub fn isotropic_of(axis: [f64; 3], spacing: [f64; 3]) -> f64 {
    isotropic_bound(axis, inv(spacing))
}
