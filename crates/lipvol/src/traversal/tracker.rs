//! The per-ray state of a crossings query, shared by every exact method: the side of each
//! iso-value and its last crossing, the start sample, and the exact solve of one cell.
//!
//! A method decides *which* cells to solve (those it cannot prove empty of every
//! iso-value) and in what order (ray order); the tracker decides *what* a solved cell
//! holds. The state changes only in solved cells, and a cell a method skips holds no
//! crossing of any value of the set, so every method leaves the tracker in the same state
//! at every cell it solves, and delivers the same crossings.
//!
//! Per iso-value `T` the state is the side of `T` the ray is on (`above`, unknown right
//! after an on-surface start until the field leaves the surface) and `t_last`, the last
//! crossing (or the on-surface start). In a cell with piece ends `s_0 = 0 < ... < s_n`
//! ([`CellCubic`]) the next crossing is found as the first-hit test always found it: the
//! first piece end where `F = G - T` has left the side (zero counts as left), refined
//! inside that piece; the cell's entry `s_0` is a crossing when `F` has already left the
//! side there (a crossing exactly on the shared face). After a crossing the search goes
//! on from the end of the piece that holds it (a monotone piece holds one root), on the
//! other side. A cell that holds `t_last` is searched from the end of the piece holding
//! `t_last` on, so a ray restarted at a crossing (the next layer) finds exactly the
//! crossings after it, and never the crossing itself.

use super::{Probe, Walker};
use crate::cell::{CellCubic, StartSide, corner_range};
use crate::crossing::{Crossing, Flow, IsoSet, MAX_ISOS, Segment, Sink};
use crate::field::{Field, trilinear_gradient};
use crate::ray::IndexRay;
use crate::stats::RayLog;
use crate::volume::Voxel;

#[derive(Clone, Copy, Debug)]
struct IsoState {
    /// The side the ray is on; `None` until known after an on-surface start.
    above: Option<bool>,
    /// Crossings are reported only after this parameter.
    t_last: f64,
}

/// The query's state along one ray.
pub(crate) struct Tracker<'q, S: Sink + ?Sized> {
    isos: &'q IsoSet,
    state: [IsoState; MAX_ISOS],
    t0: f64,
    t1: f64,
    sink: &'q mut S,
}

impl<'q, S: Sink + ?Sized> Tracker<'q, S> {
    /// Samples the field at the walker (which starts the segment) to fix each side;
    /// reports the values met exactly there. `None` when the walk is over before it
    /// starts (the sink stopped, or the segment is empty). Inlined into each method, so
    /// the state is built in place rather than moved (it runs once per ray).
    #[inline(always)]
    pub fn begin<T: Voxel>(
        field: &Field<'_, T>,
        ray: &IndexRay,
        w: &Walker,
        isos: &'q IsoSet,
        seg: &Segment,
        sink: &'q mut S,
        log: &mut RayLog,
    ) -> Option<(Tracker<'q, S>, Probe)> {
        let t0 = w.t();
        let t1 = seg.t1.min(ray.t_max);
        if t1 < t0 {
            return None;
        }
        let probe = Probe::take(field, ray, w, log);
        let mut q = Tracker {
            isos,
            state: [IsoState {
                above: None,
                t_last: f64::NEG_INFINITY,
            }; MAX_ISOS],
            t0,
            t1,
            sink,
        };
        for (i, &iso) in isos.values().iter().enumerate() {
            let st = &mut q.state[i];
            if let Some(on) = seg.on_surface.filter(|on| on.iso == i) {
                *st = IsoState {
                    above: on.side,
                    t_last: t0,
                };
            } else if probe.value != iso {
                st.above = Some(probe.value > iso);
            } else {
                // On the surface at the start, unannounced: a crossing at t0, in the
                // direction the field moves along the ray there.
                *st = IsoState {
                    above: None,
                    t_last: t0,
                };
                let p = ray.at(t0);
                let c = w.cell();
                let local = [p[0] - c[0] as f64, p[1] - c[1] as f64, p[2] - c[2] as f64];
                let g = trilinear_gradient(&probe.corners, local);
                let slope = g[0] * ray.d[0] + g[1] * ray.d[1] + g[2] * ray.d[2];
                let c = Crossing {
                    t: t0,
                    iso: i,
                    rising: slope >= 0.0,
                };
                if q.sink.crossing(c) == Flow::Stop {
                    return None;
                }
            }
        }
        Some((q, probe))
    }

