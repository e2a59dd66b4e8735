//! `lipvol.Volume` (from a NumPy array, zero-copy where possible) and `lipvol.open`.
//!
//! # Zero-copy and its safety argument
//!
//! A C-contiguous, aligned array in native byte order with a supported dtype is read in
//! place: the volume's [`NumpyStore`] holds a strong reference to the array object (so its
//! buffer stays allocated for as long as any volume, renderer or background job uses it)
//! and a raw pointer to its first element. The store is `Send + Sync` because lipvol only
//! ever reads through the pointer, never writes, and keeps the owning reference alive.
//!
//! What Rust cannot rule out is Python code writing to the same array from another thread
//! while a render runs with the GIL released (or between `Renderer(volume)` and a render).
//! lipvol never changes the user's array flags to prevent that. The render then reads
//! plain numbers while they change: a data race on `u8`/`f32`/... samples, which on every
//! supported platform yields a torn or stale image, and no pointer, length or index is ever
//! derived from sample values without bounds checks. Write to an array only when no render
//! is using it, and build a new `Renderer` afterwards (its hierarchy describes the samples
//! it was built from). Resizing the array in place (`ndarray.resize(refcheck=False)`) while
//! lipvol holds it is outside what can be made safe.
//!
//! Every other array (non-contiguous, negative strides, Fortran order, unaligned, byte
//! swapped) is copied exactly once into a private C-ordered array of the same dtype; the
//! dtype is never changed.

use std::path::PathBuf;
use std::sync::Arc;

