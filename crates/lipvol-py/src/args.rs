//! Argument parsing shared by the classes: triples, image sizes, colours, methods. Every
//! refusal is a `TypeError` (wrong kind of object) or a `ValueError` (wrong value) whose
//! message names the argument.

use lipvol::Method;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyByteArray, PyBytes, PyString};

/// A Python number as f64 (`int`, `float`, NumPy scalars; not `bool`, not strings).
pub fn number(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a number, got {}",
            type_name(obj)
        )));
    }
    obj.extract::<f64>().map_err(|_| {
        PyTypeError::new_err(format!("{name} must be a number, got {}", type_name(obj)))
    })
}

/// One number or a sequence of numbers (a list of iso-values), as a vector.
pub fn numbers(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    if let Ok(v) = number(obj, name) {
        return Ok(vec![v]);
    }
    // Text and bytes iterate, but are not a list of iso-values.
    if obj.is_instance_of::<PyString>()
        || obj.is_instance_of::<PyBytes>()
        || obj.is_instance_of::<PyByteArray>()
    {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a number or a sequence of numbers, got {}",
            type_name(obj)
        )));
    }
    let items = obj.try_iter().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name} must be a number or a sequence of numbers, got {}",
            type_name(obj)
        ))
    })?;
    items
        .enumerate()
        .map(|(i, item)| number(&item?, &format!("{name}[{i}]")))
        .collect()
}

/// A finite number.
pub fn finite(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let v = number(obj, name)?;
    if !v.is_finite() {
        return Err(PyValueError::new_err(format!(
            "{name} is {v}: it must be a finite number"
        )));
    }
    Ok(v)
}

/// Three numbers `(a, b, c)` from any sequence (tuple, list, NumPy array); with
/// `scalar_ok`, a single number `v` means `(v, v, v)`. Finiteness is left to the core,
/// whose messages name the axis.
pub fn triple(
    obj: &Bound<'_, PyAny>,
    name: &str,
    what: &str,
    scalar_ok: bool,
) -> PyResult<[f64; 3]> {
    let bad = || {
        PyValueError::new_err(format!(
            "{name} must be three numbers {what}{}, got {}",
            if scalar_ok {
                " (or one number for all three)"
            } else {
                ""
            },
            repr(obj)
        ))
    };
    let plain_number = !obj.is_instance_of::<PyString>() && !obj.is_instance_of::<PyBool>();
    match obj.extract::<f64>() {
        Ok(v) if scalar_ok && plain_number => return Ok([v, v, v]),
        _ => {}
    }
    if obj.is_instance_of::<PyString>() {
        return Err(bad());
    }
    let items: Vec<Bound<'_, PyAny>> = match obj.try_iter() {
        Ok(it) => it.collect::<PyResult<_>>().map_err(|_| bad())?,
        Err(_) => return Err(bad()),
    };
    if items.len() != 3 {
        return Err(bad());
    }
    let mut out = [0.0; 3];
    for (o, item) in out.iter_mut().zip(&items) {
        if item.is_instance_of::<PyString>() || item.is_instance_of::<PyBool>() {
            return Err(bad());
        }
        *o = item.extract::<f64>().map_err(|_| bad())?;
    }
    Ok(out)
}

/// Three finite numbers.
pub fn finite_triple(obj: &Bound<'_, PyAny>, name: &str, what: &str) -> PyResult<[f64; 3]> {
    let v = triple(obj, name, what, false)?;
    if v.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name} must be three finite numbers {what}, got {v:?}"
        )));
    }
    Ok(v)
}

/// An image side in pixels: a whole number from 1 to the core's maximum. Python ints of
/// any size are accepted so that absurd sizes are a `ValueError`, not an `OverflowError`.
pub fn image_side(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<usize> {
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a whole number of pixels, got a bool"
        )));
    }
    let index = obj.call_method0("__index__").map_err(|_| {
        PyTypeError::new_err(format!(
            "{name} must be a whole number of pixels, got {}",
            type_name(obj)
        ))
    })?;
    let max = lipvol::render::MAX_IMAGE_SIDE;
    match index.extract::<i128>() {
        Ok(v) if v >= 1 && v <= max as i128 => Ok(v as usize),
        _ => Err(PyValueError::new_err(format!(
            "{name} {} is invalid: an image side must be from 1 to {max} pixels",
            repr(&index)
        ))),
    }
}

