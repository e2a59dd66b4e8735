//! The exact ray-cell intersection shared by every method (NOTES.md section 6).
//!
//! Along the segment of a ray inside one cell, with `s = t - t_in`, the local coordinates
//! are linear, `u(s) = u0 + s du` (likewise `v`, `w`), so `F(s) = f(x(s)) - iso` is a cubic
//! `c0 + c1 s + c2 s^2 + c3 s^3`. Its first root in `[0, S]` is found by splitting `[0, S]`
//! at the roots of `F'` (a quadratic) into monotone pieces, taking the first piece whose far
//! end leaves the side of `iso` the ray started on, and refining the root there by
//! safeguarded regula falsi (Illinois). A piece whose ends lie strictly on the starting
//! side holds no crossing: a ray that grazes the surface without reaching the iso-value
//! is not a hit. A touch that reaches it (`F == 0` at a critical point, as computed) has
//! left the starting side there and is a hit at the touch point (`hard_rays.rs` tests
//! both on a field where the touch is exact in floating point).
//!
//! "The side the ray started on" is the sign of `f - iso` where the ray entered the volume.
//! Tracking it, rather than looking for a sign change inside each cell alone, makes a
//! crossing that falls exactly on a shared face (where two cells' cubics may round to
//! opposite sides) a hit at the entry of the second cell instead of a hole.
//!
//! Before the pieces are formed, the tracker asks [`SegmentCubic::stays_on`] whether the
//! cubic provably stays on the ray's side over the whole segment (its Bernstein
//! coefficients, with a margin for the rounding of every evaluation the solve would make):
//! such a cell holds no crossing and leaves the ray's state as it was, so it is done after
//! the cubic's four coefficients.

use crate::ray::IndexRay;

/// Which side of the iso-value the ray started on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StartSide {
    above: bool,
}

impl StartSide {
    /// The side of `value` relative to `iso`; `None` when `value == iso` (a hit right there).
    #[inline(always)]
    pub fn of(value: f64, iso: f64) -> Option<StartSide> {
        if value == iso {
            None
        } else {
            Some(StartSide { above: value > iso })
        }
    }

    /// The side `above` (`true`) or below.
    #[inline(always)]
    pub fn from_above(above: bool) -> StartSide {
        StartSide { above }
    }

    #[inline(always)]
    pub fn is_above(self) -> bool {
        self.above
    }

    /// Whether `F = f - iso` has left the starting side (is zero or across).
    #[inline(always)]
    pub fn crossed(self, f_minus_iso: f64) -> bool {
        if self.above {
            f_minus_iso <= 0.0
        } else {
            f_minus_iso >= 0.0
        }
    }
}

/// The cubic `F(s) = f(x(s)) - iso` of a ray segment in a cell, `s` from the segment start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentCubic {
    pub c: [f64; 4],
}

impl SegmentCubic {
    /// Builds the cubic for corners `v` (indexed `a + 2b + 4c`), the local coordinates `p0`
    /// of the segment start, and the index-space direction `d`.
    #[inline(always)]
    pub fn new(v: &[f64; 8], p0: [f64; 3], d: [f64; 3], iso: f64) -> SegmentCubic {
        let [u0, v0, w0] = p0;
        let [du, dv, dw] = d;
        // Along x: four edges e(s) = e0 + e1 s.
        let ex = |lo: f64, hi: f64| {
            let diff = hi - lo;
            (lo + diff * u0, diff * du)
        };
        let e00 = ex(v[0], v[1]);
        let e10 = ex(v[2], v[3]);
        let e01 = ex(v[4], v[5]);
        let e11 = ex(v[6], v[7]);
        // Along y: two quadratics g(s) = e_lo + (e_hi - e_lo) (v0 + s dv).
        let gy = |lo: (f64, f64), hi: (f64, f64)| {
            let (d0, d1) = (hi.0 - lo.0, hi.1 - lo.1);
            [lo.0 + d0 * v0, lo.1 + d0 * dv + d1 * v0, d1 * dv]
        };
        let g0 = gy(e00, e10);
        let g1 = gy(e01, e11);
        // Along z: the cubic f(s) = g0 + (g1 - g0) (w0 + s dw).
        let q = [g1[0] - g0[0], g1[1] - g0[1], g1[2] - g0[2]];
        SegmentCubic {
            c: [
                g0[0] + q[0] * w0 - iso,
                g0[1] + q[0] * dw + q[1] * w0,
                g0[2] + q[1] * dw + q[2] * w0,
                q[2] * dw,
            ],
        }
    }

    #[inline(always)]
    pub fn eval(&self, s: f64) -> f64 {
        let c = &self.c;
        ((c[3] * s + c[2]) * s + c[1]) * s + c[0]
    }

