//! `render`'s surface look: colours and the Blinn-Phong weights of
//! [`lipvol::Shading`] (`colour = base (ambient + diffuse n.l) + specular (n.h)^shininess`).

use clap::Args;
use lipvol::Shading;

use crate::args;
use crate::error::CliError;

/// The defaults as the help prints them.
const D: Shading = Shading::DEFAULT;

#[derive(Args, Debug, Clone)]
pub struct ShadingArgs {
    /// Background colour: #rrggbb[aa], r,g,b[,a] (0-255) or a CSS name (black, white, ...).
    #[arg(long, value_parser = args::color, default_value = "black", help_heading = "Shading")]
    pub background: [u8; 4],
    /// Surface colour: #rrggbb, r,g,b (0-255) or a CSS name [default: 235,204,158].
    #[arg(long, value_parser = args::color, help_heading = "Shading")]
    pub color: Option<[u8; 4]>,
    /// Ambient weight (>= 0).
    #[arg(long, default_value_t = D.ambient, value_name = "W", allow_hyphen_values = true, help_heading = "Shading")]
    pub ambient: f64,
    /// Diffuse weight (>= 0).
    #[arg(long, default_value_t = D.diffuse, value_name = "W", allow_hyphen_values = true, help_heading = "Shading")]
    pub diffuse: f64,
    /// Specular weight (>= 0).
    #[arg(long, default_value_t = D.specular, value_name = "W", allow_hyphen_values = true, help_heading = "Shading")]
    pub specular: f64,
    /// Specular exponent (>= 0; larger is a smaller, sharper highlight).
    #[arg(long, default_value_t = D.shininess, value_name = "EXP", allow_hyphen_values = true, help_heading = "Shading")]
    pub shininess: f64,
}

impl ShadingArgs {
    /// The shading these options give, checked by the core.
    pub fn shading(&self) -> Result<Shading, CliError> {
        let mut s = Shading {
            background: self.background,
            ambient: self.ambient,
            diffuse: self.diffuse,
            specular: self.specular,
            shininess: self.shininess,
            ..Shading::default()
        };
        if let Some(c) = self.color {
            s.base = lipvol::color::unit_rgb(c);
        }
        // The core names the weight ("specular is -1: ..."); here it is an option.
        s.check().map_err(|e| CliError::input(format!("--{e}")))?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn help_colour_is_the_core_default() {
        // The help's surface colour is the core's base, in 0-255.
        assert_eq!(
            lipvol::color::rgb8(Shading::default().base),
            [235, 204, 158]
        );
    }
}