/// A memory size (`max_memory=`): a whole number of bytes >= 1, or a string such as
/// ``"512M"`` or ``"4G"`` (binary units, as the CLI's `--max-memory`).
pub fn memory_size(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<u64> {
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a number of bytes or a size such as \"512M\", got a bool"
        )));
    }
    if let Ok(text) = obj.extract::<String>() {
        return lipvol::budget::parse_memory_size(&text)
            .map_err(|e| PyValueError::new_err(format!("{name}: {e}")));
    }
    let index = obj.call_method0("__index__").map_err(|_| {
        PyTypeError::new_err(format!(
            "{name} must be a number of bytes or a size such as \"512M\", got {}",
            type_name(obj)
        ))
    })?;
    match index.extract::<i128>() {
        Ok(v) if v >= 1 && v < i128::from(i64::MAX) => Ok(v as u64),
        _ => Err(PyValueError::new_err(format!(
            "{name} {} is invalid: give at least 1 byte",
            repr(&index)
        ))),
    }
}

/// [`memory_size`] for the package's Python code (`open_zarr`'s ``max_memory``).
#[pyfunction]
pub fn _memory_size(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<u64> {
    memory_size(obj, name)
}

/// The most worker threads a call may ask for (the CLI's `--threads` range).
pub const MAX_THREADS: i128 = 4096;

/// `threads=`: `None` (one per core) or a whole number from 1 to [`MAX_THREADS`].
pub fn threads(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let bad = || {
        PyValueError::new_err(format!(
            "threads {} is invalid: give a whole number from 1 to {MAX_THREADS}, or None for one per core",
            repr(obj)
        ))
    };
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(
            "threads must be a whole number, got a bool",
        ));
    }
    let index = obj.call_method0("__index__").map_err(|_| {
        PyTypeError::new_err(format!(
            "threads must be a whole number, got {}",
            type_name(obj)
        ))
    })?;
    match index.extract::<i128>() {
        Ok(v) if (1..=MAX_THREADS).contains(&v) => Ok(Some(v as usize)),
        _ => Err(bad()),
    }
}

/// A traversal method by name (`None`: the core's default).
pub fn method(name: Option<&str>) -> PyResult<Method> {
    match name {
        None => Ok(Method::DEFAULT),
        Some(s) => s
            .parse::<Method>()
            .map_err(|e| PyValueError::new_err(format!("method: {e}"))),
    }
}

/// A colour in the one convention of [`lipvol::color`] (the CLI's): a string
/// `"#rrggbb[aa]"`, `"r,g,b[,a]"` or a CSS name (`"red"`), or a sequence of 3 or 4
/// integers from 0 to 255 (alpha 255 when omitted).
pub fn color(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[u8; 4]> {
    if let Ok(s) = obj.cast::<PyString>() {
        return lipvol::color::parse(&s.to_cow()?)
            .map_err(|e| PyValueError::new_err(format!("{name} {e}")));
    }
    let bad = || {
        PyValueError::new_err(format!(
            "{name} {} is not a colour: use (r, g, b) or (r, g, b, a) with integers 0-255, \
             or a string: {}",
            repr(obj),
            lipvol::color::FORMS
        ))
    };
    let items: Vec<Bound<'_, PyAny>> = match obj.try_iter() {
        Ok(it) => it.collect::<PyResult<_>>().map_err(|_| bad())?,
        Err(_) => return Err(bad()),
    };
    if !(items.len() == 3 || items.len() == 4) {
        return Err(bad());
    }
    let mut out = [255u8; 4];
    for (o, item) in out.iter_mut().zip(&items) {
        if item.is_instance_of::<PyBool>() {
            return Err(bad());
        }
        let v: i64 = item
            .call_method0("__index__")
            .and_then(|i| i.extract())
            .map_err(|_| bad())?;
        *o = u8::try_from(v).map_err(|_| bad())?;
    }
    Ok(out)
}

pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

pub fn repr(obj: &Bound<'_, PyAny>) -> String {
    let r = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| format!("<{}>", type_name(obj)));
    if r.chars().count() > 80 {
        let short: String = r.chars().take(77).collect();
        format!("{short}...")
    } else {
        r
    }
}
