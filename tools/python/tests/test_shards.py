"""Sharded libraries from Python: shard builds, manifests, shard files answering the engine's
shard calls, and a library over Python shard objects, against the single-file library."""

import json
from pathlib import Path

import pytest

import kinatlas
from conftest import without_timing, read_task

KINDS = ("position", "centroid-distance", "curvature", "cumulative-angle")

# Fields naming the library file (a set's manifest, or the single file).
PATH_FIELDS = {"file", "library"}


def without_paths(doc):
    """``doc`` without timing fields nor the fields naming the library file."""
    if isinstance(doc, dict):
        return {k: without_paths(v) for k, v in doc.items() if k not in PATH_FIELDS}
    if isinstance(doc, list):
        return [without_paths(v) for v in doc]
    return doc


def same_answer(a, b):
    return without_paths(without_timing(a)) == without_paths(without_timing(b))


def assert_same_library(files, whole_file):
    """The shard files hold exactly the whole file's entries and vectors, in id order."""
    whole = kinatlas.ShardFile.open(whole_file)
    shards = [kinatlas.ShardFile.open(f) for f in files]
    for kind in KINDS:
        joined = [v for s in shards for v in s.vectors(kind)]
        assert joined == whole.vectors(kind), kind
    total = json.loads(whole.info())["entries"]
    ids = list(range(total))
    joined, at = [], 0
    for s in shards:
        part = json.loads(s.info())["shard"]
        assert part["first"] == at
        held = json.loads(s.info())["entries"]
        joined += json.loads(s.entries(ids[at : at + held]))
        at += held
    assert at == total
    assert joined == json.loads(whole.entries(ids))


@pytest.fixture(scope="module")
def two_shards(tmp_path_factory):
    """The tiny library as 2 shards built by ``kinatlas.build(shard=)``, and its manifest."""
    folder = tmp_path_factory.mktemp("set")
    files = [folder / f"part-{i}.sqlite" for i in (1, 2)]
    for i, f in enumerate(files, start=1):
        summary = kinatlas.build("tiny", f, shard=f"{i}/2", threads=1)
        assert Path(summary["file"]) == f and summary["entries"] > 0
    manifest = folder / "set.toml"
    written = kinatlas.write_shard_set(manifest, list(reversed(files)))
    assert written["preset"] == "tiny" and len(written["shards"]) == 2
    return manifest, files


def test_shard_builds_and_manifest_make_the_whole_library(two_shards, tiny_file, tiny, cli):
    manifest, files = two_shards
    assert [Path(f) for f in kinatlas.shard_set_files(manifest)] == files
    assert_same_library(files, tiny_file)
    info = kinatlas.Library.open(manifest).info()
    assert info["entries"] == tiny.info()["entries"]
    assert info == cli("info", "--library", manifest)
    # The command line reads the manifest Python wrote and answers as from the single file.
    points = read_task("table6.2-closed.csv")
    assert same_answer(kinatlas.Library.open(manifest).query_path(points), tiny.query_path(points))


def test_bad_shard_sets_raise(two_shards, tmp_path):
    manifest, files = two_shards
    m = str(pytest.raises(kinatlas.Error, kinatlas.write_shard_set, tmp_path / "x.toml", files[:1]).value)
    assert "shard" in m
    assert not (tmp_path / "x.toml").exists()
    with pytest.raises(kinatlas.Error):
        kinatlas.write_shard_set(tmp_path / "x.toml", files[0])
    with pytest.raises(kinatlas.Error):
        kinatlas.shard_set_files(tmp_path / "none.toml")
    with pytest.raises(kinatlas.Error, match="descriptor"):
        kinatlas.ShardFile.open(files[0]).nearest("colour", [0.0], 3)


def test_shard_files_answer_by_distance_then_id(two_shards, tiny_file):
    manifest, files = two_shards
    whole = kinatlas.ShardFile.open(tiny_file)
    shards = [kinatlas.ShardFile.open(f) for f in files]
    dims = len(whole.vectors("curvature")) // json.loads(whole.info())["entries"]
    query = whole.vectors("curvature")[5 * dims : 6 * dims]
    merged = sorted((p for s in shards for p in s.nearest("curvature", query, 7)), key=lambda p: (p[1], p[0]))
    assert merged[:7] == whole.nearest("curvature", query, 7)
    assert whole.nearest("curvature", query, 1)[0] == (5, 0.0)


def test_a_library_over_python_shards_answers_as_the_file(two_shards, tiny):
    manifest, files = two_shards
    calls = []

    class Counted:
        """A shard file seen through Python, counting the engine's calls."""

        def __init__(self, path):
            self.file = kinatlas.ShardFile.open(path)

        def __getattr__(self, name):
            method = getattr(self.file, name)

            def call(*args):
                calls.append(name)
                return method(*args)

            return call

    library = kinatlas.Library.from_shards(manifest, [Counted(f) for f in reversed(files)], manifest)
    assert library.info() == kinatlas.Library.open(manifest).info()
    path = read_task("table6.2-closed.csv")
    motion = read_task("ch7.6-crank-rocker-motion.csv")
    assert same_answer(library.query_path(path, k=3), tiny.query_path(path, k=3))
    assert same_answer(library.query_motion(motion, grid=24), tiny.query_motion(motion, grid=24))
    # A motion's map takes the nearer traversal direction: probed, then searched within.
    assert {"nearest_many_within", "probe_many", "family_nearest_many", "entries"} <= set(calls)


