//! An exact first-hit reference that shares no code with lipvol's traversal: its own
//! world-to-index transform and slab clipping, its own cell partition of the ray, its own
//! trilinear formula on the raw samples, and its own root search.
//!
//! The ray is cut at every integer plane it crosses; on each piece it stays in one cell,
//! where `g(t) = f(p(t)) - iso` is a cubic (NOTES.md section 6). The cubic's critical
//! points are located from its interpolating polynomial through four samples (not from
//! lipvol's coefficient expansion), so between consecutive candidate points (piece ends,
//! critical points and 16 evenly spaced samples) `g` is monotone up to rounding and a sign
//! change cannot hide between them: a dip too thin for any fixed sampling step is still
//! seen. The first candidate off the start side is refined by 200 bisection steps on the
//! trilinear formula itself, so the reported parameter is the first point known to be
//! across, to within a few ulps of the root.
//!
//! The rule it implements is the documented one: the first `t` in the clipped ray where
//! `f - iso` leaves the side of the entry point (`== 0` counts as leaving).

use lipvol::ray::Ray;
use lipvol::{AnyVolume, Grid, Volume, Voxel, with_volume};

/// The ray in index space, clipped to the box `[0, n-1]^3` by this module's own slabs.
#[derive(Clone, Copy, Debug)]
pub struct Clipped {
    pub o: [f64; 3],
    pub d: [f64; 3],
    pub t0: f64,
    pub t1: f64,
    /// Index-space length of a unit of `t`.
    pub cells_per_t: f64,
}

impl Clipped {
    pub fn at(&self, t: f64) -> [f64; 3] {
        std::array::from_fn(|a| self.o[a] + t * self.d[a])
    }
}

/// The inverse of a 3x3 matrix by its adjugate; `None` when singular.
fn inverse3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let c =
        |r0: usize, c0: usize, r1: usize, c1: usize| m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0];
    let adj = [
        [c(1, 1, 2, 2), -c(0, 1, 2, 2), c(0, 1, 1, 2)],
        [-c(1, 0, 2, 2), c(0, 0, 2, 2), -c(0, 0, 1, 2)],
        [c(1, 0, 2, 1), -c(0, 0, 2, 1), c(0, 0, 1, 1)],
    ];
    let det = m[0][0] * adj[0][0] + m[0][1] * adj[1][0] + m[0][2] * adj[2][0];
    if det == 0.0 {
        return None;
    }
    Some(adj.map(|row| row.map(|x| x / det)))
}

/// Clips `ray` to the closed box of the lattice; `None` when it does not meet it.
pub fn clip(g: &Grid, ray: &Ray) -> Option<Clipped> {
    // world = origin + M i with M = D S (the 3x3 part of the grid's affine), so
    // i = M^-1 (world - origin). An axis-aligned M is divided per axis (a touch at a
    // lattice point is decided by rounding, so the plain division is the documented
    // arithmetic); an oblique one is inverted here by cofactors, not by lipvol's inverse.
    let a4 = g.affine();
    let m: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| a4[r][c]));
    let diagonal = (0..3).all(|r| (0..3).all(|c| r == c || m[r][c] == 0.0));
    let (o, d): ([f64; 3], [f64; 3]) = if diagonal {
        (
            std::array::from_fn(|a| (ray.origin[a] - a4[a][3]) / m[a][a]),
            std::array::from_fn(|a| ray.dir[a] / m[a][a]),
        )
    } else {
        let inv = inverse3(&m)?;
        let apply = |v: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|r| inv[r][0] * v[0] + inv[r][1] * v[1] + inv[r][2] * v[2])
        };
        (
            apply(std::array::from_fn(|a| ray.origin[a] - a4[a][3])),
            apply(ray.dir),
        )
    };
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        let hi = (g.dims[a] - 1) as f64;
        if d[a] == 0.0 {
            if o[a] < 0.0 || o[a] > hi {
                return None;
            }
        } else {
            let (ta, tb) = ((0.0 - o[a]) / d[a], (hi - o[a]) / d[a]);
            t0 = t0.max(ta.min(tb));
            t1 = t1.min(ta.max(tb));
        }
    }
    if t0 > t1 {
        return None;
    }
    let cells_per_t = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    Some(Clipped {
        o,
        d,
        t0,
        t1,
        cells_per_t,
    })
}

