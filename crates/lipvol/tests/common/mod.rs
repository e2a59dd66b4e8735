//! Shared helpers for the integration tests: volumes, rays and an independent brute-force
//! first-hit reference that knows nothing of cells, DDAs or cubics.
#![allow(dead_code)]

use lipvol::field::Field;
use lipvol::ray::{IndexRay, Ray};
use lipvol::{AnyVolume, Grid, Volume, Voxel};

/// A tiny deterministic generator (xorshift), so failures reproduce.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

pub fn grid(dims: [usize; 3], spacing: [f64; 3]) -> Grid {
    Grid::new(dims, spacing, [0.0; 3]).unwrap()
}

pub fn volume_f32(dims: [usize; 3], spacing: [f64; 3], f: impl Fn(f64, f64, f64) -> f64) -> AnyVolume {
    AnyVolume::from_fn_f32(grid(dims, spacing), |i, j, k| f(i as f64, j as f64, k as f64) as f32)
}

pub fn noise_u8(dims: [usize; 3], rng: &mut Rng) -> AnyVolume {
    let g = grid(dims, [1.0; 3]);
    let data = (0..g.sample_count()).map(|_| rng.below(256) as u8).collect();
    AnyVolume::U8(Volume::new(g, data).unwrap())
}

pub fn mask_u8(dims: [usize; 3], rng: &mut Rng, density: f64) -> AnyVolume {
    let g = grid(dims, [1.0; 3]);
    let data = (0..g.sample_count())
        .map(|_| if rng.unit() < density { 255 } else { 0 })
        .collect();
    AnyVolume::U8(Volume::new(g, data).unwrap())
}

/// A random ray that usually passes through the volume: from outside or inside, towards a
/// random point in the box.
pub fn random_ray(g: &Grid, rng: &mut Rng) -> Ray {
    let (lo, hi) = g.world_bounds();
    let ext: Vec<f64> = (0..3).map(|a| hi[a] - lo[a]).collect();
    let inside = rng.unit() < 0.25;
    let origin: [f64; 3] = std::array::from_fn(|a| {
        if inside {
            rng.range(lo[a], hi[a])
        } else {
            rng.range(lo[a] - ext[a], hi[a] + ext[a])
        }
    });
    let target: [f64; 3] = std::array::from_fn(|a| rng.range(lo[a], hi[a]));
    let mut dir = [target[0] - origin[0], target[1] - origin[1], target[2] - origin[2]];
    if rng.unit() < 0.15 {
        // Axis-parallel.
        let keep = rng.below(3);
        for (a, d) in dir.iter_mut().enumerate() {
            if a != keep {
                *d = 0.0;
            }
        }
        if dir[keep] == 0.0 {
            dir[keep] = 1.0;
        }
    }
    Ray::new(origin, dir).unwrap_or(Ray::new(origin, [1.0, 0.3, 0.2]).unwrap())
}

/// Brute-force first hit: samples the field on the clipped ray every `1/per_cell` cells,
/// finds the first sample whose side of `iso` differs from the entry's (or equals it),
/// and bisects between it and the previous sample. Uses only [`Field::value`].
pub fn brute_force<T: Voxel>(field: &Field<'_, T>, g: &Grid, ray: &Ray, iso: f64, per_cell: f64) -> Option<f64> {
    let r = IndexRay::new(g, ray)?;
    let f = |t: f64| field.value(r.at(t)) - iso;
    let f0 = f(r.t_min);
    if f0 == 0.0 {
        return Some(r.t_min);
    }
    let above = f0 > 0.0;
    let crossed = |v: f64| if above { v <= 0.0 } else { v >= 0.0 };
    let len = r.t_max - r.t_min;
    let n = ((len * r.cells_per_t * per_cell).ceil() as usize).max(1);
    let dt = len / n as f64;
    let mut prev = r.t_min;
    for i in 1..=n {
        let t = if i == n { r.t_max } else { r.t_min + dt * i as f64 };
        if crossed(f(t)) {
            let (mut a, mut b) = (prev, t);
            for _ in 0..80 {
                let m = 0.5 * (a + b);
                if crossed(f(m)) {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Some(b);
        }
        prev = t;
    }
    None
}
