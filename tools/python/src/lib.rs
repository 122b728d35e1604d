//! `kinatlas._native`: the engine's front-end calls for Python. Each function takes the
//! HTTP API's request document (`{"points": ..., "options": {...}}`) as JSON text, makes
//! the same call the server makes (the task layer, `kinatlas::task`), and answers the CLI's
//! `--json` document as JSON text; `kinatlas/__init__.py` turns arrays and keyword options into the
//! request and the answer into a dict. The GIL is released while the engine computes.
//!
//! Every long call runs on a thread of its own while the calling thread waits without the
//! GIL and looks at Python's signals every [`SIGNAL_POLL`]: a signal handler that raises
//! (Ctrl-C's `KeyboardInterrupt`) cancels the work, which stops at its next step, and the
//! call raises. Queries stop through the engine's own cancellation ([`kinatlas::cancel`]:
//! they run on a [`Worker`] under a [`Cancel`] token); builds stop at their next progress
//! event, unwinding (without the panic hook) out of the engine, which removes its partial
//! file on the way.

use std::cell::OnceCell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::sync::{Mutex, PoisonError};
use std::time::Duration;

use kinatlas::cancel::{Cancel, Worker};
use kinatlas::error::Wording;
use kinatlas::input::{read_task as read_task_file, TaskKind};
use kinatlas::kinematics::geom::Point;
use kinatlas::library::atlas::{default_library_path, Atlas, DefaultLibrary};
use kinatlas::library::build::{build as build_library, build_shard};
use kinatlas::library::file::LibraryFile;
use kinatlas::library::index::Neighbour;
use kinatlas::library::info::{Entry, LibraryInfo};
use kinatlas::library::mechanism::Mechanism;
use kinatlas::library::preset::Preset;
use kinatlas::library::progress::BuildEvent;
use kinatlas::library::shard::{within_radius, Shard, ShardSpec};
use kinatlas::library::shard_set::{write_manifest, Manifest};
use kinatlas::library::yields::{
    count_yields as count_family_yields, family_blocks, YieldCount, YieldTable, YIELD_BLOCK,
};
use kinatlas::limits::{within, THREADS};
use kinatlas::report::svg::drawing_svg;
use kinatlas::shape::descriptor::DescriptorKind;
use kinatlas::task::{
    analyze as analyze_task, describe as describe_task, explore, motion, path, synth, Limits,
};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use serde_json::Value;

create_exception!(
    _native,
    Error,
    PyException,
    "A task, option or library kinatlas refuses; the message is the command line's."
);

/// The engine's error as a Python [`Error`], naming options by their keywords.
fn raise(e: kinatlas::Error) -> PyErr {
    Error::new_err(e.worded(Wording::Keys))
}

/// A request document: a JSON object.
fn request(body: &str) -> PyResult<Value> {
    match serde_json::from_str(body) {
        Ok(v @ Value::Object(_)) => Ok(v),
        Ok(_) => Err(Error::new_err("the request must be a JSON object")),
        Err(e) => Err(Error::new_err(format!("invalid request: {e}"))),
    }
}

/// How often a waiting call looks at Python's signals.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs `work` on a thread of its own under a cancellation token while this thread waits
/// without the GIL, looking at Python's signals every [`SIGNAL_POLL`]. A signal handler
/// that raises cancels the token; once `work` has stopped, its exception is raised.
fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&Cancel) -> PyResult<T> + Send,
) -> PyResult<T> {
    let token = Cancel::new(None);
    let (send, mut receive) = channel();
    std::thread::scope(|scope| {
        let shared = &token;
        scope.spawn(move || {
            let _ = send.send(work(shared));
        });
        loop {
            // The receiver goes into the wait and comes back: it is not `Sync`.
            let (got, back) = py.detach(move || (receive.recv_timeout(SIGNAL_POLL), receive));
            receive = back;
            match got {
                Ok(answer) => return answer,
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(signal) = py.check_signals() {
                        token.cancel();
                        let _ = py.detach(move || receive.recv());
                        return Err(signal);
                    }
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(Error::new_err("the computation ended without an answer"))
                }
            }
        }
    })
}

thread_local! {
    /// The engine's worker of the Python thread calling (its threads see the token of the
    /// call they run): made on the thread's first query, one per calling thread so that
    /// threads querying at once cancel only their own work.
    static WORKER: OnceCell<Worker> = const { OnceCell::new() };
}

