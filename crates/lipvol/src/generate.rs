//! Synthetic volumes: the paper's spheres and fields for tests and benchmarks.

use crate::error::Result;
use crate::volume::{AnyVolume, Grid, Volume};

/// The paper's sphere volume: `V = x^2 + y^2 + z^2` on an `n^3` integer lattice centred on
/// the volume (centre at `(n-1)/2`), stored as f32 (exact for `n <= 2^11`).
pub fn sphere(n: usize) -> Result<AnyVolume> {
    let grid = Grid::new([n, n, n], [1.0; 3], [0.0; 3])?;
    let c = (n as f64 - 1.0) / 2.0;
    Ok(AnyVolume::from_fn_f32(grid, |i, j, k| {
        let (x, y, z) = (i as f64 - c, j as f64 - c, k as f64 - c);
        (x * x + y * y + z * z) as f32
    }))
}

/// A smooth pseudo-random u8 field of `n^3` samples (sum of a few sinusoids), with blobs
/// and thin shells at mid-range values: a stand-in for large CT-like volumes.
pub fn blobs_u8(dims: [usize; 3], seed: u64) -> Result<AnyVolume> {
    let grid = Grid::new(dims, [1.0; 3], [0.0; 3])?;
    let mut rng = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let waves: Vec<[f64; 4]> = (0..6)
        .map(|_| {
            [
                next() * 0.25 + 0.02,
                next() * 0.25 + 0.02,
                next() * 0.25 + 0.02,
                next() * std::f64::consts::TAU,
            ]
        })
        .collect();
    let [nx, ny, nz] = dims;
    let mut data = Vec::with_capacity(grid.sample_count());
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let (x, y, z) = (i as f64, j as f64, k as f64);
                let s: f64 = waves
                    .iter()
                    .map(|w| (w[0] * x + w[1] * y + w[2] * z + w[3]).sin())
                    .sum::<f64>()
                    / waves.len() as f64;
                data.push((127.5 + 127.5 * s.clamp(-1.0, 1.0)) as u8);
            }
        }
    }
    Ok(AnyVolume::U8(Volume::new(grid, data)?))
}
