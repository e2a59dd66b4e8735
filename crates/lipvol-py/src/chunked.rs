//! The native half of `lipvol.ChunkedRenderer` (python/lipvol/_chunked.py): what a block
//! will hold and which pixels it covers, known before its samples are read, so that the
//! cache plans its evictions and skips blocks off the image without loading them. The
//! blocks themselves are `lipvol.dask`'s (`_Block`, crates/lipvol-py/src/dask.rs).

use std::sync::Arc;

use lipvol::DType;
use lipvol::window::SurfaceRanges;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::dask::{parse_view, whole_grid};

/// `(held, peak, ranges)` bytes of a block storing `stored_dims` samples (x, y, z) of
/// `dtype` (a name in `DTYPES`) and owning cells `lo..hi`: what `_Block.memory_bytes` will
/// be once it is built, the most its build holds at once, and its `_SurfaceRanges`
/// (`lipvol::window::block_memory_bytes`).
#[pyfunction]
pub fn _block_memory(
    stored_dims: [usize; 3],
    dtype: &str,
    lo: [usize; 3],
    hi: [usize; 3],
) -> PyResult<(u64, u64, u64)> {
    let dtype = DType::parse(dtype)
        .ok_or_else(|| PyValueError::new_err(format!("_block_memory: no dtype {dtype:?}")))?;
    if (0..3).any(|a| stored_dims[a] < 2 || lo[a] >= hi[a]) {
        return Err(PyValueError::new_err(format!(
            "_block_memory: {stored_dims:?} samples owning cells {lo:?}..{hi:?}"
        )));
    }
    Ok(lipvol::window::block_memory_bytes(
        stored_dims,
        dtype,
        lo,
        hi,
    ))
}

/// `(x0, y0, w, h)`: the pixels of a `width x height` image with `view` (from
/// `_dask_view`) whose rays may meet the whole-grid cell box `lo..hi` of a volume of `dims`
/// samples (x, y, z) with `spacing` and `origin`: the footprint `_Block.render` covers.
/// `None` when it is off the image.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn _block_footprint(
    view: &Bound<'_, PyDict>,
    dims: [usize; 3],
    spacing: [f64; 3],
    origin: [f64; 3],
    lo: [usize; 3],
    hi: [usize; 3],
    width: usize,
    height: usize,
) -> PyResult<Option<(usize, usize, usize, usize)>> {
    let grid = whole_grid(dims, spacing, origin)?;
    let (camera, _) = parse_view(view)?;
    Ok(lipvol::window::footprint(
        &grid, lo, hi, &camera, width, height,
    ))
}

/// `(x0, y0, w, h, bounds)` of `_block_entry_bounds`.
type EntryBounds<'py> = (usize, usize, usize, usize, Bound<'py, PyArray2<f64>>);

/// `(x0, y0, w, h, bounds)`: the box `lo..hi`'s footprint (as `_block_footprint`) and,
/// per pixel of it (float64 `(h, w)`), a lower bound on the hits a block owning those
/// cells reports unless it holds the ray's entry (`lipvol::window::entry_bounds`, which
/// proves it); `None` off the image.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn _block_entry_bounds<'py>(
    py: Python<'py>,
    view: &Bound<'py, PyDict>,
    dims: [usize; 3],
    spacing: [f64; 3],
    origin: [f64; 3],
    lo: [usize; 3],
    hi: [usize; 3],
    width: usize,
    height: usize,
) -> PyResult<Option<EntryBounds<'py>>> {
    let grid = whole_grid(dims, spacing, origin)?;
    let (camera, _) = parse_view(view)?;
    let found = py.detach(|| lipvol::window::entry_bounds(&grid, lo, hi, &camera, width, height));
    match found {
        None => Ok(None),
        Some(((x0, y0, w, h), bounds)) => {
            let a = PyArray1::from_vec(py, bounds).reshape([h, w])?;
            Ok(Some((x0, y0, w, h, a)))
        }
    }
}

/// A key ordering blocks nearest the camera first (`lipvol::window::near_key`).
#[pyfunction]
pub fn _block_near(
    view: &Bound<'_, PyDict>,
    dims: [usize; 3],
    spacing: [f64; 3],
    origin: [f64; 3],
    lo: [usize; 3],
    hi: [usize; 3],
) -> PyResult<f64> {
    let grid = whole_grid(dims, spacing, origin)?;
    let (camera, _) = parse_view(view)?;
    Ok(lipvol::window::near_key(&grid, lo, hi, &camera))
}

/// A block's partial node ranges (`_Block.surface_ranges()`), kept after the block is
/// dropped: they frame the surface at any threshold without the block's samples.
#[pyclass(name = "_SurfaceRanges", module = "lipvol", frozen)]
pub struct PySurfaceRanges {
    pub(crate) ranges: Arc<SurfaceRanges>,
}

#[pymethods]
impl PySurfaceRanges {
    /// As `_Block.surface_cells`.
    fn surface_cells(&self, iso: f64) -> Option<([usize; 3], [usize; 3])> {
        self.ranges.surface_cells(iso)
    }

    /// Bytes held (8 per node).
    #[getter]
    fn memory_bytes(&self) -> usize {
        self.ranges.memory_bytes()
    }
}
