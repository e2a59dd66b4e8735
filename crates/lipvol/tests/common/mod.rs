//! Shared helpers for the integration tests: volumes, rays, and (in [`oracle`]) an exact
//! first-hit reference that shares no code with the traversal.
#![allow(dead_code)]

pub mod oracle;

use lipvol::ray::Ray;
use lipvol::{AnyVolume, Camera, Grid, Projection, Volume};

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

pub fn volume_f32(
    dims: [usize; 3],
    spacing: [f64; 3],
    f: impl Fn(f64, f64, f64) -> f64,
) -> AnyVolume {
    AnyVolume::from_fn_f32(grid(dims, spacing), |i, j, k| {
        f(i as f64, j as f64, k as f64) as f32
    })
}

pub fn noise_u8(dims: [usize; 3], rng: &mut Rng) -> AnyVolume {
    let g = grid(dims, [1.0; 3]);
    let data = (0..g.sample_count())
        .map(|_| rng.below(256) as u8)
        .collect();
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
    let mut dir = [
        target[0] - origin[0],
        target[1] - origin[1],
        target[2] - origin[2],
    ];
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

/// Rays along the lattice's faces, edges and face diagonals (through cell edges and
/// corners), in both directions, plus rays along the far faces and the main diagonal.
pub fn face_and_edge_rays(g: &Grid) -> Vec<Ray> {
    let far = [
        (g.dims[0] - 1) as f64,
        (g.dims[1] - 1) as f64,
        (g.dims[2] - 1) as f64,
    ];
    let world =
        |p: [f64; 3]| -> [f64; 3] { std::array::from_fn(|i| g.origin[i] + p[i] * g.spacing[i]) };
    let mut rays = Vec::new();
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for &u in &[0.0, 1.0, 0.5 * far[b], far[b]] {
            for &w in &[0.0, 1.0, far[c]] {
                let mut o = [0.0; 3];
                o[a] = -2.0;
                o[b] = u;
                o[c] = w;
                let mut d = [0.0; 3];
                d[a] = 1.0;
                let mut o2 = o;
                o2[a] = far[a] + 3.0;
                let mut diag = d;
                diag[b] = 1.0;
                let (ow, o2w) = (world(o), world(o2));
                rays.push(Ray::new(ow, d).unwrap());
                rays.push(Ray::new(o2w, [-d[0], -d[1], -d[2]]).unwrap());
                // A face diagonal in index space is a world direction scaled by the spacing.
                let dw: [f64; 3] = std::array::from_fn(|i| diag[i] * g.spacing[i]);
                rays.push(Ray::new(ow, dw).unwrap());
            }
        }
    }
    rays.push(Ray::new(world([-1.0, far[1], far[2]]), [1.0, 0.0, 0.0]).unwrap());
    rays.push(Ray::new(world([far[0], -1.0, 0.0]), [0.0, 1.0, 0.0]).unwrap());
    let d: [f64; 3] = std::array::from_fn(|i| g.spacing[i]);
    rays.push(Ray::new(world([-1.0, -1.0, -1.0]), d).unwrap());
    rays
}

/// Rays that start inside the volume: axis-parallel ones (both senses) and random
/// directions, from random lattice points and random interior points.
pub fn inside_rays(g: &Grid, rng: &mut Rng, n: usize) -> Vec<Ray> {
    let (lo, hi) = g.world_bounds();
    (0..n)
        .map(|i| {
            let origin: [f64; 3] = if i % 3 == 0 {
                // On a lattice point: on cell faces, edges and corners at once.
                std::array::from_fn(|a| g.origin[a] + rng.below(g.dims[a]) as f64 * g.spacing[a])
            } else {
                std::array::from_fn(|a| rng.range(lo[a], hi[a]))
            };
            let dir: [f64; 3] = if i % 2 == 0 {
                let mut d = [0.0; 3];
                d[rng.below(3)] = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
                d
            } else {
                std::array::from_fn(|_| rng.range(-1.0, 1.0))
            };
            Ray::new(origin, dir).unwrap_or(Ray::new(origin, [0.0, 0.0, 1.0]).unwrap())
        })
        .collect()
}

/// An orthographic camera at `eye` looking down -z, `height` world units tall, +y up.
pub fn ortho_down(eye: [f64; 3], height: f64) -> Camera {
    let target = [eye[0], eye[1], eye[2] - 1.0];
    Camera::look_at(
        eye,
        target,
        [0.0, 1.0, 0.0],
        Projection::Orthographic { height },
    )
    .unwrap()
}

/// Whether 8-bit `got` is within `tol` of the linear colour `want` (clamped) per channel.
pub fn close(got: &[u8], want: [f64; 3], tol: f64) -> bool {
    (0..3).all(|k| (got[k] as f64 - 255.0 * want[k].clamp(0.0, 1.0)).abs() <= tol)
}

/// `f = |x - c|` around the centre `c` of an `n^3` lattice (the sphere of radius `R` is
/// `f = R`); returns the volume and `c`.
pub fn distance_sphere(n: usize) -> (AnyVolume, f64) {
    let c = (n - 1) as f64 / 2.0;
    let v = volume_f32([n; 3], [1.0; 3], |x, y, z| {
        ((x - c).powi(2) + (y - c).powi(2) + (z - c).powi(2)).sqrt()
    });
    (v, c)
}
