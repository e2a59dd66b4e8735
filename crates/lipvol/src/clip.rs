//! Clip planes and a clip box: the part of space kept, and a ray's interval inside it.
//!
//! A plane `(n, d)` keeps the half-space `n . x <= d` (world coordinates); a box
//! `[x0, x1] x [y0, y1] x [z0, z1]` is the six planes `-x <= -x0`, `x <= x1`, ... The kept
//! region is the intersection of every half-space, a convex set, so a ray `x(t) = o + t u`
//! meets it in one interval: each plane asks `(n . u) t <= d - n . o`, that is
//! `t <= (d - n . o) / (n . u)` when `n . u > 0`, `t >= ...` when `n . u < 0`, and all or
//! nothing when `n . u = 0`. The interval is applied to the ray's index-space interval
//! ([`IndexRay::t_min`], [`IndexRay::t_max`]) before any traversal starts, so every method
//! (sampling ones too) and every integrator searches exactly the kept part, with the same
//! numbers; a crossing on the far side of a plane is never reported.
//!
//! Secondary rays (shadow and occlusion rays) are cut the same way: a part clipped away is
//! not drawn, casts no shadow and occludes nothing.

use crate::error::{Error, Result};
use crate::ray::{IndexRay, Ray};

/// A plane keeping `normal . x <= d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipPlane {
    pub normal: [f64; 3],
    pub d: f64,
}

/// The kept region: the intersection of half-spaces (none: everything).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Clip {
    planes: Vec<ClipPlane>,
}

/// Where a ray is inside the kept region: `[t0, t1]`, and the plane it enters through
/// (`None` when the ray starts inside every half-space or is parallel to the planes that
/// bound it from below).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kept {
    pub t0: f64,
    pub t1: f64,
    pub entry: Option<usize>,
}

impl Clip {
    /// Nothing clipped.
    pub fn none() -> Clip {
        Clip::default()
    }

    pub fn is_empty(&self) -> bool {
        self.planes.is_empty()
    }

    pub fn planes(&self) -> &[ClipPlane] {
        &self.planes
    }

    /// Adds the half-space `normal . x <= d`; the normal need not be unit length.
    pub fn add_plane(&mut self, normal: [f64; 3], d: f64) -> Result<()> {
        let len = (normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]).sqrt();
        if !(len.is_finite() && len > 0.0 && d.is_finite()) {
            return Err(Error::Invalid(format!(
                "clip plane {normal:?}, {d}: the normal must be finite and non-zero and d finite"
            )));
        }
        // Unit normals make `n . x - d` a distance (used for caps' shading).
        self.planes.push(ClipPlane {
            normal: normal.map(|v| v / len),
            d: d / len,
        });
        Ok(())
    }

    /// Adds the box `lo <= x <= hi` (per axis) as six planes.
    pub fn add_box(&mut self, lo: [f64; 3], hi: [f64; 3]) -> Result<()> {
        if (0..3).any(|a| !(lo[a].is_finite() && hi[a].is_finite() && lo[a] < hi[a])) {
            return Err(Error::Invalid(format!(
                "clip box {lo:?} to {hi:?}: each lower corner coordinate must be below the upper one, all finite"
            )));
        }
        for a in 0..3 {
            let mut n = [0.0; 3];
            n[a] = -1.0;
            self.add_plane(n, -lo[a])?;
            n[a] = 1.0;
            self.add_plane(n, hi[a])?;
        }
        Ok(())
    }

    /// The ray's interval in the kept region; `None` when it does not meet it.
    pub fn kept(&self, ray: &Ray) -> Option<Kept> {
        let mut k = Kept {
            t0: f64::NEG_INFINITY,
            t1: f64::INFINITY,
            entry: None,
        };
        for (i, p) in self.planes.iter().enumerate() {
            let along = dot(p.normal, ray.dir);
            let room = p.d - dot(p.normal, ray.origin);
            if along == 0.0 {
                if room < 0.0 {
                    return None;
                }
                continue;
            }
            let t = room / along;
            if along > 0.0 {
                k.t1 = k.t1.min(t);
            } else if t > k.t0 {
                k.t0 = t;
                k.entry = Some(i);
            }
        }
        (k.t0 <= k.t1).then_some(k)
    }

    /// `iray` (the index-space form of `ray`) cut to the kept region, and the plane the
    /// cut ray enters through where that plane (not the volume's box, not the ray's
    /// origin) starts it. `None`: nothing of the ray is both in the volume and kept.
    pub fn cut(&self, ray: &Ray, iray: &IndexRay) -> Option<(IndexRay, Option<usize>)> {
        if self.planes.is_empty() {
            return Some((*iray, None));
        }
        let k = self.kept(ray)?;
        let mut out = *iray;
        let entry = if k.t0 > out.t_min {
            out.t_min = k.t0;
            k.entry
        } else {
            None
        };
        out.t_max = out.t_max.min(k.t1);
        (out.t_min <= out.t_max).then_some((out, entry))
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_of_a_slab() {
        let mut c = Clip::none();
        c.add_plane([0.0, 0.0, 2.0], 6.0).unwrap(); // z <= 3
        c.add_plane([0.0, 0.0, -1.0], -1.0).unwrap(); // z >= 1
        let up = Ray::new([0.0, 0.0, -1.0], [0.0, 0.0, 1.0]).unwrap();
        assert_eq!(
            c.kept(&up),
            Some(Kept {
                t0: 2.0,
                t1: 4.0,
                entry: Some(1)
            })
        );
        let flat = Ray::new([0.0, 0.0, 5.0], [1.0, 0.0, 0.0]).unwrap();
        assert_eq!(c.kept(&flat), None);
        let inside = Ray::new([0.0, 0.0, 2.0], [1.0, 0.0, 0.0]).unwrap();
        assert_eq!(c.kept(&inside).unwrap().entry, None);
        assert!(c.add_plane([0.0; 3], 1.0).is_err());
        assert!(c.add_box([0.0; 3], [1.0, 0.0, 1.0]).is_err());
    }
}
