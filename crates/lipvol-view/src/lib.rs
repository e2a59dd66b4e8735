//! lipvol's browser viewer: a web server that keeps the volume and its hierarchy in this
//! process and sends the page rendered frames.
//!
//! [`Viewer::start`] binds (loopback by default), starts a tokio runtime on its own
//! thread and returns at once with the page's URL, which carries an access token. The
//! page (`assets/`, compiled in) asks for frames over a WebSocket ([`socket`]): each
//! client's newest request only, cancelled when a newer one makes it stale, answered as
//! JPEG ([`frame`]). The CLI's `lipvol view` and Python's `lipvol.view` are thin wrappers.
//!
//! - [`access`]: token, Host and Origin checks;
//! - [`request`]: the frame request (threshold, camera, size, options) and its limits;
//! - [`look`]: the surfaces, clip and colour options, as `lipvol render`'s flags;
//! - [`histogram`]: the histogram behind the threshold slider;
//! - [`server`]: routes, JSON endpoints, the PNG screenshot.

pub mod access;
pub mod frame;
pub mod histogram;
pub mod look;
pub mod request;
mod server;
mod socket;

use std::net::{SocketAddr, TcpListener};
use std::sync::Arc;
use std::thread::JoinHandle;

use lipvol::budget::MemoryBudget;
use lipvol::camera::{DEFAULT_AZIMUTH, DEFAULT_ELEVATION, DEFAULT_FOV};
use lipvol::colormap::Colormap;
use lipvol::{Camera, Method, Scene};
use serde_json::json;
use tokio::sync::oneshot;

use crate::access::Access;
use crate::server::AppState;

/// Where to listen and what to call the volume.
#[derive(Clone, Debug)]
pub struct ViewerConfig {
    /// Address to bind; anything but loopback makes the volume reachable from elsewhere.
    pub host: String,
    /// 0: any free port.
    pub port: u16,
    /// The volume's name (its file name), shown in the page and in screenshot names.
    pub name: String,
    /// The memory limit every frame and screenshot is checked against before it renders.
    pub budget: Option<FrameBudget>,
}

/// A memory limit ([`MemoryBudget`]) and the option that set it (`--max-memory`,
/// `max_memory`), named in a refusal.
#[derive(Clone, Copy, Debug)]
pub struct FrameBudget {
    pub budget: MemoryBudget,
    pub option: &'static str,
}

impl Default for ViewerConfig {
    fn default() -> Self {
        ViewerConfig {
            host: "127.0.0.1".into(),
            port: 0,
            name: "volume".into(),
            budget: None,
        }
    }
}

