//! Property tests (proptest) of the mathematics every traversal relies on
//! (NOTES.md sections 1-3 and 6):
//!
//! 1. sampled gradients and directional derivatives of a cell never exceed its bounds, in
//!    index and in world units, and the per-axis bounds are attained (they are exact);
//! 2. trilinear interpolation and its gradient against the corner values, eq. 5 and
//!    finite differences; the field's value, analytic gradient and shading gradient;
//! 3. the hierarchy's max invariant on random non-power-of-two volumes: every node bounds
//!    the cells it covers, is tight (the f32 next to the exact bound, outward; a quantised
//!    isotropic bound within one quantum) and the
//!    level dimensions are the ceil-halving;
//! 4. the exact cell test: the segment cubic and its first root against brute-force
//!    sampling of the trilinear field;
//! 5. clipping of rays to the volume's box.
//!
//! Properties whose interesting cases could be rare count them and require a minimum, so
//! that none passes vacuously.

mod common;

use std::cell::Cell;

use common::Rng;
use lipvol::bounds::{CellBounds, directional_bound, isotropic_bound};
use lipvol::cell::{SegmentCubic, StartSide};
use lipvol::field::{Field, trilinear, trilinear_gradient};
use lipvol::hierarchy::{DEFAULT_FIRST_SHIFT, Hierarchy, Level, Node, inv};
use lipvol::ray::{IndexRay, Ray};
use lipvol::{Grid, Volume, Voxel};
use proptest::prelude::*;
use proptest::test_runner::{TestCaseError, TestRunner};

const CASES: u32 = 256;

/// Relative slack for floating-point rounding in bound checks (the expected error is a few
/// ulps, about 1e-15).
const REL: f64 = 1e-12;

fn config() -> ProptestConfig {
    ProptestConfig {
        // Failures are reported with their minimal input; nothing is written to the tree.
        failure_persistence: None,
        ..ProptestConfig::with_cases(CASES)
    }
}

/// Runs `test` on `CASES` inputs drawn from `strategy` (with shrinking on failure), for the
/// properties that count their non-trivial cases afterwards.
fn run_cases<S: Strategy>(strategy: S, test: impl Fn(S::Value) -> Result<(), TestCaseError>) {
    let mut runner = TestRunner::new(config());
    if let Err(e) = runner.run(&strategy, test) {
        panic!("{e}");
    }
}

// ---------------------------------------------------------------------------------------
// Small vector helpers.

fn axpy(p: [f64; 3], s: f64, d: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|a| p[a] + s * d[a])
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    a.map(|x| x / n)
}

fn unit(a: usize) -> [f64; 3] {
    let mut e = [0.0; 3];
    e[a] = 1.0;
    e
}

/// Largest absolute value: the scale for value tolerances.
fn mag(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
}

/// Paper eq. 5 written out as the sum over the 8 corners, independent of
/// [`trilinear`]'s nested lerps.
fn eq5(v: &[f64; 8], [u, vv, w]: [f64; 3]) -> f64 {
    (0..8)
        .map(|q| {
            let (a, b, c) = (q & 1, (q >> 1) & 1, (q >> 2) & 1);
            let wu = if a == 1 { u } else { 1.0 - u };
            let wv = if b == 1 { vv } else { 1.0 - vv };
            let ww = if c == 1 { w } else { 1.0 - w };
            wu * wv * ww * v[q]
        })
        .sum()
}

// ---------------------------------------------------------------------------------------
// Strategies.

/// Cell corners (indexed `a + 2b + 4c`): real-valued, integer-valued (u8/i16-like data),
/// binary masks, nearly constant and constant.
fn corners() -> impl Strategy<Value = [f64; 8]> {
    prop_oneof![
        4 => prop::array::uniform8(-1000.0f64..1000.0),
        4 => prop::array::uniform8(-255i32..=255).prop_map(|a| a.map(f64::from)),
        1 => prop::array::uniform8(any::<bool>())
            .prop_map(|a| a.map(|b| if b { 255.0 } else { 0.0 })),
        1 => (-1000.0f64..1000.0, prop::array::uniform8(-1e-6f64..1e-6))
            .prop_map(|(c, e)| e.map(|x| c + x)),
        1 => (-255i32..=255).prop_map(|c| [f64::from(c); 8]),
    ]
}

/// A local coordinate in `[0, 1]`, often exactly on a face.
fn unit_coord() -> impl Strategy<Value = f64> + Clone {
    prop_oneof![6 => 0.0f64..=1.0, 1 => Just(0.0), 1 => Just(1.0)]
}

fn local_point() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(unit_coord())
}

/// Anisotropic spacing, sometimes unit.
fn spacing() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(prop_oneof![3 => 0.05f64..20.0, 1 => Just(1.0)])
}

/// A unit world direction, sometimes along an axis.
fn unit_dir() -> impl Strategy<Value = [f64; 3]> {
    prop_oneof![
        4 => prop::array::uniform3(-1.0f64..1.0)
            .prop_filter("non-degenerate direction", |d| norm(*d) > 1e-3)
            .prop_map(normalize),
        1 => (0usize..3, any::<bool>()).prop_map(|(a, neg)| {
            let mut d = [0.0; 3];
            d[a] = if neg { -1.0 } else { 1.0 };
            d
        }),
    ]
}

/// Sample types of the random volumes.
#[derive(Clone, Copy, Debug)]
enum Kind {
    U8,
    I16,
    F32,
    /// Values f32 cannot hold: the stored bounds must round outward.
    F64,
}

/// A recipe for a random volume: generated from a seed so that big volumes shrink cheaply.
#[derive(Clone, Copy, Debug)]
struct VolumeSpec {
    dims: [usize; 3],
    spacing: [f64; 3],
    kind: Kind,
    /// 0 noise, 1 smooth, 2 sparse spikes, 3 constant, 4 wide exponents.
    style: u8,
    seed: u64,
}

fn volume_spec(max_dim: usize) -> impl Strategy<Value = VolumeSpec> {
    (
        prop::array::uniform3(2usize..=max_dim),
        spacing(),
        prop_oneof![
            Just(Kind::U8),
            Just(Kind::I16),
            Just(Kind::F32),
            Just(Kind::F64)
        ],
        prop_oneof![3 => Just(0u8), 2 => Just(1u8), 2 => Just(2u8), 1 => Just(3u8), 1 => Just(4u8)],
        any::<u64>(),
    )
        .prop_map(|(dims, spacing, kind, style, seed)| VolumeSpec {
            dims,
            spacing,
            kind,
            style,
            seed,
        })
}