use lipvol::volume::SampleStore;
use lipvol::{AnyVolume, DType, Grid, Volume, Voxel, with_volume};
use lipvol_io::{Endian, RawOptions, ReadOptions};
use numpy::ndarray::ArrayView3;
use numpy::{
    Element, PyArray3, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use crate::args::{self, repr, triple};
use crate::errors::{core_err, io_err};
use crate::run::run_detached;

/// Samples read in place from a NumPy array (see the module documentation for why this is
/// sound to share between threads).
struct NumpyStore<T> {
    /// Keeps the array, and so its buffer, alive.
    _owner: Py<PyAny>,
    ptr: *const T,
    len: usize,
}

// SAFETY: `ptr` points to `len` initialised, aligned `T`s owned by the array that `_owner`
// keeps alive; lipvol never writes through it. `Py<PyAny>` is itself `Send + Sync` (its
// drop without the GIL is deferred by PyO3).
unsafe impl<T: Sync> Send for NumpyStore<T> {}
unsafe impl<T: Sync> Sync for NumpyStore<T> {}

impl<T: Voxel> SampleStore<T> for NumpyStore<T> {
    fn samples(&self) -> &[T] {
        // SAFETY: see above; the pointer is non-null and aligned (checked at creation, and
        // a NumPy array of >= 8 elements never has a dangling data pointer).
        unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
    }
}

/// Where a volume came from, for `Volume.info`.
#[derive(Clone, Debug, Default)]
struct Info {
    source: Option<PathBuf>,
    format: String,
    notes: Vec<String>,
    comments: Vec<String>,
    /// `RAS` or `LPS` when the file states the world's anatomical frame.
    frame: Option<&'static str>,
    rescale: Option<(f64, f64)>,
}

/// A scalar volume: samples in their native type on a regular grid. Indexed like a C-ordered
/// NumPy array ``a[z, y, x]``; sample ``(i, j, k)`` lies at world position
/// ``origin + (i*sx, j*sy, k*sz)``.
#[pyclass(name = "Volume", module = "lipvol", frozen)]
pub struct PyVolume {
    inner: AnyVolume,
    /// The NumPy array the samples live in, when they live in one.
    array: Option<Py<PyAny>>,
    zero_copy: bool,
    info: Info,
}

impl PyVolume {
    /// Whether the samples are a map of their file (`open(..., mmap=True)` granted).
    pub(crate) fn samples_mapped(&self) -> bool {
        lipvol_io::mapped::samples_mapped(&self.info.notes)
    }

    pub fn any(&self) -> &AnyVolume {
        &self.inner
    }

    pub fn grid(&self) -> &Grid {
        self.inner.grid()
    }

    /// `shape=(nz, ny, nx), dtype=...` for other classes' reprs.
    pub fn summary(&self) -> String {
        let [nx, ny, nz] = self.grid().dims;
        format!(
            "shape=({nz}, {ny}, {nx}), dtype={}",
            self.inner.dtype().name()
        )
    }
}

/// The supported type with this NumPy kind and size, whatever its byte order.
fn dtype_of(kind: u8, itemsize: usize) -> Option<DType> {
    Some(match (kind, itemsize) {
        (b'u', 1) => DType::U8,
        (b'i', 1) => DType::I8,
        (b'u', 2) => DType::U16,
        (b'i', 2) => DType::I16,
        (b'u', 4) => DType::U32,
        (b'i', 4) => DType::I32,
        (b'f', 4) => DType::F32,
        (b'f', 8) => DType::F64,
        _ => return None,
    })
}

fn supported_list() -> String {
    let names: Vec<&str> = DType::ALL.iter().map(|d| d.name()).collect();
    names.join(", ")
}

/// Wraps a C-contiguous, aligned, native-order array of `T` without copying.
fn wrap<T: Voxel + Element>(arr: &Bound<'_, PyUntypedArray>, grid: Grid) -> PyResult<AnyVolume>
where
    Volume<T>: Into<AnyVolume>,
{
    let typed = arr
        .cast::<PyArray3<T>>()
        .map_err(|e| PyTypeError::new_err(e.to_string()))?;
    let store = NumpyStore::<T> {
        _owner: arr.clone().into_any().unbind(),
        ptr: typed.data() as *const T,
        len: typed.len(),
    };
    if store.len > 0
        && (store.ptr.is_null() || (store.ptr as usize) % std::mem::align_of::<T>() != 0)
    {
        return Err(PyValueError::new_err(
            "array data pointer is null or misaligned",
        ));
    }
    Volume::from_store(grid, Arc::new(store))
        .map(Into::into)
        .map_err(core_err)
}

fn shape_text(shape: &[usize]) -> String {
    match shape.len() {
        1 => format!("({},)", shape[0]),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Applies the NaN policy: refuse (ValueError with the core's message) or replace.
fn nan_policy(
    py: Python<'_>,
    volume: AnyVolume,
    replace_nan: Option<f64>,
    notes: &mut Vec<String>,
) -> PyResult<(AnyVolume, bool)> {
    let scan = volume.clone();
    let found = py.detach(move || scan.non_finite());
    match (found, replace_nan) {
        (None, _) => Ok((volume, false)),
        (Some((count, _)), Some(v)) => {
            let dtype = volume.dtype();
            let (replaced, still) = py.detach(move || {
                let r = volume.replace_non_finite(v);
                let still = r.non_finite().is_some();
                (r, still)
            });
            if still {
                // 1e40 as float32 is infinite.
                return Err(PyValueError::new_err(format!(
                    "replace_nan={v:e} is not a finite {dtype} value"
                )));
            }
            notes.push(format!("replaced {count} NaN/Inf sample(s) by {v}"));
            Ok((replaced, true))
        }
        (Some((count, first)), None) => Err(PyValueError::new_err(format!(
            "{} (replace_nan=VALUE replaces them)",
            lipvol::Error::NonFinite { count, first }
        ))),
    }
}

/// `(spacing, origin, direction)` of an `affine` argument: a 4x4 (last row `0 0 0 1`) or
/// 3x4 array-like of finite numbers whose first three columns are the index axes' world
/// steps (their lengths the spacing) and whose last column is the origin.
type AffineParts = ([f64; 3], [f64; 3], [[f64; 3]; 3]);

fn affine_arg(np: &Bound<'_, PyModule>, obj: &Bound<'_, PyAny>) -> PyResult<AffineParts> {
    let bad = |why: String| PyValueError::new_err(format!("Volume.from_numpy: affine {why}"));
    let arr = np
        .call_method1("asarray", (obj, np.getattr("float64")?))
        .map_err(|_| {
            bad(format!(
                "must be a 4x4 or 3x4 array of numbers, got {}",
                repr(obj)
            ))
        })?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    if !(shape == [4, 4] || shape == [3, 4]) {
        return Err(bad(format!(
            "must be a 4x4 or 3x4 array, got shape {}",
            shape_text(&shape)
        )));
    }
    let m: Vec<Vec<f64>> = arr.call_method0("tolist")?.extract()?;
    if m.iter().flatten().any(|v| !v.is_finite()) {
        return Err(bad("holds a NaN or infinite number".into()));
    }
    if shape[0] == 4 && m[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(bad(format!(
            "must have the last row 0 0 0 1 (an affine, not a projection), got {:?}",
            m[3]
        )));
    }
    let mut spacing = [0.0; 3];
    let mut direction = [[0.0; 3]; 3];
    for c in 0..3 {
        let col = [m[0][c], m[1][c], m[2][c]];
        spacing[c] = (col[0] * col[0] + col[1] * col[1] + col[2] * col[2]).sqrt();
        if spacing[c] == 0.0 {
            return Err(bad(format!(
                "column {c} (the step along index axis {c}) is zero"
            )));
        }
        for r in 0..3 {
            direction[r][c] = col[r];
        }
    }
    Ok((spacing, [m[0][3], m[1][3], m[2][3]], direction))
}

fn replace_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => Ok(Some(args::finite(o, "replace_nan")?)),
    }
}

#[pymethods]
impl PyVolume {
    /// A volume over a 3-D NumPy array indexed ``array[z, y, x]``.
    ///
    /// Supported dtypes: uint8, int8, uint16, int16, uint32, int32, float32, float64 (never
    /// converted); bool is read as uint8 0/1 (a view, as the CLI reads a bool ``.npy``). A C-contiguous, aligned, native-byte-order array is used in place (no
    /// copy; see ``zero_copy``); any other layout is copied once. NaN/Inf samples are
    /// refused with ``ValueError`` unless ``replace_nan`` gives a value for them (which
    /// makes a copy).
    ///
    /// ``affine`` (4x4 or 3x4, as ``Volume.affine`` gives it and as nibabel's ``img.affine``
    /// holds it) places an oblique grid: ``(x, y, z, 1) = affine @ (i, j, k, 1)`` with ``i``
    /// along the last NumPy index; its columns' lengths are the spacing. It replaces
    /// ``spacing`` and ``origin``, which may not be given with it.
    #[staticmethod]
    #[pyo3(signature = (array, spacing=None, origin=None, *, affine=None, replace_nan=None))]
    fn from_numpy(
        py: Python<'_>,
        array: &Bound<'_, PyAny>,
        spacing: Option<&Bound<'_, PyAny>>,
        origin: Option<&Bound<'_, PyAny>>,
        affine: Option<&Bound<'_, PyAny>>,
        replace_nan: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyVolume> {
        let np = py.import("numpy")?;
        let given = |o: Option<&Bound<'_, PyAny>>| o.is_some_and(|o| !o.is_none());
        let affine = match affine {
            Some(a) if !a.is_none() => {
                if given(spacing) || given(origin) {
                    return Err(PyValueError::new_err(
                        "Volume.from_numpy: give either affine or spacing/origin, not both \
                         (the affine's columns hold the spacing, its last column the origin)",
                    ));
                }
                Some(affine_arg(&np, a)?)
            }
            _ => None,
        };
        let (spacing, origin, direction) = match affine {
            Some((s, o, d)) => (s, o, Some(d)),
            None => (
                match spacing {
                    Some(s) if !s.is_none() => triple(s, "spacing", "(sx, sy, sz)", true)?,
                    _ => [1.0; 3],
                },
                match origin {
                    Some(o) if !o.is_none() => triple(o, "origin", "(x, y, z)", false)?,
                    _ => [0.0; 3],
                },
                None,
            ),
        };
        let replace_nan = replace_arg(replace_nan)?;

        let arr: Bound<'_, PyUntypedArray> = match array.cast::<PyUntypedArray>() {
            Ok(a) => a.clone(),
            Err(_) => {
                if array.is_none() || array.is_instance_of::<PyString>() {
                    return Err(PyTypeError::new_err(format!(
                        "Volume.from_numpy needs a 3-D NumPy array, got {}",
                        args::type_name(array)
                    )));
                }
                np.call_method1("asarray", (array,))
                    .map_err(|e| {
                        PyTypeError::new_err(format!(
                            "Volume.from_numpy needs a 3-D NumPy array; {} cannot be converted: {e}",
                            args::type_name(array)
                        ))
                    })?
                    .cast_into::<PyUntypedArray>()
                    .map_err(|e| PyTypeError::new_err(e.to_string()))?
            }
        };
        if np
            .getattr("ma")?
            .call_method1("isMaskedArray", (&arr,))?
            .is_truthy()?
        {
            return Err(PyTypeError::new_err(
                "Volume.from_numpy: masked arrays are not supported; fill the masked samples \
                 first, e.g. array.filled(0)",
            ));
        }
        let shape = arr.shape().to_vec();
        if shape.len() != 3 {
            return Err(PyValueError::new_err(format!(
                "Volume.from_numpy needs a 3-D array indexed [z, y, x], got {} dimension(s) with shape {}",
                shape.len(),
                shape_text(&shape)
            )));
        }
        // A bool array is read as uint8 0/1, as the CLI and lipvol.open read a bool .npy:
        // the same bytes, viewed without a copy.
        let is_bool = arr.dtype().kind() == b'b';
        let arr = if is_bool {
            arr.call_method1("view", (np.getattr("uint8")?,))?
                .cast_into::<PyUntypedArray>()
                .map_err(|e| PyTypeError::new_err(e.to_string()))?
        } else {
            arr
        };
        let descr = arr.dtype();
        let dtype_name = descr
            .str()
            .map(|s| s.to_string())
            .unwrap_or_else(|_| "?".into());
        let dtype = if descr.has_fields() || descr.has_subarray() {
            None
        } else {
            dtype_of(descr.kind(), descr.itemsize())
        };
        let Some(dtype) = dtype else {
            return Err(PyTypeError::new_err(format!(
                "Volume.from_numpy: unsupported dtype {dtype_name}; lipvol reads {} samples and \
                 never converts silently: convert explicitly, e.g. array.astype(numpy.float32)",
                supported_list()
            )));
        };
        let grid =
            Grid::new([shape[2], shape[1], shape[0]], spacing, origin).map_err(|e| match e {
                lipvol::Error::TooSmall { .. } | lipvol::Error::SizeOverflow { .. } => {
                    PyValueError::new_err(format!(
                        "array of shape {} [z, y, x]: {e}",
                        shape_text(&shape)
                    ))
                }
                e => core_err(e),
            })?;
        let grid = match direction {
            Some(d) => grid
                .with_direction(d)
                .map_err(|e| PyValueError::new_err(format!("Volume.from_numpy: affine: {e}")))?,
            None => grid,
        };

        let native = descr.is_native_byteorder().unwrap_or(true);
        let in_place = arr.is_c_contiguous() && arr.is_aligned() && native;
        let arr = if in_place {
            arr
        } else {
            // One copy into a private, C-ordered, aligned, native-order array of the same
            // type, made read-only so that `to_numpy()` cannot be used to change it.
            let native_dtype = np.getattr("dtype")?.call1((dtype.name(),))?;
            let kwargs = PyDict::new(py);
            kwargs.set_item("dtype", native_dtype)?;
            kwargs.set_item("order", "C")?;
            kwargs.set_item("copy", true)?;
            let copy = np.getattr("array")?.call((&arr,), Some(&kwargs))?;
            let flags = PyDict::new(py);
            flags.set_item("write", false)?;
            copy.call_method("setflags", (), Some(&flags))?;
            copy.cast_into::<PyUntypedArray>()
                .map_err(|e| PyTypeError::new_err(e.to_string()))?
        };
        let volume = match dtype {
            DType::U8 => wrap::<u8>(&arr, grid)?,
            DType::I8 => wrap::<i8>(&arr, grid)?,
            DType::U16 => wrap::<u16>(&arr, grid)?,
            DType::I16 => wrap::<i16>(&arr, grid)?,
            DType::U32 => wrap::<u32>(&arr, grid)?,
            DType::I32 => wrap::<i32>(&arr, grid)?,
            DType::F32 => wrap::<f32>(&arr, grid)?,
            DType::F64 => wrap::<f64>(&arr, grid)?,
        };
        let mut info = Info {
            format: "numpy".into(),
            ..Info::default()
        };
        if is_bool {
            info.notes.push(lipvol_io::npy::BOOL_NOTE.into());
        }
        let (volume, replaced) = nan_policy(py, volume, replace_nan, &mut info.notes)?;
        if !in_place && !replaced {
            info.notes.push("copied once into a C-ordered array (the input was not C-contiguous, aligned and native-endian)".into());
        }
        Ok(PyVolume {
            inner: volume,
            array: if replaced {
                None
            } else {
                Some(arr.into_any().unbind())
            },
            zero_copy: in_place && !replaced,
            info,
        })
    }

    /// The same volume (the same samples, shared) with ``info`` saying where it came from:
    /// for readers written in Python (``lipvol.open_zarr``), whose samples reach Rust
    /// through ``from_numpy`` and would otherwise say ``format="numpy"``, ``source=None``.
    /// ``notes`` are added after ``volume``'s own.
    #[staticmethod]
    #[pyo3(signature = (volume, source, format, notes))]
    fn _with_source(
        volume: &Bound<'_, PyVolume>,
        source: Option<String>,
        format: String,
        notes: Vec<String>,
    ) -> PyVolume {
        let v = volume.get();
        let mut info = v.info.clone();
        info.source = source.map(PathBuf::from);
        info.format = format;
        info.notes.extend(notes);
        PyVolume {
            inner: v.inner.clone(),
            array: v.array.as_ref().map(|a| a.clone_ref(volume.py())),
            zero_copy: v.zero_copy,
            info,
        }
    }

    /// ``(nz, ny, nx)``: the NumPy shape, ``array[z, y, x]``.
    #[getter]
    fn shape(&self) -> (usize, usize, usize) {
        let [nx, ny, nz] = self.grid().dims;
        (nz, ny, nx)
    }

    /// ``(nx, ny, nz)``: samples along x, y, z (the order of NRRD ``sizes`` and the CLI).
    #[getter]
    fn dims(&self) -> (usize, usize, usize) {
        let [nx, ny, nz] = self.grid().dims;
        (nx, ny, nz)
    }

    /// The sample type as a ``numpy.dtype``.
    #[getter]
    fn dtype<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("numpy")?
            .getattr("dtype")?
            .call1((self.inner.dtype().name(),))
    }

    /// ``(sx, sy, sz)``: world distance between neighbouring samples.
    #[getter]
    fn spacing(&self) -> (f64, f64, f64) {
        let s = self.grid().spacing;
        (s[0], s[1], s[2])
    }

    /// ``(x, y, z)``: world position of sample ``[0, 0, 0]``.
    #[getter]
    fn origin(&self) -> (f64, f64, f64) {
        let o = self.grid().origin;
        (o[0], o[1], o[2])
    }

    /// The 4x4 index-to-world affine as nested tuples (row-major): world
    /// ``(x, y, z, 1) = A @ (i, j, k, 1)``, with ``i`` along x (the last NumPy index).
    /// Columns 0..2 are the axis directions times the spacing, column 3 the origin.
    #[getter]
    fn affine(&self) -> Vec<(f64, f64, f64, f64)> {
        self.grid()
            .affine()
            .iter()
            .map(|r| (r[0], r[1], r[2], r[3]))
            .collect()
    }

    /// ``((xmin, ymin, zmin), (xmax, ymax, zmax))``: the world box of the samples.
    #[getter]
    fn bounds(&self) -> ((f64, f64, f64), (f64, f64, f64)) {
        let (lo, hi) = self.grid().world_bounds();
        ((lo[0], lo[1], lo[2]), (hi[0], hi[1], hi[2]))
    }

    /// ``(min, max)`` of the samples, as floats (computed on each access, GIL released).
    #[getter]
    fn value_range(&self, py: Python<'_>) -> (f64, f64) {
        let v = self.inner.clone();
        py.detach(move || v.value_range())
    }

    /// ``(counts, edges)`` of the finite samples in ``bins`` equal bins over their range,
    /// as ``numpy.histogram(a[np.isfinite(a)], bins)`` gives them (int64 and float64).
    #[pyo3(signature = (bins=64))]
    fn histogram<'py>(
        &self,
        py: Python<'py>,
        bins: usize,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        if !(1..=1 << 20).contains(&bins) {
            return Err(PyValueError::new_err(format!(
                "bins must be 1 .. 1048576, got {bins}"
            )));
        }
        let v = self.inner.clone();
        let h = py
            .detach(move || lipvol::values::histogram(&v, bins))
            .ok_or_else(|| PyValueError::new_err("no sample is finite: there is no histogram"))?;
        let counts: Vec<i64> = h.counts.iter().map(|&c| c as i64).collect();
        Ok((
            numpy::PyArray1::from_vec(py, counts).into_any(),
            numpy::PyArray1::from_vec(py, h.edges()).into_any(),
        ))
    }

    /// The ``q``-th percentile (0..100) of the finite samples, exactly as
    /// ``numpy.percentile`` (``linear``); ``q`` may be a number or a sequence.
    fn percentile(&self, py: Python<'_>, q: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let (qs, one) = match q.extract::<f64>() {
            Ok(x) => (vec![x], true),
            Err(_) => (q.extract::<Vec<f64>>()?, false),
        };
        let v = self.inner.clone();
        let qs2 = qs.clone();
        let p = py
            .detach(move || lipvol::values::percentiles(&v, &qs2))
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "percentiles {qs:?}: each must be in 0 .. 100, and some sample finite"
                ))
            })?;
        Ok(if one {
            p[0].into_pyobject(py)?.into_any().unbind()
        } else {
            PyList::new(py, p)?.into_any().unbind()
        })
    }

    /// The suggested iso-value (what ``iso="auto"`` and the CLI's ``--iso auto`` use): the
    /// boundary between the histogram's main modes nearest Otsu's threshold (see
    /// ``iso_suggestions`` for all of them).
    fn suggest_iso(&self, py: Python<'_>) -> PyResult<f64> {
        let v = self.inner.clone();
        py.detach(move || lipvol::iso::IsoSpec::Auto.resolve(&v))
            .map_err(PyValueError::new_err)
    }

    /// Every suggestion, as ``lipvol info`` prints them: a dict of ``valleys`` (the
    /// boundaries between the main modes), ``modes``, ``otsu`` and ``auto``.
    fn iso_suggestions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let v = self.inner.clone();
        let s = py
            .detach(move || lipvol::iso::Suggestions::of(&v))
            .map_err(PyValueError::new_err)?;
        let d = PyDict::new(py);
        d.set_item("valleys", PyList::new(py, &s.valleys)?)?;
        d.set_item("modes", PyList::new(py, &s.modes)?)?;
        d.set_item("otsu", s.otsu)?;
        d.set_item("auto", s.auto)?;
        Ok(d)
    }

    /// Bytes taken by the samples.
    #[getter]
    fn nbytes(&self) -> usize {
        self.inner.byte_size()
    }

    /// True when the volume reads the caller's NumPy array in place (no copy was made).
    #[getter]
    fn zero_copy(&self) -> bool {
        self.zero_copy
    }

    /// Where the volume came from: ``source`` (the path, or ``None`` for an array),
    /// ``format`` (``"numpy"``, ``"nrrd"``, ``"nifti"``, ``"metaimage"``, ``"npy"``,
    /// ``"raw"``, ``"zarr"``, ``"ome-zarr"``), the reader's ``notes``, the header's ``comments``, ``frame`` (``"RAS"``,
    /// ``"LPS"`` or ``None``: the anatomical frame of the world coordinates) and
    /// ``rescale`` (``(slope, intercept)`` applied to the stored values, or ``None``).
    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item(
            "source",
            self.info.source.as_ref().map(|p| p.display().to_string()),
        )?;
        d.set_item("format", &self.info.format)?;
        d.set_item("notes", PyList::new(py, &self.info.notes)?)?;
        d.set_item("comments", PyList::new(py, &self.info.comments)?)?;
        d.set_item("frame", self.info.frame)?;
        d.set_item("rescale", self.info.rescale)?;
        Ok(d)
    }

    /// The samples as a NumPy array ``[z, y, x]`` without copying: the caller's own array
    /// when ``zero_copy`` is true, otherwise a read-only view of lipvol's copy.
    fn to_numpy<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let this = slf.get();
        if let Some(a) = &this.array {
            return Ok(a.bind(slf.py()).clone());
        }
        let [nx, ny, nz] = this.grid().dims;
        let arr = with_volume!(&this.inner, v => borrow_view(slf, v.samples(), (nz, ny, nx))?);
        let flags = PyDict::new(slf.py());
        flags.set_item("write", false)?;
        arr.call_method("setflags", (), Some(&flags))?;
        Ok(arr)
    }

    fn __repr__(&self) -> String {
        let (nz, ny, nx) = self.shape();
        let s = self.grid().spacing;
        let o = self.grid().origin;
        format!(
            "lipvol.Volume(shape=({nz}, {ny}, {nx}), dtype={}, spacing=({:?}, {:?}, {:?}), origin=({:?}, {:?}, {:?}), zero_copy={})",
            self.inner.dtype().name(),
            s[0],
            s[1],
            s[2],
            o[0],
            o[1],
            o[2],
            if self.zero_copy { "True" } else { "False" }
        )
    }
}

