"""kinatlas: which mechanisms make a point trace a path, or a body follow a motion.

A layer over the Rust engine. Every call sends the same request the HTTP API takes
(``{"points": ..., "options": {...}}``) to the same engine call the server and the command
line make, and answers the document ``kinatlas ... --json`` prints, as a typed ``dict``
(:mod:`kinatlas.results`: equal to the JSON document, with attributes and methods)::

    import kinatlas, numpy as np

    lib = kinatlas.Library.open()          # the default library, built on first use
    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    answer = lib.query_path(np.c_[5 + 2 * np.cos(t), 1 + 2 * np.sin(t)], k=3)
    best = answer.results[0]
    best.mechanism.type, best.fit_error    # ('crank', ...)
    best.mechanism.curve(200)              # its curve, re-traced by the engine: 200 × 2
    answer["results"][0]["mechanism"]      # the same document, as a dict

Options are keyword parameters named as the command line's long options with ``-`` written
``_`` (``closed=True``, ``k=5``, ``descriptor="curvature"``, ``bspline=100``, ``grid=50``,
``region=(-3, -3, 3, 3)``, ``lines=True``); their defaults and help are the task layer's,
checked by it as the command line's options are. Queries release the GIL, so threads
sharing one :class:`Library` run in parallel; Ctrl-C stops any call within a fraction of a
second (``KeyboardInterrupt``). Every refusal raises :class:`Error` with the command line's
message, naming the keyword (``k must be between 1 and 1000, got 0``).

Task files are read by the engine's reader, as the command line reads them::

    poses = kinatlas.read_task("library/examples/ch5-table5.2-positions.csv")  # theta_deg → rad
"""

from __future__ import annotations

import inspect
import json
import os
import sys
from typing import NamedTuple, Optional

import numpy as np

from . import _native
from .results import (
    Answer,
    DescribeAnswer,
    Mechanism,
    MotionAnswer,
    MotionMaps,
    MotionResult,
    PathAnswer,
    PathResult,
    SynthAnswer,
    SynthResult,
)

__all__ = [
    "Answer",
    "analyze",
    "BuildProgress",
    "DescribeAnswer",
    "Error",
    "Library",
    "Mechanism",
    "MotionAnswer",
    "MotionMaps",
    "MotionResult",
    "PathAnswer",
    "PathResult",
    "ShardFile",
    "SynthAnswer",
    "SynthResult",
    "build",
    "count_yields",
    "default_library",
    "describe",
    "merge_yields",
    "read_task",
    "shard_set_files",
    "synth_fourbar",
    "task_options",
    "write_shard_set",
    "yield_plan",
]
__version__ = _native.__version__

Error = _native.Error
Error.__module__ = "kinatlas"

_PATH_COLUMNS = ("x", "y")
_MOTION_COLUMNS = ("x", "y", "theta")


def task_options(task):
    """The options the task ``task`` (``"query path"``, ``"query motion"``, ``"describe"``,
    ``"synth fourbar"``) takes, as the engine's task layer declares them for the command
    line and the HTTP API: a list of ``{"keyword", "default", "help", "value"}``
    (``default`` ``None`` where the engine decides; ``value`` the command line's value
    name). The keyword parameters of :class:`Library`'s queries, :func:`describe` and
    :func:`synth_fourbar` are these, with these defaults."""
    return [
        {"keyword": k, "default": json.loads(d), "help": h, "value": v}
        for k, d, h, v in _native.task_options(task)
    ]


_TASKS = {
    task: task_options(task)
    for task in ("query path", "query motion", "describe", "synth fourbar", "analyze")
}


def _documented(task, extra=""):
    """Appends the task layer's options (keyword, default, help) to a call's docstring."""

    def document(function):
        lines = []
        for option in _TASKS[task]:
            default = option["default"]
            shown = "" if default is None else f" (default ``{default!r}``)"
            lines.append(f"``{option['keyword']}``{shown}: {' '.join(option['help'].split())}")
        if extra:
            lines.append(extra)
        function.__doc__ = (
            inspect.cleandoc(function.__doc__ or "")
            + f"\n\nOptions (the task layer's, as ``kinatlas {task}`` takes them):\n\n"
            + "\n".join(lines)
            + "\n"
        )
        return function

    return document