/// Trilinear value of cell `c` at local coordinates `l`, as the textbook weighted sum of
/// the eight corners (a different association of the arithmetic from lipvol's nested
/// lerps).
/// Local coordinates a rounding error outside `[0, 1]` (a ray end computed a hair outside
/// the box) are clamped: the field is defined on the closed box, never extrapolated.
fn trilinear<T: Voxel>(v: &Volume<T>, c: [usize; 3], l: [f64; 3]) -> f64 {
    let l = l.map(|x| x.clamp(0.0, 1.0));
    let g = v.grid();
    let s = v.samples();
    let (mut sum, mut lo, mut hi) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
    for corner in 0..8 {
        let (a, b, cc) = (corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
        let w = (if a == 1 { l[0] } else { 1.0 - l[0] })
            * (if b == 1 { l[1] } else { 1.0 - l[1] })
            * (if cc == 1 { l[2] } else { 1.0 - l[2] });
        let x = s[g.index(c[0] + a, c[1] + b, c[2] + cc)].to_f64();
        sum += w * x;
        lo = lo.min(x);
        hi = hi.max(x);
    }
    // A convex combination of the corners: rounding must not take it outside their range
    // (at an iso-value equal to the data's maximum that would be a crossing that is not).
    sum.clamp(lo, hi)
}

/// The field at index-space point `p`, in the cell holding it (clamped to the lattice).
pub fn value<T: Voxel>(v: &Volume<T>, p: [f64; 3]) -> f64 {
    let n = v.grid().dims;
    let c: [usize; 3] = std::array::from_fn(|a| (p[a].floor().max(0.0) as usize).min(n[a] - 2));
    trilinear(v, c, std::array::from_fn(|a| p[a] - c[a] as f64))
}

/// Real roots in `(0, 1)` of `a1 + 2 a2 s + 3 a3 s^2` (derivative of the interpolant).
fn critical_points(a: [f64; 4]) -> Vec<f64> {
    let (qa, qb, qc) = (3.0 * a[3], 2.0 * a[2], a[1]);
    let mut out = Vec::new();
    let scale = qa.abs().max(qb.abs()).max(qc.abs());
    if scale == 0.0 {
        return out;
    }
    if qa.abs() <= 1e-14 * scale {
        if qb != 0.0 {
            out.push(-qc / qb);
        }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let sq = disc.sqrt();
            out.push((-qb - sq) / (2.0 * qa));
            out.push((-qb + sq) / (2.0 * qa));
        }
    }
    out.retain(|s| *s > 0.0 && *s < 1.0);
    out
}

/// Coefficients (in `s` on `[0, 1]`) of the cubic through `(k/3, y[k])`, `k = 0..3`, by
/// Newton's divided differences.
fn interpolate(y: [f64; 4]) -> [f64; 4] {
    let h = 1.0 / 3.0;
    let d1 = [(y[1] - y[0]) / h, (y[2] - y[1]) / h, (y[3] - y[2]) / h];
    let d2 = [(d1[1] - d1[0]) / (2.0 * h), (d1[2] - d1[1]) / (2.0 * h)];
    let d3 = (d2[1] - d2[0]) / (3.0 * h);
    // y0 + d1 s + d2 s (s - h) + d3 s (s - h) (s - 2h), expanded.
    let (x1, x2) = (h, 2.0 * h);
    [
        y[0],
        d1[0] - d2[0] * x1 + d3 * x1 * x2,
        d2[0] - d3 * (x1 + x2),
        d3,
    ]
}

/// What counts as a crossing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rule {
    /// The documented rule: leaving the entry side, `f == iso` included.
    Leave,
    /// Strictly across, starting above (`f < iso`) or below (`f > iso`): where a ray only
    /// touches the iso-value at one point (a lattice point at the ray's end, a sample
    /// equal to it), whether rounding of the ray's position sees the touch is not
    /// decided by the mathematics, and this is the answer when it does not.
    StrictFrom { above: bool },
}

/// First parameter where `f - iso` leaves the entry side, by the scheme in the module doc.
pub fn first_hit_typed<T: Voxel>(v: &Volume<T>, ray: &Ray, iso: f64) -> Option<f64> {
    crossing_typed(v, ray, iso, Rule::Leave)
}

/// The side of the entry point: `Some(true)` above, `None` exactly on the iso-value.
pub fn entry_side(v: &AnyVolume, ray: &Ray, iso: f64) -> Option<Option<bool>> {
    with_volume!(v, vol => {
        let r = clip(vol.grid(), ray)?;
        let f0 = value(vol, r.at(r.t0)) - iso;
        Some(if f0 == 0.0 { None } else { Some(f0 > 0.0) })
    })
}

