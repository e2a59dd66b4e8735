//! `Renderer.render`'s integrator options, the CLI's `--surface`, `--light`, `--shadows`,
//! `--ao` and `--spp` as keyword arguments, turned into a [`lipvol::integrator::Look`].
//!
//! - `surfaces`: a list whose items are an iso-value (a number, `"pN"`, `"auto"`), a tuple
//!   `(iso[, color[, opacity]])`, or a dict with the keys `iso`, `color`, `opacity`;
//! - `light`: three numbers (a direction towards a light infinitely far away), or a dict
//!   `{"direction": (x, y, z)}` or `{"point": (x, y, z)}` (a light at a world position);
//! - `shadows`: bool; `ao`: `N` or `(N, radius)` (radius in cells, default 8, as the CLI);
//! - `spp`: `K` for `K x K` samples per pixel;
//! - `clip_planes`, `clip_box`, `caps`, `color_by`, `colormap`, `color_range`,
//!   `colorbar`: the clip and colour options (`--clip-plane` ...), applied through
//!   [`lipvol::look_options`] as in the CLI.
//!
//! Ranges (opacity, ray counts, the light needed by shadows) are checked by
//! [`lipvol::integrator::Look::check`], the one rule the CLI also follows.

use std::sync::Arc;

use lipvol::Shading;
use lipvol::colormap::Colormap;
use lipvol::integrator::{Light, Look, Occlusion, Solid};
use lipvol::look_options::Which;
use lipvol::surface_color::ColorSource;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyString, PyTuple};

use crate::args;
use crate::volume::PyVolume;

/// The CLI's default occlusion radius in cells (`--ao N`).
pub const DEFAULT_AO_RADIUS: f64 = 8.0;

/// One `surfaces` item before its iso-value is resolved: the iso object, colour, opacity.
pub struct SurfaceItem<'py> {
    pub iso: Bound<'py, PyAny>,
    pub color: Option<[f64; 3]>,
    pub opacity: f64,
}

/// The items of `surfaces=`.
pub fn surface_items<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Vec<SurfaceItem<'py>>> {
    let seq = obj
        .cast::<PyList>()
        .map(|l| l.iter().collect::<Vec<_>>())
        .or_else(|_| obj.cast::<PyTuple>().map(|t| t.iter().collect::<Vec<_>>()))
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "surfaces must be a list of surfaces, got {}",
                args::type_name(obj)
            ))
        })?;
    if seq.is_empty() {
        return Err(PyValueError::new_err(
            "surfaces is empty: give at least one surface",
        ));
    }
    seq.iter()
        .enumerate()
        .map(|(i, item)| surface_item(item, &format!("surfaces[{i}]")))
        .collect()
}

fn surface_item<'py>(item: &Bound<'py, PyAny>, name: &str) -> PyResult<SurfaceItem<'py>> {
    let (iso, color, opacity) = if let Ok(d) = item.cast::<PyDict>() {
        for key in d.keys() {
            let k: String = key.extract().unwrap_or_default();
            if !matches!(k.as_str(), "iso" | "color" | "opacity") {
                return Err(PyValueError::new_err(format!(
                    "{name}: unknown key {}: use iso, color, opacity",
                    args::repr(&key)
                )));
            }
        }
        let iso = d
            .get_item("iso")?
            .ok_or_else(|| PyValueError::new_err(format!("{name} has no 'iso'")))?;
        (iso, d.get_item("color")?, d.get_item("opacity")?)
    } else if let Ok(t) = item.cast::<PyTuple>() {
        if t.is_empty() || t.len() > 3 {
            return Err(PyValueError::new_err(format!(
                "{name} must be (iso[, color[, opacity]]), got {}",
                args::repr(item)
            )));
        }
        (t.get_item(0)?, t.get_item(1).ok(), t.get_item(2).ok())
    } else {
        (item.clone(), None, None)
    };
    let color = match color.filter(|c| !c.is_none()) {
        None => None,
        Some(c) => {
            let rgba = args::color(&c, &format!("{name} color"))?;
            Some([0, 1, 2].map(|k| rgba[k] as f64 / 255.0))
        }
    };
    let opacity = match opacity.filter(|o| !o.is_none()) {
        None => 1.0,
        Some(o) => args::finite(&o, &format!("{name} opacity"))?,
    };
    Ok(SurfaceItem {
        iso,
        color,
        opacity,
    })
}