/// Runs `work` on the calling thread's [`Worker`] under the call's token, interruptibly.
fn on_worker<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> kinatlas::Result<T> + Send,
) -> PyResult<T> {
    WORKER.with(|cell| {
        if cell.get().is_none() {
            let threads = std::thread::available_parallelism().map_or(1, usize::from);
            let _ = cell.set(Worker::new(threads).map_err(raise)?);
        }
        let worker = cell
            .get()
            .ok_or_else(|| Error::new_err("no worker threads"))?;
        interruptible(py, |token| worker.run(token, work).map_err(raise))
    })
}

/// Runs `task` on the request `body` without the GIL, interruptibly; its document as JSON
/// text.
fn answer(
    py: Python<'_>,
    body: &str,
    task: impl FnOnce(&Value, &Limits) -> kinatlas::Result<Value> + Send,
) -> PyResult<String> {
    let body = request(body)?;
    on_worker(py, || {
        task(&body, &Limits::cli()).map(|doc| doc.to_string())
    })
}

/// The payload a build's progress callback unwinds with to stop the build.
struct Stopped;

/// The stage, name, done and total of a build event, for the Python callback: a family
/// being generated (its entries so far, of its target or candidates), or one of the four
/// descriptor kinds being indexed (kinds done, of 4).
type Event = (&'static str, String, usize, Option<usize>);

/// Runs the build `run` interruptibly, reporting its events to `progress` (a Python
/// callable taking the [`Event`] tuple). Cancelled, or when `progress` raises, the build
/// stops at its next event; the callback's exception is then raised.
fn building<T: Send>(
    py: Python<'_>,
    progress: Option<Py<PyAny>>,
    run: impl FnOnce(&(dyn Fn(BuildEvent<'_>) + Sync)) -> kinatlas::Result<T> + Send,
) -> PyResult<T> {
    interruptible(py, |token| {
        let failed: Mutex<Option<PyErr>> = Mutex::new(None);
        let family: Mutex<(String, Option<usize>, usize)> = Mutex::new((String::new(), None, 0));
        let on_event = |event: BuildEvent<'_>| {
            if token.is_cancelled() {
                resume_unwind(Box::new(Stopped));
            }
            let Some(callback) = &progress else {
                return;
            };
            let reported: Event = {
                let mut at = family.lock().unwrap_or_else(PoisonError::into_inner);
                match event {
                    BuildEvent::Family { name, expected } => {
                        at.0 = name.to_string();
                        at.1 = expected;
                        ("generate", name.to_string(), 0, expected)
                    }
                    BuildEvent::Entries(n) => ("generate", at.0.clone(), n, at.1),
                    BuildEvent::Indexing(kind) => {
                        at.2 += 1;
                        ("index", kind.name().to_string(), (at.2 - 1) % 4, Some(4))
                    }
                }
            };
            if let Err(e) = Python::attach(|py| callback.call1(py, reported).map(drop)) {
                *failed.lock().unwrap_or_else(PoisonError::into_inner) = Some(e);
                resume_unwind(Box::new(Stopped));
            }
        };
        match catch_unwind(AssertUnwindSafe(|| run(&on_event))) {
            Ok(built) => built.map_err(raise),
            Err(payload) if payload.is::<Stopped>() => Err(failed
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .take()
                .unwrap_or_else(|| raise(kinatlas::Error::Cancelled))),
            Err(payload) => resume_unwind(payload),
        }
    })
}

/// Opens the library at `path`; with none, the default library, built first (as the CLI
/// does on first use, reporting to `progress`) when it does not exist yet or was built from
/// an older default preset.
fn open(py: Python<'_>, path: Option<PathBuf>, progress: Option<Py<PyAny>>) -> PyResult<Atlas> {
    let file = match path {
        Some(p) => p,
        None => {
            let file = default_library_path();
            if let Some(notice) = DefaultLibrary::of(&file).notice(&file) {
                eprintln!("kinatlas: {notice}");
                let preset = Preset::named("default").map_err(raise)?;
                building(py, progress, |on_event| {
                    build_library(&preset, &file, on_event)
                })?;
            }
            file
        }
    };
    py.detach(|| Atlas::open(&file)).map_err(raise)
}

/// An opened library: its SQLite file, with its k-d trees loaded on first use and shared by
/// every thread that queries it.
#[pyclass(frozen, module = "kinatlas._native")]
struct Library {
    atlas: Atlas,
}

#[pymethods]
impl Library {
    /// Opens the library file `path` (default: the default library, built on first use,
    /// reporting to `progress`).
    #[staticmethod]
    #[pyo3(signature = (path=None, progress=None))]
    fn open(
        py: Python<'_>,
        path: Option<PathBuf>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<Library> {
        let atlas = open(py, path, progress)?;
        Ok(Library { atlas })
    }

    /// The library file.
    #[getter]
    fn path(&self) -> PathBuf {
        self.atlas.path().to_path_buf()
    }

    /// `info --json` as JSON text.
    fn info(&self) -> PyResult<String> {
        serde_json::to_string(self.atlas.info()).map_err(|e| Error::new_err(e.to_string()))
    }

    /// `query path --json` for the request `body`.
    fn query_path(&self, py: Python<'_>, body: &str) -> PyResult<String> {
        answer(py, body, |b, l| path::answer(&self.atlas, b, l))
    }

    /// `query motion --json` for the request `body`.
    fn query_motion(&self, py: Python<'_>, body: &str) -> PyResult<String> {
        answer(py, body, |b, l| motion::answer(&self.atlas, b, l))
    }

    /// `synth fourbar --json` for the request `body`, seeded from this library with
    /// `"method": "library"`.
    fn synth_fourbar(&self, py: Python<'_>, body: &str) -> PyResult<String> {
        answer(py, body, |b, l| synth::answer(Some(&self.atlas), b, l))
    }

    /// A library over `shards`: Python objects answering the [`Shard`] calls (as
    /// [`ShardFile`] does, or a proxy of one reached elsewhere), every shard of one set in
    /// any order, checked against the manifest `manifest` when given. `path` names the
    /// library in answers and errors. Queries call the shards with the GIL taken again.
    #[staticmethod]
    #[pyo3(signature = (path, shards, manifest=None))]
    fn from_shards(
        py: Python<'_>,
        path: PathBuf,
        shards: Vec<Py<PyAny>>,
        manifest: Option<PathBuf>,
    ) -> PyResult<Library> {
        let manifest = match manifest {
            Some(m) => Some(py.detach(|| Manifest::read(&m)).map_err(raise)?),
            None => None,
        };
        let mut parts: Vec<Box<dyn Shard>> = Vec::with_capacity(shards.len());
        for (i, object) in shards.into_iter().enumerate() {
            let text: String = object.call_method0(py, "info")?.extract(py)?;
            let info: LibraryInfo = serde_json::from_str(&text)
                .map_err(|e| Error::new_err(format!("shard {i}: info(): {e}")))?;
            parts.push(Box::new(PyShard { object, info }));
        }
        let atlas = py
            .detach(|| Atlas::from_shards(&path, manifest.as_ref(), parts))
            .map_err(raise)?;
        Ok(Library { atlas })
    }

    fn __repr__(&self) -> String {
        format!(
            "Library({:?}, entries={})",
            self.atlas.path().display().to_string(),
            self.atlas.info().entries
        )
    }
}

/// A descriptor kind by name.
fn kind(name: &str) -> PyResult<DescriptorKind> {
    name.parse().map_err(raise)
}

fn json_text<T: serde::Serialize>(value: &T) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| Error::new_err(e.to_string()))
}

/// Neighbours as `(id, distance)` pairs.
fn pairs(near: Vec<Neighbour>) -> Vec<(u32, f32)> {
    near.into_iter().map(|n| (n.entry, n.distance)).collect()
}

/// One library file (a whole library or one shard of a set), opened to answer the
/// [`Shard`] calls: what a worker holding a shard serves. Kinds are descriptor names;
/// neighbours are `(id, distance)` pairs ranked by `(distance, id)`; `info` and `entries`
/// answer JSON text. The GIL is released while the file answers.
#[pyclass(frozen, module = "kinatlas._native")]
struct ShardFile {
    file: LibraryFile,
}

#[pymethods]
impl ShardFile {
    #[staticmethod]
    fn open(py: Python<'_>, path: PathBuf) -> PyResult<ShardFile> {
        let file = py.detach(|| LibraryFile::open(&path)).map_err(raise)?;
        Ok(ShardFile { file })
    }

    #[getter]
    fn path(&self) -> PathBuf {
        self.file.path().to_path_buf()
    }

    /// `info --json` of this file as JSON text (with its place in a set).
    fn info(&self) -> PyResult<String> {
        json_text(self.file.info())
    }

    fn load(&self, py: Python<'_>, kind_name: &str) -> PyResult<usize> {
        let kind = kind(kind_name)?;
        py.detach(|| Shard::load(&self.file, kind)).map_err(raise)
    }

    fn nearest(
        &self,
        py: Python<'_>,
        kind_name: &str,
        query: Vec<f32>,
        k: usize,
    ) -> PyResult<Vec<(u32, f32)>> {
        let kind = kind(kind_name)?;
        py.detach(|| Shard::nearest(&self.file, kind, &query, k))
            .map(pairs)
            .map_err(raise)
    }

    fn family_nearest(
        &self,
        py: Python<'_>,
        kind_name: &str,
        family: &str,
        query: Vec<f32>,
        k: usize,
    ) -> PyResult<Vec<(u32, f32)>> {
        let kind = kind(kind_name)?;
        py.detach(|| Shard::family_nearest(&self.file, kind, family, &query, k))
            .map(pairs)
            .map_err(raise)
    }

    /// `nearest` for each of `queries`, in one call.
    fn nearest_many(
        &self,
        py: Python<'_>,
        kind_name: &str,
        queries: Vec<Vec<f32>>,
        k: usize,
    ) -> PyResult<Vec<Vec<(u32, f32)>>> {
        let kind = kind(kind_name)?;
        py.detach(|| Shard::nearest_many(&self.file, kind, &queries, k))
            .map(|lists| lists.into_iter().map(pairs).collect())
            .map_err(raise)
    }

    /// `nearest_many` with query `i` searched within `radius[i]` of it only.
    fn nearest_many_within(
        &self,
        py: Python<'_>,
        kind_name: &str,
        queries: Vec<Vec<f32>>,
        k: usize,
        radius: Vec<f32>,
    ) -> PyResult<Vec<Vec<(u32, f32)>>> {
        let kind = kind(kind_name)?;
        py.detach(|| Shard::nearest_many_within(&self.file, kind, &queries, k, &radius))
            .map(|lists| lists.into_iter().map(pairs).collect())
            .map_err(raise)
    }

    /// For each of `queries`, the distance to some entry near it (one descent of the tree).
    fn probe_many(
        &self,
        py: Python<'_>,
        kind_name: &str,
        queries: Vec<Vec<f32>>,
    ) -> PyResult<Vec<f32>> {
        let kind = kind(kind_name)?;
        py.detach(|| Shard::probe_many(&self.file, kind, &queries))
            .map_err(raise)
    }

    /// `family_nearest` for each of `queries`, in one call.
    fn family_nearest_many(
        &self,
        py: Python<'_>,
        kind_name: &str,
        family: &str,
        queries: Vec<Vec<f32>>,
        k: usize,
    ) -> PyResult<Vec<Vec<(u32, f32)>>> {
        let kind = kind(kind_name)?;
        py.detach(|| Shard::family_nearest_many(&self.file, kind, family, &queries, k))
            .map(|lists| lists.into_iter().map(pairs).collect())
            .map_err(raise)
    }

    /// The entries `ids` as a JSON list of `{"id", "family", "params", "class"}`.
    fn entries(&self, py: Python<'_>, ids: Vec<u32>) -> PyResult<String> {
        let entries = py
            .detach(|| Shard::entries(&self.file, &ids))
            .map_err(raise)?;
        json_text(&entries)
    }

    fn vectors(&self, py: Python<'_>, kind_name: &str) -> PyResult<Vec<f32>> {
        let kind = kind(kind_name)?;
        py.detach(|| Shard::vectors(&self.file, kind))
            .map_err(raise)
    }

    fn family_vectors(&self, py: Python<'_>, kind_name: &str) -> PyResult<Vec<(u32, Vec<f32>)>> {
        let kind = kind(kind_name)?;
        py.detach(|| Shard::family_vectors(&self.file, kind))
            .map_err(raise)
    }

    fn __repr__(&self) -> String {
        format!("ShardFile({:?})", self.file.path().display().to_string())
    }
}

/// A [`Shard`] answered by a Python object with [`ShardFile`]'s methods (a local file or a
/// proxy of a remote one); each call takes the GIL.
struct PyShard {
    object: Py<PyAny>,
    info: LibraryInfo,
}

impl PyShard {
    /// Calls `method` with `args` on the object, holding the GIL; its answer as `T`.
    fn call<A, T>(&self, method: &str, args: A) -> kinatlas::Result<T>
    where
        A: for<'py> pyo3::call::PyCallArgs<'py>,
        T: for<'a, 'py> FromPyObject<'a, 'py, Error = PyErr>,
    {
        Python::attach(|py| {
            let answer = self.object.bind(py).call_method1(method, args)?;
            answer.extract::<T>()
        })
        .map_err(|e| self.error(method, e))
    }

    /// Whether the object has `method` (the optional calls fall back to the others).
    fn has(&self, method: &str) -> bool {
        Python::attach(|py| self.object.bind(py).hasattr(method).unwrap_or(false))
    }

    fn error(&self, method: &str, detail: impl std::fmt::Display) -> kinatlas::Error {
        let place = self
            .info
            .shard
            .as_ref()
            .map_or_else(|| "1/1".to_string(), |p| format!("{}/{}", p.index, p.count));
        kinatlas::Error::Io(std::io::Error::other(format!(
            "shard {place}: {method}: {detail}"
        )))
    }
}

fn neighbours(pairs: Vec<(u32, f32)>) -> Vec<Neighbour> {
    pairs
        .into_iter()
        .map(|(entry, distance)| Neighbour { entry, distance })
        .collect()
}

impl Shard for PyShard {
    fn info(&self) -> &LibraryInfo {
        &self.info
    }

    fn load(&self, kind: DescriptorKind) -> kinatlas::Result<usize> {
        self.call("load", (kind.name(),))
    }

    fn nearest(
        &self,
        kind: DescriptorKind,
        query: &[f32],
        k: usize,
    ) -> kinatlas::Result<Vec<Neighbour>> {
        self.call("nearest", (kind.name(), query.to_vec(), k))
            .map(neighbours)
    }

    fn family_nearest(
        &self,
        kind: DescriptorKind,
        family: &str,
        query: &[f32],
        k: usize,
    ) -> kinatlas::Result<Vec<Neighbour>> {
        self.call("family_nearest", (kind.name(), family, query.to_vec(), k))
            .map(neighbours)
    }

    fn nearest_many(
        &self,
        kind: DescriptorKind,
        queries: &[Vec<f32>],
        k: usize,
    ) -> kinatlas::Result<Vec<Vec<Neighbour>>> {
        let lists: Vec<Vec<(u32, f32)>> =
            self.call("nearest_many", (kind.name(), queries.to_vec(), k))?;
        Ok(lists.into_iter().map(neighbours).collect())
    }

    fn nearest_many_within(
        &self,
        kind: DescriptorKind,
        queries: &[Vec<f32>],
        k: usize,
        radius: &[f32],
    ) -> kinatlas::Result<Vec<Vec<Neighbour>>> {
        if !self.has("nearest_many_within") {
            return Ok(within_radius(self.nearest_many(kind, queries, k)?, radius));
        }
        let lists: Vec<Vec<(u32, f32)>> = self.call(
            "nearest_many_within",
            (kind.name(), queries.to_vec(), k, radius.to_vec()),
        )?;
        Ok(lists.into_iter().map(neighbours).collect())
    }

    fn probe_many(&self, kind: DescriptorKind, queries: &[Vec<f32>]) -> kinatlas::Result<Vec<f32>> {
        if !self.has("probe_many") {
            return Ok(vec![f32::INFINITY; queries.len()]);
        }
        self.call("probe_many", (kind.name(), queries.to_vec()))
    }

    fn family_nearest_many(
        &self,
        kind: DescriptorKind,
        family: &str,
        queries: &[Vec<f32>],
        k: usize,
    ) -> kinatlas::Result<Vec<Vec<Neighbour>>> {
        let lists: Vec<Vec<(u32, f32)>> = self.call(
            "family_nearest_many",
            (kind.name(), family, queries.to_vec(), k),
        )?;
        Ok(lists.into_iter().map(neighbours).collect())
    }

    fn entries(&self, ids: &[u32]) -> kinatlas::Result<Vec<Entry>> {
        let text: String = self.call("entries", (ids.to_vec(),))?;
        serde_json::from_str(&text).map_err(|e| self.error("entries", e))
    }

    fn vectors(&self, kind: DescriptorKind) -> kinatlas::Result<Vec<f32>> {
        self.call("vectors", (kind.name(),))
    }

    fn family_vectors(&self, kind: DescriptorKind) -> kinatlas::Result<Vec<(u32, Vec<f32>)>> {
        self.call("family_vectors", (kind.name(),))
    }
}

/// Writes the manifest `manifest` of the shard files `files` (any order), checked to make
/// one complete set; the manifest as JSON text.
#[pyfunction]
fn write_shard_set(py: Python<'_>, manifest: PathBuf, files: Vec<PathBuf>) -> PyResult<String> {
    let written = py
        .detach(|| write_manifest(&manifest, &files))
        .map_err(raise)?;
    json_text(&written)
}

/// The shard files the manifest `manifest` lists, in shard order, resolved against its
/// folder.
#[pyfunction]
fn shard_set_files(py: Python<'_>, manifest: PathBuf) -> PyResult<Vec<PathBuf>> {
    py.detach(|| Manifest::read(&manifest).map(|m| m.files(&manifest)))
        .map_err(raise)
}

/// `describe --json` for the request `body`.
#[pyfunction]
fn describe(py: Python<'_>, body: &str) -> PyResult<String> {
    answer(py, body, describe_task::answer)
}

/// `analyze --json` for the request `body` (`{"mechanism", "points", "options"}`).
#[pyfunction]
fn analyze(py: Python<'_>, body: &str) -> PyResult<String> {
    answer(py, body, analyze_task::answer)
}

/// `synth fourbar --json` for the request `body`, with no library (methods `anneal`, `grid`).
#[pyfunction]
fn synth_fourbar(py: Python<'_>, body: &str) -> PyResult<String> {
    answer(py, body, |b, l| synth::answer(None, b, l))
}

/// The task file `path` read by the engine's task-file reader: `{"kind": "path", "points"}`
/// or `{"kind": "motion", "poses"}` (angles in radians) as JSON text; `kind` (`"path"` or
/// `"motion"`) says which the file must hold, else it is told from the file.
#[pyfunction]
#[pyo3(signature = (path, kind=None))]
fn read_task(py: Python<'_>, path: PathBuf, kind: Option<&str>) -> PyResult<String> {
    let kind: Option<TaskKind> = kind.map(str::parse).transpose().map_err(raise)?;
    let task = py.detach(|| read_task_file(&path, kind)).map_err(raise)?;
    Ok(explore::task_document(&task).to_string())
}

/// Builds `preset` (or its shard `shard`, `I/N`, starting where the yield table `yields`,
/// JSON text, says when given) into `out` (written atomically) on `threads` workers
/// (default: all cores); `build --json` as JSON text.
#[pyfunction]
#[pyo3(signature = (preset, out, threads=None, shard=None, yields=None, progress=None))]
fn build(
    py: Python<'_>,
    preset: &str,
    out: PathBuf,
    threads: Option<usize>,
    shard: Option<String>,
    yields: Option<String>,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    building(py, progress, |on_event| {
        build_into(
            preset,
            &out,
            threads,
            shard.as_deref(),
            yields.as_deref(),
            on_event,
        )
    })
}

fn build_into(
    preset: &str,
    out: &Path,
    threads: Option<usize>,
    shard: Option<&str>,
    yields: Option<&str>,
    on_event: &(dyn Fn(BuildEvent<'_>) + Sync),
) -> kinatlas::Result<String> {
    let preset = Preset::named(preset)?;
    let spec = shard.map(ShardSpec::parse).transpose()?;
    let table = yields
        .map(|t| YieldTable::from_json(t, "yields"))
        .transpose()?;
    if table.is_some() && spec.is_none() {
        return Err(kinatlas::Error::InvalidOption(
            "yields are for a shard build: give shard=\"I/N\" too".into(),
        ));
    }
    let threads = threads.map(|n| within("threads", n, THREADS)).transpose()?;
    let pool = rayon_pool(threads)?;
    let summary = pool.install(|| match spec {
        Some(spec) => build_shard(&preset, spec, table.as_ref(), out, on_event),
        None => build_library(&preset, out, on_event),
    })?;
    serde_json::to_string(&summary).map_err(|e| kinatlas::Error::Io(std::io::Error::other(e)))
}

/// Counts the entries each block of candidates `blocks` (`(first, end)`; all of the family
/// when `None`) of `family` of `preset` yields, on `threads` workers: the yield table as
/// JSON text (`build --count-yields FAMILY:FIRST..END`).
#[pyfunction]
#[pyo3(signature = (preset, family, blocks=None, threads=None, progress=None))]
fn count_yields(
    py: Python<'_>,
    preset: &str,
    family: &str,
    blocks: Option<(usize, usize)>,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    building(py, progress, |on_event| -> kinatlas::Result<String> {
        let preset = Preset::named(preset)?;
        let what = YieldCount {
            family: family.into(),
            blocks: blocks.map(|(first, end)| first..end),
        };
        let threads = threads.map(|n| within("threads", n, THREADS)).transpose()?;
        let table =
            rayon_pool(threads)?.install(|| count_family_yields(&preset, &what, on_event))?;
        Ok(table.to_json())
    })
}

/// The yield tables `tables` (JSON texts) of `preset` merged into one (JSON text).
#[pyfunction]
fn merge_yields(py: Python<'_>, preset: &str, tables: Vec<String>) -> PyResult<String> {
    let merge = || -> kinatlas::Result<String> {
        let preset = Preset::named(preset)?;
        let tables = tables
            .iter()
            .enumerate()
            .map(|(i, t)| YieldTable::from_json(t, &format!("yield table {i}")))
            .collect::<kinatlas::Result<Vec<_>>>()?;
        Ok(YieldTable::merge(&preset, tables)?.to_json())
    };
    py.detach(merge).map_err(raise)
}

/// What a yield count of `preset` covers, as JSON text: the block size, and each family's
/// name, blocks (`null` when its candidates are sampled until a target) and target.
#[pyfunction]
fn yield_plan(preset: &str) -> PyResult<String> {
    let preset = Preset::named(preset).map_err(raise)?;
    let families: Vec<Value> = preset
        .families()
        .iter()
        .map(|f| {
            let bounded = f.candidates() < usize::MAX;
            serde_json::json!({
                "family": f.kind().name(),
                "candidates": bounded.then(|| f.candidates()),
                "blocks": bounded.then(|| family_blocks(*f)),
                "target": f.target_entries(),
            })
        })
        .collect();
    json_text(
        &serde_json::json!({"preset": preset.name, "block": YIELD_BLOCK, "families": families}),
    )
}

/// A path answer's mechanism document (JSON text), checked.
fn mechanism(text: &str) -> PyResult<Mechanism> {
    let mechanism: Mechanism = serde_json::from_str(text).map_err(|e| {
        Error::new_err(format!(
            "mechanism must be a mechanism document of a path answer: {e}"
        ))
    })?;
    mechanism.validated().map_err(raise)
}

/// The curve the mechanism `mechanism_text` (a path answer's mechanism document, JSON text)
/// traces, with about `samples` points, and whether it is closed: the engine's trace.
#[pyfunction]
fn mechanism_curve(
    py: Python<'_>,
    mechanism_text: &str,
    samples: usize,
) -> PyResult<(Vec<[f64; 2]>, bool)> {
    let document: serde_json::Value = serde_json::from_str(mechanism_text)
        .map_err(|e| Error::new_err(format!("mechanism must be a mechanism document: {e}")))?;
    if document.get("linkage").is_some()
        && serde_json::from_value::<Mechanism>(document.clone()).is_err()
    {
        // A motion answer's mechanism: its curve is its general form's.
        let drawable = explore::drawable(&document).map_err(raise)?;
        let (curve, closed) = py
            .detach(|| drawable.curve(samples))
            .ok_or_else(|| Error::new_err("this linkage does not assemble at its reference"))?;
        return Ok((curve.iter().map(|p| [p.x, p.y]).collect(), closed));
    }
    let mechanism = mechanism(mechanism_text)?;
    let (curve, closed) = py.detach(|| mechanism.curve(samples)).ok_or_else(|| {
        Error::new_err(format!(
            "this {} does not assemble along its curve",
            mechanism.type_name()
        ))
    })?;
    Ok((curve.iter().map(|p| [p.x, p.y]).collect(), closed))
}

/// `POST /api/mechanism/frames` for the request `body` (`{"mechanism", "frames"}`).
#[pyfunction]
fn mechanism_frames(py: Python<'_>, body: &str) -> PyResult<String> {
    answer(py, body, |b, _| explore::mechanism_frames(b))
}

/// `POST /api/export/dxf` for the request `body` (`{"mechanism"}`): `{"dxf": text}`.
#[pyfunction]
fn mechanism_dxf(py: Python<'_>, body: &str) -> PyResult<String> {
    answer(py, body, explore::mechanism_dxf)
}

/// `POST /api/motion/frames` for the request `body` (`{"poses", "options", "result"}`).
#[pyfunction]
fn motion_frames(py: Python<'_>, body: &str) -> PyResult<String> {
    answer(py, body, explore::motion_frames)
}

/// The SVG drawing (as `--svg` draws one) of the path `points` (`closed` or not) and the
/// labelled mechanisms `drawn` (`(label, mechanism document as JSON text)`).
#[pyfunction]
fn path_drawing(
    py: Python<'_>,
    points: Vec<[f64; 2]>,
    closed: bool,
    drawn: Vec<(String, String)>,
) -> PyResult<String> {
    let task: Vec<Point> = points.iter().map(|p| Point::new(p[0], p[1])).collect();
    let results = drawn
        .iter()
        .map(|(label, text)| {
            let document: serde_json::Value = serde_json::from_str(text).map_err(|e| {
                Error::new_err(format!("mechanism must be a mechanism document: {e}"))
            })?;
            Ok((label.clone(), explore::drawable(&document).map_err(raise)?))
        })
        .collect::<PyResult<Vec<_>>>()?;
    Ok(py.detach(|| drawing_svg(&task, closed, &results)))
}

/// One option of a task: keyword, default (JSON text), help and value name.
type TaskOption = (String, String, String, Option<String>);

/// The options of `Request` as the task layer declares them: `(keyword, default as JSON
/// text, help, value name)`, the default `null` where the engine decides.
fn option_list<Request: clap::Args + Default + serde::Serialize>() -> PyResult<Vec<TaskOption>> {
    let defaults = serde_json::to_value(Request::default())
        .map_err(|e| Error::new_err(format!("option defaults: {e}")))?;
    let command = Request::augment_args(clap::Command::new("options"));
    Ok(command
        .get_arguments()
        .map(|arg| {
            let keyword = arg.get_id().as_str().to_string();
            let default = defaults.get(&keyword).cloned().unwrap_or(Value::Null);
            let help = arg.get_help().map(|h| h.to_string()).unwrap_or_default();
            let value = arg
                .get_value_names()
                .and_then(|names| names.first())
                .map(|n| n.to_string());
            (keyword, default.to_string(), help, value)
        })
        .collect())
}

/// The options the task `task` (`query path`, `query motion`, `describe`, `synth fourbar`)
/// takes, declared by the task layer (the command line's and the HTTP API's options):
/// `(keyword, default as JSON text, help, value name)` each, in the command line's order.
#[pyfunction]
fn task_options(task: &str) -> PyResult<Vec<TaskOption>> {
    match task {
        "query path" => option_list::<path::PathRequest>(),
        "query motion" => option_list::<motion::MotionQueryRequest>(),
        "describe" => option_list::<describe_task::DescribeRequest>(),
        "synth fourbar" => option_list::<synth::SynthRequest>(),
        "analyze" => option_list::<analyze_task::AnalyzeRequest>(),
        _ => Err(Error::new_err(format!(
            "task must be one of query path, query motion, describe, synth fourbar, analyze, \
             got {task:?}"
        ))),
    }
}

fn rayon_pool(threads: Option<usize>) -> kinatlas::Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| kinatlas::Error::Io(std::io::Error::other(e)))
}

/// The path of the default library, as the CLI finds it (`$KINATLAS_LIBRARY` or the user's
/// data folder).
#[pyfunction]
fn default_library() -> PathBuf {
    default_library_path()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Error", m.py().get_type::<Error>())?;
    m.add_class::<Library>()?;
    m.add_class::<ShardFile>()?;
    m.add_function(wrap_pyfunction!(write_shard_set, m)?)?;
    m.add_function(wrap_pyfunction!(shard_set_files, m)?)?;
    m.add_function(wrap_pyfunction!(describe, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(read_task, m)?)?;
    m.add_function(wrap_pyfunction!(synth_fourbar, m)?)?;
    m.add_function(wrap_pyfunction!(build, m)?)?;
    m.add_function(wrap_pyfunction!(count_yields, m)?)?;
    m.add_function(wrap_pyfunction!(merge_yields, m)?)?;
    m.add_function(wrap_pyfunction!(yield_plan, m)?)?;
    m.add_function(wrap_pyfunction!(default_library, m)?)?;
    m.add_function(wrap_pyfunction!(mechanism_curve, m)?)?;
    m.add_function(wrap_pyfunction!(mechanism_frames, m)?)?;
    m.add_function(wrap_pyfunction!(mechanism_dxf, m)?)?;
    m.add_function(wrap_pyfunction!(motion_frames, m)?)?;
    m.add_function(wrap_pyfunction!(path_drawing, m)?)?;
    m.add_function(wrap_pyfunction!(task_options, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
