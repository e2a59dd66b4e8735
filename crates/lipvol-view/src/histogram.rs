//! The volume's histogram, drawn behind the threshold slider: `BINS` equal bins over the
//! sample range `[lo, hi]`; sample `v` falls in bin `floor((v - lo) / (hi - lo) * BINS)`
//! (the top value in the last bin). Computed once at start, in parallel.

use lipvol::{AnyVolume, Voxel};
use rayon::prelude::*;
use serde::Serialize;

pub const BINS: usize = 256;

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Histogram {
    pub lo: f64,
    pub hi: f64,
    pub counts: Vec<u64>,
}

pub fn histogram(volume: &AnyVolume) -> Histogram {
    let (lo, hi) = volume.value_range();
    let counts = lipvol::with_volume!(volume, v => count(v.samples(), lo, hi));
    Histogram { lo, hi, counts }
}

fn count<T: Voxel>(samples: &[T], lo: f64, hi: f64) -> Vec<u64> {
    let scale = if hi > lo {
        BINS as f64 / (hi - lo)
    } else {
        0.0
    };
    samples
        .par_chunks(1 << 16)
        .fold(
            || vec![0u64; BINS],
            |mut c, chunk| {
                for s in chunk {
                    let b = ((s.to_f64() - lo) * scale) as usize;
                    c[b.min(BINS - 1)] += 1;
                }
                c
            },
        )
        .reduce(
            || vec![0u64; BINS],
            |mut a, b| {
                for (x, y) in a.iter_mut().zip(b) {
                    *x += y;
                }
                a
            },
        )
}

impl Histogram {
    /// The page's first threshold when the link names none: Otsu's split, the bin edge `k`
    /// that maximises the between-class variance `w0 w1 (m0 - m1)^2` of the counts below
    /// and above it (background against object, for most scans).
    pub fn otsu(&self) -> f64 {
        let total: f64 = self.counts.iter().map(|&c| c as f64).sum();
        let sum: f64 = self
            .counts
            .iter()
            .enumerate()
            .map(|(i, &c)| i as f64 * c as f64)
            .sum();
        let (mut w0, mut s0, mut best, mut best_k) = (0.0, 0.0, -1.0, self.counts.len() / 2);
        for (k, &c) in self.counts.iter().enumerate().take(self.counts.len() - 1) {
            w0 += c as f64;
            s0 += k as f64 * c as f64;
            let w1 = total - w0;
            if w0 == 0.0 || w1 == 0.0 {
                continue;
            }
            let d = s0 / w0 - (sum - s0) / w1;
            let between = w0 * w1 * d * d;
            if between > best {
                best = between;
                best_k = k + 1;
            }
        }
        self.lo + (self.hi - self.lo) * best_k as f64 / self.counts.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lipvol::{Grid, Volume};

    #[test]
    fn counts_every_sample_in_its_bin() {
        let grid = Grid::new([4, 2, 2], [1.0; 3], [0.0; 3]).unwrap();
        // 0, 1, ..., 15 over [0, 15]: bin of v is floor(v * 256 / 15).
        let v = Volume::new(grid, (0..16u16).collect()).unwrap();
        let h = histogram(&AnyVolume::from(v));
        assert_eq!((h.lo, h.hi), (0.0, 15.0));
        assert_eq!(h.counts.iter().sum::<u64>(), 16);
        for k in 0..16u64 {
            let b = ((k * 256) / 15).min(255) as usize;
            assert!(h.counts[b] >= 1, "value {k} should be in bin {b}");
        }
        assert_eq!(h.counts[255], 1);
        assert_eq!(h.counts[0], 1);
    }

    #[test]
    fn otsu_splits_two_clusters() {
        // Counts at bins 10..20 and 200..210: any split between the clusters separates
        // them perfectly; the maximum is the first edge after the lower cluster.
        let mut counts = vec![0u64; BINS];
        for b in (10..20).chain(200..210) {
            counts[b] = 100;
        }
        let h = Histogram {
            lo: 0.0,
            hi: 256.0,
            counts,
        };
        let t = h.otsu();
        assert!((20.0..=200.0).contains(&t), "{t}");
    }
}
