//! Blinn-Phong shading with a headlight.
//!
//! The light sits at the eye, so the light direction `l` and the view direction `v` are
//! both `-dir` and the half vector is `h = v`. With the unit normal `n` turned towards the
//! viewer (iso-surfaces have no inside colour),
//!
//! ```text
//! colour = base * (ambient + diffuse * (n.l)) + specular * (n.h)^shininess
//! ```
//!
//! The normal is the shading gradient of [`crate::field::Field::smooth_gradient`]
//! (central differences at the cell corners, trilinearly interpolated).

use crate::camera::{dot, normalize};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shading {
    /// Surface colour, linear 0..1 per channel.
    pub base: [f64; 3],
    pub ambient: f64,
    pub diffuse: f64,
    pub specular: f64,
    pub shininess: f64,
    /// Background RGBA (0..255).
    pub background: [u8; 4],
}

impl Default for Shading {
    fn default() -> Self {
        Shading {
            base: [0.92, 0.80, 0.62],
            ambient: 0.12,
            diffuse: 0.78,
            specular: 0.25,
            shininess: 32.0,
            background: [0, 0, 0, 255],
        }
    }
}

impl Shading {
    /// RGBA of a surface point with world gradient `grad`, seen along world `dir`.
    pub fn shade(&self, grad: [f64; 3], dir: [f64; 3]) -> [u8; 4] {
        let v = [-dir[0], -dir[1], -dir[2]];
        let (diff, spec) = match normalize(grad) {
            Some(n) => {
                let c = dot(n, v).abs();
                (c, c.powf(self.shininess))
            }
            // A flat spot (zero gradient): light it as if facing the viewer.
            None => (1.0, 1.0),
        };
        let mut out = [0u8; 4];
        for k in 0..3 {
            let c = self.base[k] * (self.ambient + self.diffuse * diff) + self.specular * spec;
            out[k] = (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
        }
        out[3] = 255;
        out
    }
}