impl VolumeSpec {
    fn grid(&self) -> Grid {
        Grid::new(self.dims, self.spacing, [0.0; 3]).unwrap()
    }

    /// The sample values (before conversion to the sample type).
    fn values(&self) -> Vec<f64> {
        let (lo, hi) = match self.kind {
            Kind::U8 => (0.0, 255.0),
            Kind::I16 => (-32768.0, 32767.0),
            Kind::F32 | Kind::F64 => (-1e4, 1e4),
        };
        let mut rng = Rng(self.seed | 1);
        let [nx, ny, nz] = self.dims;
        let background = rng.range(lo, hi);
        let freq: [f64; 3] = std::array::from_fn(|_| rng.range(0.1, 1.5));
        let mut out = Vec::with_capacity(nx * ny * nz);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let x = match self.style {
                        0 => rng.range(lo, hi),
                        1 => {
                            let s = (freq[0] * i as f64).sin()
                                + (freq[1] * j as f64).cos()
                                + (freq[2] * k as f64).sin();
                            lo + (hi - lo) * (s + 3.0) / 6.0
                        }
                        2 => {
                            if rng.unit() < 0.03 {
                                if rng.unit() < 0.5 { lo } else { hi }
                            } else {
                                background
                            }
                        }
                        3 => background,
                        _ => {
                            let sign = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
                            sign * rng.range(1.0, 2.0) * 2f64.powi(rng.below(80) as i32 - 40)
                        }
                    };
                    out.push(x);
                }
            }
        }
        out
    }

    fn build<T: Voxel>(&self) -> Volume<T> {
        let data = self.values().into_iter().map(T::from_f64).collect();
        Volume::new(self.grid(), data).unwrap()
    }
}

// ---------------------------------------------------------------------------------------
// 1. Cell bounds against sampled derivatives.

proptest! {
    #![proptest_config(config())]

    /// `|df/du| <= Lx` etc. in index units, `|grad f| <= L` in world units, directional
    /// derivatives below the directional bound and below `L`, values within `[min, max]`;
    /// and the per-axis bounds are attained on the cell's edges (so they are not vacuous).
    #[test]
    fn derivatives_never_exceed_cell_bounds(
        v in corners(),
        p in local_point(),
        s in spacing(),
        d in unit_dir(),
    ) {
        let b = CellBounds::from_corners(&v);
        let scale = mag(&v);
        prop_assert_eq!(b.min, v.iter().copied().fold(f64::INFINITY, f64::min));
        prop_assert_eq!(b.max, v.iter().copied().fold(f64::NEG_INFINITY, f64::max));

        let g = trilinear_gradient(&v, p);
        for (a, &ga) in g.iter().enumerate() {
            prop_assert!(
                ga.abs() <= b.axis[a] * (1.0 + REL),
                "axis {}: |df| = {} > L = {}", a, ga.abs(), b.axis[a]
            );
            // The bound is the maximum over the four edges along `a`, attained there.
            let mut on_edges: f64 = 0.0;
            for e in 0..4 {
                let mut q = p;
                let (o1, o2) = ((a + 1) % 3, (a + 2) % 3);
                q[o1] = (e & 1) as f64;
                q[o2] = (e >> 1) as f64;
                on_edges = on_edges.max(trilinear_gradient(&v, q)[a].abs());
            }
            prop_assert!(
                (on_edges - b.axis[a]).abs() <= REL * b.axis[a],
                "axis {}: max over edges {} != L = {}", a, on_edges, b.axis[a]
            );
        }

        let inv_s = inv(s);
        let gw: [f64; 3] = std::array::from_fn(|a| g[a] * inv_s[a]);
        let iso = b.isotropic(inv_s);
        prop_assert_eq!(iso, isotropic_bound(b.axis, inv_s));
        prop_assert!(norm(gw) <= iso * (1.0 + REL), "|grad| = {} > L = {}", norm(gw), iso);

        // Along a unit world direction: the index-space direction is d / s.
        let abs_dir: [f64; 3] = std::array::from_fn(|a| (d[a] * inv_s[a]).abs());
        let dd = dot(gw, d).abs();
        let dir_bound = directional_bound(b.axis, abs_dir);
        prop_assert!(dd <= dir_bound * (1.0 + REL), "|grad.d| = {} > directional {}", dd, dir_bound);
        prop_assert!(dd <= iso * (1.0 + REL), "|grad.d| = {} > isotropic {}", dd, iso);
        // Cauchy-Schwarz: for one cell the directional bound never exceeds L.
        prop_assert!(dir_bound <= iso * (1.0 + REL), "directional {} > isotropic {}", dir_bound, iso);

        let f = trilinear(&v, p);
        let slack = REL * scale;
        prop_assert!(b.min - slack <= f && f <= b.max + slack, "f = {} outside [{}, {}]", f, b.min, b.max);
        prop_assert!(b.may_contain(f.clamp(b.min, b.max)));
    }
}

// ---------------------------------------------------------------------------------------
// 2. Trilinear interpolation and the field's gradients.