    /// A tracker that starts on a known side of every iso-value (`above`), with no
    /// crossing yet, over the segment `[t0, t1]`: what [`Tracker::begin`] leaves after a
    /// start sample strictly on that side. A block of a larger volume
    /// ([`crate::window`]) does not see the ray's entry into the volume, so it walks with
    /// each side given.
    #[inline(always)]
    pub fn on_side(
        isos: &'q IsoSet,
        above: bool,
        t0: f64,
        t1: f64,
        sink: &'q mut S,
    ) -> Tracker<'q, S> {
        Tracker {
            isos,
            state: [IsoState {
                above: Some(above),
                t_last: f64::NEG_INFINITY,
            }; MAX_ISOS],
            t0,
            t1,
            sink,
        }
    }

    /// A tracker that starts with the given per-value state over `[t0, t1]`: `states[i]`
    /// is iso-value `i`'s `(side, t_last)` (`side` `None` until known after an on-surface
    /// start; crossings reported only after `t_last`), exactly as another walk left it
    /// ([`Tracker::states`]). A block of a larger volume ([`crate::window`]) continues the
    /// whole walk's state this way, at the cell where the previous block's walk stopped.
    #[inline(always)]
    pub fn with_states(
        isos: &'q IsoSet,
        states: &[(Option<bool>, f64)],
        t0: f64,
        t1: f64,
        sink: &'q mut S,
    ) -> Tracker<'q, S> {
        let mut state = [IsoState {
            above: None,
            t_last: f64::NEG_INFINITY,
        }; MAX_ISOS];
        for (st, &(above, t_last)) in state.iter_mut().zip(states) {
            *st = IsoState { above, t_last };
        }
        Tracker {
            isos,
            state,
            t0,
            t1,
            sink,
        }
    }

    /// Per iso-value of the set, `(side, t_last)`: the whole per-ray state, to hand on to
    /// [`Tracker::with_states`].
    pub fn states(&self) -> Vec<(Option<bool>, f64)> {
        self.state[..self.isos.len()]
            .iter()
            .map(|s| (s.above, s.t_last))
            .collect()
    }

    /// `min_i |value - T_i|`, for Lipschitz steps.
    #[inline(always)]
    pub fn gap(&self, value: f64) -> f64 {
        self.isos.gap(value)
    }

    /// Whether the walk has passed the segment's end.
    #[inline(always)]
    pub fn past_end(&self, t: f64) -> bool {
        t > self.t1
    }

    /// Where a walk that found nothing more ends (for the step statistics).
    #[inline(always)]
    pub fn end(&self) -> f64 {
        self.t1
    }

    /// Solves cell `c` (corners read) for every iso-value in its range and reports the
    /// crossings in order. `Stop` when the sink stopped or the segment ends in this cell.
    #[inline]
    pub fn solve_cell(&mut self, ray: &IndexRay, c: [i64; 3], corners: &[f64; 8]) -> Flow {
        self.solve_cell_in(ray, c, corners, corner_range(corners))
    }

    /// [`Tracker::solve_cell`] with the cell's corner range `(lo, hi)` already formed
    /// (`corner_range(corners)`, which a caller may have needed first).
    #[inline]
    pub fn solve_cell_in(
        &mut self,
        ray: &IndexRay,
        c: [i64; 3],
        corners: &[f64; 8],
        (lo, hi): (f64, f64),
    ) -> Flow {
        if !self.isos.any_in(lo, hi) {
            return Flow::Continue;
        }
        let cubic = CellCubic::new(ray, c, corners);
        let values = self.isos.values();
        if values.len() == 1 {
            let sink = &mut *self.sink;
            if solve_iso(
                &cubic,
                values[0],
                0,
                &mut self.state[0],
                self.t0,
                self.t1,
                |x| sink.crossing(x),
            ) == Flow::Stop
            {
                return Flow::Stop;
            }
        } else {
            // Each value's crossings come in order; merge them by t (ties by index).
            let mut found = [Crossing {
                t: 0.0,
                iso: 0,
                rising: false,
            }; 4 * MAX_ISOS];
            let mut n = 0;
            let first = values.partition_point(|&x| x < lo);
            for (i, &iso) in values.iter().enumerate().skip(first) {
                if iso > hi {
                    break;
                }
                solve_iso(&cubic, iso, i, &mut self.state[i], self.t0, self.t1, |x| {
                    if n < found.len() {
                        found[n] = x;
                        n += 1;
                    }
                    Flow::Continue
                });
            }
            let found = &mut found[..n];
            found.sort_by(|a, b| a.t.total_cmp(&b.t).then(a.iso.cmp(&b.iso)));
            for &x in found.iter() {
                if self.sink.crossing(x) == Flow::Stop {
                    return Flow::Stop;
                }
            }
        }
        if cubic.t_out > self.t1 {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
}

/// The crossings of one iso-value in one solved cell, in order, after `st.t_last`, at or
/// after `t0` and at or before `t1`; updates the state.
#[inline(always)]
fn solve_iso(
    cubic: &CellCubic,
    iso: f64,
    index: usize,
    st: &mut IsoState,
    t0: f64,
    t1: f64,
    mut emit: impl FnMut(Crossing) -> Flow,
) -> Flow {
    let f = cubic.for_iso(iso);
    let ends = &cubic.ends[..cubic.n_ends];
    let t_in = cubic.t_in;
    let mut report = |st: &mut IsoState, t: f64, was_above: bool| -> Flow {
        st.above = Some(!was_above);
        if t <= st.t_last {
            // The last crossing met again through rounding: only the side is updated.
            return Flow::Continue;
        }
        st.t_last = t;
        if t > t1 {
            return Flow::Stop;
        }
        emit(Crossing {
            t,
            iso: index,
            rising: !was_above,
        })
    };
    // Where the search starts: (s, F(s)), and the next piece end to look at.
    let (mut a, mut fa, mut j);
    if st.t_last >= t_in {
        // This cell holds the last crossing: go on from the end of its piece.
        match ends.iter().position(|&s| t_in + s >= st.t_last) {
            Some(k) => {
                a = ends[k];
                fa = f.eval(a);
                j = k + 1;
            }
            None => return Flow::Continue,
        }
        // The side comes from a point past the start, never from the start itself (where
        // F is 0 up to rounding).
        if st.above.is_none() && fa != 0.0 && t_in + a > st.t_last {
            st.above = Some(fa > 0.0);
        }
    } else {
        let (s, t_at) = if t0 > t_in {
            // The segment starts inside this cell.
            ((t0 - t_in).min(ends[ends.len() - 1]), t0)
        } else {
            (0.0, t_in)
        };
        a = s;
        fa = if s == 0.0 { f.c[0] } else { f.eval(s) };
        j = ends.partition_point(|&e| e <= s);
        match st.above {
            Some(above) => {
                if StartSide::from_above(above).crossed(fa) && report(st, t_at, above) == Flow::Stop
                {
                    return Flow::Stop;
                }
            }
            None => {
                if fa != 0.0 {
                    st.above = Some(fa > 0.0);
                }
            }
        }
    }
    while j < ends.len() {
        let b = ends[j];
        let fb = f.eval(b);
        match st.above {
            None => {
                if fb != 0.0 {
                    st.above = Some(fb > 0.0);
                }
            }
            Some(above) => {
                let side = StartSide::from_above(above);
                if side.crossed(fb) {
                    let t = t_in + f.refine(a, fa, b, fb, side);
                    if report(st, t, above) == Flow::Stop {
                        return Flow::Stop;
                    }
                }
            }
        }
        a = b;
        fa = fb;
        j += 1;
    }
    Flow::Continue
}
