//! The HTTP side: routes, the access guard, the JSON endpoints and the screenshot.
//!
//! Everything lives under `/TOKEN/`: the embedded page and its two files, `api/info`,
//! `api/histogram`, `api/screenshot?q=REQUEST` (a full-resolution PNG of a frame request)
//! and `ws` (frames). No route opens a file a client names: the page is compiled into the
//! binary and the only volume is the one the server started with.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use axum::Router;
use axum::body::Body;
use axum::extract::ws::WebSocketUpgrade;
use axum::extract::{Query, Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Redirect, Response};
use axum::routing::get;
use lipvol::Scene;
use serde::Deserialize;

use crate::FrameBudget;
use crate::access::Access;
use crate::frame::{png_bytes, render_request};
use crate::histogram::Histogram;
use crate::look::FieldRanges;
use crate::request::{FrameRequest, MAX_MESSAGE_BYTES, MAX_SCREENSHOT_PIXELS, MAX_SCREENSHOT_SIDE};
use crate::socket;

pub struct AppState {
    pub scene: Arc<Scene>,
    pub access: Access,
    pub info: serde_json::Value,
    pub histogram: Histogram,
    /// The volume's value and gradient ranges, for colormaps without a given range.
    pub ranges: FieldRanges,
    /// A file-name-safe label for screenshots.
    pub label: String,
    /// The memory limit frames and screenshots are checked against.
    pub budget: Option<FrameBudget>,
}

const INDEX: &str = include_str!("../assets/index.html");
const APP_JS: &str = include_str!("../assets/app.js");
const STYLE: &str = include_str!("../assets/style.css");

/// No remote scripts, styles, frames or connections: the page talks only to this server.
const CSP: &str = "default-src 'self'; img-src 'self' blob: data:; connect-src 'self'; \
                   style-src 'self'; script-src 'self'; frame-ancestors 'self' http://localhost:* http://127.0.0.1:*";

pub fn router(state: Arc<AppState>) -> Router {
    Router::new()
        .route("/{token}", get(to_slash))
        .route(
            "/{token}/",
            get(|| asset(INDEX, "text/html; charset=utf-8")),
        )
        .route(
            "/{token}/app.js",
            get(|| asset(APP_JS, "text/javascript; charset=utf-8")),
        )
        .route(
            "/{token}/style.css",
            get(|| asset(STYLE, "text/css; charset=utf-8")),
        )
        .route("/{token}/api/info", get(info))
        .route("/{token}/api/histogram", get(histogram))
        .route("/{token}/api/screenshot", get(screenshot))
        .route("/{token}/ws", get(ws))
        .fallback(|| async { (StatusCode::NOT_FOUND, "not found\n") })
        .layer(middleware::from_fn_with_state(state.clone(), guard))
        .with_state(state)
}

/// Refuses a request with a foreign Host or Origin or without the token, before routing.
async fn guard(State(state): State<Arc<AppState>>, req: Request, next: Next) -> Response {
    fn text(h: Option<&HeaderValue>) -> Option<&str> {
        h.and_then(|v| v.to_str().ok())
    }
    let headers = req.headers();
    if let Err(why) = state.access.check_headers(
        text(headers.get(header::HOST)),
        text(headers.get(header::ORIGIN)),
    ) {
        return (StatusCode::FORBIDDEN, format!("forbidden: {why}\n")).into_response();
    }
    if state.access.strip_token(req.uri().path()).is_none() {
        return (
            StatusCode::FORBIDDEN,
            "forbidden: open the URL that `lipvol view` printed (it contains the access token)\n",
        )
            .into_response();
    }
    let mut res = next.run(req).await;
    let h = res.headers_mut();
    // The token is in every URL: never send it on as a Referer.
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    res
}

async fn to_slash(req: Request) -> Redirect {
    Redirect::permanent(&format!("{}/", req.uri().path()))
}

async fn asset(body: &'static str, kind: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, kind),
            (header::CONTENT_SECURITY_POLICY, CSP),
        ],
        body,
    )
        .into_response()
}

async fn info(State(state): State<Arc<AppState>>) -> Response {
    axum::Json(state.info.clone()).into_response()
}

async fn histogram(State(state): State<Arc<AppState>>) -> Response {
    axum::Json(state.histogram.clone()).into_response()
}

async fn ws(State(state): State<Arc<AppState>>, upgrade: WebSocketUpgrade) -> Response {
    // Up to 4x the largest request is read (and answered with an error); anything larger
    // ends the connection.
    upgrade
        .max_message_size(4 * MAX_MESSAGE_BYTES)
        .max_frame_size(4 * MAX_MESSAGE_BYTES)
        .on_upgrade(move |s| socket::client(s, state))
}

#[derive(Deserialize)]
struct ScreenshotQuery {
    q: String,
}

async fn screenshot(State(state): State<Arc<AppState>>, query: Query<ScreenshotQuery>) -> Response {
    let bad = |e: String| (StatusCode::BAD_REQUEST, format!("{e}\n")).into_response();
    let req: FrameRequest = match serde_json::from_str(&query.q) {
        Ok(r) => r,
        Err(e) => return bad(format!("bad screenshot request: {e}")),
    };
    if let Err(e) = req.check(MAX_SCREENSHOT_SIDE, MAX_SCREENSHOT_PIXELS) {
        return bad(e);
    }
    let name = format!("{}-iso{}.png", state.label, req.iso);
    let st = state.clone();
    let out = tokio::task::spawn_blocking(move || {
        let never = AtomicBool::new(false);
        let r = render_request(&st.scene, &st.ranges, st.budget, &req, &never)
            .map_err(|e| e.to_string())?;
        png_bytes(&r)
    })
    .await;
    match out {
        Ok(Ok(png)) => (
            [
                (header::CONTENT_TYPE, "image/png".to_string()),
                (
                    header::CONTENT_DISPOSITION,
                    format!("attachment; filename=\"{name}\""),
                ),
            ],
            Body::from(png),
        )
            .into_response(),
        Ok(Err(e)) => bad(e),
        Err(e) => (StatusCode::INTERNAL_SERVER_ERROR, format!("{e}\n")).into_response(),
    }
}