proptest! {
    #![proptest_config(config())]

    /// Trilinear interpolation reproduces the corners (exactly for integer data) and
    /// equals eq. 5 written as a sum.
    #[test]
    fn trilinear_interpolates_corners(v in corners(), p in local_point()) {
        let scale = mag(&v);
        let integral = v.iter().all(|x| x.fract() == 0.0);
        for q in 0..8 {
            let c = [(q & 1) as f64, ((q >> 1) & 1) as f64, ((q >> 2) & 1) as f64];
            let f = trilinear(&v, c);
            if integral {
                prop_assert_eq!(f, v[q], "corner {}", q);
            } else {
                prop_assert!((f - v[q]).abs() <= REL * scale, "corner {}: {} != {}", q, f, v[q]);
            }
        }
        let (f, e) = (trilinear(&v, p), eq5(&v, p));
        prop_assert!((f - e).abs() <= REL * scale, "trilinear {} != eq. 5 {}", f, e);
    }

    /// The analytic gradient equals central differences of `trilinear` (which are exact up
    /// to rounding, as the interpolant is linear in each variable).
    #[test]
    fn trilinear_gradient_matches_finite_differences(v in corners(), p in local_point()) {
        let g = trilinear_gradient(&v, p);
        let h = 1e-3;
        // Rounding of f (a few ulps of the corners) divided by 2h.
        let tol = 1e-9 * mag(&v);
        for (a, &ga) in g.iter().enumerate() {
            let fd = (trilinear(&v, axpy(p, h, unit(a))) - trilinear(&v, axpy(p, -h, unit(a))))
                / (2.0 * h);
            prop_assert!((fd - ga).abs() <= tol, "axis {}: analytic {} vs difference {}", a, ga, fd);
        }
    }

    /// `Field::value`, `analytic_gradient`, `sample_gradient` and `smooth_gradient` on a
    /// random small volume: consistent with eq. 5 on the raw samples, with finite
    /// differences away from cell faces, continuous across faces where they should be, and
    /// the shading gradient at a lattice sample is that sample's central difference.
    #[test]
    fn field_consistent_with_samples(spec in volume_spec(6), point_seed in any::<u64>()) {
        let mut rng = Rng(point_seed | 1);
        match spec.kind {
            Kind::U8 => check_field(&spec.build::<u8>(), &mut rng)?,
            Kind::I16 => check_field(&spec.build::<i16>(), &mut rng)?,
            Kind::F32 => check_field(&spec.build::<f32>(), &mut rng)?,
            Kind::F64 => check_field(&spec.build::<f64>(), &mut rng)?,
        }
    }
}

