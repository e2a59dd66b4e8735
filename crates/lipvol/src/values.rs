//! What values a volume holds: counts of finite and non-finite samples, equal-width
//! histograms and exact percentiles, in NumPy's conventions so that a front-end's numbers
//! can be checked against `numpy.histogram` and `numpy.percentile`.
//!
//! Histogram: `n` bins of equal width over `[lo, hi]` (the finite range, or `lo - 0.5 ..
//! hi + 0.5` for a constant volume, as NumPy does), with edges `e_i = lo + i * (hi - lo) /
//! n` and `e_n = hi`; sample `x` falls in bin `i` when `e_i <= x < e_{i+1}`, the last bin
//! closed on the right. NaN and infinite samples are counted apart and never binned.
//!
//! Percentile `q` (NumPy's default `linear` method): with the `m` finite samples sorted as
//! `a_0 <= ... <= a_{m-1}` and `g = q / 100 * (m - 1)`, it is `a_j + (g - j) * (a_{j+1} -
//! a_j)` for `j = floor(g)`. It is found exactly without sorting a copy of the volume: a fine
//! histogram locates the bin holding rank `j` (bins are monotone in `x`), and only that
//! bin's samples are gathered and selected.

use crate::volume::{AnyVolume, Voxel};
use crate::with_volume;

/// Sample counts by kind and the range of the finite ones.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ValueCounts {
    pub finite: u64,
    pub nan: u64,
    pub pos_inf: u64,
    pub neg_inf: u64,
    /// Smallest and largest finite sample; `None` when no sample is finite.
    pub range: Option<(f64, f64)>,
}

/// Counts of equal-width bins over `[lo, hi]` (see the module notes for the rule).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Histogram {
    pub lo: f64,
    pub hi: f64,
    pub counts: Vec<u64>,
}

impl Histogram {
    /// An empty histogram of `bins` bins over the range NumPy would use for data spanning
    /// `[lo, hi]`.
    pub fn empty(lo: f64, hi: f64, bins: usize) -> Histogram {
        let (lo, hi) = if lo == hi {
            (lo - 0.5, hi + 0.5)
        } else {
            (lo, hi)
        };
        Histogram {
            lo,
            hi,
            counts: vec![0; bins.max(1)],
        }
    }

    pub fn bins(&self) -> usize {
        self.counts.len()
    }

    /// Edge `i` of `0..=bins`.
    pub fn edge(&self, i: usize) -> f64 {
        if i == self.bins() {
            self.hi
        } else {
            self.lo + i as f64 * ((self.hi - self.lo) / self.bins() as f64)
        }
    }

    /// All `bins + 1` edges.
    pub fn edges(&self) -> Vec<f64> {
        (0..=self.bins()).map(|i| self.edge(i)).collect()
    }

    /// Centre of bin `i`.
    pub fn centre(&self, i: usize) -> f64 {
        0.5 * (self.edge(i) + self.edge(i + 1))
    }

    /// The bin of `x`, or `None` outside `[lo, hi]` (or not finite). The first guess from
    /// the scaled offset is corrected against the edges, so the rule is exactly
    /// `e_i <= x < e_{i+1}`.
    #[inline]
    pub fn bin_of(&self, x: f64) -> Option<usize> {
        if !(x >= self.lo && x <= self.hi) {
            return None;
        }
        let n = self.bins();
        let scale = n as f64 / (self.hi - self.lo);
        let mut i = (((x - self.lo) * scale) as usize).min(n - 1);
        if x < self.edge(i) {
            i -= 1;
        } else if i + 1 < n && x >= self.edge(i + 1) {
            i += 1;
        }
        Some(i)
    }

    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }
}

/// Counts every sample by kind.
pub fn counts(volume: &AnyVolume) -> ValueCounts {
    with_volume!(volume, v => counts_of(v.samples()))
}