/// A NumPy view of samples owned by `owner` (which keeps them alive and never changes them).
fn borrow_view<'py, T: Element>(
    owner: &Bound<'py, PyVolume>,
    samples: &[T],
    shape: (usize, usize, usize),
) -> PyResult<Bound<'py, PyAny>> {
    let view =
        ArrayView3::from_shape(shape, samples).map_err(|e| PyValueError::new_err(e.to_string()))?;
    // SAFETY: the samples belong to `owner`'s volume (an `Arc` store that is never mutated
    // or reallocated), and the NumPy array keeps `owner` alive as its base object.
    let arr = unsafe { PyArray3::borrow_from_array(&view, owner.clone().into_any()) };
    Ok(arr.into_any())
}

fn dtype_arg(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<DType> {
    let name: String = if let Ok(s) = obj.cast::<PyString>() {
        s.to_string()
    } else {
        py.import("numpy")?
            .getattr("dtype")?
            .call1((obj,))
            .and_then(|d| d.getattr("name"))
            .and_then(|n| n.extract())
            .map_err(|_| {
                PyTypeError::new_err(format!("dtype {} is not a sample type", args::repr(obj)))
            })?
    };
    DType::parse(&name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "unknown sample type '{name}' (use {})",
            supported_list()
        ))
    })
}

