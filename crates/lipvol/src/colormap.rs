//! Named colormaps: a value in `[lo, hi]` to a colour, through the `colorous` crate's
//! tables (d3-scale-chromatic: viridis, magma, cividis, turbo; grey is its "greys" run
//! from black to white).
//!
//! `x = (v - lo) / (hi - lo)`, clamped to `[0, 1]` (a value outside the range takes the end
//! colour; a NaN the low end); an empty range (`lo == hi`) maps everything to the middle.

use crate::error::{Error, Result};

/// A colormap by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colormap {
    Viridis,
    Magma,
    Cividis,
    Turbo,
    Grey,
}

impl Colormap {
    pub const ALL: [Colormap; 5] = [
        Colormap::Viridis,
        Colormap::Magma,
        Colormap::Cividis,
        Colormap::Turbo,
        Colormap::Grey,
    ];
    pub const DEFAULT: Colormap = Colormap::Viridis;

    pub fn name(self) -> &'static str {
        match self {
            Colormap::Viridis => "viridis",
            Colormap::Magma => "magma",
            Colormap::Cividis => "cividis",
            Colormap::Turbo => "turbo",
            Colormap::Grey => "grey",
        }
    }

    /// The map named `name` (case-insensitive; `gray` is `grey`).
    pub fn parse(name: &str) -> Result<Colormap> {
        let lower = name.trim().to_ascii_lowercase();
        let lower = if lower == "gray" {
            "grey".into()
        } else {
            lower
        };
        Colormap::ALL
            .into_iter()
            .find(|m| m.name() == lower)
            .ok_or_else(|| {
                let names: Vec<&str> = Colormap::ALL.iter().map(|m| m.name()).collect();
                Error::Invalid(format!(
                    "unknown colormap '{name}': use one of {}",
                    names.join(", ")
                ))
            })
    }

    /// The colour at `x` in `[0, 1]` (clamped), linear 0..1 per channel of the 8-bit table.
    pub fn at(self, x: f64) -> [f64; 3] {
        let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
        let c = match self {
            Colormap::Viridis => colorous::VIRIDIS.eval_continuous(x),
            Colormap::Magma => colorous::MAGMA.eval_continuous(x),
            Colormap::Cividis => colorous::CIVIDIS.eval_continuous(x),
            Colormap::Turbo => colorous::TURBO.eval_continuous(x),
            Colormap::Grey => colorous::GREYS.eval_continuous(1.0 - x),
        };
        [c.r, c.g, c.b].map(|v| v as f64 / 255.0)
    }

    /// The colour of value `v` over the range `[lo, hi]`.
    pub fn of(self, v: f64, (lo, hi): (f64, f64)) -> [f64; 3] {
        let x = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
        self.at(x)
    }
}

impl std::fmt::Display for Colormap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Colormap {
    type Err = Error;
    fn from_str(s: &str) -> Result<Colormap> {
        Colormap::parse(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_names() {
        // Published end points of viridis (#440154, #fde725) and the grey ramp.
        let to8 = |c: [f64; 3]| c.map(|v| (v * 255.0).round() as u8);
        assert_eq!(to8(Colormap::Viridis.at(0.0)), [0x44, 0x01, 0x54]);
        assert_eq!(to8(Colormap::Viridis.at(1.0)), [0xfd, 0xe7, 0x25]);
        assert_eq!(to8(Colormap::Grey.at(0.0)), [0, 0, 0]);
        assert_eq!(to8(Colormap::Grey.at(1.0)), [255, 255, 255]);
        assert_eq!(
            Colormap::Viridis.of(5.0, (0.0, 10.0)),
            Colormap::Viridis.at(0.5)
        );
        assert_eq!(
            Colormap::Viridis.of(50.0, (0.0, 10.0)),
            Colormap::Viridis.at(1.0)
        );
        for m in Colormap::ALL {
            assert_eq!(Colormap::parse(m.name()).unwrap(), m);
        }
        assert_eq!(Colormap::parse("Gray").unwrap(), Colormap::Grey);
        assert!(
            Colormap::parse("jet")
                .unwrap_err()
                .to_string()
                .contains("viridis")
        );
    }
}
