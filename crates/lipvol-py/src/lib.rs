//! Python bindings for lipvol: the extension module `lipvol._lipvol`, re-exported by the
//! pure-Python package `lipvol` (python/lipvol/__init__.py).
//!
//! - [`volume`]: `Volume.from_numpy` (zero-copy over C-contiguous arrays) and `open`.
//! - [`renderer`]: `Renderer` (the hierarchy, built once), `render`, `trace`, `RenderResult`.
//! - [`camera`]: `Camera` (orbit / look-at, perspective / orthographic) and `Shading`.
//! - [`dask`]: `lipvol.dask`'s blocks (`_Block`), views and merged results.
//! - [`chunked`]: `lipvol.ChunkedRenderer`'s plans of a block before it is read.
//! - [`view`]: `lipvol.view`'s server (the browser viewer) on a background thread.
//! - [`run`]: running core work with the GIL released while Ctrl-C stays responsive.
//! - [`errors`]: core and I/O errors as Python exceptions.
//!
//! Every default (image size, camera angles, field of view, method, shading) comes from the
//! core's constants, so that Python renders what the CLI renders for the same arguments.

mod args;
mod camera;
mod chunked;
mod dask;
mod errors;
mod look;
mod renderer;
mod run;
mod view;
mod volume;

use pyo3::prelude::*;

#[pymodule]
fn _lipvol(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    run::calibrate_clock(py)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<volume::PyVolume>()?;
    m.add_class::<renderer::PyRenderer>()?;
    m.add_class::<renderer::PyRenderResult>()?;
    m.add_class::<camera::PyCamera>()?;
    m.add_class::<camera::PyShading>()?;
    m.add_function(wrap_pyfunction!(volume::open, m)?)?;
    m.add_function(wrap_pyfunction!(args::_memory_size, m)?)?;
    m.add_class::<dask::PyBlock>()?;
    m.add_function(wrap_pyfunction!(dask::_dask_view, m)?)?;
    m.add_function(wrap_pyfunction!(dask::_camera_frames_surface, m)?)?;
    m.add_function(wrap_pyfunction!(dask::_render_result, m)?)?;
    m.add_function(wrap_pyfunction!(chunked::_block_memory, m)?)?;
    m.add_class::<chunked::PySurfaceRanges>()?;
    m.add_function(wrap_pyfunction!(chunked::_block_footprint, m)?)?;
    m.add_function(wrap_pyfunction!(dask::_composite, m)?)?;
    m.add_function(wrap_pyfunction!(dask::_dask_styles, m)?)?;
    m.add_function(wrap_pyfunction!(chunked::_block_entry_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(chunked::_block_near, m)?)?;
    m.add_class::<view::PyViewer>()?;
    m.add_function(wrap_pyfunction!(view::_view, m)?)?;
    m.add("FileFormatError", errors::file_format_error(py)?)?;

    m.add("DEFAULT_METHOD", lipvol::Method::DEFAULT.name())?;
    let methods: Vec<&str> = lipvol::Method::ALL.iter().map(|m| m.name()).collect();
    m.add("METHODS", pyo3::types::PyTuple::new(py, methods)?)?;
    let exact: Vec<&str> = lipvol::Method::ALL
        .iter()
        .filter(|m| m.is_exact())
        .map(|m| m.name())
        .collect();
    m.add("EXACT_METHODS", pyo3::types::PyTuple::new(py, exact)?)?;
    let maps: Vec<&str> = lipvol::colormap::Colormap::ALL
        .iter()
        .map(|m| m.name())
        .collect();
    m.add("COLORMAPS", pyo3::types::PyTuple::new(py, maps)?)?;
    m.add("DEFAULT_STEP", lipvol::method::MethodOptions::DEFAULT_STEP)?;
    m.add("DEFAULT_FOV", lipvol::camera::DEFAULT_FOV)?;
    m.add("DEFAULT_AZIMUTH", lipvol::camera::DEFAULT_AZIMUTH)?;
    m.add("DEFAULT_ELEVATION", lipvol::camera::DEFAULT_ELEVATION)?;
    m.add("DEFAULT_IMAGE_SIZE", lipvol::camera::DEFAULT_IMAGE_SIZE)?;
    m.add("MAX_IMAGE_SIDE", lipvol::render::MAX_IMAGE_SIDE)?;
    let dtypes: Vec<&str> = lipvol::DType::ALL.iter().map(|d| d.name()).collect();
    m.add("DTYPES", pyo3::types::PyTuple::new(py, dtypes)?)?;
    Ok(())
}
