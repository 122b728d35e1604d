//! Front ends: `kinatlas serve`, a JSON API over the engine (every answer the document the
//! CLI prints with `--json`) and the single-page web app embedded in the binary. Requests
//! run in parallel on blocking threads, each bounded in body size, task size and time.

mod app;

use std::net::SocketAddr;
use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{header, Method, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde_json::{json, Value};
use tokio::sync::Semaphore;

use crate::error::{Error, Result, Wording};
use crate::library::atlas::Atlas;
use crate::task::{compare, describe, explore, motion, path, synth, Limits};

struct Server {
    atlas: Atlas,
    limits: Limits,
    /// Requests admitted (computing or waiting to).
    permits: Arc<Semaphore>,
    /// Requests computing: one per core, taken in arrival order, so a burst of requests is
    /// answered first come first served instead of all slowing down together.
    workers: Arc<Semaphore>,
}

type Shared = Arc<Server>;

/// Serves `atlas` on `addr` until interrupted, calling `ready` with the bound address once
/// it listens (port 0 picks a free one). Every k-d tree is loaded before the first request.
pub fn serve(
    atlas: Atlas,
    addr: SocketAddr,
    limits: Limits,
    ready: impl FnOnce(SocketAddr),
) -> Result<()> {
    atlas.load_indexes()?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(addr).await?;
        ready(listener.local_addr()?);
        let shutdown = async {
            let _ = tokio::signal::ctrl_c().await;
        };
        axum::serve(listener, router(atlas, limits))
            .with_graceful_shutdown(shutdown)
            .await
    })?;
    Ok(())
}

/// The routes: the web app at `/`, the API under `/api/`.
pub fn router(atlas: Atlas, limits: Limits) -> Router {
    let state = Arc::new(Server {
        permits: Arc::new(Semaphore::new(limits.max_concurrent)),
        workers: Arc::new(Semaphore::new(
            std::thread::available_parallelism().map_or(1, |n| n.get()),
        )),
        atlas,
        limits,
    });
    Router::new()
        .route("/", get(app::index))
        .route("/app/{file}", get(app::file))
        .route("/api/library", get(library))
        .route(
            "/api/query/path",
            post(|s: State<Shared>, b| answer(s, b, path::answer)),
        )
        .route(
            "/api/query/motion",
            post(|s: State<Shared>, b| answer(s, b, motion::answer)),
        )
        .route(
            "/api/synth/fourbar",
            post(|s: State<Shared>, b| answer(s, b, |a, b, l| synth::answer(Some(a), b, l))),
        )
        .route(
            "/api/describe",
            post(|s: State<Shared>, b| answer(s, b, |_, b, l| describe::answer(b, l))),
        )
        .route(
            "/api/compare",
            post(|s: State<Shared>, b| answer(s, b, compare::answer)),
        )
        .route(
            "/api/task/read",
            post(|s: State<Shared>, b| answer(s, b, |_, b, l| explore::read(b, l))),
        )
        .route(
            "/api/motion/point",
            post(|s: State<Shared>, b| answer(s, b, |_, b, l| explore::motion_point(b, l))),
        )
        .route(
            "/api/motion/assemble",
            post(|s: State<Shared>, b| answer(s, b, |_, b, l| explore::motion_assemble(b, l))),
        )
        .route(
            "/api/motion/frames",
            post(|s: State<Shared>, b| answer(s, b, |_, b, l| explore::motion_frames(b, l))),
        )
        .route(
            "/api/mechanism/frames",
            post(|s: State<Shared>, b| answer(s, b, |_, b, _| explore::mechanism_frames(b))),
        )
        .route(
            "/api/export/dxf",
            post(|s: State<Shared>, b| answer(s, b, |_, b, _| explore::mechanism_dxf(b))),
        )
        .fallback(no_route)
        .with_state(state)
}

/// `{"error": message}` with `status`.
fn error(status: StatusCode, message: impl std::fmt::Display) -> Response {
    (status, Json(json!({ "error": message.to_string() }))).into_response()
}

/// The status an engine error is answered with.
fn status_of(e: &Error) -> StatusCode {
    match e {
        Error::Input { .. }
        | Error::Degenerate(_)
        | Error::InvalidMechanism(_)
        | Error::InvalidOption(_)
        | Error::Option { .. }
        | Error::Output { .. } => StatusCode::BAD_REQUEST,
        Error::TooLarge(_) => StatusCode::PAYLOAD_TOO_LARGE,
        Error::Store(_) | Error::Plot(_) | Error::Io(_) => StatusCode::INTERNAL_SERVER_ERROR,
    }
}

async fn library(State(server): State<Shared>) -> Response {
    Json(server.atlas.info()).into_response()
}

async fn no_route(method: Method, uri: Uri) -> Response {
    error(
        StatusCode::NOT_FOUND,
        format!("no such route: {method} {}", uri.path()),
    )
}

/// Runs `task` on the request body on a blocking thread, within the concurrency and time
/// limits, and answers its document or its error.
async fn answer(
    State(server): State<Shared>,
    request: Request,
    task: fn(&Atlas, &Value, &Limits) -> Result<Value>,
) -> Response {
    let limit = server.limits.max_body_bytes;
    let too_large = || {
        error(
            StatusCode::PAYLOAD_TOO_LARGE,
            format!("too large: the request body exceeds {limit} bytes"),
        )
    };
    // Refused from its announced length before any of it is read.
    let announced = request
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok()?.parse::<u64>().ok());
    if announced.is_some_and(|n| n > limit as u64) {
        return too_large();
    }
    let body = match axum::body::to_bytes(request.into_body(), limit).await {
        Ok(b) => b,
        Err(_) => return too_large(),
    };
    let body: Value = match serde_json::from_slice(&body) {
        Ok(v @ Value::Object(_)) => v,
        Ok(_) => {
            return error(
                StatusCode::BAD_REQUEST,
                "the request body must be a JSON object",
            )
        }
        Err(e) => return error(StatusCode::BAD_REQUEST, format!("invalid JSON: {e}")),
    };
    let Ok(permit) = server.permits.clone().try_acquire_owned() else {
        let n = server.limits.max_concurrent;
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            format!("busy: {n} requests are computing; try again"),
        );
    };
    let timeout = server.limits.timeout;
    let worker = server.clone();
    let job = async move {
        let slot = worker.workers.clone().acquire_owned().await;
        tokio::task::spawn_blocking(move || {
            let _held = (permit, slot);
            task(&worker.atlas, &body, &worker.limits)
        })
        .await
    };
    match tokio::time::timeout(timeout, job).await {
        Ok(Ok(Ok(doc))) => Json(doc).into_response(),
        Ok(Ok(Err(e))) => error(status_of(&e), e.worded(Wording::Keys)),
        Ok(Err(e)) => error(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("the request failed: {e}"),
        ),
        Err(_) => error(
            StatusCode::SERVICE_UNAVAILABLE,
            format!(
                "the request took longer than the server's limit of {} s",
                timeout.as_secs()
            ),
        ),
    }
}
