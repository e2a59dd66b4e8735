//! Colours as every front-end spells them (CLI `--color`, `--background`, `--surface
//! ISO:COLOR:OPACITY`; Python `color=`, `background=`, `Shading(color=...)`).
//!
//! One convention: a colour is 8-bit sRGB components 0-255 (plus alpha, 255 when not
//! given), written as
//! - `#rrggbb`, `#rrggbbaa`, `#rgb`, `#rgba` (hexadecimal);
//! - `r,g,b` or `r,g,b,a` with integers 0-255;
//! - a CSS Color Level 4 name (`red`, `white`, `cornflowerblue`; any case) or
//!   `transparent`;
//! - a CSS function (`rgb(255 128 0)`, `hsl(30 100% 50%)`, ...).
//!
//! The CSS names and functions come from `csscolorparser` (a maintained parser of CSS
//! Color Level 4, with the W3C's table of names). A bare hexadecimal string without `#`
//! (which that parser would take) is refused: `add` or `bed` should not silently be a
//! colour.
//!
//! The shading works in 0..1 per channel: [`unit_rgb`] is `c / 255`, and the
//! quantisation back is [`crate::shading::quantize`] (`round(255 c)`), so a colour goes
//! through the renderer unchanged.

/// What a colour may be written as, for messages.
pub const FORMS: &str =
    "#rrggbb, #rrggbbaa, r,g,b[,a] with integers 0-255, or a CSS colour name (red, white, ...)";

/// Parses a colour in any of the module's forms into RGBA 0-255.
pub fn parse(s: &str) -> Result<[u8; 4], String> {
    let t = s.trim();
    let bad = || format!("'{s}' is not a colour: use {FORMS}");
    if t.contains(',') && !t.contains('(') {
        let parts: Vec<&str> = t.split(',').map(str::trim).collect();
        if !(parts.len() == 3 || parts.len() == 4) {
            return Err(bad());
        }
        let mut out = [255u8; 4];
        for (o, p) in out.iter_mut().zip(&parts) {
            *o = p.parse::<u8>().map_err(|_| {
                format!(
                    "'{s}' is not a colour: '{p}' is not an integer from 0 to 255 (use {FORMS})"
                )
            })?;
        }
        return Ok(out);
    }
    if t.starts_with('#') || t.contains('(') {
        return csscolorparser::parse(t)
            .map(|c| c.to_rgba8())
            .map_err(|_| bad());
    }
    if !t.is_empty() && t.bytes().all(|b| b.is_ascii_alphabetic()) {
        if t.eq_ignore_ascii_case("transparent") {
            return Ok([0, 0, 0, 0]);
        }
        if let Some(rgb) = named(t) {
            return Ok([rgb[0], rgb[1], rgb[2], 255]);
        }
        return Err(format!(
            "'{s}' is not a CSS colour name (such as red, white, steelblue): use {FORMS}"
        ));
    }
    Err(bad())
}

/// The CSS Color Level 4 colour of `name` (any case). A scan of the 148 names: colours
/// are parsed once per option, and the table's own key type is not re-exported.
pub fn named(name: &str) -> Option<[u8; 3]> {
    csscolorparser::NAMED_COLORS
        .entries()
        .find(|(k, _)| k.as_str().eq_ignore_ascii_case(name))
        .map(|(_, v)| *v)
}

/// The colour's RGB as the shading's 0..1 channels (`c / 255`).
pub fn unit_rgb(c: [u8; 4]) -> [f64; 3] {
    [0, 1, 2].map(|k| c[k] as f64 / 255.0)
}

/// 0..1 channels as 0-255 (rounded, clamped): the inverse of [`unit_rgb`].
pub fn rgb8(c: [f64; 3]) -> [u8; 3] {
    c.map(crate::shading::quantize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_form() {
        assert_eq!(parse("#ff8000"), Ok([255, 128, 0, 255]));
        assert_eq!(parse("#FF800010"), Ok([255, 128, 0, 16]));
        assert_eq!(parse("#f80"), Ok([255, 136, 0, 255]));
        assert_eq!(parse("#f808"), Ok([255, 136, 0, 136]));
        assert_eq!(parse(" 1, 2,3 "), Ok([1, 2, 3, 255]));
        assert_eq!(parse("1,2,3,4"), Ok([1, 2, 3, 4]));
        assert_eq!(parse("red"), Ok([255, 0, 0, 255]));
        assert_eq!(parse("White"), Ok([255, 255, 255, 255]));
        assert_eq!(parse("rebeccapurple"), Ok([102, 51, 153, 255]));
        assert_eq!(parse("transparent"), Ok([0, 0, 0, 0]));
        assert_eq!(parse("rgb(255 128 0)"), Ok([255, 128, 0, 255]));
        for bad in [
            "",
            "#ff80f",
            "256,0,0",
            "1,2",
            "1,2,3,4,5",
            "ff0000",
            "bed",
            "redd",
            "#ééé",
            "1.5,0,0",
        ] {
            let e = parse(bad).unwrap_err();
            assert!(e.contains("colour") && e.contains("0-255"), "{bad}: {e}");
        }
        assert!(parse("redd").unwrap_err().contains("not a CSS colour name"));
        assert!(
            parse("256,0,0")
                .unwrap_err()
                .contains("'256' is not an integer")
        );
    }

    #[test]
    fn unit_channels_round_trip() {
        for v in 0..=255u8 {
            assert_eq!(rgb8(unit_rgb([v, v, v, 255])), [v, v, v]);
        }
    }
}
