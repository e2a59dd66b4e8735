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

    /// RGBA of a surface point with world gradient `grad`, seen along world `dir`: the
    /// quantised [`Shading::shade_linear`], bit for bit.
    #[inline]
    pub fn shade(&self, grad: [f64; 3], dir: [f64; 3]) -> [u8; 4] {
        let v = [-dir[0], -dir[1], -dir[2]];
        match normalize(grad) {
            Some(n) => self.shade_facing(dot(n, v).abs()),
            None => rgba(self.channels(self.base, 1.0, 1.0)),
        }
    }

    /// [`Shading::shade`] at `|n.v| = c`, without `powf` where the bytes do not depend on
    /// it. For an integer shininess `n` (1 to 1024), `p = c^n` by repeated squaring is
    /// within `(n - 1) u (1 + 1e-13)` of `c^n` relatively (`u = 2^-53`: each of the
    /// product's multiplications adds one rounding, and the relative errors of the
    /// factors add), and `powf` within one ulp (`2 u`), so `powf(c, n)` lies in
    /// `[lo, hi] = p (1 -+ 4 (n + 2) u) -+ 1e-300` (the absolute term for results in
    /// the subnormal range). Each channel `base (ambient + diffuse c) + specular spec`,
    /// then [`quantize`], is a chain of rounded additions and of multiplications by
    /// factors `>= 0` (`specular >= 0`), each non-decreasing in `spec`: so the bytes at
    /// `spec = powf(c, n)` lie between those at `lo` and at `hi`, and where those agree
    /// they are the bytes of `powf` itself. Elsewhere (a channel within about `1e-13`
    /// of a rounding edge, or any other shininess) `powf` decides.
    #[inline]
    pub(crate) fn shade_facing(&self, c: f64) -> [u8; 4] {
        let n = self.shininess;
        if c.is_finite() && self.specular >= 0.0 && n.fract() == 0.0 && (1.0..=1024.0).contains(&n)
        {
            let p = int_power(c, n as u32);
            let m = 4.0 * (n + 2.0) * f64::EPSILON * 0.5;
            let lo = (p * (1.0 - m) - 1e-300).max(0.0);
            let hi = p * (1.0 + m) + 1e-300;
            let low = rgba(self.channels(self.base, c, lo));
            if low == rgba(self.channels(self.base, c, hi)) {
                return low;
            }
        }
        rgba(self.channels(self.base, c, c.powf(n)))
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
        self.channels(base, diff, spec)
    }

    /// `base * (ambient + diffuse * diff) + specular * spec` per channel.
    #[inline(always)]
    fn channels(&self, base: [f64; 3], diff: f64, spec: f64) -> [f64; 3] {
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

/// Opaque RGBA of linear channels.
#[inline(always)]
fn rgba(c: [f64; 3]) -> [u8; 4] {
    [quantize(c[0]), quantize(c[1]), quantize(c[2]), 255]
}

/// `c^n` by repeated squaring (`n >= 1`).
#[inline(always)]
fn int_power(c: f64, mut n: u32) -> f64 {
    let mut sq = c;
    let mut acc = 1.0;
    loop {
        if n & 1 == 1 {
            acc *= sq;
        }
        n >>= 1;
        if n == 0 {
            return acc;
        }
        sq *= sq;
    }
}

/// A linear 0..1 channel as 0..255, rounded.
#[inline(always)]
pub fn quantize(c: f64) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// What `shade` computed before its `powf`-free path: the quantised `shade_linear`.
    fn reference(s: &Shading, grad: [f64; 3], dir: [f64; 3]) -> [u8; 4] {
        rgba(s.shade_linear(grad, dir, s.base))
    }

    /// The bytes at the cosine `c` through `powf`.
    fn reference_facing(s: &Shading, c: f64) -> [u8; 4] {
        rgba(s.channels(s.base, c, c.powf(s.shininess)))
    }

    /// Every cosine within `k` ulps of a place where a byte of the default look changes:
    /// where the `powf`-free bytes could differ from `powf`'s, if anywhere.
    fn edges(s: &Shading, k: u64) -> Vec<f64> {
        let mut out = Vec::new();
        let steps = 20_000;
        let mut prev = reference_facing(s, 0.0);
        for i in 1..=steps {
            let hi0 = i as f64 / steps as f64;
            let now = reference_facing(s, hi0);
            if now != prev {
                // Bisect to the first cosine with the new bytes.
                let (mut lo, mut hi) = ((i - 1) as f64 / steps as f64, hi0);
                while lo.next_up() < hi {
                    let mid = 0.5 * (lo + hi);
                    let mid = if mid <= lo || mid >= hi {
                        lo.next_up()
                    } else {
                        mid
                    };
                    if reference_facing(s, mid) == prev {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                let b = hi.to_bits();
                out.extend((b - k..=b + k).map(f64::from_bits));
            }
            prev = now;
        }
        out
    }

    #[test]
    fn facing_bytes_are_powf_bytes_at_every_edge() {
        for shininess in [32.0, 1.0, 7.0, 100.0] {
            let s = Shading {
                shininess,
                ..Shading::DEFAULT
            };
            let cs = edges(&s, 40);
            assert!(cs.len() > 1000, "{} cosines", cs.len());
            for c in cs {
                assert_eq!(
                    s.shade_facing(c),
                    reference_facing(&s, c),
                    "shininess {shininess}, c = {c:e}"
                );
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]
        /// `shade` is the quantised `shade_linear`, bit for bit, for any gradient and
        /// direction (zero gradients included) and integer or other shininess.
        #[test]
        fn shade_is_the_quantised_linear_colour(
            g in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
            g_scale in prop_oneof![Just(0.0), Just(1e-200), Just(1.0), Just(1e6)],
            d in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
            shininess in prop_oneof![Just(32.0), Just(1.0), Just(5.0), Just(1024.0), Just(2000.0), Just(0.0), 0.0f64..200.0],
            specular in prop_oneof![Just(0.25), Just(0.0), Just(1.0), 0.0f64..2.0],
        ) {
            let len = (d.0 * d.0 + d.1 * d.1 + d.2 * d.2).sqrt();
            prop_assume!(len > 1e-3);
            let dir = [d.0 / len, d.1 / len, d.2 / len];
            let grad = [g.0 * g_scale, g.1 * g_scale, g.2 * g_scale];
            let s = Shading { shininess, specular, ..Shading::DEFAULT };
            prop_assert_eq!(s.shade(grad, dir), reference(&s, grad, dir));
        }
    }
}