/// First parameter where `f - iso` crosses by `rule`.
pub fn crossing_typed<T: Voxel>(v: &Volume<T>, ray: &Ray, iso: f64, rule: Rule) -> Option<f64> {
    let g = *v.grid();
    let r = clip(&g, ray)?;
    let f0 = value(v, r.at(r.t0)) - iso;
    let crossed = |x: f64| match rule {
        Rule::Leave if f0 > 0.0 => x <= 0.0,
        Rule::Leave => x >= 0.0,
        Rule::StrictFrom { above: true } => x < 0.0,
        Rule::StrictFrom { above: false } => x > 0.0,
    };
    if crossed(f0) || (rule == Rule::Leave && f0 == 0.0) {
        return Some(r.t0);
    }

    // Piece ends: every integer plane the ray crosses strictly inside (t0, t1).
    let mut cuts = vec![r.t0, r.t1];
    for a in 0..3 {
        if r.d[a] == 0.0 {
            continue;
        }
        let (pa, pb) = (r.o[a] + r.t0 * r.d[a], r.o[a] + r.t1 * r.d[a]);
        let (lo, hi) = (pa.min(pb).ceil() as i64, pa.max(pb).floor() as i64);
        for k in lo..=hi {
            let t = (k as f64 - r.o[a]) / r.d[a];
            if t > r.t0 && t < r.t1 {
                cuts.push(t);
            }
        }
    }
    cuts.sort_by(|a, b| a.partial_cmp(b).unwrap());
    cuts.dedup();

    let n = g.dims;
    for w in cuts.windows(2) {
        let (ta, tb) = (w[0], w[1]);
        let mid = r.at(0.5 * (ta + tb));
        let c: [usize; 3] =
            std::array::from_fn(|a| (mid[a].floor().max(0.0) as usize).min(n[a] - 2));
        let gv = |t: f64| {
            let p = r.at(t);
            trilinear(v, c, std::array::from_fn(|a| p[a] - c[a] as f64)) - iso
        };
        let span = tb - ta;
        let coeffs = interpolate(std::array::from_fn(|k| gv(ta + span * k as f64 / 3.0)));
        let mut cand: Vec<f64> = (0..=16).map(|k| ta + span * k as f64 / 16.0).collect();
        cand.extend(critical_points(coeffs).into_iter().map(|s| ta + span * s));
        cand.push(tb);
        cand.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let mut prev = ta;
        for &t in &cand {
            if crossed(gv(t)) {
                if t == prev {
                    return Some(t);
                }
                let (mut lo, mut hi) = (prev, t);
                for _ in 0..200 {
                    let m = 0.5 * (lo + hi);
                    if m <= lo || m >= hi {
                        break;
                    }
                    if crossed(gv(m)) {
                        hi = m;
                    } else {
                        lo = m;
                    }
                }
                return Some(hi);
            }
            prev = t;
        }
    }
    None
}

/// [`first_hit_typed`] for any sample type.
pub fn first_hit(v: &AnyVolume, ray: &Ray, iso: f64) -> Option<f64> {
    with_volume!(v, vol => first_hit_typed(vol, ray, iso))
}

/// [`crossing_typed`] for any sample type.
pub fn crossing(v: &AnyVolume, ray: &Ray, iso: f64, rule: Rule) -> Option<f64> {
    with_volume!(v, vol => crossing_typed(vol, ray, iso, rule))
}

/// The answers a correct traversal may give besides [`first_hit`] when `f` only touches
/// `iso`: the strict crossing from the entry side, or from either side when the entry is
/// exactly on the iso-value.
pub fn touch_alternatives(v: &AnyVolume, ray: &Ray, iso: f64) -> Vec<Option<f64>> {
    match entry_side(v, ray, iso) {
        None => vec![],
        Some(Some(above)) => vec![crossing(v, ray, iso, Rule::StrictFrom { above })],
        Some(None) => [true, false]
            .iter()
            .map(|&above| crossing(v, ray, iso, Rule::StrictFrom { above }))
            .collect(),
    }
}

/// Whether the ray's point at `t` lies on the iso-surface to rounding: `|f - iso|` at most
/// `1e-12` of the data's magnitude (a position error of an ulp times the steepest slope).
pub fn on_surface(v: &AnyVolume, ray: &Ray, t: f64, iso: f64) -> bool {
    let (lo, hi) = v.value_range();
    let eps = 1e-12 * (lo.abs().max(hi.abs()) + iso.abs());
    with_volume!(v, vol => match clip(vol.grid(), ray) {
        Some(r) => (value(vol, r.at(t)) - iso).abs() <= eps,
        None => false,
    })
}
