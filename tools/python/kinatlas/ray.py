"""Sharded kinatlas libraries on a Ray cluster: shard builds as Ray tasks (a yield count,
then the shards), and a query service with one Ray actor per shard.

``ray`` is an optional dependency (``pip install ray``); this module imports it::

    import ray, kinatlas.ray as kray

    ray.init()                                   # or ray.init(address="auto") on a cluster
    kray.build_shards("default", 8, "/shared/set.toml")  # counts the yields, builds 8 shards
    service = kray.ShardService("/shared/set.toml")
    service.query_path(points, k=3)              # the document `kinatlas query path --json` prints

The shard files are written, and read, at the paths given: on a cluster of several machines
they must be on a file system every node sees at that path (or copied there before the
service starts).
"""

import math
import os

import ray

import kinatlas

__all__ = [
    "RemoteShard",
    "ShardActor",
    "ShardService",
    "build_shards",
    "count_yields",
    "shard_files",
]


def shard_files(manifest, n):
    """The files of the ``n`` shards of the set ``manifest``, beside it and named after it as
    ``kinatlas build --shards`` names them (``set.toml`` → ``set.shard-2-of-4.sqlite``)."""
    manifest = os.path.abspath(os.fspath(manifest))
    folder, name = os.path.split(manifest)
    stem = os.path.splitext(name)[0] or "library"
    return [os.path.join(folder, f"{stem}.shard-{i}-of-{n}.sqlite") for i in range(1, n + 1)]


@ray.remote(num_cpus=1)
def _build_shard(preset, out, shard, threads, yields):
    """One shard build (``kinatlas build --shard I/N --yields``) on a Ray worker."""
    return kinatlas.build(preset, out, shard=shard, threads=threads, yields=yields)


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


def count_yields(preset, tasks, threads=1):
    """The yield table of ``preset``, counted by waves of at most ``tasks`` Ray tasks (one
    CPU each, ``threads`` worker threads inside each): every block of the families with a
    known number of candidates and ``tasks`` blocks of each family sampled until a target
    first, then, while a sampled family's count is short of its target, the blocks its
    yield so far says are left (and 2% more). A block's cost is taken as its candidates
    plus the entries they are expected to yield (each is described). Answers the table (a
    dict), which ``build_shards`` of any number of shards of the preset takes."""
    if not isinstance(tasks, int) or isinstance(tasks, bool) or tasks < 1:
        raise kinatlas.Error(f"tasks must be a positive number of Ray tasks, got {tasks!r}")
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
        table = kinatlas.merge_yields(preset, [table] + ray.get(counts))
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


def build_shards(preset, n, manifest, threads=1, yields=None):
    """Builds the ``n`` shards of the library ``preset`` on Ray in two phases, then writes
    the manifest ``manifest`` listing them: the yield table (``yields``, or counted by
    :func:`count_yields` in ``n`` tasks at a time), then ``n`` shard tasks (one CPU each,
    ``threads`` worker threads inside each), each generating about its own ``1/n`` of the
    library with it. Answers ``{"manifest": ..., "shards": [build summary of each shard],
    "yields": the table}``."""
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise kinatlas.Error(f"n must be a positive number of shards, got {n!r}")
    manifest = os.path.abspath(os.fspath(manifest))
    files = shard_files(manifest, n)
    if yields is None:
        yields = count_yields(preset, n, threads)
    table = ray.put(yields)
    builds = [
        _build_shard.remote(preset, out, f"{i}/{n}", threads, table)
        for i, out in enumerate(files, start=1)
    ]
    summaries = ray.get(builds)
    written = kinatlas.write_shard_set(manifest, files)
    return {"manifest": written, "shards": summaries, "yields": yields}


@ray.remote
class ShardActor:
    """A Ray actor holding one shard file open (:class:`kinatlas.ShardFile`) and answering
    its calls."""

    def __init__(self, path):
        self._file = kinatlas.ShardFile.open(path)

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
    """A :class:`ShardActor` seen as a shard: each call waits for the actor's answer. The
    engine calls these methods from inside a query."""

    __slots__ = ("actor", "_info")

    def __init__(self, actor):
        self.actor = actor
        self._info = None

    def info(self):
        if self._info is None:
            self._info = ray.get(self.actor.info.remote())
        return self._info

    def load(self, kind):
        return ray.get(self.actor.load.remote(kind))

    def nearest(self, kind, query, k):
        return ray.get(self.actor.nearest.remote(kind, query, k))

    def family_nearest(self, kind, family, query, k):
        return ray.get(self.actor.family_nearest.remote(kind, family, query, k))

    def nearest_many(self, kind, queries, k):
        return ray.get(self.actor.nearest_many.remote(kind, queries, k))

    def nearest_many_within(self, kind, queries, k, radius):
        return ray.get(self.actor.nearest_many_within.remote(kind, queries, k, radius))

    def probe_many(self, kind, queries):
        return ray.get(self.actor.probe_many.remote(kind, queries))

    def family_nearest_many(self, kind, family, queries, k):
        return ray.get(self.actor.family_nearest_many.remote(kind, family, queries, k))

    def entries(self, ids):
        return ray.get(self.actor.entries.remote(ids))

    def vectors(self, kind):
        return ray.get(self.actor.vectors.remote(kind))

    def family_vectors(self, kind):
        return ray.get(self.actor.family_vectors.remote(kind))


class ShardService:
    """The shard set ``manifest`` served by one :class:`ShardActor` per shard, and queried
    through a :class:`kinatlas.Library` over them: the query runs in this process, in Rust,
    and asks every shard for its nearest entries and the entries it keeps.

    ``num_cpus`` is what each actor reserves from Ray (0: actors are placed without taking
    a CPU from tasks); ``actor_options`` go to ``ShardActor.options`` (e.g. ``memory=`` or
    a ``scheduling_strategy``)."""

    def __init__(self, manifest, num_cpus=0, **actor_options):
        manifest = os.path.abspath(os.fspath(manifest))
        files = kinatlas.shard_set_files(manifest)
        options = {"num_cpus": num_cpus, **actor_options}
        self.actors = [ShardActor.options(**options).remote(os.fspath(f)) for f in files]
        self.shards = [RemoteShard(a) for a in self.actors]
        self.library = kinatlas.Library.from_shards(manifest, self.shards, manifest=manifest)

    @property
    def path(self):
        """The manifest."""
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
        """Stops the actors."""
        for actor in self.actors:
            ray.kill(actor)
        self.actors = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
