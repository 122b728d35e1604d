"""Sharded kinatlas libraries on a Ray cluster: shard builds as Ray tasks (a yield count,
then the shards), and a query service with one Ray actor per shard.

``ray`` is an optional dependency (``pip install ray``); this module imports it::

    import ray, kinatlas.ray as kray

    ray.init()                                   # or ray.init(address="auto") on a cluster
    shards = kray.build_shards("default", 8)     # counts the yields, builds 8 shards
    with kray.ShardService(shards) as service:   # one actor per shard, anywhere in the cluster
        service.query_path(points, k=3)          # the document `kinatlas query path --json` prints

Shards travel as data, never through the driver's paths: each shard task builds its shard
in its own node's local storage (``$KINATLAS_RAY_DIR``, or the process's temporary folder),
reads the file back and hands its bytes to the Ray object store; the service's actors take
their shard from the object store and write it into their own node's local storage before
opening it. :meth:`ShardSet.save` writes a set into a folder the driver owns (with its
manifest), and :meth:`ShardSet.from_manifest` (or ``ShardService(manifest)``) puts a set
saved there back into the object store. A lost object (its node gone) is rebuilt by Ray from
its task; an actor lost with its node is restarted elsewhere and the queries waiting on it
are retried.

kinatlas must be importable on every node: install the same package there (``pip install
tools/python`` on each), or hand Ray a wheel of it at connection time,
``ray.init(address=..., runtime_env={"py_modules": ["kinatlas-....whl"]})``.
"""

import json
import math
import os
import re
import shutil
import stat
import tempfile
import time
import uuid

import numpy as np
import ray
import ray.exceptions

import kinatlas

__all__ = [
    "RemoteShard",
    "ShardActor",
    "ShardService",
    "ShardSet",
    "build_shards",
    "count_yields",
    "local_dir",
    "shard_files",
]

# Memory an actor needs beyond twice its shard's bytes (the file's pages and its trees).
ACTOR_BASE_MEMORY = 64 << 20

# Colours in Ray's messages.
_ANSI = re.compile(r"\x1b\[[0-9;]*m")

# Seconds `close` waits for the actors it stopped to be gone.
CLOSE_WAIT = 30.0


def shard_files(manifest, n):
    """The files of the ``n`` shards of the set ``manifest``, beside it and named after it as
    ``kinatlas build --shards`` names them (``set.toml`` → ``set.shard-2-of-4.sqlite``)."""
    manifest = os.path.abspath(os.fspath(manifest))
    folder, name = os.path.split(manifest)
    stem = os.path.splitext(name)[0] or "library"
    return [os.path.join(folder, f"{stem}.shard-{i}-of-{n}.sqlite") for i in range(1, n + 1)]


def local_dir():
    """This process's node-local storage for shard files: ``$KINATLAS_RAY_DIR``, or the
    temporary folder (``$TMPDIR``)."""
    return os.environ.get("KINATLAS_RAY_DIR") or tempfile.gettempdir()


def _node():
    return ray.get_runtime_context().get_node_id()


def _place(info):
    part = info.get("shard") or {}
    return f"shard {part.get('index', 1)}/{part.get('count', 1)}"


def _reason(e):
    """A Ray failure in one line: the error the remote code raised, or why Ray gave up."""
    if isinstance(e, ray.exceptions.RayTaskError):
        cause = e.cause
        if isinstance(cause, kinatlas.Error):
            return str(cause)
        if isinstance(cause, Exception) and not isinstance(cause, ray.exceptions.RayError):
            return f"{type(cause).__name__}: {cause}"
    text = _ANSI.sub("", str(getattr(e, "error_msg", None) or e))
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    if not lines:
        return type(e).__name__
    if getattr(e, "_actor_init_failed", False):
        # The creation task's traceback ends with the error it raised.
        return f"its creation raised {lines[-1]}"
    if len(lines) > 1 and not lines[-1].endswith(":"):
        return f"{lines[0]} {lines[-1]}"
    return lines[0]


class _Described:
    """A shard known only by its ``info``: enough for the engine to check a set."""

    __slots__ = ("_text",)

    def __init__(self, info):
        self._text = json.dumps(info)

    def info(self):
        return self._text


