//! `render`'s clip and colour options: `--clip-plane`, `--clip-box`, `--caps`,
//! `--color-by`, `--colormap`, `--color-range`, `--colorbar`, added to the
//! [`lipvol::integrator::Look`] that [`crate::look_args`] builds.

use std::path::PathBuf;
use std::sync::Arc;

use clap::Args;
use lipvol::AnyVolume;
use lipvol::colormap::Colormap;
use lipvol::integrator::{Look, Solid};
use lipvol::look_options::{BarScale, ClipColorOptions, Which};
use lipvol::surface_color::ColorSource;

use crate::args;
use crate::error::CliError;

#[derive(Args, Debug, Clone)]
pub struct ClipColorArgs {
    /// Clip plane NX,NY,NZ,D: keeps the world points x with n.x <= D (repeatable; every
    /// ray, shadow and occlusion rays too, is cut to the kept part).
    #[arg(long = "clip-plane", value_parser = plane, allow_hyphen_values = true, value_name = "NX,NY,NZ,D", help_heading = "Clip and colour")]
    pub clip_planes: Vec<([f64; 3], f64)>,
    /// Clip box X0,Y0,Z0,X1,Y1,Z1 in world coordinates: keeps the inside.
    #[arg(long = "clip-box", value_parser = clip_box, allow_hyphen_values = true, value_name = "X0,Y0,Z0,X1,Y1,Z1", help_heading = "Clip and colour")]
    pub clip_box: Option<([f64; 3], [f64; 3])>,
    /// Draw the cut faces where the clip planes pass inside the surface, coloured by the
    /// field through --colormap. SIDE is the solid side of the iso-value: above (densities,
    /// the default) or below (distances).
    #[arg(long, num_args = 0..=1, default_missing_value = "above", value_parser = ["above", "below"], value_name = "SIDE", help_heading = "Clip and colour")]
    pub caps: Option<String>,
    /// Colour the surfaces by a colormap of: value (the field), gradient (its magnitude),
    /// or FILE, a second volume on the same grid, sampled trilinearly at the hit.
    #[arg(
        long = "color-by",
        value_name = "FILE|value|gradient",
        help_heading = "Clip and colour"
    )]
    pub color_by: Option<String>,
    /// Colormap for --color-by, --caps and --colorbar: viridis, magma, cividis, turbo, grey.
    #[arg(long, default_value_t = Colormap::DEFAULT, value_parser = colormap, help_heading = "Clip and colour")]
    pub colormap: Colormap,
    /// Range LO,HI the colormap spans (default: the coloured quantity's range over the
    /// samples).
    #[arg(long = "color-range", value_parser = range, allow_hyphen_values = true, value_name = "LO,HI", help_heading = "Clip and colour")]
    pub color_range: Option<(f64, f64)>,
    /// Draw a colour bar (the colormap and its range, labelled) at the image's right edge.
    #[arg(long, help_heading = "Clip and colour")]
    pub colorbar: bool,
}

/// What the colour bar shows, once the look is built.
pub struct Bar {
    pub scale: BarScale,
    pub what: String,
}

impl ClipColorArgs {
    /// Adds the clip, caps and colour to `look` for `volume`; the bar to draw, if asked.
    pub fn apply(&self, look: &mut Look, volume: &AnyVolume) -> Result<Option<Bar>, CliError> {
        let (color_by, what) = match self.color_by.as_deref() {
            None => (None, "value".to_string()),
            Some("value") => (Some(ColorSource::Value), "value".into()),
            Some("gradient") => (Some(ColorSource::Gradient), "gradient".into()),
            Some(file) => (
                Some(ColorSource::Volume(Arc::new(read_color_volume(file)?))),
                file.to_string(),
            ),
        };
        let options = ClipColorOptions {
            planes: self.clip_planes.clone(),
            clip_box: self.clip_box,
            caps: self.caps.as_deref().map(|side| {
                if side == "below" {
                    Solid::Below
                } else {
                    Solid::Above
                }
            }),
            color_by,
            colormap: Some(self.colormap),
            range: self.color_range,
        };
        let scale = options.apply(look, volume).map_err(|(which, e)| {
            let flag = match which {
                Which::ClipPlane(i) => format!("--clip-plane #{}", i + 1),
                Which::ClipBox => "--clip-box".into(),
                Which::Caps => "--caps (needs --clip-plane or --clip-box)".into(),
                Which::ColorBy => format!("--color-by {}", self.color_by.as_deref().unwrap_or("")),
                Which::ColorRange => "--color-range".into(),
            };
            CliError::core(&flag, e)
        })?;
        if !self.colorbar {
            return Ok(None);
        }
        match scale {
            Some(scale) => Ok(Some(Bar { scale, what })),
            None => Err(CliError::input(
                "--colorbar shows the colormap of --color-by or --caps: give one",
            )),
        }
    }
}

/// The second volume of `--color-by FILE` (its own format and placement; NaN refused).
fn read_color_volume(file: &str) -> Result<AnyVolume, CliError> {
    let path = PathBuf::from(file);
    let read = lipvol_io::read_volume(&path, &lipvol_io::ReadOptions::default())?;
    if let Some((count, first)) = read.volume.non_finite() {
        return Err(CliError::core(
            &format!("--color-by {file}"),
            lipvol::Error::NonFinite { count, first },
        ));
    }
    Ok(read.volume)
}

fn numbers<const N: usize>(s: &str, like: &str) -> Result<[f64; N], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != N {
        return Err(format!(
            "expected {N} comma-separated numbers like {like}, got '{s}'"
        ));
    }
    let mut out = [0.0; N];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = args::finite(p)?;
    }
    Ok(out)
}

pub fn plane(s: &str) -> Result<([f64; 3], f64), String> {
    let [x, y, z, d] = numbers::<4>(s, "0,0,1,10")?;
    Ok(([x, y, z], d))
}

pub fn clip_box(s: &str) -> Result<([f64; 3], [f64; 3]), String> {
    let [x0, y0, z0, x1, y1, z1] = numbers::<6>(s, "0,0,0,10,10,5")?;
    Ok(([x0, y0, z0], [x1, y1, z1]))
}

fn range(s: &str) -> Result<(f64, f64), String> {
    let [lo, hi] = numbers::<2>(s, "0,255")?;
    Ok((lo, hi))
}

fn colormap(s: &str) -> Result<Colormap, String> {
    Colormap::parse(s).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_clip_and_colour() {
        assert_eq!(plane("0,0,-1,-2.5").unwrap(), ([0.0, 0.0, -1.0], -2.5));
        assert!(plane("0,0,1").is_err());
        assert!(plane("0,0,1,x").is_err());
        assert_eq!(
            clip_box("0,1,2,3,4,5").unwrap(),
            ([0.0, 1.0, 2.0], [3.0, 4.0, 5.0])
        );
        assert_eq!(range("-1,2").unwrap(), (-1.0, 2.0));
        assert_eq!(colormap("magma").unwrap(), Colormap::Magma);
        assert!(colormap("jet").is_err());
    }
}
