//! Small value parsers shared by the subcommands (`x,y,z` triples, `WxH` sizes, colours).

/// Parses `a,b,c` into three finite numbers.
pub fn triple(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!(
            "expected three comma-separated numbers like 1,1,1.4, got '{s}'"
        ));
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p
            .parse::<f64>()
            .map_err(|_| format!("'{p}' is not a number"))?;
        if !o.is_finite() {
            return Err(format!("'{p}' is not a finite number"));
        }
    }
    Ok(out)
}

/// Parses `a,b,c` into three positive integers (raw volume sizes).
pub fn dims(s: &str) -> Result<[usize; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!(
            "expected three comma-separated sizes like 256,256,128, got '{s}'"
        ));
    }
    let mut out = [0usize; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p
            .parse::<usize>()
            .map_err(|_| format!("'{p}' is not a whole number"))?;
    }
    Ok(out)
}

/// Parses `WxH` (or a single `N` for a square).
pub fn image_size(s: &str) -> Result<(usize, usize), String> {
    let parse = |p: &str| {
        p.trim()
            .parse::<usize>()
            .map_err(|_| format!("'{p}' is not a whole number of pixels"))
    };
    match s.split_once(['x', 'X']) {
        Some((w, h)) => Ok((parse(w)?, parse(h)?)),
        None => {
            let n = parse(s)?;
            Ok((n, n))
        }
    }
}

/// Parses a colour in the one convention of [`lipvol::color`]: `#rrggbb[aa]`, `r,g,b[,a]`
/// with 0-255 components, or a CSS name.
pub fn color(s: &str) -> Result<[u8; 4], String> {
    lipvol::color::parse(s)
}

/// Parses a finite number (for `--iso` and friends).
pub fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("'{s}' is not a finite number"))
    }
}

/// Parses a memory size (`--max-memory`): see [`lipvol::budget::parse_memory_size`].
pub fn byte_size(s: &str) -> Result<u64, String> {
    lipvol::budget::parse_memory_size(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_values() {
        assert_eq!(triple("1, 2,3.5").unwrap(), [1.0, 2.0, 3.5]);
        assert!(triple("1,2").is_err());
        assert!(triple("1,nan,2").is_err());
        assert_eq!(image_size("640x480").unwrap(), (640, 480));
        assert_eq!(image_size("64").unwrap(), (64, 64));
        assert!(image_size("axb").is_err());
        assert!(finite("inf").is_err());
        assert_eq!(dims("3,4,5").unwrap(), [3, 4, 5]);
    }
}