def _check_set(name, infos, manifest=None):
    """The whole library's ``info`` of the shards ``infos``, or :class:`kinatlas.Error` when
    they do not make one complete set (of ``manifest``'s, when given)."""
    library = kinatlas.Library.from_shards(name, [_Described(i) for i in infos], manifest)
    return library.info()


@ray.remote(num_cpus=1, num_returns=2, max_retries=3)
def _build_shard(preset, shard, threads, yields, name):
    """One shard build (``kinatlas build --shard I/N --yields``) in this node's local
    storage: its build summary and ``info`` (both naming the file ``name``), and the file's
    bytes."""
    folder = tempfile.mkdtemp(prefix="kinatlas-build-", dir=local_dir())
    try:
        out = os.path.join(folder, name)
        summary = kinatlas.build(preset, out, shard=shard, threads=threads, yields=yields)
        info = json.loads(kinatlas.ShardFile.open(out).info())
        data = np.fromfile(out, dtype=np.uint8)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    summary["file"] = info["file"] = name
    summary["node"] = _node()
    return {"summary": summary, "info": info}, data


@ray.remote(num_cpus=1)
def _count_yields(preset, ranges, threads):
    """The yields of ``ranges`` (``(family, first, end)`` blocks each) on a Ray worker, as
    one table."""
    tables = [kinatlas.count_yields(preset, f, (a, b), threads=threads) for f, a, b in ranges]
    return kinatlas.merge_yields(preset, tables)


def _split(blocks, tasks):
    """``blocks`` (``(family, block, cost)`` each, in order) cut into at most ``tasks`` runs
    of about equal cost, each as a list of ``(family, first, end)`` ranges."""
    total = sum(c for _, _, c in blocks)
    groups, load = [[]], 0
    for family, block, cost in blocks:
        if load >= total * len(groups) / tasks and groups[-1]:
            groups.append([])
        group = groups[-1]
        if group and group[-1][0] == family and group[-1][2] == block:
            group[-1][2] = block + 1
        else:
            group.append([family, block, block + 1])
        load += cost
    return [[tuple(r) for r in g] for g in groups if g]


def _prefix(table, family):
    """The yields of ``family``'s blocks from block 0 on in ``table``."""
    runs = [r for r in table["runs"] if r["family"] == family and r["first_block"] == 0]
    return runs[0]["entries"] if runs else []


def _positive(value, what):
    if not isinstance(value, int) or isinstance(value, bool) or value < 1:
        raise kinatlas.Error(f"{what}, got {value!r}")


def count_yields(preset, tasks, threads=1):
    """The yield table of ``preset``, counted by waves of at most ``tasks`` Ray tasks (one
    CPU each, ``threads`` worker threads inside each): every block of the families with a
    known number of candidates and ``tasks`` blocks of each family sampled until a target
    first, then, while a sampled family's count is short of its target, the blocks its
    yield so far says are left (and 2% more). A block's cost is taken as its candidates
    plus the entries they are expected to yield (each is described). Answers the table (a
    dict), which ``build_shards`` of any number of shards of the preset takes."""
    _positive(tasks, "tasks must be a positive number of Ray tasks")
    plan = kinatlas.yield_plan(preset)
    block = plan["block"]

    def blocks_of(f, first, end, per_candidate=1.0):
        """Blocks ``first..end`` of family ``f``, each costed as its candidates and entries."""
        out = []
        for b in range(first, end):
            n = block if f["candidates"] is None else min(block, f["candidates"] - b * block)
            out.append((f["family"], b, n * (1 + per_candidate)))
        return out

    wave = []
    for f in plan["families"]:
        wave += blocks_of(f, 0, f["blocks"] if f["blocks"] is not None else tasks)
    table = kinatlas.merge_yields(preset, [])
    while wave:
        counts = [_count_yields.remote(preset, r, threads) for r in _split(wave, tasks)]
        table = kinatlas.merge_yields(preset, [table] + _get(counts, "yield count"))
        wave = []
        for f in plan["families"]:
            target, yields = f["target"], _prefix(table, f["family"])
            have = sum(yields)
            if target is None or have >= target or len(yields) == f["blocks"]:
                continue
            per_block = have / len(yields)
            more = math.ceil((target - have) / per_block * 1.02) if per_block else len(yields)
            wave += blocks_of(f, len(yields), len(yields) + more, per_block / block)
    return table


