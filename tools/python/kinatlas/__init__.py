"""kinatlas: which mechanisms make a point trace a path, or a body follow a motion.

A thin layer over the Rust engine. Every call sends the same request the HTTP API takes
(``{"points": ..., "options": {...}}``) to the same engine call the server and the command
line make, and answers the document ``kinatlas ... --json`` prints, as a dict::

    import kinatlas, numpy as np

    lib = kinatlas.Library.open()          # the default library, built on first use
    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    answer = lib.query_path(np.c_[5 + 2 * np.cos(t), 1 + 2 * np.sin(t)], k=3)
    answer["results"][0]["mechanism"]      # {'type': 'crank', 'center': [5.0, 1.0], ...}

Options are the command line's long option names with ``-`` written ``_`` (``closed=True``,
``k=5``, ``descriptor="curvature"``, ``bspline=100``, ``grid=50``,
``region=(-3, -3, 3, 3)``, ``lines=True``), checked by the engine's task layer as the
command line's options are. Queries release the GIL, so threads sharing one
:class:`Library` run in parallel. Every refusal raises :class:`Error` with the command
line's message, naming the keyword (``k must be between 1 and 1000, got 0``).

Task files are read by the engine's reader, as the command line reads them::

    poses = kinatlas.read_task("library/examples/ch5-table5.2-positions.csv")  # theta_deg → rad
"""

import json
import os

import numpy as np

from . import _native

__all__ = [
    "Error",
    "Library",
    "ShardFile",
    "build",
    "count_yields",
    "default_library",
    "describe",
    "merge_yields",
    "read_task",
    "shard_set_files",
    "synth_fourbar",
    "write_shard_set",
    "yield_plan",
]
__version__ = _native.__version__

Error = _native.Error
Error.__module__ = "kinatlas"

_PATH_COLUMNS = ("x", "y")
_MOTION_COLUMNS = ("x", "y", "theta")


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
    """``data`` (an n × len(columns) array or nested sequence) as a list of rows of floats."""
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


def _request(key, data, columns, options):
    """The HTTP API's request document for a task and its options, as JSON text."""
    try:
        return json.dumps(
            {key: _rows(data, key, columns), "options": options},
            default=_json_default,
            allow_nan=False,
        )
    except (TypeError, ValueError) as e:
        raise Error(f"options: {e}") from None


class Library:
    """An opened library file: the k-d trees load on first use and are shared by every
    thread querying it."""

    __slots__ = ("_native",)

    def __init__(self, native):
        self._native = native

    @classmethod
    def open(cls, path=None):
        """Opens the library at ``path``; with ``None``, the default library (the command
        line's: ``$KINATLAS_LIBRARY`` or the user's data folder), built first when it does
        not exist yet."""
        if path is not None:
            try:
                path = os.fspath(path)
            except TypeError:
                raise Error(f"path must be a library path, got {path!r}") from None
        return cls(_native.Library.open(path))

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

    def query_path(self, points, **options):
        """Mechanisms whose point traces ``points`` (n × 2): ``kinatlas query path --json``.

        Options: ``closed``/``open`` (bool, overriding detection), ``descriptor`` (``position``,
        ``centroid-distance``, ``curvature``, ``cumulative-angle``), ``k`` (results, default 5).
        """
        body = _request("points", points, _PATH_COLUMNS, options)
        return json.loads(self._native.query_path(body))

    def query_motion(self, poses, **options):
        """Mechanisms whose coupler follows ``poses`` (n × 3 of x, y, theta in radians):
        ``kinatlas query motion --json``.

        Options: ``bspline`` (the poses are control positions: sample their B-spline motion
        at N poses) or ``interpolate`` (the poses are positions to interpolate: sample the
        B-spline motion through them at N poses), ``closed``/``open``,
        ``region`` ((x0, y0, x1, y1)), ``grid``, ``descriptor``, ``k`` (default 10), ``lines``,
        ``maps`` (also the error maps as numeric grids).
        """
        body = _request("poses", poses, _MOTION_COLUMNS, options)
        return json.loads(self._native.query_motion(body))

    def synth_fourbar(self, points, **options):
        """:func:`synth_fourbar` with this library for ``method="library"``."""
        body = _request("points", points, _PATH_COLUMNS, options)
        return json.loads(self._native.synth_fourbar(body))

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


def describe(points, **options):
    """A path's four Fourier descriptors and spectra: ``kinatlas describe --json``.

    Options: ``closed``/``open``, ``samples``, ``harmonics``.
    """
    body = _request("points", points, _PATH_COLUMNS, options)
    return json.loads(_native.describe(body))


def synth_fourbar(points, library=None, **options):
    """Four-bars whose coupler point follows a time-prescribed path (chapter 6):
    ``kinatlas synth fourbar --json``.

    Options: ``closed``/``open``, ``timing`` (``input-angle``, ``arc-length``), ``range``,
    ``harmonics``, ``kmax``, ``method`` (``anneal``, ``grid``, ``library``), ``k``, ``seed``.
    ``method="library"`` seeds the search from ``library`` (a :class:`Library` or a path;
    default: the default library).
    """
    if options.get("method") == "library":
        if not isinstance(library, Library):
            library = Library.open(library)
        return library.synth_fourbar(points, **options)
    if library is not None and not isinstance(library, (Library, str, os.PathLike)):
        raise Error(f"library must be a Library or a path, got {type(library).__name__}")
    body = _request("points", points, _PATH_COLUMNS, options)
    return json.loads(_native.synth_fourbar(body))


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


def build(preset, out, shard=None, threads=None, yields=None):
    """Builds the library ``preset`` (``tiny``, ``default``, ``large``) into the file ``out``,
    written atomically: ``kinatlas build --json``. ``threads`` bounds the worker threads
    (default: all cores). With ``shard="I/N"``, builds only shard ``I`` of ``N`` of the
    library (``kinatlas build --shard I/N``); :func:`write_shard_set` then lists the shards
    in a manifest. With ``yields``, a yield table of the preset (:func:`count_yields`,
    :func:`merge_yields`), the shard generates only about its own share
    (``--yields``); the file is the same."""
    if shard is not None and not isinstance(shard, str):
        raise Error(f"shard must be a text I/N, got {shard!r}")
    threads = _check_threads(threads)
    _check_preset(preset)
    try:
        out = os.fspath(out)
    except TypeError:
        raise Error(f"out must be a file path, got {out!r}") from None
    yields = None if yields is None else _table_text(yields)
    return json.loads(_native.build(preset, out, threads, shard, yields))


def count_yields(preset, family, blocks=None, threads=None):
    """Counts how many entries each block of :func:`yield_plan`'s ``block`` candidates of
    ``family`` yields, for blocks ``blocks = (first, end)`` (all of the family when
    ``None``: up to its target for a sampled one), generating and describing them as a
    build does: ``kinatlas build --count-yields FAMILY:FIRST..END``. Answers the yield table
    as a dict; :func:`merge_yields` joins tables."""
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
    return json.loads(_native.count_yields(preset, family, blocks, threads))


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

