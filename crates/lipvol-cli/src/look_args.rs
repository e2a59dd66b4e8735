//! `render`'s integrator options: several surfaces, a light and its shadows, ambient
//! occlusion, samples per pixel (all turned into a [`lipvol::integrator::Look`]).

use clap::Args;
use lipvol::Shading;
use lipvol::integrator::{Light, Look, Occlusion};

use crate::args;
use crate::error::CliError;

#[derive(Args, Debug, Clone)]
pub struct LookArgs {
    /// A surface ISO[:COLOR[:OPACITY]] (repeatable; instead of --iso): colour as for
    /// --color (#rrggbb, r,g,b or r/g/b with 0-255 components, or a CSS name), opacity in
    /// (0, 1] (default 1). Several surfaces, or one with opacity below 1, are composited
    /// front to back.
    #[arg(long = "surface", value_parser = surface, allow_hyphen_values = true, help_heading = "Integrator")]
    pub surfaces: Vec<(f64, Option<[f64; 3]>, f64)>,
    /// Light: a direction X,Y,Z towards a light infinitely far away, or point:X,Y,Z for a
    /// light at that world position (default: a headlight at the eye).
    #[arg(long, value_parser = light, allow_hyphen_values = true, help_heading = "Integrator")]
    pub light: Option<Light>,
    /// Shadows from --light (shadow rays through the exact crossings query).
    #[arg(long, requires = "light", help_heading = "Integrator")]
    pub shadows: bool,
    /// Ambient occlusion: N[,RADIUS] hemisphere rays per sample, up to RADIUS cells
    /// (default 8).
    #[arg(long, value_parser = occlusion, help_heading = "Integrator")]
    pub ao: Option<Occlusion>,
    /// K: K x K samples per pixel (antialiasing).
    #[arg(long, default_value_t = 1, help_heading = "Integrator")]
    pub spp: u32,
}

impl LookArgs {
    /// The iso-values of --surface, if any.
    pub fn isos(&self) -> Vec<f64> {
        self.surfaces.iter().map(|s| s.0).collect()
    }

    pub fn look(&self, shading: Shading) -> Look {
        Look::styled(
            shading,
            &self.surfaces,
            self.light.unwrap_or(Light::Headlight),
            self.shadows,
            self.ao,
            self.spp,
        )
    }

    /// A core refusal of these options, named as the CLI spells them.
    pub fn refused(e: lipvol::Error) -> CliError {
        CliError::core(
            "--surface/--light/--shadows/--ao/--spp/--clip-plane/--clip-box/--caps/--color-by",
            e,
        )
    }
}

/// `ISO[:COLOR[:OPACITY]]`; the colour in the `--color` syntax (`:` separates the
/// fields), or with `/` between its components (the form this option took first).
fn surface(s: &str) -> Result<(f64, Option<[f64; 3]>, f64), String> {
    let mut parts = s.split(':');
    let iso = args::finite(parts.next().unwrap_or(""))?;
    let color = match parts.next() {
        None | Some("") => None,
        Some(c) => {
            let text = if c.contains('(') {
                c.to_string()
            } else {
                c.replace('/', ",")
            };
            Some(lipvol::color::unit_rgb(args::color(&text)?))
        }
    };
    let opacity = match parts.next() {
        None => 1.0,
        Some(o) => {
            let v = args::finite(o)?;
            if !(v > 0.0 && v <= 1.0) {
                return Err(format!("opacity {v} must be in (0, 1]"));
            }
            v
        }
    };
    if parts.next().is_some() {
        return Err(format!("'{s}': expected ISO[:COLOR[:OPACITY]]"));
    }
    Ok((iso, color, opacity))
}

fn light(s: &str) -> Result<Light, String> {
    match s.strip_prefix("point:") {
        Some(p) => Ok(Light::Point(args::triple(p)?)),
        None => Ok(Light::Directional(args::triple(s)?)),
    }
}

fn occlusion(s: &str) -> Result<Occlusion, String> {
    let (n, r) = s.split_once(',').unwrap_or((s, "8"));
    let rays = n
        .trim()
        .parse::<u32>()
        .map_err(|_| format!("'{n}' is not a whole number of rays"))?;
    let radius = args::finite(r)?;
    Ok(Occlusion { rays, radius })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_looks() {
        assert_eq!(surface("40").unwrap(), (40.0, None, 1.0));
        let (iso, c, a) = surface("-2.5:#ff0000:0.5").unwrap();
        assert_eq!((iso, c, a), (-2.5, Some([1.0, 0.0, 0.0]), 0.5));
        assert_eq!(surface("1:0/255/0").unwrap().1, Some([0.0, 1.0, 0.0]));
        assert!(surface("1::0").is_err());
        assert!(surface("1:red:2").is_err());
        assert_eq!(surface("1:red").unwrap().1, Some([1.0, 0.0, 0.0]));
        assert_eq!(surface("1:0,0,255:0.5").unwrap().1, Some([0.0, 0.0, 1.0]));
        assert!(surface("1:reddish").is_err());
        assert!(surface("x").is_err());
        assert_eq!(light("1,0,2").unwrap(), Light::Directional([1.0, 0.0, 2.0]));
        assert_eq!(light("point:1,2,3").unwrap(), Light::Point([1.0, 2.0, 3.0]));
        assert!(light("point:1,2").is_err());
        assert_eq!(
            occlusion("16").unwrap(),
            Occlusion {
                rays: 16,
                radius: 8.0
            }
        );
        assert_eq!(
            occlusion("4,2.5").unwrap(),
            Occlusion {
                rays: 4,
                radius: 2.5
            }
        );
        assert!(occlusion("a").is_err());
    }
}