/// `light=`.
pub fn light_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Light> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Light::Headlight);
    };
    if let Ok(d) = obj.cast::<PyDict>() {
        let bad = || {
            PyValueError::new_err(format!(
                "light {} must be {{'direction': (x, y, z)}} or {{'point': (x, y, z)}}",
                args::repr(obj)
            ))
        };
        if d.len() != 1 {
            return Err(bad());
        }
        if let Some(v) = d.get_item("direction")? {
            return Ok(Light::Directional(args::finite_triple(
                &v,
                "light direction",
                "(towards the light)",
            )?));
        }
        if let Some(v) = d.get_item("point")? {
            return Ok(Light::Point(args::finite_triple(
                &v,
                "light point",
                "(world position)",
            )?));
        }
        return Err(bad());
    }
    Ok(Light::Directional(args::finite_triple(
        obj,
        "light",
        "(a direction towards the light; or a dict {'point': (x, y, z)})",
    )?))
}

/// `ao=`: `N` or `(N, radius)`.
pub fn ao_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Occlusion>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    // Out-of-range counts reach the core's check, which names the range.
    let rays = |o: &Bound<'_, PyAny>| whole(o, "ao rays");
    if let Ok(t) = obj.cast::<PyTuple>() {
        if t.len() != 2 {
            return Err(PyValueError::new_err(format!(
                "ao must be N or (N, radius), got {}",
                args::repr(obj)
            )));
        }
        return Ok(Some(Occlusion {
            rays: rays(&t.get_item(0)?)?,
            radius: args::finite(&t.get_item(1)?, "ao radius")?,
        }));
    }
    Ok(Some(Occlusion {
        rays: rays(obj)?,
        radius: DEFAULT_AO_RADIUS,
    }))
}

/// `spp=`: the side `K` of `K x K` samples.
pub fn spp_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<u32> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(1);
    };
    whole(obj, "spp")
}

/// A whole number as `u32`, saturated (negative: 0), so that the core's range check
/// names the range.
fn whole(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<u32> {
    let bad = || {
        PyTypeError::new_err(format!(
            "{name} must be a whole number, got {}",
            args::repr(obj)
        ))
    };
    if obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyString>() {
        return Err(bad());
    }
    let n: i64 = obj
        .call_method0("__index__")
        .and_then(|i| i.extract())
        .map_err(|_| bad())?;
    Ok(u32::try_from(n).unwrap_or(if n < 0 { 0 } else { u32::MAX }))
}

/// The look: `styles` are the resolved surfaces (empty for `iso=`).
pub fn look(
    shading: Shading,
    styles: &[(f64, Option<[f64; 3]>, f64)],
    light: Light,
    shadows: bool,
    occlusion: Option<Occlusion>,
    spp: u32,
) -> Look {
    Look::styled(shading, styles, light, shadows, occlusion, spp)
}

/// `clip_planes=`: a list of `(nx, ny, nz, d)`, each keeping `n . x <= d`.
pub fn clip_planes_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<([f64; 3], f64)>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Vec::new());
    };
    let items: Vec<Bound<'_, PyAny>> = obj
        .cast::<PyList>()
        .map(|l| l.iter().collect())
        .or_else(|_| obj.cast::<PyTuple>().map(|t| t.iter().collect()))
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "clip_planes must be a list of (nx, ny, nz, d), got {}",
                args::type_name(obj)
            ))
        })?;
    items
        .iter()
        .enumerate()
        .map(|(i, item)| {
            let v = finite_numbers::<4>(item, &format!("clip_planes[{i}]"), "(nx, ny, nz, d)")?;
            Ok(([v[0], v[1], v[2]], v[3]))
        })
        .collect()
}