def _get(refs, what):
    """``ray.get(refs)``, a failure raised as :class:`kinatlas.Error` naming ``what``."""
    try:
        return ray.get(refs)
    except ray.exceptions.RayError as e:
        raise kinatlas.Error(f"{what}: {_reason(e)}") from None


class ShardSet:
    """The shards of one library held in the Ray object store: ``infos``, for each shard (in
    shard order) its ``info`` (``kinatlas info --json`` of the file, ``"file"`` its name in
    the set), and ``data``, an object ref of its file's bytes (a uint8 array) for each;
    ``info`` is the whole library's (``kinatlas info --json`` of the set). Made by
    :func:`build_shards` or :meth:`from_manifest`; checked to be one complete set when
    made. ``summaries`` are the shard builds' summaries (``None`` for a set read from
    files), ``yields`` the yield table they used, ``manifest`` the manifest it was saved
    to or read from (``None`` until then)."""

    __slots__ = ("preset", "infos", "data", "summaries", "yields", "manifest", "info")

    def __init__(self, infos, data, summaries=None, yields=None, manifest=None):
        if len(infos) != len(data):
            raise kinatlas.Error(
                f"a shard set needs one object per shard: {len(infos)} infos, {len(data)} objects"
            )
        self.info = _check_set(manifest or "shard-set", infos, manifest)
        order = sorted(range(len(infos)), key=lambda i: infos[i]["shard"]["index"])
        self.infos = [infos[i] for i in order]
        self.data = [data[i] for i in order]
        self.summaries = None if summaries is None else [summaries[i] for i in order]
        self.preset = self.infos[0]["shard"]["preset"]
        self.yields = yields
        self.manifest = manifest

    def __len__(self):
        return len(self.infos)

    @property
    def names(self):
        """The shards' names in the set (their ``info``'s ``"file"``)."""
        return [i["file"] for i in self.infos]

    @property
    def bytes(self):
        """Each shard file's size in bytes."""
        return [int(i["bytes"]) for i in self.infos]

    @classmethod
    def from_manifest(cls, manifest):
        """The set the manifest ``manifest`` lists, read by this process (from a folder it
        owns) and put into the object store. The files are checked to make the manifest's
        complete set before any is read whole."""
        manifest = os.path.abspath(os.fspath(manifest))
        infos = []
        for f in kinatlas.shard_set_files(manifest):
            infos.append(json.loads(kinatlas.ShardFile.open(f).info()))
        _check_set(manifest, infos, manifest)
        data = []
        for info in infos:
            array = np.fromfile(info["file"], dtype=np.uint8)
            if array.size != int(info["bytes"]):
                raise kinatlas.Error(
                    f"{info['file']}: changed while being read "
                    f"({array.size} bytes, {info['bytes']} before)"
                )
            data.append(ray.put(array))
            del array
        return cls(infos, data, manifest=manifest)

    def save(self, manifest):
        """Writes the shard files beside ``manifest`` (named as :func:`shard_files` names
        them) and the manifest listing them, in a folder this process owns, by the rule of
        every file kinatlas writes: each path new, an empty regular file or one of its kind
        (a kinatlas library; the manifest a manifest), checked for all before any is
        written; each written to ``FILE.partial`` beside it and moved into place. Answers
        the manifest (a dict)."""
        manifest = os.path.abspath(os.fspath(manifest))
        files = shard_files(manifest, len(self))
        _check_output(manifest, "manifest")
        for out in files:
            _check_output(out, "library")
        for ref, info, out in zip(self.data, self.infos, files):
            (array,) = _get([ref], f"{_place(info)} ({info['file']})")
            _write_output(out, memoryview(array))
            del array
        written = kinatlas.write_shard_set(manifest, files)
        self.manifest = manifest
        return written


_KINDS = {"library": "a kinatlas library", "manifest": "a shard-set manifest"}