def _json_default(value):
    """numpy scalars and arrays in options, as plain JSON numbers and lists."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise TypeError(f"{type(value).__name__} is not a JSON value")


def _rows(data, key, columns):
    """``data`` (an n × len(columns) array or nested sequence, or a task file's path read by
    :func:`read_task`) as a list of rows of floats."""
    if isinstance(data, (str, os.PathLike)):
        data = read_task(data, "path" if key == "points" else "motion")
    width = len(columns)
    shape_name = f"an n × {width} array of [{', '.join(columns)}] rows"
    try:
        array = np.asarray(data, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise Error(f"{key} must be {shape_name} of numbers: {e}") from None
    if array.ndim != 2 or array.shape[1] != width:
        raise Error(f"{key} must be {shape_name}, got an array of shape {array.shape}")
    finite = np.isfinite(array)
    if not finite.all():
        i, j = (int(v) for v in np.argwhere(~finite)[0])
        raise Error(
            f"{key}[{i}]{columns[j]} is {array[i, j]}: coordinates must be finite numbers"
        )
    return array.tolist()


def _options(task, given, extra=()):
    """The request's options: the task's keywords (and ``extra``) given a value."""
    keys = [o["keyword"] for o in _TASKS[task]] + list(extra)
    return {k: given[k] for k in keys if given.get(k) is not None}


def _request(key, data, columns, options):
    """The HTTP API's request document for a task and its options, as a dict and as JSON
    text."""
    document = {key: _rows(data, key, columns), "options": options}
    try:
        return document, json.dumps(document, default=_json_default, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise Error(f"options: {e}") from None


class BuildProgress(NamedTuple):
    """What a build reports to its ``progress`` callback: ``stage`` ``"generate"`` (family
    ``name`` has ``done`` entries so far, of ``total``: its target, or its candidates when
    it has no target, so a family may stop short of it) or ``"index"`` (descriptor kind
    ``name`` being indexed, ``done`` of the ``total`` 4 kinds finished)."""

    stage: str
    name: str
    done: int
    total: Optional[int]


class _StderrBar:
    """The default progress of a build when stderr is a terminal: one line, redrawn."""

    def __init__(self):
        self.shown = False

    def __call__(self, event):
        if event.stage == "index":
            text = f"indexing {event.name} ({event.done + 1}/{event.total})"
        elif event.total:
            share = min(1.0, event.done / event.total)
            bar = "=" * int(share * 30)
            text = f"{event.name:>24} [{bar:<30}] {event.done:,}/{event.total:,}"
        else:
            text = f"{event.name:>24} {event.done:,}"
        sys.stderr.write("\r\x1b[K" + text)
        sys.stderr.flush()
        self.shown = True

    def close(self):
        if self.shown:
            sys.stderr.write("\r\x1b[K")
            sys.stderr.flush()


class _Progress:
    """A call's ``progress`` argument as the native callback (four positional values)."""

    def __init__(self, progress):
        self.bar = None
        if progress is None:
            progress = sys.stderr is not None and sys.stderr.isatty()
        if progress is True:
            self.bar = _StderrBar()
            progress = self.bar
        if progress is False:
            self.callback = None
        elif callable(progress):
            self.callback = lambda stage, name, done, total: progress(
                BuildProgress(stage, name, done, total)
            )
        else:
            raise Error(
                f"progress must be a callable taking a BuildProgress, True, False or None, "
                f"got {progress!r}"
            )

    def __enter__(self):
        return self.callback

    def __exit__(self, *_):
        if self.bar is not None:
            self.bar.close()


