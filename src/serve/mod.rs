//! Front ends: `kinatlas serve`, a JSON API over the engine (every answer the document the
//! CLI prints with `--json`) and the single-page web app embedded in the binary. Requests
//! run in parallel on blocking threads, each bounded in body size, task size and time.

mod app;
mod guard;

use std::net::SocketAddr;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use axum::extract::{Request, State};
use axum::http::{header, Method, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use serde_json::{json, Value};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use crate::cancel::{Cancel, Worker};
use crate::error::{Error, Result, Wording};
use crate::library::atlas::Atlas;
use crate::task::{analyze, compare, describe, explore, linkage, motion, path, synth, Limits};

/// Longest a connection may take to send a request's head, or wait idle between requests,
/// before it is closed.
pub const READ_TIMEOUT: Duration = Duration::from_secs(5);
/// Longest a request's body may take to arrive (408 beyond).
pub const BODY_TIMEOUT: Duration = Duration::from_secs(10);
/// Requests computing at once per core: a few, so that cheap requests share the cores
/// with expensive ones (each stopped at its deadline) instead of queueing behind them.
pub const WORKERS_PER_CORE: usize = 4;
/// Most threads of one request's parallel work: with [`WORKERS_PER_CORE`] workers per core,
/// a large machine's server holds at most `32 × cores` threads, not `4 × cores²`.
pub const MAX_WORKER_THREADS: usize = 8;
/// Most connections open at once; further ones wait to be accepted.
pub const MAX_CONNECTIONS: usize = 256;

struct Server {
    atlas: Atlas,
    limits: Limits,
    /// Requests admitted (computing or waiting to).
    permits: Arc<Semaphore>,
    /// Requests computing: [`WORKERS_PER_CORE`] per core, taken in arrival order.
    workers: Arc<Workers>,
    /// The addresses requests may name in `Host` and `Origin`.
    addresses: guard::Addresses,
}

type Shared = Arc<Server>;

/// The worker pools of the requests computing, each with the threads of one request's
/// parallel work, so that cancelling a request reaches every thread computing it.
struct Workers {
    idle: Mutex<Vec<Worker>>,
    free: Arc<Semaphore>,
}

impl Workers {
    fn new(count: usize) -> Result<Workers> {
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(MAX_WORKER_THREADS);
        Ok(Workers {
            idle: Mutex::new(
                (0..count)
                    .map(|_| Worker::new(threads))
                    .collect::<Result<_>>()?,
            ),
            free: Arc::new(Semaphore::new(count)),
        })
    }

    /// An idle worker, once one is free (in arrival order).
    async fn lease(self: &Arc<Self>) -> Option<Lease> {
        let permit = self.free.clone().acquire_owned().await.ok()?;
        let worker = self
            .idle
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .pop()?;
        Some(Lease {
            worker: Some(worker),
            workers: self.clone(),
            _permit: permit,
        })
    }
}

/// A worker in use, given back when dropped (even when its work panicked).
struct Lease {
    worker: Option<Worker>,
    workers: Arc<Workers>,
    _permit: OwnedSemaphorePermit,
}

impl Drop for Lease {
    fn drop(&mut self) {
        if let Some(worker) = self.worker.take() {
            let mut idle = self
                .workers
                .idle
                .lock()
                .unwrap_or_else(PoisonError::into_inner);
            idle.push(worker);
        }
    }
}

/// Serves `atlas` on `addr` until interrupted, calling `ready` with the bound address once
/// it listens (port 0 picks a free one). Every k-d tree is loaded before the first request.
/// A connection is closed when it sends no request head within [`READ_TIMEOUT`]; at most
/// [`MAX_CONNECTIONS`] are open at once.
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
        let bound = listener.local_addr()?;
        let app = router(atlas, limits, bound)?;
        ready(bound);
        let connections = Arc::new(Semaphore::new(MAX_CONNECTIONS));
        let mut http = hyper::server::conn::http1::Builder::new();
        http.timer(TokioTimer::new())
            .header_read_timeout(READ_TIMEOUT);
        let shutdown = tokio::signal::ctrl_c();
        tokio::pin!(shutdown);
        loop {
            let permit = tokio::select! {
                permit = connections.clone().acquire_owned() => permit,
                _ = &mut shutdown => break,
            };
            let Ok(permit) = permit else { break };
            let stream = tokio::select! {
                accepted = listener.accept() => accepted,
                _ = &mut shutdown => break,
            };
            let stream = match stream {
                Ok((stream, _)) => stream,
                // Out of file descriptors or a connection reset before it was accepted:
                // nothing to answer; try again shortly.
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(20)).await;
                    continue;
                }
            };
            let connection =
                http.serve_connection(TokioIo::new(stream), TowerToHyperService::new(app.clone()));
            tokio::spawn(async move {
                let _ = connection.await;
                drop(permit);
            });
        }
        Ok::<(), Error>(())
    })
}

