//! Detached data file names: one file, `LIST`, or the format-string form.

/// The data file names of a `data file` field, and its subdimension if given.
pub(super) fn data_file_names(
    value: &str,
    list: &[String],
) -> Result<(Vec<String>, Option<usize>), String> {
    let parts: Vec<&str> = value.split_whitespace().collect();
    let parse_subdim = |s: &str| {
        s.parse::<usize>()
            .map_err(|_| format!("data file: subdimension '{s}' is not a whole number"))
    };
    if parts.first() == Some(&"LIST") {
        let subdim = match parts.get(1) {
            Some(s) => Some(parse_subdim(s)?),
            None => None,
        };
        let names: Vec<String> = list.iter().filter(|n| !n.is_empty()).cloned().collect();
        if names.is_empty() {
            return Err("data file: LIST is followed by no file names".into());
        }
        return Ok((names, subdim));
    }
    if (4..=5).contains(&parts.len()) && parts[0].contains('%') {
        let nums: Vec<Option<i64>> = parts[1..4].iter().map(|s| s.parse().ok()).collect();
        if let [Some(min), Some(max), Some(step)] = nums[..] {
            let subdim = match parts.get(4) {
                Some(s) => Some(parse_subdim(s)?),
                None => None,
            };
            if step == 0 || (step > 0 && min > max) || (step < 0 && min < max) {
                return Err(format!(
                    "data file: the range {min} to {max} in steps of {step} is empty or endless"
                ));
            }
            let count = (max as i128 - min as i128) / step as i128 + 1;
            if count > 1_000_000 {
                return Err(format!(
                    "data file: {count} files is more than any real volume"
                ));
            }
            let mut names = Vec::with_capacity(count as usize);
            let mut i = min as i128;
            for _ in 0..count {
                names.push(printf_int(parts[0], i)?);
                i += step as i128;
            }
            return Ok((names, subdim));
        }
    }
    Ok((vec![value.trim().to_string()], None))
}

/// Formats one integer into a printf pattern with a single `%d`/`%i`/`%u` conversion
/// (flags `0` and `-`, a width); `%%` is a percent sign.
pub(super) fn printf_int(pattern: &str, value: i128) -> Result<String, String> {
    let mut out = String::new();
    let mut chars = pattern.chars().peekable();
    let mut used = false;
    while let Some(c) = chars.next() {
        if c != '%' {
            out.push(c);
            continue;
        }
        if chars.peek() == Some(&'%') {
            chars.next();
            out.push('%');
            continue;
        }
        let (mut zero, mut left) = (false, false);
        while let Some(&f) = chars.peek() {
            match f {
                '0' => zero = true,
                '-' => left = true,
                '+' | ' ' => {}
                _ => break,
            }
            chars.next();
        }
        let mut width = 0usize;
        while let Some(d) = chars.peek().and_then(|c| c.to_digit(10)) {
            width = (width * 10 + d as usize).min(64);
            chars.next();
        }
        match chars.next() {
            Some('d' | 'i' | 'u') if !used => used = true,
            _ => {
                return Err(format!(
                    "data file: '{pattern}' is not a pattern with one %d"
                ));
            }
        }
        let digits = value.unsigned_abs().to_string();
        let sign = if value < 0 { "-" } else { "" };
        let len = sign.len() + digits.len();
        let pad = width.saturating_sub(len);
        if left {
            out.push_str(sign);
            out.push_str(&digits);
            out.push_str(&" ".repeat(pad));
        } else if zero {
            out.push_str(sign);
            out.push_str(&"0".repeat(pad));
            out.push_str(&digits);
        } else {
            out.push_str(&" ".repeat(pad));
            out.push_str(sign);
            out.push_str(&digits);
        }
    }
    if !used {
        return Err(format!("data file: '{pattern}' has no %d"));
    }
    Ok(out)
}