class Library:
    """An opened library file: the k-d trees load on first use and are shared by every
    thread querying it."""

    __slots__ = ("_native",)

    def __init__(self, native):
        self._native = native

    @classmethod
    def open(cls, path=None, progress=None):
        """Opens the library at ``path``; with ``None``, the default library (the command
        line's: ``$KINATLAS_LIBRARY`` or the user's data folder), built first when it does
        not exist yet, reporting to ``progress`` as :func:`build` does."""
        if path is not None:
            try:
                path = os.fspath(path)
            except TypeError:
                raise Error(f"path must be a library path, got {path!r}") from None
        with _Progress(progress) as callback:
            return cls(_native.Library.open(path, callback))

    @classmethod
    def from_shards(cls, path, shards, manifest=None):
        """A library over ``shards``: every shard of one set, in any order, each an object
        with :class:`ShardFile`'s methods (a :class:`ShardFile`, or a proxy of one held by
        another process or machine, as :mod:`kinatlas.ray`'s). ``path`` names the library in
        answers; with ``manifest``, the shards are checked against that manifest. Queries
        run in Rust with the GIL released and call the shards' methods, taking it again."""
        try:
            path = os.fspath(path)
            manifest = None if manifest is None else os.fspath(manifest)
        except TypeError:
            raise Error("path and manifest must be file paths") from None
        return cls(_native.Library.from_shards(path, list(shards), manifest))

    @property
    def path(self):
        """The library file."""
        return self._native.path

    def info(self):
        """What the library holds: ``kinatlas info --json``."""
        return json.loads(self._native.info())

    @_documented("query path")
    def query_path(
        self,
        points,
        *,
        open=None,
        closed=None,
        descriptor="position",
        k=5,
        max_link_ratio=None,
        pivots_in=None,
        grashof=None,
        min_transmission=None,
        types=None,
    ):
        """Mechanisms whose point traces ``points`` (n × 2): ``kinatlas query path --json``,
        as a :class:`PathAnswer`."""
        options = _options("query path", locals())
        request, body = _request("points", points, _PATH_COLUMNS, options)
        return PathAnswer(json.loads(self._native.query_path(body)), request["points"])

    @_documented(
        "query motion",
        "``maps`` (default ``False``): Also the error maps, as numeric grids "
        "(:attr:`MotionAnswer.maps`: arrays of the grid's shape).",
    )
    def query_motion(
        self,
        poses,
        *,
        bspline=None,
        interpolate=None,
        open=None,
        closed=None,
        region=None,
        grid=100,
        descriptor="position",
        k=10,
        lines=False,
        max_link_ratio=None,
        pivots_in=None,
        grashof=None,
        min_transmission=None,
        types=None,
        maps=False,
    ):
        """Mechanisms whose coupler follows ``poses`` (n × 3 of x, y, theta in radians):
        ``kinatlas query motion --json``, as a :class:`MotionAnswer`."""
        options = _options("query motion", locals(), ["maps"])
        request, body = _request("poses", poses, _MOTION_COLUMNS, options)
        return MotionAnswer(json.loads(self._native.query_motion(body)), request)

    @_documented("synth fourbar")
    def synth_fourbar(
        self,
        points,
        *,
        open=None,
        closed=None,
        timing="input-angle",
        range=None,
        harmonics=None,
        kmax=5.0,
        method="library",
        k=5,
        seed=1,
    ):
        """:func:`synth_fourbar` with this library for ``method="library"``."""
        options = _options("synth fourbar", locals())
        _, body = _request("points", points, _PATH_COLUMNS, options)
        return SynthAnswer(json.loads(self._native.synth_fourbar(body)))

    def __repr__(self):
        return repr(self._native)


def read_task(path, kind=None):
    """The task file ``path`` (CSV ``x,y`` or ``x,y,theta``/``theta_deg``, or JSON
    ``{"points"}``/``{"poses"}``) read by the engine's task-file reader: an n × 2 array of
    points, or an n × 3 array of poses with angles in radians. ``kind`` (``"path"`` or
    ``"motion"``) says which the file must hold; by default it is told from the file."""
    try:
        path = os.fspath(path)
    except TypeError:
        raise Error(f"path must be a task file path, got {path!r}") from None
    if kind is not None and kind not in ("path", "motion"):
        raise Error(f"kind must be 'path' or 'motion', got {kind!r}")
    task = json.loads(_native.read_task(path, kind))
    rows = task["points"] if task["kind"] == "path" else task["poses"]
    return np.asarray(rows, dtype=np.float64)