fn counts_of<T: Voxel>(samples: &[T]) -> ValueCounts {
    let mut c = ValueCounts {
        finite: 0,
        nan: 0,
        pos_inf: 0,
        neg_inf: 0,
        range: None,
    };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in samples {
        let x = s.to_f64();
        if x.is_finite() {
            c.finite += 1;
            lo = lo.min(x);
            hi = hi.max(x);
        } else if x.is_nan() {
            c.nan += 1;
        } else if x > 0.0 {
            c.pos_inf += 1;
        } else {
            c.neg_inf += 1;
        }
    }
    if c.finite > 0 {
        c.range = Some((lo, hi));
    }
    c
}

/// The histogram of the finite samples in `bins` bins over their range; `None` when no
/// sample is finite.
pub fn histogram(volume: &AnyVolume, bins: usize) -> Option<Histogram> {
    let (lo, hi) = counts(volume).range?;
    Some(histogram_over(volume, lo, hi, bins))
}

/// The histogram of the finite samples in `bins` bins over `[lo, hi]` (samples outside
/// are not counted).
pub fn histogram_over(volume: &AnyVolume, lo: f64, hi: f64, bins: usize) -> Histogram {
    let mut h = Histogram::empty(lo, hi, bins);
    with_volume!(volume, v => fill(&mut h, v.samples()));
    h
}

fn fill<T: Voxel>(h: &mut Histogram, samples: &[T]) {
    for s in samples {
        if let Some(i) = h.bin_of(s.to_f64()) {
            h.counts[i] += 1;
        }
    }
}

/// The distinct values of an integer volume and their counts, ascending, when there are
/// at most `max` of them (and the range is small enough to count them in a table);
/// `None` otherwise and for float volumes.
pub fn integer_levels(volume: &AnyVolume, max: usize) -> Option<Vec<(f64, u64)>> {
    const MAX_SPAN: f64 = (1u64 << 20) as f64;
    if volume.dtype().is_float() {
        return None;
    }
    let (lo, hi) = counts(volume).range?;
    if hi - lo >= MAX_SPAN {
        return None;
    }
    let mut table = vec![0u64; (hi - lo) as usize + 1];
    with_volume!(volume, v => {
        for s in v.samples() {
            table[(s.to_f64() - lo) as usize] += 1;
        }
    });
    let levels: Vec<(f64, u64)> = table
        .iter()
        .enumerate()
        .filter(|(_, c)| **c > 0)
        .map(|(i, &c)| (lo + i as f64, c))
        .collect();
    (levels.len() <= max).then_some(levels)
}

/// The spacing of the values an integer volume can hold above its minimum: the greatest
/// common divisor of `x - min` over the samples (1 for most data, larger for data stored
/// in steps, such as a CT rescaled by a whole factor). `None` for float volumes and for
/// constant ones.
pub fn value_step(volume: &AnyVolume) -> Option<f64> {
    if volume.dtype().is_float() {
        return None;
    }
    let (lo, _) = counts(volume).range?;
    let g = with_volume!(volume, v => gcd_above(v.samples(), lo));
    (g > 0).then_some(g as f64)
}

fn gcd_above<T: Voxel>(samples: &[T], lo: f64) -> u64 {
    let mut g = 0u64;
    for s in samples {
        let d = (s.to_f64() - lo) as u64;
        if d != 0 {
            g = gcd(g, d);
            if g == 1 {
                break;
            }
        }
    }
    g
}

fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// Bins of the histogram that locates ranks for [`percentiles`]: fine enough that a bin
/// holds few samples of a smooth distribution, small enough to stay in cache.
const RANK_BINS: usize = 4096;