/// A running viewer; dropping it (or [`Viewer::close`]) stops the server.
pub struct Viewer {
    url: String,
    addr: SocketAddr,
    stop: Option<oneshot::Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl Viewer {
    /// Binds and starts serving `scene` in the background.
    pub fn start(scene: Arc<Scene>, config: &ViewerConfig) -> Result<Viewer, String> {
        let bind = format!("{}:{}", bracket(&config.host), config.port);
        let listener =
            TcpListener::bind(&bind).map_err(|e| format!("cannot listen on {bind}: {e}"))?;
        let addr = listener.local_addr().map_err(|e| e.to_string())?;
        listener
            .set_nonblocking(true)
            .map_err(|e| format!("cannot listen on {bind}: {e}"))?;
        let token = access::new_token()?;
        let access = Access::new(token.clone(), &config.host, addr.port());
        let url = format!("http://{}:{}/{token}/", bracket(&config.host), addr.port());
        let histogram = histogram::histogram(scene.volume());
        let info = info(&scene, &config.name, &histogram)?;
        let state = Arc::new(AppState {
            label: label(&config.name),
            ranges: look::FieldRanges::with_value_range((histogram.lo, histogram.hi)),
            scene,
            access,
            info,
            histogram,
            budget: config.budget,
        });
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .thread_name("lipvol-view")
            .enable_all()
            .build()
            .map_err(|e| format!("cannot start the server's runtime: {e}"))?;
        let (stop, stopped) = oneshot::channel::<()>();
        let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<(), String>>();
        let thread = std::thread::Builder::new()
            .name("lipvol-view".into())
            .spawn(move || {
                runtime.block_on(async move {
                    let listener = match tokio::net::TcpListener::from_std(listener) {
                        Ok(l) => l,
                        Err(e) => {
                            let _ = ready_tx.send(Err(e.to_string()));
                            return;
                        }
                    };
                    let _ = ready_tx.send(Ok(()));
                    let app = server::router(state);
                    let _ = axum::serve(listener, app)
                        .with_graceful_shutdown(async {
                            let _ = stopped.await;
                        })
                        .await;
                });
                // Open WebSockets would hold a graceful shutdown forever: drop them.
                runtime.shutdown_background();
            })
            .map_err(|e| format!("cannot start the server thread: {e}"))?;
        ready_rx
            .recv()
            .map_err(|_| "the server thread stopped at start".to_string())??;
        Ok(Viewer {
            url,
            addr,
            stop: Some(stop),
            thread: Some(thread),
        })
    }

    /// The page's address, with the access token.
    pub fn url(&self) -> &str {
        &self.url
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Blocks until the server stops (for a command that serves until Ctrl-C).
    pub fn wait(mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }

    /// Stops the server: new connections are refused at once, open ones are dropped.
    pub fn close(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Viewer {
    fn drop(&mut self) {
        self.close();
    }
}

/// `::1` as `[::1]` for URLs and bind addresses.
fn bracket(host: &str) -> String {
    if host.contains(':') && !host.starts_with('[') {
        format!("[{host}]")
    } else {
        host.to_string()
    }
}

/// The volume's name reduced to characters safe in a file name and a header.
fn label(name: &str) -> String {
    let stem = std::path::Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let clean: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .take(64)
        .collect();
    if clean.is_empty() {
        "volume".into()
    } else {
        clean
    }
}

/// What the page needs to know at start: the volume, the defaults, the methods, the limits.
fn info(
    scene: &Scene,
    name: &str,
    histogram: &histogram::Histogram,
) -> Result<serde_json::Value, String> {
    let grid = scene.grid();
    let centre = grid.centre();
    let distance = request::default_distance(grid).map_err(|e| e.to_string())?;
    let (lo, hi) = grid.world_bounds();
    // Each colormap's colours at 9 even steps, for the page's legend (a CSS gradient).
    let colormaps: Vec<_> = Colormap::ALL
        .iter()
        .map(|m| {
            let stops: Vec<[u8; 3]> = (0..9)
                .map(|i| lipvol::color::rgb8(m.at(i as f64 / 8.0)))
                .collect();
            json!({ "name": m.name(), "stops": stops })
        })
        .collect();
    let methods: Vec<_> = Method::ALL
        .iter()
        .map(|m| json!({ "name": m.name(), "exact": m.is_exact() }))
        .collect();
    Ok(json!({
        "name": name,
        "version": env!("CARGO_PKG_VERSION"),
        "dims": grid.dims,
        "spacing": grid.spacing,
        "origin": grid.origin,
        "dtype": scene.volume().dtype().name(),
        "value_range": [histogram.lo, histogram.hi],
        "centre": centre,
        "default_distance": distance,
        "framing_height": Camera::framing_height(grid),
        "defaults": {
            "iso": histogram.otsu(),
            "azimuth": DEFAULT_AZIMUTH,
            "elevation": DEFAULT_ELEVATION,
            "fov": DEFAULT_FOV,
            "method": Method::DEFAULT.name(),
            "step": lipvol::method::MethodOptions::DEFAULT_STEP,
            "options": serde_json::to_value(request::RenderOptions::default()).map_err(|e| e.to_string())?,
        },
        "methods": methods,
        "world_bounds": [lo, hi],
        "colormaps": colormaps,
        "limits": {
            "max_frame_side": request::MAX_FRAME_SIDE,
            "max_screenshot_side": request::MAX_SCREENSHOT_SIDE,
            "zoom": request::ZOOM_RANGE,
            "max_surfaces": look::MAX_SURFACES,
            "max_clip_planes": look::MAX_CLIP_PLANES,
            "max_ao_rays": request::MAX_AO_RAYS,
        },
    }))
}