def test_shard_objects_without_the_optional_calls_answer_the_same(two_shards, tiny):
    manifest, files = two_shards
    required = {"info", "load", "nearest", "family_nearest", "nearest_many",
                "family_nearest_many", "entries", "vectors", "family_vectors"}

    class Plain:
        """A shard file with only the required calls."""

        def __init__(self, path):
            self.file = kinatlas.ShardFile.open(path)

        def __getattr__(self, name):
            if name not in required:
                raise AttributeError(name)
            return getattr(self.file, name)

    library = kinatlas.Library.from_shards(manifest, [Plain(f) for f in files], manifest)
    motion = read_task("ch7.6-crank-rocker-motion.csv")
    assert same_answer(library.query_motion(motion, grid=24), tiny.query_motion(motion, grid=24))


def test_a_failing_shard_raises_its_message(two_shards):
    manifest, files = two_shards

    class Down:
        def __init__(self, path):
            self.file = kinatlas.ShardFile.open(path)

        def info(self):
            return self.file.info()

        def __getattr__(self, name):
            def fail(*args):
                raise RuntimeError("shard host unreachable")

            return fail

    library = kinatlas.Library.from_shards(manifest, [kinatlas.ShardFile.open(files[0]), Down(files[1])])
    with pytest.raises(kinatlas.Error, match="shard host unreachable"):
        library.query_path(read_task("table6.2-closed.csv"))
    # One shard missing from the set is refused when the library is made.
    with pytest.raises(kinatlas.Error, match="shard"):
        kinatlas.Library.from_shards(manifest, [kinatlas.ShardFile.open(files[0])], manifest)
    with pytest.raises(kinatlas.Error, match="info"):
        kinatlas.Library.from_shards(manifest, [type("Bad", (), {"info": lambda self: "{"})()])


def whole_yields(preset="tiny"):
    """Every family of ``preset`` counted whole, merged."""
    plan = kinatlas.yield_plan(preset)
    tables = [kinatlas.count_yields(preset, f["family"], threads=1) for f in plan["families"]]
    return kinatlas.merge_yields(preset, tables)


def test_shards_built_with_yields_equal_those_built_without(two_shards, tmp_path):
    manifest, files = two_shards
    plan = kinatlas.yield_plan("tiny")
    assert plan["block"] == 1024
    assert [f["family"] for f in plan["families"]][-2:] == ["four-bar", "four-bar-portion"]
    assert plan["families"][-1]["blocks"] is None and plan["families"][-1]["target"] == 20000
    table = whole_yields()
    # Counted in parts, in any order, the table is the same.
    four_bar = [r for r in table["runs"] if r["family"] == "four-bar"][0]["entries"]
    parts = [kinatlas.count_yields("tiny", "four-bar", (b, b + 1)) for b in range(len(four_bar))]
    merged = kinatlas.merge_yields("tiny", list(reversed(parts)))
    assert merged["runs"] == [{"family": "four-bar", "first_block": 0, "entries": four_bar}]
    out = tmp_path / "part-2.sqlite"
    summary = kinatlas.build("tiny", out, shard="2/2", threads=1, yields=table)
    assert summary["shard"]["index"] == 2
    with_table, without = kinatlas.ShardFile.open(out), kinatlas.ShardFile.open(files[1])
    for kind in KINDS:
        assert with_table.vectors(kind) == without.vectors(kind), kind
    info = json.loads(with_table.info())
    assert info["shard"] == json.loads(without.info())["shard"]
    ids = list(range(info["shard"]["first"], info["shard"]["end"]))
    assert json.loads(with_table.entries(ids)) == json.loads(without.entries(ids))


def test_bad_yields_raise(tmp_path):
    out = tmp_path / "x.sqlite"
    with pytest.raises(kinatlas.Error, match="is for preset default"):
        kinatlas.build("tiny", out, shard="2/2", yields=kinatlas.count_yields("default", "circle"))
    short = kinatlas.merge_yields("tiny", [kinatlas.count_yields("tiny", "four-bar", (0, 2))])
    with pytest.raises(kinatlas.Error, match="does not reach entry"):
        kinatlas.build("tiny", out, shard="2/2", yields=short)
    with pytest.raises(kinatlas.Error, match="yields are for a shard build"):
        kinatlas.build("tiny", out, yields=short)
    for bad in ("table", [short], {"format": 1}):
        with pytest.raises(kinatlas.Error):
            kinatlas.build("tiny", out, shard="1/2", yields=bad)
    for blocks in ((3, 3), (0, 10**9), (1,), "0..2", (-1, 2), (0.5, 2)):
        with pytest.raises(kinatlas.Error, match="blocks"):
            kinatlas.count_yields("tiny", "four-bar", blocks)
    with pytest.raises(kinatlas.Error, match="no family `gears`"):
        kinatlas.count_yields("tiny", "gears")
    with pytest.raises(kinatlas.Error, match="list of yield tables"):
        kinatlas.merge_yields("tiny", short)
    assert not out.exists()