/// `clip_box=`: `(x0, y0, z0, x1, y1, z1)`.
pub fn clip_box_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<([f64; 3], [f64; 3])>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let v = finite_numbers::<6>(obj, "clip_box", "(x0, y0, z0, x1, y1, z1)")?;
    Ok(Some(([v[0], v[1], v[2]], [v[3], v[4], v[5]])))
}

/// `color_range=`: `(lo, hi)`.
pub fn color_range_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<(f64, f64)>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let v = finite_numbers::<2>(obj, "color_range", "(lo, hi)")?;
    Ok(Some((v[0], v[1])))
}

/// `caps=`: `False`/`None` (none), `True` or `"above"` (solid above the iso-value),
/// `"below"`.
pub fn caps_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Solid>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(b.is_true().then_some(Solid::Above));
    }
    match obj.extract::<String>().as_deref() {
        Ok("above") => Ok(Some(Solid::Above)),
        Ok("below") => Ok(Some(Solid::Below)),
        _ => Err(PyValueError::new_err(format!(
            "caps must be True, False, 'above' or 'below' (the solid side), got {}",
            args::repr(obj)
        ))),
    }
}

/// `color_by=`: `"value"`, `"gradient"` or a `lipvol.Volume` on the same grid; and the
/// name the colour bar gives it.
pub fn color_by_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<(Option<ColorSource>, String)> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok((None, "value".into()));
    };
    if let Ok(v) = obj.cast::<PyVolume>() {
        return Ok((
            Some(ColorSource::Volume(Arc::new(v.get().any().clone()))),
            "volume".into(),
        ));
    }
    match obj.extract::<String>().as_deref() {
        Ok("value") => Ok((Some(ColorSource::Value), "value".into())),
        Ok("gradient") => Ok((Some(ColorSource::Gradient), "gradient".into())),
        _ => Err(PyTypeError::new_err(format!(
            "color_by must be 'value', 'gradient' or a lipvol.Volume on the same grid, got {}",
            args::repr(obj)
        ))),
    }
}

/// `colormap=`: a name of `lipvol.COLORMAPS`.
pub fn colormap_arg(name: Option<&str>) -> PyResult<Option<Colormap>> {
    name.map(|n| Colormap::parse(n).map_err(|e| PyValueError::new_err(format!("colormap: {e}"))))
        .transpose()
}

/// A refusal of the clip and colour options, named as Python spells them.
pub fn clip_color_err((which, e): (Which, lipvol::Error)) -> PyErr {
    let name = match which {
        Which::ClipPlane(i) => format!("clip_planes[{i}]"),
        Which::ClipBox => "clip_box".into(),
        Which::Caps => "caps (needs clip_planes or clip_box)".into(),
        Which::ColorBy => "color_by".into(),
        Which::ColorRange => "color_range".into(),
    };
    PyValueError::new_err(format!("{name}: {e}"))
}

fn finite_numbers<const N: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    what: &str,
) -> PyResult<[f64; N]> {
    let bad = || {
        PyValueError::new_err(format!(
            "{name} must be {N} finite numbers {what}, got {}",
            args::repr(obj)
        ))
    };
    if obj.is_instance_of::<PyString>() {
        return Err(bad());
    }
    let items: Vec<Bound<'_, PyAny>> = match obj.try_iter() {
        Ok(it) => it.collect::<PyResult<_>>().map_err(|_| bad())?,
        Err(_) => return Err(bad()),
    };
    if items.len() != N {
        return Err(bad());
    }
    let mut out = [0.0; N];
    for (o, item) in out.iter_mut().zip(&items) {
        *o = args::finite(item, name).map_err(|_| bad())?;
    }
    Ok(out)
}