fn check_field<T: Voxel>(vol: &Volume<T>, rng: &mut Rng) -> Result<(), TestCaseError> {
    let g = *vol.grid();
    let field = Field::new(vol);
    let raw: Vec<f64> = vol.samples().iter().map(|x| x.to_f64()).collect();
    let at = |i: usize, j: usize, k: usize| raw[g.index(i, j, k)];
    let corners_of = |c: [usize; 3]| -> [f64; 8] {
        std::array::from_fn(|q| at(c[0] + (q & 1), c[1] + ((q >> 1) & 1), c[2] + ((q >> 2) & 1)))
    };
    let scale = mag(&raw);
    let cells = g.cell_dims();

    for _ in 0..8 {
        let c: [usize; 3] = std::array::from_fn(|a| rng.below(cells[a]));
        let frac: [f64; 3] = std::array::from_fn(|_| rng.range(0.01, 0.99));
        let p: [f64; 3] = std::array::from_fn(|a| c[a] as f64 + frac[a]);
        prop_assert_eq!(field.cell_of(p), c);
        prop_assert_eq!(field.corners(c), corners_of(c));

        let f = field.value(p);
        let e = eq5(&corners_of(c), frac);
        prop_assert!(
            (f - e).abs() <= REL * scale,
            "value {} != eq. 5 {} at {:?}",
            f,
            e,
            p
        );

        let grad = field.analytic_gradient(p);
        let h = 1e-4;
        for (a, &ga) in grad.iter().enumerate() {
            let fd =
                (field.value(axpy(p, h, unit(a))) - field.value(axpy(p, -h, unit(a)))) / (2.0 * h);
            prop_assert!(
                (fd - ga).abs() <= 1e-9 * scale,
                "axis {} at {:?}: analytic {} vs difference {}",
                a,
                p,
                ga,
                fd
            );
        }

        // Across an interior face: the value is continuous (C0), and so is the shading
        // gradient (interpolated sample gradients), unlike the analytic gradient.
        let a = rng.below(3);
        if cells[a] >= 2 {
            let i = 1 + rng.below(cells[a] - 1);
            let mut q = p;
            q[a] = i as f64;
            let mut below = c;
            below[a] = i - 1;
            let mut local = frac;
            local[a] = 1.0;
            let (fq, fb) = (field.value(q), eq5(&corners_of(below), local));
            prop_assert!(
                (fq - fb).abs() <= REL * scale,
                "value jumps across face: {} vs {}",
                fq,
                fb
            );

            let gmag = (0..raw.len()).fold(0.0f64, |m, n| {
                let (i, j, k) = (
                    n % g.dims[0],
                    (n / g.dims[0]) % g.dims[1],
                    n / (g.dims[0] * g.dims[1]),
                );
                m.max(mag(&field.sample_gradient(i, j, k)))
            });
            let s_on = field.smooth_gradient(q);
            let s_off = field.smooth_gradient(axpy(q, -1e-9, unit(a)));
            for b in 0..3 {
                prop_assert!(
                    (s_on[b] - s_off[b]).abs() <= 1e-6 * gmag,
                    "shading gradient jumps across face: {:?} vs {:?}",
                    s_on,
                    s_off
                );
            }
        }
    }

    // Every lattice sample: the central (one-sided at the faces) difference in world units,
    // and the shading gradient there equals it.
    for k in 0..g.dims[2] {
        for j in 0..g.dims[1] {
            for i in 0..g.dims[0] {
                let idx = [i, j, k];
                let sg = field.sample_gradient(i, j, k);
                for a in 0..3 {
                    let lo = idx[a].saturating_sub(1);
                    let hi = (idx[a] + 1).min(g.dims[a] - 1);
                    let (mut plo, mut phi) = (idx, idx);
                    plo[a] = lo;
                    phi[a] = hi;
                    let want = (at(phi[0], phi[1], phi[2]) - at(plo[0], plo[1], plo[2]))
                        / ((hi - lo) as f64 * g.spacing[a]);
                    prop_assert!(
                        (sg[a] - want).abs() <= 1e-14 * want.abs(),
                        "sample gradient {:?} axis {}: {} != {}",
                        idx,
                        a,
                        sg[a],
                        want
                    );
                }
                let sm = field.smooth_gradient([i as f64, j as f64, k as f64]);
                prop_assert_eq!(sm, sg, "shading gradient at sample {:?}", idx);
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// 3. The hierarchy's max invariant.

/// Exact (f64) bounds over a set of cells, from the raw samples.
#[derive(Clone, Copy, Debug)]
struct Exact {
    min: f64,
    max: f64,
    axis: [f64; 3],
    iso: f64,
    cells: usize,
}

impl Exact {
    const EMPTY: Exact = Exact {
        min: f64::INFINITY,
        max: f64::NEG_INFINITY,
        axis: [0.0; 3],
        iso: 0.0,
        cells: 0,
    };

    fn merge(&mut self, o: &Exact) {
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
        for a in 0..3 {
            self.axis[a] = self.axis[a].max(o.axis[a]);
        }
        self.iso = self.iso.max(o.iso);
        self.cells += o.cells;
    }
}

/// `x` is the smallest f32 `>= exact` (rounded outward, and tight).
fn is_f32_up(x: f32, exact: f64) -> bool {
    x as f64 >= exact && (x.next_down() as f64) < exact
}

/// `x` is the largest f32 `<= exact`.
fn is_f32_down(x: f32, exact: f64) -> bool {
    x as f64 <= exact && (x.next_up() as f64) > exact
}

/// `iso_step`: the quantum of a quantised isotropic bound (0 where it is stored as f32).
fn check_node(
    node: &Node,
    e: &Exact,
    integral: bool,
    iso_step: f64,
    what: &str,
) -> Result<(), TestCaseError> {
    prop_assert!(e.cells > 0, "{}: covers no cell", what);
    // The invariant: the node bounds every cell it covers ...
    prop_assert!(
        node.min as f64 <= e.min,
        "{}: min {} > {}",
        what,
        node.min,
        e.min
    );
    prop_assert!(
        node.max as f64 >= e.max,
        "{}: max {} < {}",
        what,
        node.max,
        e.max
    );
    for a in 0..3 {
        prop_assert!(
            node.axis[a] as f64 >= e.axis[a],
            "{}: axis {} {} < {}",
            what,
            a,
            node.axis[a],
            e.axis[a]
        );
    }
    prop_assert!(
        node.iso as f64 >= e.iso,
        "{}: iso {} < {}",
        what,
        node.iso,
        e.iso
    );
    // ... and is the exact bound rounded outward to the next f32 (so the max is attained).
    prop_assert!(
        is_f32_down(node.min, e.min),
        "{}: min {} not f32_down({})",
        what,
        node.min,
        e.min
    );
    prop_assert!(
        is_f32_up(node.max, e.max),
        "{}: max {} not f32_up({})",
        what,
        node.max,
        e.max
    );
    for a in 0..3 {
        prop_assert!(
            is_f32_up(node.axis[a], e.axis[a]),
            "{}: axis {} {} not f32_up({})",
            what,
            a,
            node.axis[a],
            e.axis[a]
        );
    }
    if iso_step == 0.0 {
        prop_assert!(
            is_f32_up(node.iso, e.iso),
            "{}: iso {} not f32_up({})",
            what,
            node.iso,
            e.iso
        );
    } else {
        // Quantised storage: at most one quantum (plus f32 rounding) above the exact bound.
        prop_assert!(
            node.iso as f64 <= (e.iso + iso_step) * (1.0 + 1e-6),
            "{}: iso {} more than a quantum {} above {}",
            what,
            node.iso,
            iso_step,
            e.iso
        );
    }
    if integral {
        prop_assert_eq!(node.min as f64, e.min, "{}: min", what);
        prop_assert_eq!(node.max as f64, e.max, "{}: max", what);
        for a in 0..3 {
            prop_assert_eq!(node.axis[a] as f64, e.axis[a], "{}: axis {}", what, a);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    /// On random volumes of 2..=20 samples per axis (mostly not powers of two) and u8,
    /// i16 and f32 data: every node of every stored level bounds the cells it covers
    /// (`x*2^shift .. min((x+1)*2^shift, ncells)`), tightly; the levels are the
    /// ceil-halving down to one node; the root bounds the whole volume; and sampled
    /// gradients, directional derivatives and values respect the nodes above them.
    #[test]
    fn hierarchy_max_invariant(
        spec in volume_spec(20),
        first_shift in prop_oneof![3 => Just(DEFAULT_FIRST_SHIFT), 1 => 0u32..=6],
        point_seed in any::<u64>(),
    ) {
        let mut rng = Rng(point_seed | 1);
        match spec.kind {
            Kind::U8 => check_hierarchy(&spec.build::<u8>(), first_shift, true, &mut rng)?,
            Kind::I16 => check_hierarchy(&spec.build::<i16>(), first_shift, true, &mut rng)?,
            Kind::F32 => check_hierarchy(&spec.build::<f32>(), first_shift, false, &mut rng)?,
            Kind::F64 => check_hierarchy(&spec.build::<f64>(), first_shift, false, &mut rng)?,
        }
    }
}

fn check_hierarchy<T: Voxel>(
    vol: &Volume<T>,
    first_shift: u32,
    integral: bool,
    rng: &mut Rng,
) -> Result<(), TestCaseError> {
    let g = *vol.grid();
    let field = Field::new(vol);
    let h = if first_shift == DEFAULT_FIRST_SHIFT {
        Hierarchy::build(&field)
    } else {
        Hierarchy::build_from(&field, first_shift)
    };
    let n = g.cell_dims();
    prop_assert_eq!(h.cell_dims, n);
    let inv_s = inv(g.spacing);

    // Exact bounds of every cell from the raw samples.
    let raw: Vec<f64> = vol.samples().iter().map(|x| x.to_f64()).collect();
    let at = |i: usize, j: usize, k: usize| raw[g.index(i, j, k)];
    let mut cells = Vec::with_capacity(n[0] * n[1] * n[2]);
    for ck in 0..n[2] {
        for cj in 0..n[1] {
            for ci in 0..n[0] {
                let v: [f64; 8] = std::array::from_fn(|q| {
                    at(ci + (q & 1), cj + ((q >> 1) & 1), ck + ((q >> 2) & 1))
                });
                let mut e = Exact::EMPTY;
                e.min = v.iter().copied().fold(f64::INFINITY, f64::min);
                e.max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                // Edges along axis a join corners q and q + 2^a.
                for a in 0..3 {
                    for q in (0..8).filter(|q| q & (1 << a) == 0) {
                        e.axis[a] = e.axis[a].max((v[q + (1 << a)] - v[q]).abs());
                    }
                }
                e.iso = isotropic_bound(e.axis, inv_s);
                e.cells = 1;
                let lib = CellBounds::from_corners(&field.corners([ci, cj, ck]));
                prop_assert_eq!(
                    lib,
                    CellBounds {
                        min: e.min,
                        max: e.max,
                        axis: e.axis
                    },
                    "cell bounds of {:?}",
                    [ci, cj, ck]
                );
                cells.push(e);
            }
        }
    }

    // Level structure.
    prop_assert!(!h.levels.is_empty());
    let mut prev: Option<[usize; 3]> = None;
    for (li, level) in h.levels.iter().enumerate() {
        let shift = first_shift.max(1) + li as u32;
        prop_assert_eq!(level.shift, shift, "level {}", li);
        let want: [usize; 3] = std::array::from_fn(|a| n[a].div_ceil(1 << shift));
        prop_assert_eq!(level.dims, want, "level {} dims", li);
        if let Some(p) = prev {
            prop_assert_eq!(
                level.dims,
                p.map(|x| x.div_ceil(2)),
                "level {} halves level {}",
                li,
                li - 1
            );
        }
        prop_assert_eq!(level.len(), want[0] * want[1] * want[2]);
        let last = li + 1 == h.levels.len();
        prop_assert_eq!(
            level.dims == [1, 1, 1],
            last,
            "only the last level is 1x1x1 (level {})",
            li
        );
        // u8 and i16 hierarchies quantise the isotropic bound in steps of root / 65535.
        let iso_step = if integral {
            h.root.iso as f64 / 65535.0
        } else {
            0.0
        };
        check_level(level, &cells, n, integral, iso_step, li)?;
        prev = Some(level.dims);
    }

    // The root bounds the whole volume; for integer data exactly.
    let root = h.root;
    prop_assert_eq!(root, h.levels.last().unwrap().node_at(0));
    let (lo, hi) = vol.value_range();
    prop_assert!(
        root.min as f64 <= lo && root.max as f64 >= hi,
        "root [{}, {}] vs data [{}, {}]",
        root.min,
        root.max,
        lo,
        hi
    );
    if integral {
        prop_assert_eq!((root.min as f64, root.max as f64), (lo, hi));
    }
    let gb = h.global_bounds();
    prop_assert_eq!(
        (gb.min, gb.max, gb.axis),
        (root.min as f64, root.max as f64, root.axis_f64())
    );
    prop_assert_eq!(h.global_isotropic(), root.iso as f64);

    // Sampled derivatives and values at random points respect every node above them.
    let scale = mag(&raw);
    for _ in 0..8 {
        let p: [f64; 3] = std::array::from_fn(|a| {
            let hi = n[a] as f64;
            if rng.unit() < 0.2 {
                rng.below(n[a] + 1) as f64
            } else {
                rng.range(0.0, hi)
            }
        });
        let c = field.cell_of(p);
        let gi = field.analytic_gradient(p);
        let gw: [f64; 3] = std::array::from_fn(|a| gi[a] * inv_s[a]);
        let d = normalize(std::array::from_fn(|_| rng.range(-1.0, 1.0)));
        let abs_dir: [f64; 3] = std::array::from_fn(|a| (d[a] * inv_s[a]).abs());
        let f = field.value(p);
        for (li, level) in h.levels.iter().enumerate() {
            let node = level.node_of_cell(c);
            for (a, &ga) in gi.iter().enumerate() {
                prop_assert!(
                    ga.abs() <= node.axis[a] as f64 * (1.0 + REL),
                    "level {} axis {}",
                    li,
                    a
                );
            }
            prop_assert!(
                norm(gw) <= node.iso as f64 * (1.0 + REL),
                "level {}: |grad| {} > {}",
                li,
                norm(gw),
                node.iso
            );
            let dd = dot(gw, d).abs();
            let dir_bound = directional_bound(node.axis_f64(), abs_dir);
            prop_assert!(
                dd <= dir_bound * (1.0 + REL),
                "level {}: |grad.d| {} > {}",
                li,
                dd,
                dir_bound
            );
            prop_assert!(
                dd <= node.iso as f64 * (1.0 + REL),
                "level {}: |grad.d| {} > iso {}",
                li,
                dd,
                node.iso
            );
            let slack = REL * scale;
            prop_assert!(
                node.min as f64 - slack <= f && f <= node.max as f64 + slack,
                "level {}: f = {} outside [{}, {}]",
                li,
                f,
                node.min,
                node.max
            );
        }
    }
    Ok(())
}

/// Every node of `level` against the exact bounds of the cells it covers.
fn check_level(
    level: &Level,
    cells: &[Exact],
    n: [usize; 3],
    integral: bool,
    iso_step: f64,
    li: usize,
) -> Result<(), TestCaseError> {
    let side = 1usize << level.shift;
    let [dx, dy, dz] = level.dims;
    for z in 0..dz {
        for y in 0..dy {
            for x in 0..dx {
                let mut e = Exact::EMPTY;
                for ck in (z * side)..((z + 1) * side).min(n[2]) {
                    for cj in (y * side)..((y + 1) * side).min(n[1]) {
                        for ci in (x * side)..((x + 1) * side).min(n[0]) {
                            e.merge(&cells[ci + n[0] * (cj + n[1] * ck)]);
                            prop_assert!(
                                level.index_of_cell([ci, cj, ck]) == x + dx * (y + dy * z),
                                "level {}: node_of_cell({:?}) is not node ({}, {}, {})",
                                li,
                                [ci, cj, ck],
                                x,
                                y,
                                z
                            );
                        }
                    }
                }
                check_node(
                    &level.node(x, y, z),
                    &e,
                    integral,
                    iso_step,
                    &format!("level {li} node ({x}, {y}, {z})"),
                )?;
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// 4. The exact cell test against brute force.

/// A ray segment inside one cell: local start `p0`, index-space direction `d`, parameter
/// length `len` (`p0 + len*d` is in the cell too).
#[derive(Clone, Copy, Debug)]
struct SegmentCase {
    v: [f64; 8],
    p0: [f64; 3],
    d: [f64; 3],
    len: f64,
    iso: f64,
    side: StartSide,
}

fn segment_case() -> impl Strategy<Value = SegmentCase> {
    (
        corners(),
        local_point(),
        local_point(),
        prop_oneof![8 => 0.05f64..4.0, 1 => Just(0.0)],
        prop_oneof![3 => Just(0u8), 1 => Just(1u8), 1 => Just(2u8), 1 => Just(3u8)],
        0.0f64..=1.0,
        0usize..8,
        0u8..4,
        any::<bool>(),
    )
        .prop_map(|(v, p0, p1, len, iso_mode, t, corner, side_mode, flip)| {
            let d: [f64; 3] = if len > 0.0 {
                std::array::from_fn(|a| (p1[a] - p0[a]) / len)
            } else {
                std::array::from_fn(|a| p1[a] - p0[a])
            };
            let b = CellBounds::from_corners(&v);
            let iso = match iso_mode {
                // A value the segment attains.
                0 => trilinear(&v, std::array::from_fn(|a| p0[a] + t * (p1[a] - p0[a]))),
                1 => b.min + t * (b.max - b.min),
                2 => v[corner],
                // Outside the cell's range: no crossing.
                _ if flip => b.max + 1.0 + t,
                _ => b.min - 1.0 - t,
            };
            let forced = StartSide::of(if flip { 1.0 } else { -1.0 }, 0.0).unwrap();
            let side = match side_mode {
                0 => forced,
                _ => StartSide::of(trilinear(&v, p0), iso).unwrap_or(forced),
            };
            SegmentCase {
                v,
                p0,
                d,
                len,
                iso,
                side,
            }
        })
}

/// A bound on `|F''|` along the segment: `F'' = 2 (du dv f_uv + du dw f_uw + dv dw f_vw)`
/// and each mixed derivative is linear in the third coordinate, so bounded by its values
/// on the two faces.
fn second_derivative_bound(v: &[f64; 8], d: [f64; 3]) -> f64 {
    let m = |a: f64, b: f64| a.abs().max(b.abs());
    let f_uv = m(v[3] - v[2] - v[1] + v[0], v[7] - v[6] - v[5] + v[4]);
    let f_uw = m(v[5] - v[4] - v[1] + v[0], v[7] - v[6] - v[3] + v[2]);
    let f_vw = m(v[6] - v[4] - v[2] + v[0], v[7] - v[5] - v[3] + v[1]);
    2.0 * ((d[0] * d[1]).abs() * f_uv + (d[0] * d[2]).abs() * f_uw + (d[1] * d[2]).abs() * f_vw)
}

#[derive(Default)]
struct SegmentCounts {
    /// Brute force found an unambiguous first crossing inside the segment; compared.
    bracket: Cell<usize>,
    /// The segment starts across the start side; compared.
    start: Cell<usize>,
    /// Brute force proves there is no crossing; compared.
    none: Cell<usize>,
    /// Only the always-true properties were checked.
    ambiguous: Cell<usize>,
}

fn bump(c: &Cell<usize>) {
    c.set(c.get() + 1);
}

fn check_segment(case: SegmentCase, counts: &SegmentCounts) -> Result<(), TestCaseError> {
    let SegmentCase {
        v,
        p0,
        d,
        len,
        iso,
        side,
    } = case;
    let cubic = SegmentCubic::new(&v, p0, d, iso);
    let f = |s: f64| trilinear(&v, axpy(p0, s, d)) - iso;
    let scale = mag(&v) + iso.abs();

    // The cubic is exactly trilinear along the segment, minus iso.
    for j in 0..=16 {
        let s = len * j as f64 / 16.0;
        let (c, t) = (cubic.eval(s), f(s));
        prop_assert!(
            (c - t).abs() <= REL * scale,
            "cubic({}) = {} but trilinear - iso = {}",
            s,
            c,
            t
        );
    }
    let f_uvw = v[7] - v[6] - v[5] + v[4] - v[3] + v[2] + v[1] - v[0];
    let lead = f_uvw * d[0] * d[1] * d[2];
    prop_assert!(
        (cubic.c[3] - lead).abs() <= REL * mag(&v) * (d[0] * d[1] * d[2]).abs(),
        "leading coefficient {} != {}",
        cubic.c[3],
        lead
    );

    // Brute force: dense samples of trilinear along the segment.
    let tolv = 1e-10 * scale; // "clearly" off the iso-value: far beyond rounding
    let m2 = 1.01 * second_derivative_bound(&v, d);
    let n = if len > 0.0 { 20_000 } else { 0 };
    let h = if n > 0 { len / n as f64 } else { 0.0 };
    let s_of = |i: usize| if i == n { len } else { h * i as f64 };
    // Between two samples on the start side at least this far from iso, |F''| <= m2 rules
    // out a hidden excursion across (the chord deviates by at most m2 h^2 / 8).
    let chord = m2 * h * h / 8.0 + tolv;
    let mut vals = Vec::with_capacity(n + 1);
    let mut first = None; // first sample across (or on) the iso-value
    let mut first_clear = None; // first sample clearly across
    let mut clean = true; // no crossing can hide before `first`
    for i in 0..=n {
        let fi = f(s_of(i));
        if side.crossed(fi) {
            first.get_or_insert(i);
            if fi.abs() > tolv {
                first_clear = Some(i);
                vals.push(fi);
                break;
            }
        } else if first.is_none()
            && (fi.abs() <= tolv || (i > 0 && vals[i - 1].abs().min(fi.abs()) <= chord))
        {
            clean = false;
        }
        vals.push(fi);
    }

    let found = cubic.first_crossing(len, side);

    // Always: a reported root is in [0, len], is a root of trilinear - iso (or the start,
    // already across), and no sample clearly across precedes it; no root means no sample
    // is clearly across.
    match found {
        Some(s) => {
            prop_assert!((0.0..=len).contains(&s), "root {} outside [0, {}]", s, len);
            let fs = f(s);
            prop_assert!(
                fs.abs() <= 1e-9 * scale || (s == 0.0 && side.crossed(f(0.0))),
                "root {}: trilinear - iso = {}",
                s,
                fs
            );
            if let Some(i) = first_clear {
                prop_assert!(
                    s <= s_of(i) + 1e-6,
                    "root {} after sample {} (s = {}) clearly across: F = {}",
                    s,
                    i,
                    s_of(i),
                    vals[i]
                );
            }
        }
        None => {
            if let Some(i) = first_clear {
                return Err(TestCaseError::fail(format!(
                    "no root, but sample {} (s = {}) is clearly across: F = {}",
                    i,
                    s_of(i),
                    vals[i]
                )));
            }
        }
    }

    // When brute force is unambiguous, the finder agrees with it.
    match first {
        Some(0) if vals[0].abs() > tolv => {
            prop_assert_eq!(found, Some(0.0), "starts across (F(0) = {})", vals[0]);
            bump(&counts.start);
        }
        Some(k) if k > 0 && clean => {
            let (fa, fb) = (vals[k - 1], vals[k]);
            // A lower bound on |F'| over the bracket: no second root hides in it, and the
            // root is well-conditioned (value errors of tolv move it by < 1e-7).
            let slope = (fb - fa).abs() / h - 2.0 * tolv / h - m2 * h;
            // A crossing within rounding of the segment's end may round either way (in a
            // traversal the next cell then starts across it).
            let at_end = k == n && fb.abs() <= tolv;
            if slope > 2.0 * tolv / 1e-7 && !at_end {
                let (mut a, mut b) = (s_of(k - 1), s_of(k));
                for _ in 0..200 {
                    let m = 0.5 * (a + b);
                    if m <= a || m >= b {
                        break;
                    }
                    if side.crossed(f(m)) {
                        b = m;
                    } else {
                        a = m;
                    }
                }
                let s = found.ok_or_else(|| {
                    TestCaseError::fail(format!("no root; brute force finds one at {b}"))
                })?;
                prop_assert!(
                    (s - b).abs() <= 1e-6,
                    "root {} but brute force finds {}",
                    s,
                    b
                );
                bump(&counts.bracket);
            } else {
                bump(&counts.ambiguous);
            }
        }
        None if clean => {
            prop_assert_eq!(found, None, "brute force proves no crossing");
            bump(&counts.none);
        }
        _ => bump(&counts.ambiguous),
    }
    Ok(())
}

/// `SegmentCubic` is the exact cubic, and `first_crossing` finds the first crossing that
/// dense sampling (20000 samples and bisection) finds, and no other.
#[test]
fn cell_root_finder_matches_brute_force() {
    let counts = SegmentCounts::default();
    run_cases(segment_case(), |case| check_segment(case, &counts));
    let (bracket, start, none, ambiguous) = (
        counts.bracket.get(),
        counts.start.get(),
        counts.none.get(),
        counts.ambiguous.get(),
    );
    eprintln!(
        "root finder: {bracket} brackets, {start} starts across, {none} without crossing, {ambiguous} ambiguous"
    );
    assert!(
        bracket >= CASES as usize / 8,
        "too few compared crossings: {bracket}"
    );
    assert!(start >= 4, "too few segments starting across: {start}");
    assert!(
        none >= 8,
        "too few segments proven without crossing: {none}"
    );
}

// ---------------------------------------------------------------------------------------
// 5. Clipping rays to the box.

#[derive(Clone, Copy, Debug)]
struct RayCase {
    grid: Grid,
    ray: Ray,
}

fn ray_case() -> impl Strategy<Value = RayCase> {
    (
        prop::array::uniform3(2usize..=30),
        spacing(),
        prop::array::uniform3(-10.0f64..10.0),
        // Where the origin is, as a fraction of the box: anywhere nearby, inside, or near
        // (or on) the faces.
        prop_oneof![
            2 => prop::array::uniform3(-1.0f64..2.0),
            1 => prop::array::uniform3(0.0f64..=1.0),
            1 => prop::array::uniform3(prop_oneof![
                -1.0f64..2.0,
                -0.05f64..0.0,
                1.0f64..1.05,
                Just(0.0),
                Just(1.0)
            ]),
        ],
        prop::array::uniform3(0.0f64..=1.0),
        prop::array::uniform3(-1.0f64..1.0),
        0u8..6,
        0usize..3,
        any::<bool>(),
    )
        .prop_map(|(dims, spacing, origin, of, tf, dr, mode, axis, flag)| {
            let grid = Grid::new(dims, spacing, origin).unwrap();
            let (lo, hi) = grid.world_bounds();
            let world = |f: [f64; 3]| -> [f64; 3] {
                std::array::from_fn(|a| lo[a] + f[a] * (hi[a] - lo[a]))
            };
            let mut o = world(of);
            let mut dir = dr;
            let face = if flag { hi[axis] } else { lo[axis] };
            match mode {
                // Aimed at a point of the box.
                0 => {
                    let t = world(tf);
                    dir = std::array::from_fn(|a| t[a] - o[a]);
                }
                // Random.
                1 => {}
                // Along an axis.
                2 => {
                    dir = [0.0; 3];
                    dir[axis] = if flag { 1.0 } else { -1.0 };
                }
                // Parallel to a pair of faces.
                3 => dir[axis] = 0.0,
                // Starting on a face.
                4 => o[axis] = face,
                // Starting on a face, moving in its plane.
                _ => {
                    o[axis] = face;
                    dir[axis] = 0.0;
                }
            }
            let ray = Ray::new(o, dir).unwrap_or_else(|| Ray::new(o, [1.0, 0.3, 0.2]).unwrap());
            RayCase { grid, ray }
        })
}

#[derive(Default)]
struct RayCounts {
    entering: Cell<usize>,
    inside: Cell<usize>,
    missing: Cell<usize>,
}

fn check_ray(case: RayCase, counts: &RayCounts) -> Result<(), TestCaseError> {
    let RayCase { grid: g, ray } = case;
    let hi: [f64; 3] = std::array::from_fn(|a| (g.dims[a] - 1) as f64);
    // Index-space point of the world ray at t, computed here from the world ray.
    let point = |t: f64| -> [f64; 3] {
        let w = ray.at(t);
        std::array::from_fn(|a| (w[a] - g.origin[a]) / g.spacing[a])
    };
    let o = point(0.0);
    let dn: [f64; 3] = std::array::from_fn(|a| ray.dir[a] / g.spacing[a]);
    let slack = |t: f64| 1e-9 * (1.0 + mag(&o) + t.abs() * mag(&dn));
    let inside = |p: [f64; 3], m: f64| (0..3).all(|a| p[a] >= -m && p[a] <= hi[a] + m);
    let on_boundary =
        |p: [f64; 3], m: f64| (0..3).any(|a| p[a].abs() <= m || (p[a] - hi[a]).abs() <= m);
    let strictly_inside = |p: [f64; 3], m: f64| (0..3).all(|a| p[a] > m && p[a] < hi[a] - m);

    match IndexRay::new(&g, &ray) {
        Some(r) => {
            prop_assert!(
                r.t_min >= 0.0 && r.t_min <= r.t_max && r.t_max.is_finite(),
                "t = [{}, {}]",
                r.t_min,
                r.t_max
            );
            for a in 0..3 {
                prop_assert!(
                    (r.o[a] - o[a]).abs() <= slack(0.0),
                    "o' {:?} vs {:?}",
                    r.o,
                    o
                );
                prop_assert!(
                    (r.d[a] - dn[a]).abs() <= 1e-15 * mag(&dn),
                    "d' {:?} vs {:?}",
                    r.d,
                    dn
                );
                prop_assert_eq!(r.abs_d[a], r.d[a].abs());
                if r.d[a] != 0.0 {
                    prop_assert!((r.inv_d[a] * r.d[a] - 1.0).abs() <= 1e-15);
                }
            }
            prop_assert!((r.cells_per_t - norm(dn)).abs() <= 1e-14 * norm(dn));

            let (t0, t1) = (r.t_min, r.t_max);
            for j in 0..=8 {
                let t = if j == 8 {
                    t1
                } else {
                    t0 + (t1 - t0) * j as f64 / 8.0
                };
                let (p, pr) = (point(t), r.at(t));
                prop_assert!(
                    inside(p, slack(t)),
                    "p({}) = {:?} outside [0, {:?}] (t in [{}, {}])",
                    t,
                    p,
                    hi,
                    t0,
                    t1
                );
                for a in 0..3 {
                    prop_assert!(
                        (p[a] - pr[a]).abs() <= slack(t),
                        "at({}) = {:?} vs {:?}",
                        t,
                        pr,
                        p
                    );
                }
                let c = r.cell_at(t, g.cell_dims());
                for a in 0..3 {
                    prop_assert!(
                        c[a] >= 0 && (c[a] as usize) < g.cell_dims()[a],
                        "cell_at({}) = {:?}",
                        t,
                        c
                    );
                    prop_assert!(
                        p[a] >= c[a] as f64 - slack(t) && p[a] <= (c[a] + 1) as f64 + slack(t),
                        "cell_at({}) = {:?} does not hold {:?}",
                        t,
                        c,
                        p
                    );
                }
            }
            // The box interval of all cells is the clipped interval itself.
            let n = g.cell_dims().map(|x| x as i64);
            let (bi, bo) = r.box_interval([0; 3], n);
            prop_assert!(
                (bi - t0).abs() <= 1e-12 * (1.0 + t0) && (bo - t1).abs() <= 1e-12 * (1.0 + t1),
                "box_interval ({}, {}) vs ({}, {})",
                bi,
                bo,
                t0,
                t1
            );

            // The ends are on the boundary (the start only when the ray starts outside),
            // and just beyond them the ray is outside or on the boundary.
            prop_assert!(
                on_boundary(point(t1), slack(t1)),
                "exit {:?} not on the boundary",
                point(t1)
            );
            let eps = 1e-7 * (1.0 + t1);
            prop_assert!(
                !strictly_inside(point(t1 + eps), slack(t1 + eps)),
                "still inside after the exit: {:?}",
                point(t1 + eps)
            );
            if t0 > 0.0 {
                prop_assert!(
                    on_boundary(point(t0), slack(t0)),
                    "entry {:?} not on the boundary",
                    point(t0)
                );
                let eps = 1e-7 * (1.0 + t0);
                let before = (t0 - eps).max(0.0);
                prop_assert!(
                    !strictly_inside(point(before), slack(before)),
                    "already inside before the entry: {:?}",
                    point(before)
                );
                bump(&counts.entering);
            } else {
                prop_assert!(
                    inside(o, slack(0.0)),
                    "t_min = 0 but the origin {:?} is outside",
                    o
                );
                bump(&counts.inside);
            }
        }
        None => {
            // An independent slab computation on the closed box. A ray that lies in a face
            // or runs along an edge is inside the closed box, so it must be clipped too:
            // only a meeting shorter than the rounding slack (a touch at a corner or edge,
            // or a graze of a face) may be reported as a miss.
            let (mut lo_t, mut hi_t) = (0.0f64, f64::INFINITY);
            let mut possible = true;
            for a in 0..3 {
                if dn[a] == 0.0 {
                    possible &= o[a] >= 0.0 && o[a] <= hi[a];
                } else {
                    let (ta, tb) = ((0.0 - o[a]) / dn[a], (hi[a] - o[a]) / dn[a]);
                    lo_t = lo_t.max(ta.min(tb));
                    hi_t = hi_t.min(ta.max(tb));
                }
            }
            if possible && hi_t.is_finite() {
                let length_cells = (hi_t - lo_t) * norm(dn);
                prop_assert!(
                    length_cells <= 1e-9 * (1.0 + mag(&o) + mag(&hi)),
                    "missed a ray that runs {} cells through the closed box, from p({}) = {:?} to p({}) = {:?}",
                    length_cells,
                    lo_t,
                    point(lo_t),
                    hi_t,
                    point(hi_t)
                );
            }
            bump(&counts.missing);
        }
    }
    Ok(())
}

/// `IndexRay::new` clips to exactly the part of the ray inside the box `[0, n-1]^3`.
#[test]
fn index_ray_clips_to_the_box() {
    let counts = RayCounts::default();
    run_cases(ray_case(), |case| check_ray(case, &counts));
    let (entering, inside, missing) = (
        counts.entering.get(),
        counts.inside.get(),
        counts.missing.get(),
    );
    eprintln!("rays: {entering} entering, {inside} starting inside, {missing} missing");
    assert!(
        entering >= 16,
        "too few rays entering from outside: {entering}"
    );
    assert!(inside >= 16, "too few rays starting inside: {inside}");
    assert!(missing >= 16, "too few rays missing the box: {missing}");
}

/// A ray whose origin lies exactly on a face, with a subnormal direction component across
/// it (`|d'| < 1 / f64::MAX`, so `1 / d'` is infinite), is clipped like the same ray with
/// that component 0: `IndexRay::new` treats such a component as 0, so `0 * inf` never
/// turns a slab bound into NaN (this once reported the ray as missing the box).
#[test]
fn index_ray_subnormal_direction_on_a_face() {
    let g = Grid::new([4, 4, 4], [1.0; 3], [0.0; 3]).unwrap();
    for dx in [0.0, 1e-300, 1e-310] {
        let ray = Ray::new([0.0, -1.0, 1.5], [dx, 1.0, 0.0]).unwrap();
        let clipped = IndexRay::new(&g, &ray).map(|r| (r.t_min, r.t_max));
        assert_eq!(clipped, Some((1.0, 4.0)), "dx = {dx:e}");
    }
}
