//! One WebSocket client: frame requests in, frames out, never a queue.
//!
//! The client's slot holds only its newest request: a request that arrives while a frame
//! renders replaces whatever waited and sets the running render's cancel flag, so the
//! render stops within a tile and the newest request starts next. At most one render per
//! client runs at a time; renders use the shared rayon pool, so several clients share
//! the cores. A malformed message is answered with an error message and the client stays
//! connected.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use axum::extract::ws::{Message, WebSocket};
use serde_json::json;
use tokio::task::JoinHandle;

use crate::frame::{jpeg_message, render_request};
use crate::request::{FrameRequest, MAX_MESSAGE_BYTES};
use crate::server::AppState;

enum Failure {
    Stale,
    Message(String),
}

type Running = (u64, JoinHandle<Result<Vec<u8>, Failure>>, Arc<AtomicBool>);

pub async fn client(mut socket: WebSocket, state: Arc<AppState>) {
    let mut pending: Option<FrameRequest> = None;
    let mut running: Option<Running> = None;
    loop {
        if running.is_none()
            && let Some(req) = pending.take()
        {
            running = Some(start(&state, req));
        }
        tokio::select! {
            msg = socket.recv() => {
                let reply = match msg {
                    None | Some(Err(_)) | Some(Ok(Message::Close(_))) => break,
                    Some(Ok(Message::Text(text))) => match FrameRequest::parse(text.as_str()) {
                        Ok(req) => {
                            if let Some((_, _, cancel)) = &running {
                                cancel.store(true, Ordering::Relaxed);
                            }
                            pending = Some(req);
                            None
                        }
                        Err(e) => Some(error(seq_of(text.as_str()), &e)),
                    },
                    Some(Ok(Message::Binary(_))) => {
                        Some(error(None, "binary messages are not frame requests: send JSON text"))
                    }
                    Some(Ok(_)) => None,
                };
                if let Some(r) = reply
                    && socket.send(r).await.is_err()
                {
                    break;
                }
            }
            done = async { (&mut running.as_mut().expect("guarded").1).await }, if running.is_some() => {
                let (seq, _, _) = running.take().expect("guarded");
                let reply = match done {
                    Ok(Ok(bytes)) => Message::Binary(bytes.into()),
                    Ok(Err(Failure::Stale)) => continue,
                    Ok(Err(Failure::Message(e))) => error(Some(seq), &e),
                    Err(e) => error(Some(seq), &format!("render failed: {e}")),
                };
                if socket.send(reply).await.is_err() {
                    break;
                }
            }
        }
    }
    if let Some((_, handle, cancel)) = running {
        cancel.store(true, Ordering::Relaxed);
        let _ = handle.await;
    }
}

fn start(state: &Arc<AppState>, req: FrameRequest) -> Running {
    let cancel = Arc::new(AtomicBool::new(false));
    let (state, flag, seq) = (state.clone(), cancel.clone(), req.seq);
    let handle = tokio::task::spawn_blocking(move || {
        match render_request(&state.scene, &state.ranges, state.budget, &req, &flag) {
            Ok(r) => jpeg_message(r, req.quality).map_err(Failure::Message),
            Err(lipvol::Error::Interrupted) => Err(Failure::Stale),
            Err(e) => Err(Failure::Message(e.to_string())),
        }
    });
    (seq, handle, cancel)
}

fn error(seq: Option<u64>, message: &str) -> Message {
    Message::Text(json!({ "seq": seq, "error": message }).to_string().into())
}

/// The `seq` of a request that failed to parse, when it has one (so the page can match
/// the error to its request).
fn seq_of(text: &str) -> Option<u64> {
    if text.len() > MAX_MESSAGE_BYTES {
        return None;
    }
    serde_json::from_str::<serde_json::Value>(text)
        .ok()?
        .get("seq")?
        .as_u64()
}
