//! `lipvol.view`: the browser viewer (crates/lipvol-view) serving a `Renderer`'s scene from
//! a background thread of this process. The server is pure Rust: it never takes the GIL,
//! so Python (and Jupyter) keep running while it serves.

use std::sync::Mutex;

use lipvol_view::{FrameBudget, Viewer, ViewerConfig};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;

use crate::renderer::PyRenderer;

/// A running viewer: ``url`` (with its access token) and ``close()``.
#[pyclass(name = "Viewer", module = "lipvol", frozen)]
pub struct PyViewer {
    url: String,
    inner: Mutex<Option<Viewer>>,
}

#[pymethods]
impl PyViewer {
    /// The page's address; it contains the access token.
    #[getter]
    fn url(&self) -> &str {
        &self.url
    }

    /// Whether the server still runs.
    #[getter]
    fn running(&self) -> bool {
        self.inner.lock().map(|v| v.is_some()).unwrap_or(false)
    }

    /// Stops the server (open pages lose their connection). Safe to call twice.
    fn close(&self, py: Python<'_>) {
        let viewer = self.inner.lock().ok().and_then(|mut v| v.take());
        if let Some(v) = viewer {
            py.detach(move || drop(v));
        }
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    fn __exit__(
        &self,
        py: Python<'_>,
        _t: Option<&Bound<'_, PyAny>>,
        _v: Option<&Bound<'_, PyAny>>,
        _tb: Option<&Bound<'_, PyAny>>,
    ) {
        self.close(py);
    }

    fn __repr__(&self) -> String {
        let state = if self.running() { "running" } else { "closed" };
        format!("<lipvol.Viewer {} ({state})>", self.url)
    }
}

/// Starts a viewer for `renderer` on `host:port` (0: a free port); `name` labels the page.
#[pyfunction]
#[pyo3(signature = (renderer, port=0, host="127.0.0.1", name="volume"))]
pub fn _view(
    py: Python<'_>,
    renderer: &Bound<'_, PyRenderer>,
    port: u16,
    host: &str,
    name: &str,
) -> PyResult<PyViewer> {
    let scene = renderer.get().scene();
    let config = ViewerConfig {
        host: host.to_string(),
        port,
        name: name.to_string(),
        budget: renderer.get().budget().map(|budget| FrameBudget {
            budget,
            option: "max_memory",
        }),
    };
    let viewer = py
        .detach(move || Viewer::start(scene, &config))
        .map_err(PyOSError::new_err)?;
    Ok(PyViewer {
        url: viewer.url().to_string(),
        inner: Mutex::new(Some(viewer)),
    })
}
