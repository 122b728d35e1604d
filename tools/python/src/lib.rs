//! `kinatlas._native`: the engine's front-end calls for Python. Each function takes the
//! HTTP API's request document (`{"points": ..., "options": {...}}`) as JSON text, makes
//! the same call the server makes (`kinatlas::serve::tasks`), and answers the CLI's `--json`
//! document as JSON text; `kinatlas/__init__.py` turns arrays and keyword options into the
//! request and the answer into a dict. The GIL is released while the engine computes.

use std::path::{Path, PathBuf};

use kinatlas::library::atlas::{default_library_path, Atlas};
use kinatlas::library::build::build as build_library;
use kinatlas::library::preset::Preset;
use kinatlas::limits::{within, GRID, MAX_TASK_POINTS, RESULTS, SAMPLES, THREADS};
use kinatlas::serve::{tasks, Limits};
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

/// The engine's error as a Python [`Error`] with its message.
fn raise(e: kinatlas::Error) -> PyErr {
    Error::new_err(e.to_string())
}

/// The bounds of the command line (not the server's tighter ones): a script asks what the
/// CLI may ask.
fn limits() -> Limits {
    Limits {
        max_points: MAX_TASK_POINTS,
        max_grid: *GRID.end(),
        max_results: *RESULTS.end(),
        max_samples: *SAMPLES.end(),
        ..Limits::default()
    }
}

/// A request document: a JSON object.
fn request(body: &str) -> PyResult<Value> {
    match serde_json::from_str(body) {
        Ok(v @ Value::Object(_)) => Ok(v),
        Ok(_) => Err(Error::new_err("the request must be a JSON object")),
        Err(e) => Err(Error::new_err(format!("invalid request: {e}"))),
    }
}

/// Runs `task` on the request `body` without the GIL; its document as JSON text.
fn answer(
    py: Python<'_>,
    body: &str,
    task: impl FnOnce(&Value, &Limits) -> kinatlas::Result<Value> + Send,
) -> PyResult<String> {
    let body = request(body)?;
    py.detach(|| task(&body, &limits()).map(|doc| doc.to_string()))
        .map_err(raise)
}

/// Opens the library at `path`; with none, the default library, built first (as the CLI
/// does on first use) when it does not exist yet.
fn open(path: Option<PathBuf>) -> kinatlas::Result<Atlas> {
    let file = match path {
        Some(p) => p,
        None => {
            let file = default_library_path();
            if !file.exists() {
                eprintln!(
                    "kinatlas: no library at {} yet; building the default library once (about a minute)",
                    file.display()
                );
                build_library(&Preset::named("default")?, &file, &|_| {})?;
            }
            file
        }
    };
    Atlas::open(&file)
}

/// An opened library: its SQLite file, with its k-d trees loaded on first use and shared by
/// every thread that queries it.
#[pyclass(frozen, module = "kinatlas._native")]
struct Library {
    atlas: Atlas,
}

#[pymethods]
impl Library {
    /// Opens the library file `path` (default: the default library, built on first use).
    #[staticmethod]
    #[pyo3(signature = (path=None))]
    fn open(py: Python<'_>, path: Option<PathBuf>) -> PyResult<Library> {
        let atlas = py.detach(|| open(path)).map_err(raise)?;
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
        answer(py, body, |b, l| tasks::path_query(&self.atlas, b, l))
    }

    /// `query motion --json` for the request `body`.
    fn query_motion(&self, py: Python<'_>, body: &str) -> PyResult<String> {
        answer(py, body, |b, l| tasks::motion_query(&self.atlas, b, l))
    }

    /// `synth fourbar --json` for the request `body`, seeded from this library with
    /// `"method": "library"`.
    fn synth_fourbar(&self, py: Python<'_>, body: &str) -> PyResult<String> {
        answer(py, body, |b, l| {
            tasks::synth_fourbar(Some(&self.atlas), b, l)
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Library({:?}, entries={})",
            self.atlas.path().display().to_string(),
            self.atlas.info().entries
        )
    }
}

/// `describe --json` for the request `body`.
#[pyfunction]
fn describe(py: Python<'_>, body: &str) -> PyResult<String> {
    answer(py, body, tasks::describe_path)
}

/// `synth fourbar --json` for the request `body`, with no library (methods `anneal`, `grid`).
#[pyfunction]
fn synth_fourbar(py: Python<'_>, body: &str) -> PyResult<String> {
    answer(py, body, |b, l| tasks::synth_fourbar(None, b, l))
}

/// Builds `preset` into `out` (written atomically) on `threads` workers (default: all
/// cores); `build --json` as JSON text.
#[pyfunction]
#[pyo3(signature = (preset, out, threads=None))]
fn build(py: Python<'_>, preset: &str, out: PathBuf, threads: Option<usize>) -> PyResult<String> {
    py.detach(|| build_into(preset, &out, threads))
        .map_err(raise)
}

fn build_into(preset: &str, out: &Path, threads: Option<usize>) -> kinatlas::Result<String> {
    let preset = Preset::named(preset)?;
    let threads = threads.map(|n| within("threads", n, THREADS)).transpose()?;
    let pool = rayon_pool(threads)?;
    let summary = pool.install(|| build_library(&preset, out, &|_| {}))?;
    serde_json::to_string(&summary).map_err(|e| kinatlas::Error::Io(std::io::Error::other(e)))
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
    m.add_function(wrap_pyfunction!(describe, m)?)?;
    m.add_function(wrap_pyfunction!(synth_fourbar, m)?)?;
    m.add_function(wrap_pyfunction!(build, m)?)?;
    m.add_function(wrap_pyfunction!(default_library, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