/// The routes: the web app at `/`, the API under `/api/`, for a server bound to `addr`
/// (requests naming another host or coming from another site's page are refused).
pub fn router(atlas: Atlas, limits: Limits, addr: SocketAddr) -> Result<Router> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let workers = WORKERS_PER_CORE * cores;
    let state = Arc::new(Server {
        permits: Arc::new(Semaphore::new(limits.max_concurrent)),
        workers: Arc::new(Workers::new(workers)?),
        addresses: guard::Addresses::new(addr),
        atlas,
        limits,
    });
    Ok(Router::new()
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
            "/api/linkage/frames",
            post(|s: State<Shared>, b| answer(s, b, |_, b, l| linkage::frames(b, l))),
        )
        .route(
            "/api/linkage/refine",
            post(|s: State<Shared>, b| answer(s, b, |_, b, l| linkage::refine(b, l))),
        )
        .route(
            "/api/analyze",
            post(|s: State<Shared>, b| answer(s, b, |_, b, l| analyze::answer(b, l))),
        )
        .route(
            "/api/export/dxf",
            post(|s: State<Shared>, b| answer(s, b, |_, b, l| explore::mechanism_dxf(b, l))),
        )
        .fallback(no_route)
        .method_not_allowed_fallback(wrong_method)
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            guard::same_site_json,
        ))
        .with_state(state))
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
        Error::Cancelled => StatusCode::SERVICE_UNAVAILABLE,
        Error::Store(_) | Error::Plot(_) | Error::Io(_) => StatusCode::INTERNAL_SERVER_ERROR,
    }
}

async fn library(State(server): State<Shared>) -> Response {
    Json(server.atlas.info()).into_response()
}

async fn wrong_method(method: Method, uri: Uri) -> Response {
    let path = uri.path();
    let takes = if path.starts_with("/api/") && path != "/api/library" {
        "POST"
    } else {
        "GET"
    };
    error(
        StatusCode::METHOD_NOT_ALLOWED,
        format!("{method} is not allowed on {path}; it takes {takes}"),
    )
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
    let body = match tokio::time::timeout(
        BODY_TIMEOUT,
        axum::body::to_bytes(request.into_body(), limit),
    )
    .await
    {
        Ok(Ok(b)) => b,
        Ok(Err(_)) => return too_large(),
        Err(_) => {
            return error(
                StatusCode::REQUEST_TIMEOUT,
                format!(
                    "the request body did not arrive within {} s",
                    BODY_TIMEOUT.as_secs()
                ),
            )
        }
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
    // Cancelled at the deadline, and when this handler is dropped: hyper drops it when the
    // client goes away, and the computation nobody waits for stops at its next check.
    let token = Cancel::new(Some(Instant::now() + timeout));
    let _cancel_when_abandoned = token.on_drop();
    let worker = server.clone();
    let job = async move {
        let Some(lease) = worker.workers.lease().await else {
            return Err(Error::Io(std::io::Error::other("no worker is left")));
        };
        tokio::task::spawn_blocking(move || {
            let _held = permit;
            let Some(threads) = lease.worker.as_ref() else {
                return Err(Error::Io(std::io::Error::other("no worker is left")));
            };
            threads.run(&token, || task(&worker.atlas, &body, &worker.limits))
        })
        .await
        .map_err(|e| Error::Io(std::io::Error::other(format!("the request failed: {e}"))))?
    };
    let timed_out = || {
        error(
            StatusCode::SERVICE_UNAVAILABLE,
            format!(
                "the request took longer than the server's limit of {} s",
                timeout.as_secs()
            ),
        )
    };
    match tokio::time::timeout(timeout, job).await {
        Ok(Ok(doc)) => Json(doc).into_response(),
        Ok(Err(Error::Cancelled)) | Err(_) => timed_out(),
        Ok(Err(e)) => error(status_of(&e), e.worded(Wording::Keys)),
    }
}