    /// Roots of `F'(s) = c1 + 2 c2 s + 3 c3 s^2` strictly inside `(0, len)`, ascending.
    #[inline]
    pub fn critical_points(&self, len: f64) -> ([f64; 2], usize) {
        let (a, b, c) = (3.0 * self.c[3], 2.0 * self.c[2], self.c[1]);
        let mut out = [0.0; 2];
        let mut n = 0;
        let mut push = |r: f64| {
            if r > 0.0 && r < len {
                out[n] = r;
                n += 1;
            }
        };
        if a == 0.0 {
            if b != 0.0 {
                push(-c / b);
            }
        } else {
            let disc = b * b - 4.0 * a * c;
            if disc >= 0.0 {
                // Numerically stable pair of roots.
                let sq = disc.sqrt();
                let qq = -0.5 * (b + b.signum() * sq);
                if qq == 0.0 {
                    push(0.0);
                } else {
                    let (r1, r2) = (qq / a, c / qq);
                    let (lo, hi) = if r1 <= r2 { (r1, r2) } else { (r2, r1) };
                    push(lo);
                    if hi != lo {
                        push(hi);
                    }
                }
            }
        }
        (out, n)
    }

    /// `F - iso` (for a base `G` with iso-value 0: `G - iso`), with the constant term
    /// rounded as [`SegmentCubic::new`] rounds it.
    #[inline(always)]
    pub fn minus(&self, iso: f64) -> SegmentCubic {
        let c = self.c;
        SegmentCubic {
            c: [c[0] - iso, c[1], c[2], c[3]],
        }
    }

    /// Whether every value this solver computes for `F` on `[0, len]` lies strictly on
    /// `side`: then the segment holds no crossing, and [`SegmentCubic::first_crossing`]
    /// or the tracker's solve would find none and change nothing. A cheap, exact reject
    /// before the critical points and the evaluations at the piece ends.
    ///
    /// With `s = len x`, `a_i = c_i len^i`, the cubic on `x` in `[0, 1]` has the Bernstein
    /// coefficients
    ///
    /// ```text
    /// b0 = a0,  b1 = a0 + a1/3,  b2 = a0 + (2 a1 + a2)/3,  b3 = a0 + a1 + a2 + a3
    /// ```
    ///
    /// and `F(s)` lies between the least and the largest of them (convex hull property).
    /// What the solver compares is not `F` but its Horner evaluation [`SegmentCubic::eval`]
    /// (and `c0` itself), whose error at `s` in `[0, len]` is at most
    /// `gamma_6 sum |c_i| s^i <= 6.01 u M`, `M = sum |a_i|`, `u = 2^-53` (Higham, *Accuracy
    /// and Stability*, eq. 5.3); the `b_i` computed here are off their exact values by
    /// under `8 u M`. So the least computed `b_i` exceeding `1e-14 M` (about `90 u M`, a
    /// margin of 6x) proves every Horner value on the segment positive; `1e-290` covers
    /// the absolute error of results in the subnormal range. Mirror image below the
    /// iso-value. An overflow or a NaN makes the comparison false: no reject.
    #[inline(always)]
    pub fn stays_on(&self, len: f64, side: StartSide) -> bool {
        let c = &self.c;
        let l2 = len * len;
        let a1 = c[1] * len;
        let a2 = c[2] * l2;
        let a3 = c[3] * (l2 * len);
        const THIRD: f64 = 1.0 / 3.0;
        let b1 = c[0] + a1 * THIRD;
        let b2 = c[0] + (2.0 * a1 + a2) * THIRD;
        let b3 = c[0] + a1 + a2 + a3;
        let margin = 1e-14 * (c[0].abs() + a1.abs() + a2.abs() + a3.abs()) + 1e-290;
        if side.is_above() {
            c[0].min(b1).min(b2).min(b3) > margin
        } else {
            c[0].max(b1).max(b2).max(b3) < -margin
        }
    }

    /// First `s` in `[0, len]` where `F` leaves `side`, or `None`. (No
    /// [`SegmentCubic::stays_on`] reject here: its callers, `march` and `macrocell`,
    /// solve a cell only between two samples on opposite sides, where it seldom fires and
    /// measured a net cost.)
    pub fn first_crossing(&self, len: f64, side: StartSide) -> Option<f64> {
        if side.crossed(self.c[0]) {
            return Some(0.0);
        }
        if len <= 0.0 {
            return None;
        }
        let (crit, n) = self.critical_points(len);
        let mut a = 0.0;
        let mut fa = self.c[0];
        for i in 0..=n {
            let b = if i < n { crit[i] } else { len };
            let fb = self.eval(b);
            if side.crossed(fb) {
                return Some(self.refine(a, fa, b, fb, side));
            }
            a = b;
            fa = fb;
        }
        None
    }