fn dims_arg(obj: &Bound<'_, PyAny>) -> PyResult<[usize; 3]> {
    let bad = || {
        PyValueError::new_err(format!(
            "dims must be three whole numbers (nx, ny, nz), got {}",
            args::repr(obj)
        ))
    };
    if obj.is_instance_of::<PyString>() {
        return Err(bad());
    }
    let items: Vec<Bound<'_, PyAny>> = obj
        .try_iter()
        .map_err(|_| bad())?
        .collect::<PyResult<_>>()
        .map_err(|_| bad())?;
    if items.len() != 3 {
        return Err(bad());
    }
    let mut out = [0usize; 3];
    for (o, item) in out.iter_mut().zip(&items) {
        *o = item
            .call_method0("__index__")
            .and_then(|i| i.extract::<usize>())
            .map_err(|_| bad())?;
    }
    Ok(out)
}

/// Reads a volume file: ``.nrrd`` / ``.nhdr`` (NRRD), ``.nii`` / ``.nii.gz`` / ``.hdr`` /
/// ``.img`` (NIfTI-1 and -2), ``.mha`` / ``.mhd`` (MetaImage), ``.npy`` (a 3-D array
/// ``[z, y, x]``), ``.vti`` (VTK ImageData), ``.tif`` (multi-page, OME-TIFF, BigTIFF),
/// ``.dcm``; a directory or glob pattern of TIFF slices or of a DICOM series; or headerless
/// raw data when ``dims`` and ``dtype`` are given. The axis directions the file states are
/// kept: see ``Volume.affine``.
///
/// Keyword arguments are the CLI's options: ``format`` (read as this format, whatever the
/// extension says), ``spacing``, ``origin`` (override the file's),
/// ``series`` (the SeriesInstanceUID to read from DICOM files holding several), ``array``
/// (the point data array of a ``.vti`` file), ``dims=(nx, ny, nz)``, ``dtype``, ``endian``
/// (``"little"``/``"big"``), ``header_skip``
/// (raw data), ``replace_nan`` (a value for NaN/Inf samples instead of refusing them), and
/// ``max_bytes`` (largest sample allocation; default: the available memory).
///
/// Raises ``FileNotFoundError`` for a missing file, other ``OSError`` subclasses for
/// operating-system failures, ``lipvol.FileFormatError`` (an ``OSError`` and a
/// ``ValueError``) for contents lipvol cannot use, and ``ValueError`` for bad arguments and
/// NaN samples. Every message names the file.
#[pyfunction]
#[pyo3(signature = (path, *, format=None, series=None, array=None, spacing=None, origin=None, dims=None, dtype=None, endian=None, header_skip=None, replace_nan=None, max_bytes=None, mmap=false))]
#[allow(clippy::too_many_arguments)]
pub fn open(
    py: Python<'_>,
    path: PathBuf,
    format: Option<&str>,
    series: Option<String>,
    array: Option<String>,
    spacing: Option<&Bound<'_, PyAny>>,
    origin: Option<&Bound<'_, PyAny>>,
    dims: Option<&Bound<'_, PyAny>>,
    dtype: Option<&Bound<'_, PyAny>>,
    endian: Option<&str>,
    header_skip: Option<&Bound<'_, PyAny>>,
    replace_nan: Option<&Bound<'_, PyAny>>,
    max_bytes: Option<&Bound<'_, PyAny>>,
    mmap: bool,
) -> PyResult<PyVolume> {
    let none = |o: Option<&Bound<'_, PyAny>>| o.is_none_or(|o| o.is_none());
    let endian = match endian {
        None | Some("little") => Endian::Little,
        Some("big") => Endian::Big,
        Some(e) => {
            return Err(PyValueError::new_err(format!(
                "endian must be 'little' or 'big', got '{e}'"
            )));
        }
    };
    let header_skip = match header_skip {
        Some(h) if !h.is_none() => h
            .call_method0("__index__")
            .and_then(|i| i.extract::<usize>())
            .map_err(|_| {
                PyValueError::new_err(format!(
                    "header_skip must be a whole number of bytes >= 0, got {}",
                    args::repr(h)
                ))
            })?,
        _ => 0,
    };
    let raw = match (
        dims.filter(|d| !d.is_none()),
        dtype.filter(|d| !d.is_none()),
    ) {
        (Some(d), Some(t)) => Some(RawOptions {
            dims: dims_arg(d)?,
            dtype: dtype_arg(py, t)?,
            endian,
            header_skip,
        }),
        (None, None) => None,
        _ => {
            return Err(PyValueError::new_err(
                "raw data needs both dims=(nx, ny, nz) and dtype=...",
            ));
        }
    };
    let format = match format {
        None => None,
        Some(f) => Some(lipvol_io::Format::parse(f).ok_or_else(|| {
            PyValueError::new_err(format!(
                "unknown format '{f}' (use {})",
                lipvol_io::Format::names()
            ))
        })?),
    };
    let mut opts = ReadOptions {
        format,
        raw,
        spacing: if none(spacing) {
            None
        } else {
            Some(triple(spacing.unwrap(), "spacing", "(sx, sy, sz)", true)?)
        },
        origin: if none(origin) {
            None
        } else {
            Some(triple(origin.unwrap(), "origin", "(x, y, z)", false)?)
        },
        mmap,
        series,
        array,
        ..ReadOptions::default()
    };
    if let Some(m) = max_bytes.filter(|m| !m.is_none()) {
        opts.max_bytes = m
            .call_method0("__index__")
            .and_then(|i| i.extract::<u64>())
            .map_err(|_| {
                PyValueError::new_err(format!(
                    "max_bytes must be a whole number of bytes >= 0, got {}",
                    args::repr(m)
                ))
            })?;
    }
    let replace_nan = replace_arg(replace_nan)?;
    let p = path.clone();
    let read = run_detached(
        py,
        move || lipvol_io::read_volume(&p, &opts),
        |e| io_err(py, e),
    )?;
    let mut info = Info {
        source: Some(path.clone()),
        format: read.format.to_string(),
        notes: read.notes,
        comments: read.comments,
        frame: read.frame,
        rescale: read.rescale,
    };
    let (volume, _) = nan_policy(py, read.volume, replace_nan, &mut info.notes)
        .map_err(|e| PyValueError::new_err(format!("{}: {}", path.display(), e.value(py))))?;
    Ok(PyVolume {
        inner: volume,
        array: None,
        zero_copy: false,
        info,
    })
}