def _holds(path, kind, size):
    """Whether the regular file ``path`` of ``size`` bytes holds ``kind`` (or is empty)."""
    if size == 0:
        return True
    with open(path, "rb") as f:
        head = f.read(64 * 1024)
    sqlite = head.startswith(b"SQLite format 3\0")
    if kind == "library":
        return sqlite and head[68:72] == b"KATL"
    return not sqlite and b"kinatlas-shard-set" in head


def _what_is(path, mode):
    if stat.S_ISLNK(mode):
        return f"a symbolic link (to {os.readlink(path)}), which kinatlas does not write through"
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _check_output(path, kind):
    """Refuses ``path`` as a file of ``kind`` to write unless nothing is there, or an empty
    regular file, or a regular file holding ``kind``: the engine's rule for its outputs."""
    try:
        meta = os.lstat(path)
    except FileNotFoundError:
        return
    except OSError as e:
        raise kinatlas.Error(f"{path}: {e.strerror}") from None
    advice = f"name a new file or {_KINDS[kind]}"
    if not stat.S_ISREG(meta.st_mode):
        if stat.S_ISDIR(meta.st_mode):
            advice = "name a file (a new one, or one inside it)"
        raise kinatlas.Error(
            f"refusing to write {path}: it is {_what_is(path, meta.st_mode)}; {advice}"
        )
    try:
        holds = _holds(path, kind, meta.st_size)
    except OSError as e:
        raise kinatlas.Error(f"{path}: {e.strerror}") from None
    if not holds:
        raise kinatlas.Error(
            f"refusing to write {path}: it is a file that is not {_KINDS[kind]}; {advice}"
        )


