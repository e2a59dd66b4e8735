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
use crate::cell::{CellCubic, CellSegment, StartSide, corner_range};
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
        range: (f64, f64),
    ) -> Flow {
        self.solve_cell_with::<true>(ray, c, corners, range)
    }

    /// [`Tracker::solve_cell_in`], with (`REJECT`) or without the [`SegmentCubic::stays_on`](crate::cell::SegmentCubic::stays_on)
    /// reject of a single value's cell; without it is the reference the reject is tested
    /// against.
    #[inline(always)]
    fn solve_cell_with<const REJECT: bool>(
        &mut self,
        ray: &IndexRay,
        c: [i64; 3],
        corners: &[f64; 8],
        (lo, hi): (f64, f64),
    ) -> Flow {
        if !self.isos.any_in(lo, hi) {
            return Flow::Continue;
        }
        let seg = CellSegment::new(ray, c, corners);
        let values = self.isos.values();
        if values.len() == 1 {
            // A ray on a known side of the one value whose cubic stays strictly on it
            // (every value `solve_iso` would compute, [`SegmentCubic::stays_on`](crate::cell::SegmentCubic::stays_on)): no
            // crossing and no change of state, so the pieces are not formed.
            if REJECT
                && let Some(above) = self.state[0].above
                && seg
                    .for_iso(values[0])
                    .stays_on(seg.len, StartSide::from_above(above))
            {
                return if seg.t_out > self.t1 {
                    Flow::Stop
                } else {
                    Flow::Continue
                };
            }
        }
        let cubic = seg.pieces();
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crossing::{AllCrossings, OnSurface};
    use crate::ray::Ray;
    use crate::volume::{Grid, Volume};
    use proptest::prelude::*;

    /// A test walk's crossings, final per-value states and cells the reject took.
    type Walked = (Vec<Crossing>, Vec<(Option<bool>, f64)>, usize);

    /// `dda`'s walk (every cell in order), solving with or without the reject; the
    /// crossings, the final states and the number of cells the reject took.
    fn walk<const REJECT: bool>(
        field: &Field<'_, u16>,
        ray: &IndexRay,
        isos: &IsoSet,
        seg: &Segment,
    ) -> Walked {
        let mut sink = AllCrossings::default();
        let mut log = RayLog::new();
        let mut w = Walker::start_at(ray, seg.t0, field.cell_dims());
        let mut rejected = 0;
        let states = {
            let Some((mut q, mut probe)) =
                Tracker::begin(field, ray, &w, isos, seg, &mut sink, &mut log)
            else {
                return (Vec::new(), Vec::new(), 0);
            };
            loop {
                let (lo, hi) = corner_range(&probe.corners);
                if isos.len() == 1 && isos.any_in(lo, hi) {
                    let s = CellSegment::new(ray, w.cell(), &probe.corners);
                    if let Some(above) = q.state[0].above
                        && s.for_iso(isos.values()[0])
                            .stays_on(s.len, StartSide::from_above(above))
                    {
                        rejected += 1;
                    }
                }
                if q.solve_cell_with::<REJECT>(ray, w.cell(), &probe.corners, (lo, hi))
                    == Flow::Stop
                {
                    break;
                }
                if !w.leave_node(ray, 0) || q.past_end(w.t()) {
                    break;
                }
                probe = Probe::take(field, ray, &w, &mut log);
            }
            q.states()
        };
        (sink.crossings, states, rejected)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        /// The tracker's solve with the `stays_on` reject is the solve without it: the same
        /// crossings bit for bit (parameter, value, direction) and the same final state, on
        /// whole walks over random fields — small integer ranges (exact zeros, touches and
        /// crossings on cell faces), integer and half-integer iso-values, rays from faces
        /// and along axes, segments that start inside a cell or on the surface — and the
        /// reject does take cells (the test is not vacuous).
        #[test]
        fn reject_changes_no_crossing(
            dims in (2usize..7, 2usize..7, 2usize..7),
            range in prop_oneof![Just(3u64), Just(5u64), Just(1000u64)],
            seed in any::<u64>(),
            iso2 in 0u32..12,
            rays in proptest::collection::vec(
                (
                    (-2.0f64..8.0, -2.0f64..8.0, -2.0f64..8.0),
                    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
                    0u8..4,
                    0.0f64..6.0,
                ),
                30,
            ),
        ) {
            let dims = [dims.0, dims.1, dims.2];
            let n = dims[0] * dims[1] * dims[2];
            let mut x = seed | 1;
            let samples: Vec<u16> = (0..n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (x % range) as u16
                })
                .collect();
            let grid = Grid::new(dims, [1.0, 1.0, 1.0], [0.0; 3]).unwrap();
            let vol = Volume::new(grid, samples).unwrap();
            let field = Field::new(&vol);
            let iso = if range == 1000 { 100.0 * f64::from(iso2) + 0.5 } else { f64::from(iso2) * 0.5 };
            let isos = IsoSet::single(iso).unwrap();
            let mut rejected = 0;
            for &((ox, oy, oz), (dx, dy, dz), kind, t0) in &rays {
                // kind 0: any; 1: axis-parallel from a face; 2: diagonal; 3: in-cell start.
                let (o, d) = match kind {
                    1 => ([ox.round(), oy, oz], [dx.signum(), 0.0, 0.0]),
                    2 => ([ox, oy.round(), oz.round()], [1.0, dy.signum(), -1.0]),
                    // Towards a point inside the volume, so that most rays meet it.
                    _ => {
                        let at = |v: f64, k: usize| (v + 1.0) / 2.0 * (dims[k] - 1) as f64;
                        let p = [at(dx, 0), at(dy, 1), at(dz, 2)];
                        ([ox, oy, oz], [p[0] - ox, p[1] - oy, p[2] - oz])
                    }
                };
                let Some(ray) = Ray::new(o, d) else { continue };
                let Some(iray) = IndexRay::new(&grid, &ray) else { continue };
                let mut segs = vec![Segment::WHOLE];
                if kind == 3 {
                    segs.push(Segment::new(iray.t_min + t0, iray.t_min + 2.0 * t0 + 0.3));
                    segs.push(Segment {
                        t0: iray.t_min + t0,
                        t1: f64::INFINITY,
                        on_surface: Some(OnSurface { iso: 0, side: None }),
                    });
                }
                for seg in &segs {
                    let (fast, fast_states, r) = walk::<true>(&field, &iray, &isos, seg);
                    let (full, full_states, _) = walk::<false>(&field, &iray, &isos, seg);
                    rejected += r;
                    prop_assert_eq!(fast.len(), full.len());
                    for (a, b) in fast.iter().zip(&full) {
                        prop_assert_eq!(a.t.to_bits(), b.t.to_bits());
                        prop_assert_eq!((a.iso, a.rising), (b.iso, b.rising));
                    }
                    prop_assert_eq!(fast_states.len(), full_states.len());
                    for (a, b) in fast_states.iter().zip(&full_states) {
                        prop_assert_eq!(a.0, b.0);
                        prop_assert_eq!(a.1.to_bits(), b.1.to_bits());
                    }
                }
            }
            // Over the cases the reject fires (checked where it is likely: a non-trivial
            // field and a threshold inside its range).
            if range == 1000 && iso2 > 0 && iso2 < 9 && dims.iter().all(|&d| d >= 4) {
                prop_assert!(rejected > 0, "the reject took no cell");
            }
        }
    }
}