/// Exact percentiles (`0..=100`) of the finite samples, NumPy's `linear` method; `None`
/// when no sample is finite or a `q` is outside `0..=100`.
pub fn percentiles(volume: &AnyVolume, qs: &[f64]) -> Option<Vec<f64>> {
    if qs.iter().any(|q| !(0.0..=100.0).contains(q)) {
        return None;
    }
    let h = histogram(volume, RANK_BINS)?;
    let m = h.total();
    let mut cumulative = Vec::with_capacity(h.bins() + 1);
    let mut acc = 0u64;
    cumulative.push(0);
    for c in &h.counts {
        acc += c;
        cumulative.push(acc);
    }
    let kth = |k: u64| -> f64 {
        // Bin b holds ranks cumulative[b] .. cumulative[b+1].
        let b = cumulative.partition_point(|&c| c <= k) - 1;
        let mut inside: Vec<f64> = with_volume!(volume, v => gather(&h, b, v.samples()));
        let r = (k - cumulative[b]) as usize;
        let (_, x, _) = inside.select_nth_unstable_by(r, f64::total_cmp);
        *x
    };
    Some(
        qs.iter()
            .map(|&q| {
                let g = q / 100.0 * (m - 1) as f64;
                let j = g.floor();
                let frac = g - j;
                let a = kth(j as u64);
                if frac == 0.0 {
                    return a;
                }
                let b = kth((j as u64 + 1).min(m - 1));
                lerp(a, b, frac)
            })
            .collect(),
    )
}

/// NumPy's `_lerp`: exact at both ends, monotone in `t`.
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    let d = b - a;
    if t >= 0.5 {
        b - d * (1.0 - t)
    } else {
        a + d * t
    }
}

fn gather<T: Voxel>(h: &Histogram, bin: usize, samples: &[T]) -> Vec<f64> {
    samples
        .iter()
        .map(|s| s.to_f64())
        .filter(|&x| h.bin_of(x) == Some(bin))
        .collect()
}

/// The percentiles `info` reports.
pub const REPORTED_PERCENTILES: [f64; 7] = [1.0, 5.0, 25.0, 50.0, 75.0, 95.0, 99.0];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::{Grid, Volume};

    fn vol(data: Vec<f32>) -> AnyVolume {
        let g = Grid::new([2, 2, data.len() / 4], [1.0; 3], [0.0; 3]).expect("test sizes");
        AnyVolume::F32(Volume::new(g, data).expect("count"))
    }

    fn sorted_percentile(mut xs: Vec<f64>, q: f64) -> f64 {
        xs.sort_by(f64::total_cmp);
        let g = q / 100.0 * (xs.len() - 1) as f64;
        let j = g.floor() as usize;
        let k = (j + 1).min(xs.len() - 1);
        lerp(xs[j], xs[k], g - j as f64)
    }

    #[test]
    fn percentiles_match_sorting() {
        // 2 x 2 x 250 samples with repeats, negatives, and a NaN that must be skipped.
        let mut data: Vec<f32> = (0..1000)
            .map(|i| (((i * 7919) % 1000) as f32 - 300.0) * 0.37)
            .collect();
        data[10] = 5.0;
        data[11] = 5.0;
        data[500] = f32::NAN;
        let v = vol(data.clone());
        let finite: Vec<f64> = data
            .iter()
            .filter(|x| x.is_finite())
            .map(|&x| x as f64)
            .collect();
        let qs = [0.0, 0.1, 1.0, 33.3, 50.0, 99.0, 100.0];
        let got = percentiles(&v, &qs).expect("finite samples");
        for (q, g) in qs.iter().zip(got) {
            assert_eq!(g, sorted_percentile(finite.clone(), *q), "q = {q}");
        }
        let c = counts(&v);
        assert_eq!((c.finite, c.nan), (999, 1));
        assert!(percentiles(&v, &[101.0]).is_none());
    }

    #[test]
    fn histogram_edges_are_inclusive_like_numpy() {
        let v = vol(vec![0.0, 1.0, 1.0, 2.0, 3.0, 4.0, 4.0, 4.0]);
        let h = histogram(&v, 4).expect("finite");
        // Edges 0,1,2,3,4: [0,1) [1,2) [2,3) [3,4].
        assert_eq!(h.counts, vec![1, 2, 1, 4]);
        let flat = histogram(&vol(vec![2.0; 8]), 2).expect("finite");
        assert_eq!(
            (flat.lo, flat.hi, flat.counts.clone()),
            (1.5, 2.5, vec![0, 8])
        );
    }
}
