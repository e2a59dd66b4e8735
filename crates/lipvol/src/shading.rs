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

impl Shading {
    /// The default look (what `Shading::default()` gives; a constant so that help texts
    /// can print it).
    pub const DEFAULT: Shading = Shading {
        // 235, 204, 158 in the 0-255 convention of `crate::color`, exactly.
        base: [235.0 / 255.0, 204.0 / 255.0, 158.0 / 255.0],
        ambient: 0.12,
        diffuse: 0.78,
        specular: 0.25,
        shininess: 32.0,
        background: [0, 0, 0, 255],
    };
}

impl Default for Shading {
    fn default() -> Self {
        Shading::DEFAULT
    }
}

impl Shading {
    /// Refuses weights that are not finite or negative and a base colour outside 0..1
    /// (the message names the parameter as every front-end spells it).
    pub fn check(&self) -> crate::Result<()> {
        for (name, v) in [
            ("ambient", self.ambient),
            ("diffuse", self.diffuse),
            ("specular", self.specular),
            ("shininess", self.shininess),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(crate::Error::Invalid(format!(
                    "{name} is {v}: it must be a finite number >= 0"
                )));
            }
        }
        if self.base.iter().any(|c| !(0.0..=1.0).contains(c)) {
            return Err(crate::Error::Invalid(format!(
                "the surface colour {:?} must have channels from 0 to 1",
                self.base
            )));
        }
        Ok(())
    }

    /// RGBA of a surface point with world gradient `grad`, seen along world `dir`.
    pub fn shade(&self, grad: [f64; 3], dir: [f64; 3]) -> [u8; 4] {
        let c = self.shade_linear(grad, dir, self.base);
        let mut out = [0u8; 4];
        for k in 0..3 {
            out[k] = quantize(c[k]);
        }
        out[3] = 255;
        out
    }

    /// The headlight colour before quantisation, for surface colour `base`.
    #[inline]
    pub fn shade_linear(&self, grad: [f64; 3], dir: [f64; 3], base: [f64; 3]) -> [f64; 3] {
        let v = [-dir[0], -dir[1], -dir[2]];
        let (diff, spec) = match normalize(grad) {
            Some(n) => {
                let c = dot(n, v).abs();
                (c, c.powf(self.shininess))
            }
            // A flat spot (zero gradient): light it as if facing the viewer.
            None => (1.0, 1.0),
        };
        std::array::from_fn(|k| {
            base[k] * (self.ambient + self.diffuse * diff) + self.specular * spec
        })
    }

    /// Blinn-Phong with a light in direction `l` (unit, towards the light), the normal
    /// turned towards the viewer:
    ///
    /// ```text
    /// colour = occlusion * (base * (ambient + diffuse * max(n.l, 0) * lit)) + specular * max(n.h, 0)^shininess * lit
    /// h = normalize(l + v)
    /// ```
    ///
    /// `lit` is the light's visibility (1 unshadowed, 0 in shadow, between through
    /// translucent surfaces), `occlusion` the unoccluded fraction of ambient occlusion.
    /// With the headlight (`l = v`), `lit = 1` and `occlusion = 1` this is
    /// [`Shading::shade_linear`] exactly.
    pub fn shade_lit(
        &self,
        grad: [f64; 3],
        dir: [f64; 3],
        base: [f64; 3],
        l: [f64; 3],
        lit: f64,
        occlusion: f64,
    ) -> [f64; 3] {
        let v = [-dir[0], -dir[1], -dir[2]];
        let (diff, spec) = match normalize(grad) {
            Some(g) => {
                let n = if dot(g, v) < 0.0 {
                    [-g[0], -g[1], -g[2]]
                } else {
                    g
                };
                let diff = dot(n, l).max(0.0);
                let spec = match normalize([l[0] + v[0], l[1] + v[1], l[2] + v[2]]) {
                    Some(h) if diff > 0.0 => dot(n, h).max(0.0).powf(self.shininess),
                    _ => 0.0,
                };
                (diff, spec)
            }
            None => (1.0, 1.0),
        };
        std::array::from_fn(|k| {
            occlusion * base[k] * (self.ambient + self.diffuse * diff * lit)
                + self.specular * spec * lit
        })
    }
}

/// A linear 0..1 channel as 0..255, rounded.
#[inline(always)]
pub fn quantize(c: f64) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}
