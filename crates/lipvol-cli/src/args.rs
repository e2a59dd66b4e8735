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

/// Parses a memory size: a whole number of bytes, or a number with a binary unit
/// (`K`, `M`, `G`, `T`, with or without `iB`/`B`: `512M` is 512 MiB, `1.5G` 1.5 GiB).
pub fn byte_size(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let digits = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(digits);
    let shift = match unit.trim().to_ascii_uppercase().as_str() {
        "" | "B" => 0,
        "K" | "KB" | "KIB" => 10,
        "M" | "MB" | "MIB" => 20,
        "G" | "GB" | "GIB" => 30,
        "T" | "TB" | "TIB" => 40,
        _ => {
            return Err(format!(
                "'{s}' is not a memory size (use bytes, or a number with K, M, G or T: 512M, 4G)"
            ));
        }
    };
    let n: f64 = number
        .parse()
        .map_err(|_| format!("'{s}' is not a memory size (use e.g. 512M or 4G)"))?;
    let bytes = n * (1u64 << shift) as f64;
    if !(bytes >= 1.0 && bytes < 2f64.powi(63)) {
        return Err(format!(
            "'{s}' is not a usable memory size (at least 1 byte)"
        ));
    }
    Ok(bytes as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_memory_sizes() {
        assert_eq!(byte_size("4096"), Ok(4096));
        assert_eq!(byte_size("512M"), Ok(512 << 20));
        assert_eq!(byte_size("512MiB"), Ok(512 << 20));
        assert_eq!(byte_size("1.5g"), Ok(3 << 29));
        assert_eq!(byte_size(" 2 GB "), Ok(2 << 30));
        for bad in ["", "M", "-1G", "0", "0.1", "4Q", "1e3", "12 apples"] {
            assert!(byte_size(bad).is_err(), "{bad}");
        }
    }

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