    /// Root of `F` in `(a, b]`, with `F(a)` on the starting side and `F(b)` across it.
    /// Illinois-modified regula falsi: converges superlinearly on a monotone piece and
    /// never leaves the bracket.
    pub(crate) fn refine(
        &self,
        mut a: f64,
        mut fa: f64,
        mut b: f64,
        mut fb: f64,
        side: StartSide,
    ) -> f64 {
        if fb == 0.0 {
            return b;
        }
        let tol = 1e-13 * b.abs().max(1e-300) + 1e-15;
        let mut last = 0i8;
        for _ in 0..100 {
            if b - a <= tol {
                break;
            }
            let mut m = b - fb * (b - a) / (fb - fa);
            if !(m > a && m < b) {
                m = 0.5 * (a + b);
            }
            let fm = self.eval(m);
            if fm == 0.0 {
                return m;
            }
            if side.crossed(fm) {
                b = m;
                fb = fm;
                if last == 1 {
                    fa *= 0.5;
                }
                last = 1;
            } else {
                a = m;
                fa = fm;
                if last == -1 {
                    fb *= 0.5;
                }
                last = -1;
            }
        }
        // The bracket is [a, b] with b across: report its midpoint-free upper end, the
        // first point known to be on the far side, so the result never precedes the root
        // by more than the tolerance.
        if (b - a) <= tol { b } else { 0.5 * (a + b) }
    }
}

/// Result of testing one cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CellTest {
    /// The cell's range excludes the iso-value.
    Empty,
    /// The segment crosses no surface.
    Miss,
    /// First crossing at this ray parameter.
    Hit(f64),
}

/// Tests the ray's segment inside cell `c` for the first crossing of `iso`, with the
/// cell's corners already read. The segment is always the full `[t_in, t_out]` of the cell
/// clipped to the ray, computed by [`IndexRay::box_interval`], so every method that tests a
/// cell gets the same answer.
#[inline]
pub fn test_cell_with_corners(
    ray: &IndexRay,
    c: [i64; 3],
    corners: &[f64; 8],
    iso: f64,
    side: StartSide,
) -> CellTest {
    // The range test alone (the per-axis bounds are not needed here).
    let (lo, hi) = corner_range(corners);
    if iso < lo || iso > hi {
        return CellTest::Empty;
    }
    let (t_in, t_out) = ray.box_interval(c, [c[0] + 1, c[1] + 1, c[2] + 1]);
    let p = ray.at(t_in);
    let local = [p[0] - c[0] as f64, p[1] - c[1] as f64, p[2] - c[2] as f64];
    let cubic = SegmentCubic::new(corners, local, ray.d, iso);
    match cubic.first_crossing((t_out - t_in).max(0.0), side) {
        Some(s) => CellTest::Hit(t_in + s),
        None => CellTest::Miss,
    }
}

/// The field along the ray's full segment in one cell, without the iso-value:
/// `G(s) = f(p(t_in + s))` for `s` in `[0, len]`. The first half of [`CellCubic`]: what a
/// cell's [`SegmentCubic::stays_on`] reject needs, before the critical points.
#[derive(Clone, Copy, Debug)]
pub struct CellSegment {
    pub t_in: f64,
    pub t_out: f64,
    /// `G` (iso-value 0).
    pub base: SegmentCubic,
    /// `max(t_out - t_in, 0)`.
    pub len: f64,
}

impl CellSegment {
    #[inline(always)]
    pub fn new(ray: &IndexRay, c: [i64; 3], corners: &[f64; 8]) -> CellSegment {
        let (t_in, t_out) = ray.box_interval(c, [c[0] + 1, c[1] + 1, c[2] + 1]);
        let p = ray.at(t_in);
        let local = [p[0] - c[0] as f64, p[1] - c[1] as f64, p[2] - c[2] as f64];
        CellSegment {
            t_in,
            t_out,
            base: SegmentCubic::new(corners, local, ray.d, 0.0),
            len: (t_out - t_in).max(0.0),
        }
    }

    /// `F = G - iso`, with the constant term rounded as [`SegmentCubic::new`] rounds it.
    #[inline(always)]
    pub fn for_iso(&self, iso: f64) -> SegmentCubic {
        self.base.minus(iso)
    }