@_documented("describe")
def describe(points, *, open=None, closed=None, samples=256, harmonics=8):
    """A path's four Fourier descriptors and spectra: ``kinatlas describe --json``, as a
    :class:`DescribeAnswer`."""
    options = _options("describe", locals())
    _, body = _request("points", points, _PATH_COLUMNS, options)
    return DescribeAnswer(json.loads(_native.describe(body)))


@_documented("analyze")
def analyze(
    mechanism, *, points=None, result=1, speed=60.0, load=None, tolerance=None, samples=360
):
    """A mechanism's motion over its circuit, its transmission angles, the torque and link
    forces that hold a static ``load`` (fx, fy) at its point, and its path's tolerance band
    for dimensions within ±``tolerance``: ``kinatlas analyze --json``, as a dict.
    ``mechanism`` is any document ``kinatlas analyze`` reads (a ``linkage``, a mechanism, a
    result or a whole answer, whose ``result``-th result is taken); ``points`` (n × 2), a
    path task whose points are timed on the circuit."""
    options = _options("analyze", locals())
    document = {"mechanism": mechanism, "options": options}
    if points is not None:
        document["points"] = _rows(points, "points", _PATH_COLUMNS)
    try:
        body = json.dumps(document, default=_json_default, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise Error(f"analyze: {e}") from None
    return Answer(json.loads(_native.analyze(body)))


@_documented("synth fourbar")
def synth_fourbar(
    points,
    library=None,
    *,
    open=None,
    closed=None,
    timing="input-angle",
    range=None,
    harmonics=None,
    kmax=5.0,
    method="anneal",
    k=5,
    seed=1,
):
    """Four-bars whose coupler point follows a time-prescribed path (chapter 6):
    ``kinatlas synth fourbar --json``, as a :class:`SynthAnswer`. ``method="library"``
    seeds the search from ``library`` (a :class:`Library` or a path; default: the default
    library)."""
    options = _options("synth fourbar", locals())
    if method == "library":
        if not isinstance(library, Library):
            library = Library.open(library)
        _, body = _request("points", points, _PATH_COLUMNS, options)
        return SynthAnswer(json.loads(library._native.synth_fourbar(body)))
    if library is not None and not isinstance(library, (Library, str, os.PathLike)):
        raise Error(f"library must be a Library or a path, got {type(library).__name__}")
    _, body = _request("points", points, _PATH_COLUMNS, options)
    return SynthAnswer(json.loads(_native.synth_fourbar(body)))


ShardFile = _native.ShardFile
ShardFile.__doc__ = """One library file (a whole library or one shard of a set) answering the engine's
shard calls: ``ShardFile.open(path)``; ``info()`` (JSON text), ``load(kind)``,
``nearest(kind, query, k)`` and ``family_nearest(kind, family, query, k)`` (lists of
``(id, distance)`` ranked by distance then id), ``nearest_many(kind, queries, k)`` and
``family_nearest_many(kind, family, queries, k)`` (one such list per query: what a motion's
error map asks in one call), ``nearest_many_within(kind, queries, k, radius)`` (query ``i``
searched within ``radius[i]``) and ``probe_many(kind, queries)`` (a cheap distance to some
entry near each query; both optional on other shard objects), ``entries(ids)`` (JSON text),
``vectors(kind)``, ``family_vectors(kind)``. Kinds are descriptor names."""


def _check_threads(threads):
    if threads is not None and (
        not isinstance(threads, (int, np.integer)) or isinstance(threads, bool) or threads < 1
    ):
        raise Error(f"threads must be a positive integer, got {threads!r}")
    return None if threads is None else int(threads)


def _check_preset(preset):
    if not isinstance(preset, str):
        raise Error(f"preset must be a preset name, got {preset!r}")


def _table_text(table, what="yields"):
    if not isinstance(table, dict):
        raise Error(f"{what} must be a yield table (a dict, from count_yields), got {table!r}")
    return json.dumps(table)


def build(preset, out, shard=None, threads=None, yields=None, progress=None):
    """Builds the library ``preset`` (``tiny``, ``default``, ``large``) into the file ``out``,
    written atomically: ``kinatlas build --json``. ``threads`` bounds the worker threads
    (default: all cores). With ``shard="I/N"``, builds only shard ``I`` of ``N`` of the
    library (``kinatlas build --shard I/N``); :func:`write_shard_set` then lists the shards
    in a manifest. With ``yields``, a yield table of the preset (:func:`count_yields`,
    :func:`merge_yields`), the shard generates only about its own share
    (``--yields``); the file is the same.

    ``progress`` is called with a :class:`BuildProgress` at every step of the build (by
    default, when stderr is a terminal, a bar is drawn there; ``False`` for none). Ctrl-C
    (or ``progress`` raising) stops the build at its next step and leaves no file."""
    if shard is not None and not isinstance(shard, str):
        raise Error(f"shard must be a text I/N, got {shard!r}")
    threads = _check_threads(threads)
    _check_preset(preset)
    try:
        out = os.fspath(out)
    except TypeError:
        raise Error(f"out must be a file path, got {out!r}") from None
    yields = None if yields is None else _table_text(yields)
    with _Progress(progress) as callback:
        return json.loads(_native.build(preset, out, threads, shard, yields, callback))


def count_yields(preset, family, blocks=None, threads=None, progress=None):
    """Counts how many entries each block of :func:`yield_plan`'s ``block`` candidates of
    ``family`` yields, for blocks ``blocks = (first, end)`` (all of the family when
    ``None``: up to its target for a sampled one), generating and describing them as a
    build does: ``kinatlas build --count-yields FAMILY:FIRST..END``. Answers the yield table
    as a dict; :func:`merge_yields` joins tables. ``progress`` as :func:`build`'s."""
    _check_preset(preset)
    if not isinstance(family, str):
        raise Error(f"family must be a family name, got {family!r}")
    if blocks is not None:
        ok = isinstance(blocks, (tuple, list)) and len(blocks) == 2
        ok = ok and all(
            isinstance(b, (int, np.integer)) and not isinstance(b, bool) and b >= 0 for b in blocks
        )
        if not ok:
            raise Error(f"blocks must be a pair (first, end) of block numbers, got {blocks!r}")
        blocks = (int(blocks[0]), int(blocks[1]))
    threads = _check_threads(threads)
    with _Progress(progress) as callback:
        return json.loads(_native.count_yields(preset, family, blocks, threads, callback))


def merge_yields(preset, tables):
    """The yield tables ``tables`` (dicts, of any blocks) of ``preset`` as one table;
    blocks counted twice must agree."""
    _check_preset(preset)
    if isinstance(tables, dict):
        raise Error("tables must be a list of yield tables")
    texts = [_table_text(t, "each table") for t in tables]
    return json.loads(_native.merge_yields(preset, texts))


def yield_plan(preset):
    """What a yield count of ``preset`` covers: ``{"preset", "block": candidates per block,
    "families": [{"family", "candidates", "blocks", "target"}]}``, ``candidates`` and
    ``blocks`` ``None`` for a family sampled until its ``target``."""
    _check_preset(preset)
    return json.loads(_native.yield_plan(preset))


def _paths(files, what):
    try:
        return [os.fspath(f) for f in files]
    except TypeError:
        raise Error(f"{what} must be file paths") from None


def write_shard_set(manifest, files):
    """Writes the shard-set manifest ``manifest`` listing the shard files ``files`` (any
    order), after checking they make one complete set: ``kinatlas shards write``. Answers
    the manifest as a dict."""
    (manifest,) = _paths([manifest], "manifest")
    if isinstance(files, (str, os.PathLike)):
        raise Error("files must be a list of shard files")
    return json.loads(_native.write_shard_set(manifest, _paths(files, "files")))


def shard_set_files(manifest):
    """The shard files the manifest ``manifest`` lists, in shard order."""
    (manifest,) = _paths([manifest], "manifest")
    return _native.shard_set_files(manifest)


def default_library():
    """Where the default library is (``$KINATLAS_LIBRARY`` or the user's data folder)."""
    return _native.default_library()

