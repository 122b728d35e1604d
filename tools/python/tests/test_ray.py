"""kinatlas.ray on a real local Ray runtime (2 CPUs, no dashboard, no usage reporting):
the shard builds as Ray tasks (the yield count, then the shards), and the query service with
one actor per shard, against the single-file library. Skipped only when ray is not
installed."""

import os
import time

import pytest

ray = pytest.importorskip("ray")

import kinatlas  # noqa: E402
import kinatlas.ray as kray  # noqa: E402
from conftest import EXAMPLES, read_task  # noqa: E402
from test_shards import assert_same_library, same_answer, whole_yields  # noqa: E402


@pytest.fixture(scope="module")
def runtime():
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def ray_set(runtime, tmp_path_factory):
    """The tiny library built as 4 shards by Ray tasks."""
    manifest = tmp_path_factory.mktemp("ray-set") / "set.toml"
    started = time.perf_counter()
    built = kray.build_shards("tiny", 4, manifest)
    print(f"\n4-shard Ray build of tiny: {time.perf_counter() - started:.2f} s")
    assert len(built["shards"]) == 4 and built["manifest"]["preset"] == "tiny"
    assert built["yields"]["preset"] == "tiny"
    return manifest


def test_ray_build_equals_the_single_file(ray_set, tiny_file, tiny):
    files = kinatlas.shard_set_files(ray_set)
    assert [os.path.basename(f) for f in files] == [f"set.shard-{i}-of-4.sqlite" for i in range(1, 5)]
    assert_same_library(files, tiny_file)
    info = kinatlas.Library.open(ray_set).info()
    assert info["entries"] == tiny.info()["entries"]
    assert [f["entries"] for f in info["families"]] == [f["entries"] for f in tiny.info()["families"]]


def test_yields_counted_in_waves_are_the_serial_count(runtime, tiny_file, tmp_path):
    serial = {r["family"]: r["entries"] for r in whole_yields()["runs"]}
    counted = kray.count_yields("tiny", 3)
    runs = {r["family"]: r for r in counted["runs"]}
    assert list(runs) == list(serial)
    for family, entries in serial.items():
        # From block 0, the blocks the serial count took and perhaps a few more.
        assert runs[family]["first_block"] == 0
        assert runs[family]["entries"][: len(entries)] == entries, family
    # One table serves any number of shards.
    manifest = tmp_path / "set.toml"
    built = kray.build_shards("tiny", 7, manifest, yields=counted)
    assert built["yields"] is counted
    assert_same_library(kinatlas.shard_set_files(manifest), tiny_file)


def test_bad_shard_counts_raise(runtime, tmp_path):
    for n in (0, -1, 1.5, True):
        with pytest.raises(kinatlas.Error, match="n must be"):
            kray.build_shards("tiny", n, tmp_path / "set.toml")
        with pytest.raises(kinatlas.Error, match="tasks must be"):
            kray.count_yields("tiny", n)


def test_service_answers_as_the_single_file(ray_set, tiny, tiny_file, cli):
    path = read_task("table6.2-closed.csv")
    motion = read_task("ch7.6-crank-rocker-motion.csv")
    with kray.ShardService(ray_set) as service:
        assert len(service.actors) == 4
        assert service.info() == kinatlas.Library.open(ray_set).info()
        for options in ({}, {"descriptor": "curvature", "k": 3}):
            answer = service.query_path(path, **options)
            assert same_answer(answer, tiny.query_path(path, **options)), options
            assert len(answer["results"]) == options.get("k", 5)
        # and as the command line, over the single file and over the Ray-built manifest.
        default = service.query_path(path)
        for library in (tiny_file, ray_set):
            expected = cli("query", "path", EXAMPLES / "table6.2-closed.csv", "--library", library)
            assert same_answer(default, expected), library
        answer = service.query_motion(motion, grid=24)
        assert same_answer(answer, tiny.query_motion(motion, grid=24))
        example = EXAMPLES / "ch7.6-crank-rocker-motion.csv"
        expected = cli("query", "motion", example, "--grid", "24", "--library", ray_set)
        assert same_answer(answer, expected)
        assert answer["results"]
        # The same manifest opened from files answers the very same document.
        local = kinatlas.Library.open(ray_set).query_path(path)
        assert same_answer(service.query_path(path), local)


def test_service_reports_a_dead_shard(ray_set):
    service = kray.ShardService(ray_set)
    service.info()
    ray.kill(service.actors[2])
    with pytest.raises(kinatlas.Error, match="shard 3/4"):
        service.query_path(read_task("table6.2-closed.csv"))
    service.close()