    /// The segment with the ends of its monotone pieces.
    #[inline(always)]
    pub fn pieces(self) -> CellCubic {
        let CellSegment {
            t_in,
            t_out,
            base,
            len,
        } = self;
        let mut ends = [0.0; 4];
        let mut n_ends = 1;
        if len > 0.0 {
            let (crit, n) = base.critical_points(len);
            ends[1..1 + n].copy_from_slice(&crit[..n]);
            ends[1 + n] = len;
            n_ends = n + 2;
        }
        CellCubic {
            t_in,
            t_out,
            base,
            ends,
            n_ends,
        }
    }
}

/// The field along the ray's full segment in one cell, without the iso-value:
/// `G(s) = f(p(t_in + s))` for `s` in `[0, len]`, and the ends of its monotone pieces
/// (the roots of `G'`, which does not depend on the iso-value). Every iso-value of a query
/// shares it; `G - T` is built exactly as [`SegmentCubic::new`] builds it for `T`, so a
/// crossing of `T` found here equals [`test_cell_with_corners`]'s bit for bit.
#[derive(Clone, Copy, Debug)]
pub struct CellCubic {
    pub t_in: f64,
    pub t_out: f64,
    /// `G` (iso-value 0).
    pub base: SegmentCubic,
    /// Piece ends in `s`: `0`, the critical points, `len` (just `0` when `len == 0`).
    pub ends: [f64; 4],
    pub n_ends: usize,
}

impl CellCubic {
    #[inline]
    pub fn new(ray: &IndexRay, c: [i64; 3], corners: &[f64; 8]) -> CellCubic {
        CellSegment::new(ray, c, corners).pieces()
    }

    /// `F = G - iso`, with the constant term rounded as [`SegmentCubic::new`] rounds it.
    #[inline(always)]
    pub fn for_iso(&self, iso: f64) -> SegmentCubic {
        self.base.minus(iso)
    }
}

/// The corner range `(min, max)` of a cell: the trilinear field stays inside it.
#[inline(always)]
pub fn corner_range(corners: &[f64; 8]) -> (f64, f64) {
    let (mut lo, mut hi) = (corners[0], corners[0]);
    for &v in &corners[1..] {
        lo = if v < lo { v } else { lo };
        hi = if v > hi { v } else { hi };
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The values the full solve compares with the side: `c0`, and Horner at `s`.
    fn on_side(f: &SegmentCubic, s: f64, side: StartSide) -> bool {
        !side.crossed(if s == 0.0 { f.c[0] } else { f.eval(s) })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]
        /// Where `stays_on` rejects, the full solve finds no crossing and every Horner
        /// value on a dense grid of the segment (its ends included) is strictly on the
        /// side. The cubics are built to sit on the edge: `c0` is shifted by the least
        /// (or largest) Horner value over the grid, plus a few ulps either way, so the
        /// curve touches the iso-value within rounding at an end or inside (a margin too
        /// small, or a hull coefficient wrong, is caught here). Also: the reject fires on
        /// clearly one-sided cubics (it is not vacuous).
        #[test]
        fn stays_on_implies_no_value_leaves_the_side(
            c in (-4.0f64..4.0, -4.0f64..4.0, -4.0f64..4.0, -4.0f64..4.0),
            scale in prop_oneof![Just(1.0), Just(1e-3), Just(1e5), Just(1e-300)],
            len in prop_oneof![Just(1.0), 0.01f64..2.0],
            above in any::<bool>(),
            edge in any::<bool>(),
            ulps in -8i64..8,
        ) {
            let side = StartSide::from_above(above);
            let mut f = SegmentCubic { c: [c.0 * scale, c.1 * scale, c.2 * scale, c.3 * scale] };
            let n = 400;
            let grid: Vec<f64> = (0..=n).map(|i| if i == n { len } else { len * i as f64 / n as f64 }).collect();
            if edge {
                // Shift so that the extreme grid value sits at 0 (then nudge by ulps).
                let vals: Vec<f64> = grid.iter().map(|&s| f.eval(s)).collect();
                let ext = if above {
                    vals.iter().cloned().fold(f64::INFINITY, f64::min)
                } else {
                    vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                };
                let c0 = f.c[0] - ext;
                let bits = c0.to_bits() as i64 + ulps;
                f.c[0] = f64::from_bits(bits as u64);
            }
            if f.stays_on(len, side) {
                prop_assert_eq!(f.first_crossing(len, side), None);
                for &s in &grid {
                    prop_assert!(on_side(&f, s, side), "s = {}: F = {}", s, f.eval(s));
                }
            }
            // A constant well on the side is rejected.
            let k = SegmentCubic { c: [if above { 1.0 } else { -1.0 }, 0.0, 0.0, 0.0] };
            prop_assert!(k.stays_on(len, side));
        }
    }
}
