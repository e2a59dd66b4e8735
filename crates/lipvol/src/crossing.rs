//! The crossings query: every crossing of a set of iso-values along a ray segment, in
//! order, delivered to a sink that may stop the walk.
//!
//! For iso-values `T_0 < T_1 < ... < T_{n-1}` (an [`IsoSet`]) and a segment `[t0, t1]` of a
//! clipped ray, a *crossing* of `T_i` is a parameter `t` where `F_i(t) = f(p(t)) - T_i`
//! changes sign. It is reported with its iso index, `t`, and its direction: rising
//! (`F_i` goes from below 0 to above) or falling. A touch that reaches `F_i = 0` exactly
//! counts as leaving the side the ray was on (as the first-hit test always has), so it
//! comes as a falling/rising pair at the same `t`; a touch that stays strictly on one
//! side is no crossing.
//!
//! **Where the side comes from.** The side of each `T_i` at `t0` is the sign of the field
//! sampled there ([`Start::Sample`]); a value exactly `T_i` there is a crossing at `t0`.
//! A ray that starts *on* the surface of one `T_i` (the next layer behind a hit, a
//! shadow or occlusion ray from a hit) names it ([`Segment::on_surface`]): its start is not
//! a crossing, and the side is the crossing's direction when known ([`OnSurface::side`]:
//! the next layer continues on the side the crossing entered) or else the sign of the field
//! at the end of the monotone piece of the cubic that holds the start (the start is that
//! piece's only root, so the sign there is the side the ray moves into). Either way the
//! next crossing is the first sign change after the start, never the start itself.
//!
//! Every exact method answers this query with the same per-cell solver
//! ([`crate::cell::CellCubic`]) and the same per-ray state, visiting the cells in ray
//! order and skipping only cells whose value range holds no `T_i`, so they all deliver
//! `dda`'s crossings bit for bit (`tests/crossings.rs`).

use crate::error::{Error, Result};

/// The most iso-values one query may hold (the per-ray state lives on the stack).
pub const MAX_ISOS: usize = 8;

/// A sorted set of distinct finite iso-values.
#[derive(Clone, Debug, PartialEq)]
pub struct IsoSet {
    values: Vec<f64>,
    /// The smallest value, kept inline: a one-value set answers its tests without
    /// reading the vector (the first-hit path's node tests).
    first: f64,
}

impl IsoSet {
    /// Sorts and checks `values`: at least one, at most [`MAX_ISOS`], finite, distinct.
    pub fn new(values: &[f64]) -> Result<IsoSet> {
        if values.is_empty() {
            return Err(Error::Invalid("no iso-value given".into()));
        }
        if values.len() > MAX_ISOS {
            return Err(Error::Invalid(format!(
                "{} iso-values given: at most {MAX_ISOS} can be traced at once",
                values.len()
            )));
        }
        if let Some(&v) = values.iter().find(|v| !v.is_finite()) {
            return Err(Error::BadIso(v));
        }
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::Invalid(format!("iso-value {} is given twice", w[0])));
        }
        Ok(IsoSet {
            first: sorted[0],
            values: sorted,
        })
    }

    /// The set of one value (which must be finite).
    pub fn single(iso: f64) -> Result<IsoSet> {
        IsoSet::new(&[iso])
    }

    /// The set of one value, unchecked (a non-finite value is never met).
    pub fn one(iso: f64) -> IsoSet {
        IsoSet {
            values: vec![iso],
            first: iso,
        }
    }

    /// The values, ascending: a crossing's [`Crossing::iso`] indexes this slice.
    #[inline(always)]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    #[inline(always)]
    pub fn len(&self) -> usize {
        self.values.len()
    }

    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Whether some value lies in `[lo, hi]`: the one range test a node or cell needs
    /// (a binary search on the sorted values).
    #[inline(always)]
    pub fn any_in(&self, lo: f64, hi: f64) -> bool {
        let v = &self.values;
        if v.len() == 1 {
            lo <= self.first && self.first <= hi
        } else {
            let i = v.partition_point(|&x| x < lo);
            i < v.len() && v[i] <= hi
        }
    }

    /// `min_i |value - T_i|`: the distance in value to the nearest surface, for
    /// Lipschitz steps.
    #[inline(always)]
    pub fn gap(&self, value: f64) -> f64 {
        let v = &self.values;
        if v.len() == 1 {
            (value - self.first).abs()
        } else {
            v.iter()
                .fold(f64::INFINITY, |m, &x| m.min((value - x).abs()))
        }
    }
}