def _write_output(out, data):
    """``data`` written to ``out.partial`` and moved into place, ``out`` checked again
    first; a new path is taken with a hard link, so a file made there meanwhile is kept."""
    partial = f"{out}.partial"
    try:
        if os.path.lexists(partial):
            os.remove(partial)
        with open(partial, "xb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        _check_output(out, "library")
        if os.path.lexists(out):
            os.replace(partial, out)
        else:
            try:
                os.link(partial, out)
            except FileExistsError:
                raise kinatlas.Error(
                    f"refusing to write {out}: a file was made there meanwhile"
                ) from None
    except OSError as e:
        raise kinatlas.Error(f"{e.filename or out}: cannot write the shard: {e.strerror}") from None
    finally:
        if os.path.lexists(partial):
            os.remove(partial)


def build_shards(preset, n, manifest=None, threads=1, yields=None):
    """Builds the ``n`` shards of the library ``preset`` on Ray in two phases: the yield
    table (``yields``, or counted by :func:`count_yields` in ``n`` tasks at a time), then
    ``n`` shard tasks (one CPU each, spread over the nodes, ``threads`` worker threads
    inside each), each generating about its own ``1/n`` of the library with it, in its
    node's local storage, and answering the file's bytes through the object store.
    Answers the :class:`ShardSet`; with ``manifest`` (a path in a folder this process
    owns), also saved there (:meth:`ShardSet.save`)."""
    _positive(n, "n must be a positive number of shards")
    _positive(threads, "threads must be a positive number of threads")
    if manifest is not None:
        # Where the set will be saved is checked before any work.
        _check_output(os.path.abspath(os.fspath(manifest)), "manifest")
        for out in shard_files(manifest, n):
            _check_output(out, "library")
    if yields is None:
        yields = count_yields(preset, n, threads)
    stem = (
        "library"
        if manifest is None
        else os.path.splitext(os.path.basename(os.fspath(manifest)))[0]
    )
    table = ray.put(yields)
    builds = [
        _build_shard.options(scheduling_strategy="SPREAD").remote(
            preset, f"{i}/{n}", threads, table, f"{stem or 'library'}.shard-{i}-of-{n}.sqlite"
        )
        for i in range(1, n + 1)
    ]
    metas = [
        _get([meta], f"the build of shard {i}/{n} of {preset}")[0]
        for i, (meta, _) in enumerate(builds, start=1)
    ]
    shards = ShardSet(
        [m["info"] for m in metas],
        [data for _, data in builds],
        summaries=[m["summary"] for m in metas],
        yields=yields,
    )
    if manifest is not None:
        shards.save(manifest)
    return shards


@ray.remote
class ShardActor:
    """A Ray actor holding one shard: it writes the shard's bytes (from the object store)
    into its node's local storage, checks the file is the shard ``info`` describes, holds
    it open (:class:`kinatlas.ShardFile`) and answers its calls."""

    def __init__(self, data, info):
        # `data` is ``[ref]``: fetched here rather than as an argument Ray resolves, so that
        # a restarted actor fetches it again, and Ray rebuilds it from its task if its node
        # is gone.
        (data,) = ray.get(data)
        self._folder = tempfile.mkdtemp(prefix="kinatlas-shard-", dir=local_dir())
        path = os.path.join(self._folder, os.path.basename(info["file"]))
        with open(path, "wb") as f:
            f.write(memoryview(data))
        del data
        self._file = kinatlas.ShardFile.open(path)
        held = json.loads(self._file.info())
        for key in ("shard", "entries", "bytes", "preset", "families"):
            if held.get(key) != info.get(key):
                raise kinatlas.Error(
                    f"{_place(info)} ({info['file']}): the bytes received are not this shard "
                    f"(their {key} differ)"
                )

    def ready(self):
        """Where the shard is held: ``{"node": node id, "path": the local file}``."""
        path = None if self._file is None else os.fspath(self._file.path)
        return {"node": _node(), "path": path}

    def close(self):
        """Removes the local file (the actor is stopped next)."""
        self._file = None
        shutil.rmtree(self._folder, ignore_errors=True)

    def info(self):
        return self._file.info()

    def load(self, kind):
        return self._file.load(kind)

    def nearest(self, kind, query, k):
        return self._file.nearest(kind, query, k)

    def family_nearest(self, kind, family, query, k):
        return self._file.family_nearest(kind, family, query, k)

    def nearest_many(self, kind, queries, k):
        return self._file.nearest_many(kind, queries, k)

    def nearest_many_within(self, kind, queries, k, radius):
        return self._file.nearest_many_within(kind, queries, k, radius)

    def probe_many(self, kind, queries):
        return self._file.probe_many(kind, queries)

    def family_nearest_many(self, kind, family, queries, k):
        return self._file.family_nearest_many(kind, family, queries, k)

    def entries(self, ids):
        return self._file.entries(ids)

    def vectors(self, kind):
        return self._file.vectors(kind)

    def family_vectors(self, kind):
        return self._file.family_vectors(kind)


class RemoteShard:
    """A :class:`ShardActor` seen as a shard: ``info`` is the set's (known before the actor
    started), each other call waits for the actor's answer (at most ``timeout`` seconds;
    ``None``: as long as it takes, through the actor's restarts). A call that fails raises
    :class:`kinatlas.Error` with the reason in one line; the engine names the shard."""

    __slots__ = ("actor", "_info", "_text", "timeout")

    def __init__(self, actor, info, timeout=None):
        self.actor = actor
        self._info = info
        self._text = json.dumps(info)
        self.timeout = timeout

    def _call(self, method, *args):
        try:
            return ray.get(getattr(self.actor, method).remote(*args), timeout=self.timeout)
        except ray.exceptions.GetTimeoutError:
            raise kinatlas.Error(f"its Ray actor gave no answer within {self.timeout} s") from None
        except ray.exceptions.RayError as e:
            raise kinatlas.Error(f"its Ray actor failed: {_reason(e)}") from None

    def info(self):
        return self._text

    def load(self, kind):
        return self._call("load", kind)

    def nearest(self, kind, query, k):
        return self._call("nearest", kind, query, k)

    def family_nearest(self, kind, family, query, k):
        return self._call("family_nearest", kind, family, query, k)

    def nearest_many(self, kind, queries, k):
        return self._call("nearest_many", kind, queries, k)

    def nearest_many_within(self, kind, queries, k, radius):
        return self._call("nearest_many_within", kind, queries, k, radius)

    def probe_many(self, kind, queries):
        return self._call("probe_many", kind, queries)

    def family_nearest_many(self, kind, family, queries, k):
        return self._call("family_nearest_many", kind, family, queries, k)

    def entries(self, ids):
        return self._call("entries", ids)

    def vectors(self, kind):
        return self._call("vectors", kind)

    def family_vectors(self, kind):
        return self._call("family_vectors", kind)


def _megabytes(n):
    return f"{n / 1e6:,.0f} MB"


def _check_room(infos, needs):
    """Refuses actors no node of the cluster could ever hold, before any starts."""
    nodes = [n["Resources"] for n in ray.nodes() if n.get("Alive")]
    for info, need in zip(infos, needs):
        if not any(all(r.get(k, 0) >= v for k, v in need.items()) for r in nodes):
            wanted = ", ".join(
                _megabytes(v) + " of memory" if k == "memory" else f"{v:g} {k}"
                for k, v in need.items()
            )
            raise kinatlas.Error(
                f"{_place(info)} ({info['file']}) needs {wanted}; no node of the cluster has "
                "as much (num_cpus=, memory= and resources= say what each actor takes)"
            )
    cpus = sum(need.get("CPU", 0) for need in needs)
    total = sum(r.get("CPU", 0) for r in nodes)
    if cpus > total:
        raise kinatlas.Error(
            f"the {len(needs)} shard actors need {cpus:g} CPUs together, the cluster has "
            f"{total:g}: pass a smaller num_cpus="
        )


class ShardService:
    """A shard set served by one :class:`ShardActor` per shard, and queried through a
    :class:`kinatlas.Library` over them: the query runs in this process, in Rust, and asks
    every shard for its nearest entries and the entries it keeps.

    ``shards`` is a :class:`ShardSet` (from :func:`build_shards`) or a manifest path in a
    folder this process owns (:meth:`ShardSet.from_manifest`). The set is checked whole
    before any actor starts; each actor then takes its shard from the object store into its
    node's local storage. Every failure raises :class:`kinatlas.Error` naming the shard,
    and one while starting stops every actor already started.

    Each actor reserves ``num_cpus`` CPUs and ``memory`` bytes (default: twice its shard's
    bytes and 64 MiB) so that Ray spreads them (``scheduling_strategy`` ``"SPREAD"`` by
    default); ``actor_options`` go to ``ShardActor.options`` (``resources=``,
    ``runtime_env=``, ...). An actor that dies (its node lost) is restarted, up to
    ``max_restarts`` times (``-1``: always), on any node with room, and the calls it was
    answering are retried: queries wait for it. ``timeout`` bounds each call in seconds
    (``None``: no bound), ``start_timeout`` the actors' start. Each actor answers up to
    ``max_concurrency`` calls at once (the shard's calls release the GIL), so concurrent
    queries from threads sharing the service do not wait for each other."""

    def __init__(
        self,
        shards,
        num_cpus=1,
        memory=None,
        max_restarts=-1,
        timeout=None,
        start_timeout=300.0,
        max_concurrency=4,
        **actor_options,
    ):
        if isinstance(shards, (str, os.PathLike)):
            shards = ShardSet.from_manifest(shards)
        if not isinstance(shards, ShardSet):
            raise kinatlas.Error(
                f"shards must be a ShardSet or a manifest path, got {type(shards).__name__}"
            )
        if not isinstance(num_cpus, (int, float)) or isinstance(num_cpus, bool) or num_cpus < 0:
            raise kinatlas.Error(f"num_cpus must be a number of CPUs, at least 0, got {num_cpus!r}")
        if memory is not None and (
            not isinstance(memory, int) or isinstance(memory, bool) or memory < 1
        ):
            raise kinatlas.Error(f"memory must be a positive number of bytes, got {memory!r}")
        if not isinstance(max_restarts, int) or isinstance(max_restarts, bool) or max_restarts < -1:
            raise kinatlas.Error(
                f"max_restarts must be -1 (always) or a number of restarts, got {max_restarts!r}"
            )
        if (
            not isinstance(max_concurrency, int)
            or isinstance(max_concurrency, bool)
            or max_concurrency < 1
        ):
            raise kinatlas.Error(
                f"max_concurrency must be a positive number of calls, got {max_concurrency!r}"
            )
        for key, value in (("timeout", timeout), ("start_timeout", start_timeout)):
            if value is not None and (
                not isinstance(value, (int, float)) or isinstance(value, bool) or value <= 0
            ):
                raise kinatlas.Error(f"{key} must be a positive number of seconds, got {value!r}")
        self.shards = shards
        self.actors = []
        self.names = []
        needs = []
        for size in shards.bytes:
            need = {"memory": memory if memory is not None else 2 * size + ACTOR_BASE_MEMORY}
            if num_cpus:
                need["CPU"] = num_cpus
            need.update(actor_options.get("resources") or {})
            needs.append(need)
        _check_room(shards.infos, needs)
        options = {
            "num_cpus": num_cpus,
            "max_restarts": max_restarts,
            "max_task_retries": -1 if max_restarts else 0,
            "scheduling_strategy": "SPREAD",
            # The shard's calls release the GIL: concurrent queries run in parallel.
            "max_concurrency": max_concurrency,
            **actor_options,
        }
        token = uuid.uuid4().hex[:8]
        try:
            for info, data, need in zip(shards.infos, shards.data, needs):
                part = info["shard"]
                name = f"kinatlas-{token}-shard-{part['index']}-of-{part['count']}"
                actor = ShardActor.options(name=name, memory=need["memory"], **options).remote(
                    [data], info
                )
                self.actors.append(actor)
                self.names.append(name)
            self.placed = self._started(start_timeout)
            self.remote = [RemoteShard(a, i, timeout) for a, i in zip(self.actors, shards.infos)]
            name = shards.manifest if shards.manifest is not None else f"{shards.preset}.shard-set"
            self.library = kinatlas.Library.from_shards(name, self.remote, shards.manifest)
        except BaseException:
            self.close()
            raise

    def _started(self, timeout):
        """Waits for every actor to hold its shard: where each is."""
        ready = [a.ready.options(max_task_retries=0).remote() for a in self.actors]
        end = None if timeout is None else time.monotonic() + timeout
        placed = []
        for info, ref in zip(self.shards.infos, ready):
            left = None if end is None else max(end - time.monotonic(), 0.001)
            where = f"{_place(info)} ({info['file']})"
            try:
                placed.append(ray.get(ref, timeout=left))
            except ray.exceptions.GetTimeoutError:
                raise kinatlas.Error(
                    f"{where}: its Ray actor did not start within {timeout} s"
                ) from None
            except ray.exceptions.RayError as e:
                raise kinatlas.Error(
                    f"{where}: its Ray actor did not start: {_reason(e)}"
                ) from None
        return placed

    def where(self):
        """Where each shard is held now: ``{"node", "path"}`` per shard, in shard order
        (after a restart, the new place)."""
        placed = []
        for shard, info in zip(self.remote, self.shards.infos):
            try:
                placed.append(shard._call("ready"))
            except kinatlas.Error as e:
                raise kinatlas.Error(f"{_place(info)} ({info['file']}): {e}") from None
        return placed

    @property
    def path(self):
        """The set's name in answers: its manifest, or ``PRESET.shard-set``."""
        return self.library.path

    def info(self):
        """``kinatlas info --json`` of the set."""
        return self.library.info()

    def query_path(self, points, **options):
        """:meth:`kinatlas.Library.query_path` over the served shards."""
        return self.library.query_path(points, **options)

    def query_motion(self, poses, **options):
        """:meth:`kinatlas.Library.query_motion` over the served shards."""
        return self.library.query_motion(poses, **options)

    def close(self):
        """Removes the actors' local files and stops them; returns once they are gone (or
        after ``CLOSE_WAIT`` seconds)."""
        actors, self.actors = self.actors, []
        if not actors:
            return
        closing = []
        for actor in actors:
            try:
                closing.append(actor.close.remote())
            except ray.exceptions.RayError:
                pass
        try:
            ray.wait(closing, num_returns=len(closing), timeout=CLOSE_WAIT / 2)
        except ray.exceptions.RayError:
            pass
        for actor in actors:
            ray.kill(actor, no_restart=True)
        # A call to a stopped actor fails at once: each is gone when a call to it fails.
        end = time.monotonic() + CLOSE_WAIT
        for actor in actors:
            while time.monotonic() < end:
                try:
                    ping = actor.ready.options(max_task_retries=0).remote()
                    ray.get(ping, timeout=max(end - time.monotonic(), 0.001))
                except ray.exceptions.RayError:
                    break
                time.sleep(0.05)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