/// One crossing of the query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Ray parameter (world distance along the unit ray).
    pub t: f64,
    /// Index of the iso-value in the [`IsoSet`].
    pub iso: usize,
    /// `true` when the field rises above the iso-value here, `false` when it falls below.
    pub rising: bool,
}

impl Crossing {
    /// `+1.0` rising above the iso-value, `-1.0` falling below.
    pub fn direction(&self) -> f64 {
        if self.rising { 1.0 } else { -1.0 }
    }
}

/// Whether the walk goes on after a crossing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Stop,
}

/// Receives the crossings of one query in ray order.
pub trait Sink {
    fn crossing(&mut self, c: Crossing) -> Flow;
}

/// The first crossing (of any iso-value of the set); stops there.
#[derive(Clone, Copy, Debug, Default)]
pub struct FirstHit {
    pub hit: Option<Crossing>,
}

impl Sink for FirstHit {
    #[inline]
    fn crossing(&mut self, c: Crossing) -> Flow {
        self.hit = Some(c);
        Flow::Stop
    }
}

/// Every crossing, in order.
#[derive(Clone, Debug, Default)]
pub struct AllCrossings {
    pub crossings: Vec<Crossing>,
}

impl Sink for AllCrossings {
    #[inline]
    fn crossing(&mut self, c: Crossing) -> Flow {
        self.crossings.push(c);
        Flow::Continue
    }
}

/// Whether any crossing lies in the segment (a shadow or occlusion ray: the segment ends
/// at the light or at the occlusion radius); stops at the first.
#[derive(Clone, Copy, Debug, Default)]
pub struct AnyHit {
    pub hit: bool,
}

impl Sink for AnyHit {
    #[inline]
    fn crossing(&mut self, _: Crossing) -> Flow {
        self.hit = true;
        Flow::Stop
    }
}

/// A ray that starts on the surface of one iso-value of the set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OnSurface {
    /// Index of the iso-value in the set.
    pub iso: usize,
    /// The side the ray moves into, `Some(true)` above: the direction of the crossing it
    /// continues from (`Crossing::rising`). `None`: found from the field (see the module
    /// notes), for rays in a new direction.
    pub side: Option<bool>,
}

/// The part of a ray to search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Start parameter (clamped to the ray's entry into the volume).
    pub t0: f64,
    /// End parameter: crossings after it are not reported.
    pub t1: f64,
    /// The iso-value whose surface holds the start, if any.
    pub on_surface: Option<OnSurface>,
}

impl Segment {
    /// The whole ray inside the volume.
    pub const WHOLE: Segment = Segment {
        t0: f64::NEG_INFINITY,
        t1: f64::INFINITY,
        on_surface: None,
    };

    /// `[t0, t1]`, the side at `t0` from a field sample.
    pub fn new(t0: f64, t1: f64) -> Segment {
        Segment {
            t0,
            t1,
            on_surface: None,
        }
    }

    /// The rest of the ray after crossing `c`, continuing on the side it entered.
    pub fn after(c: &Crossing) -> Segment {
        Segment {
            t0: c.t,
            t1: f64::INFINITY,
            on_surface: Some(OnSurface {
                iso: c.iso,
                side: Some(c.rising),
            }),
        }
    }

    /// `[0, t1]` of a ray leaving the surface of iso index `iso` in a new direction.
    pub fn leaving(iso: usize, t1: f64) -> Segment {
        Segment {
            t0: 0.0,
            t1,
            on_surface: Some(OnSurface { iso, side: None }),
        }
    }
}
