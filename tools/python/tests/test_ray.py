"""kinatlas.ray on a real local Ray runtime (4 logical CPUs, no dashboard, no usage
reporting): the shard builds as Ray tasks (the yield count, then the shards, handed back
through the object store), the query service with one actor per shard against the
single-file library, and its failures: broken sets refused before any actor starts, as
kinatlas.Error, with no actor left. Skipped only when ray is not installed."""

import json
import os
import re
import time

import pytest

ray = pytest.importorskip("ray")

import kinatlas  # noqa: E402
import kinatlas.ray as kray  # noqa: E402
from conftest import EXAMPLES, read_task  # noqa: E402
from test_shards import assert_same_library, same_answer, whole_yields  # noqa: E402


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    """The node-local storage of the runtime's workers."""
    return tmp_path_factory.mktemp("node-local")


@pytest.fixture(scope="module")
def runtime(local):
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    # The workers inherit the driver's environment: their local storage is `local`.
    saved = os.environ.get("KINATLAS_RAY_DIR")
    os.environ["KINATLAS_RAY_DIR"] = str(local)
    ray.init(num_cpus=4, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()
    if saved is None:
        del os.environ["KINATLAS_RAY_DIR"]
    else:
        os.environ["KINATLAS_RAY_DIR"] = saved


def live_actors():
    """The actors of this job Ray does not count as dead, and the named ones."""
    job = ray.get_runtime_context().get_job_id()
    table = ray._private.state.actors()
    alive = [a for a in table.values() if a["State"] != "DEAD" and a["JobID"] == job]
    return alive, ray.util.list_named_actors(all_namespaces=True)


def assert_no_actor_left():
    end = time.monotonic() + 10
    while time.monotonic() < end and any(live_actors()):
        time.sleep(0.1)
    assert live_actors() == ([], [])


@pytest.fixture(scope="module")
def ray_build(runtime, tmp_path_factory, local):
    """The tiny library built as 4 shards by Ray tasks, and saved with its manifest."""
    manifest = tmp_path_factory.mktemp("ray-set") / "set.toml"
    started = time.perf_counter()
    shards = kray.build_shards("tiny", 4, manifest)
    print(f"\n4-shard Ray build of tiny: {time.perf_counter() - started:.2f} s")
    assert isinstance(shards, kray.ShardSet) and len(shards) == 4
    assert shards.preset == "tiny" and shards.yields["preset"] == "tiny"
    assert shards.manifest == str(manifest)
    assert [s["shard"]["index"] for s in shards.summaries] == [1, 2, 3, 4]
    # Built in the workers' local storage, which they left empty.
    assert list(local.iterdir()) == []
    return shards


@pytest.fixture(scope="module")
def ray_set(ray_build):
    return ray_build.manifest


def test_ray_build_equals_the_single_file(ray_build, ray_set, tiny_file, tiny):
    files = kinatlas.shard_set_files(ray_set)
    assert [os.path.basename(f) for f in files] == [
        f"set.shard-{i}-of-4.sqlite" for i in range(1, 5)
    ]
    assert ray_build.names == [os.path.basename(f) for f in files]
    assert ray_build.bytes == [os.path.getsize(f) for f in files]
    assert_same_library(files, tiny_file)
    info = kinatlas.Library.open(ray_set).info()
    assert info["entries"] == tiny.info()["entries"] == ray_build.info["entries"]
    assert [f["entries"] for f in info["families"]] == [
        f["entries"] for f in tiny.info()["families"]
    ]
    # The bytes in the object store are the saved files.
    for ref, f in zip(ray_build.data, files):
        assert ray.get(ref).tobytes() == open(f, "rb").read()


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
    assert built.yields is counted
    assert_same_library(kinatlas.shard_set_files(manifest), tiny_file)


def test_bad_shard_counts_raise(runtime, tmp_path):
    for n in (0, -1, 1.5, True):
        with pytest.raises(kinatlas.Error, match="n must be"):
            kray.build_shards("tiny", n, tmp_path / "set.toml")
        with pytest.raises(kinatlas.Error, match="tasks must be"):
            kray.count_yields("tiny", n)
    with pytest.raises(kinatlas.Error, match="threads must be"):
        kray.build_shards("tiny", 2, threads=0)
    assert list(tmp_path.iterdir()) == []


def test_service_answers_as_the_single_file(ray_build, ray_set, tiny, tiny_file, cli, local):
    path = read_task("table6.2-closed.csv")
    motion = read_task("ch7.6-crank-rocker-motion.csv")
    with kray.ShardService(ray_set) as service:
        assert len(service.actors) == 4
        assert service.info() == kinatlas.Library.open(ray_set).info()
        # Each actor holds its shard in its own local storage, not at the driver's path.
        held = [w["path"] for w in service.where()]
        assert all(os.path.dirname(os.path.dirname(p)) == str(local) for p in held)
        assert [os.path.basename(p) for p in held] == ray_build.names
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
    # Closed: the local files are gone, and so are the actors.
    assert list(local.iterdir()) == []
    assert_no_actor_left()
    # The set straight from the object store answers the same, named after its manifest.
    with kray.ShardService(ray_build) as service:
        assert same_answer(service.query_path(path), default)
        assert str(service.path) == str(ray_set)
    assert_no_actor_left()


def test_service_reports_a_dead_shard(ray_set):
    service = kray.ShardService(ray_set)
    ray.kill(service.actors[2], no_restart=True)
    with pytest.raises(kinatlas.Error, match="shard 3/4") as failed:
        service.query_path(read_task("table6.2-closed.csv"))
    message = str(failed.value)
    assert "died" in message and "Traceback" not in message and len(message.splitlines()) == 1
    service.close()
    assert_no_actor_left()


def test_a_restarted_actor_answers_the_same(ray_set, tiny):
    path = read_task("table6.2-closed.csv")
    with kray.ShardService(ray_set) as service:
        before = service.where()[1]
        # Killed as a crash would: Ray restarts it, and the query waits for it.
        ray.kill(service.actors[1], no_restart=False)
        assert same_answer(service.query_path(path), tiny.query_path(path))
        after = service.where()[1]
        assert after["path"] != before["path"] and os.path.basename(
            after["path"]
        ) == os.path.basename(before["path"])
    assert_no_actor_left()


def write_manifest(path, preset_hash, files):
    """A manifest written by hand, with no check of the files it lists."""
    listed = ", ".join(json.dumps(str(f)) for f in files)
    path.write_text(
        f'format = "kinatlas-shard-set-1"\npreset = "tiny"\npreset_hash = "{preset_hash}"\n'
        f"shards = [{listed}]\n"
    )
    return path


def test_broken_sets_are_refused_before_any_actor_starts(ray_build, ray_set, tmp_path):
    files = kinatlas.shard_set_files(ray_set)
    preset_hash = ray_build.infos[0]["shard"]["preset_hash"]
    other = tmp_path / "other.shard-1-of-3.sqlite"
    kinatlas.build("tiny", other, shard="1/3", threads=1)
    garbage = tmp_path / "garbage.sqlite"
    garbage.write_bytes(b"not a library" * 100)
    cases = {
        "missing": ([*files[:3], tmp_path / "gone.sqlite"], "gone.sqlite"),
        "another split": ([other, *files[1:]], "shard 1 of 3"),
        "a shard left out": (files[:3], "shard"),
        "not a library": ([garbage, *files[1:]], "garbage.sqlite"),
    }
    for case, (listed, expected) in cases.items():
        manifest = write_manifest(tmp_path / "broken.toml", preset_hash, listed)
        with pytest.raises(kinatlas.Error, match=expected) as failed:
            kray.ShardService(manifest)
        assert "Traceback" not in str(failed.value), case
        assert live_actors() == ([], []), case
    # A set made of two builds' shards is refused when it is made.
    mixed_infos = [
        dict(ray_build.infos[0], shard=json.loads(kinatlas.ShardFile.open(other).info())["shard"])
    ]
    with pytest.raises(kinatlas.Error, match="shard 1 of 3"):
        kray.ShardSet(mixed_infos + ray_build.infos[1:], ray_build.data)
    assert live_actors() == ([], [])


def test_failures_while_starting_stop_every_actor(ray_build):
    # Shard 2's bytes handed to shard 1: the actor refuses them; the others are stopped.
    swapped = kray.ShardSet(ray_build.infos, [ray_build.data[1], *ray_build.data[1:]])
    with pytest.raises(
        kinatlas.Error, match=r"shard 1/4 \(set.shard-1-of-4.sqlite\).*not this shard"
    ):
        kray.ShardService(swapped)
    assert_no_actor_left()
    # More than any node has: refused before any actor starts.
    with pytest.raises(
        kinatlas.Error,
        match=r"shard 1/4 \(set.shard-1-of-4.sqlite\) needs [\d,]+ MB of memory, 1 CPU; no node",
    ):
        kray.ShardService(ray_build, memory=1 << 50)
    with pytest.raises(kinatlas.Error, match="need 6 CPUs together, the cluster has 4"):
        kray.ShardService(ray_build, num_cpus=1.5)
    with pytest.raises(kinatlas.Error, match=r"needs [\d,]+ MB of memory, 1 CPU, 1 gpu; no node"):
        kray.ShardService(ray_build, resources={"gpu": 1})
    assert live_actors() == ([], [])
    for bad, message in (
        (dict(num_cpus=-1), "num_cpus must be"),
        (dict(memory=0), "memory must be"),
        (dict(max_restarts=-2), "max_restarts must be"),
        (dict(timeout=0), "timeout must be"),
        (dict(start_timeout=-1.0), "start_timeout must be"),
        (dict(max_concurrency=0), "max_concurrency must be"),
    ):
        with pytest.raises(kinatlas.Error, match=message):
            kray.ShardService(ray_build, **bad)
    with pytest.raises(kinatlas.Error, match="shards must be a ShardSet or a manifest path"):
        kray.ShardService(42)
    assert live_actors() == ([], [])


def test_concurrent_queries_share_the_service(ray_build, tiny):
    from concurrent.futures import ThreadPoolExecutor

    path = read_task("table6.2-closed.csv")
    expected = tiny.query_path(path, k=3)
    with kray.ShardService(ray_build, num_cpus=0.5, max_concurrency=2) as service:
        with ThreadPoolExecutor(4) as pool:
            answers = list(pool.map(lambda _: service.query_path(path, k=3), range(8)))
    assert all(same_answer(a, expected) for a in answers)
    assert_no_actor_left()


def test_saving_follows_the_rule_of_every_output(ray_build, tmp_path):
    files = kray.shard_files(tmp_path / "set.toml", 4)
    text = tmp_path / "notes.txt"
    text.write_text("not a library")
    link = "a symbolic link (to notes.txt), which kinatlas does not write through"
    cases = {
        link: lambda f: os.symlink("notes.txt", f),
        "a directory; name a file": lambda f: os.mkdir(f),
        "a FIFO (named pipe)": lambda f: os.mkfifo(f),
        "a file that is not a kinatlas library": lambda f: open(f, "w").write("x,y\n"),
    }
    for expected, make in cases.items():
        make(files[2])
        before = sorted(p.name for p in tmp_path.iterdir())
        with pytest.raises(
            kinatlas.Error, match=re.escape(f"refusing to write {files[2]}: it is {expected}")
        ):
            ray_build.save(tmp_path / "set.toml")
        # Refused before any file is written.
        assert sorted(p.name for p in tmp_path.iterdir()) == before, expected
        with pytest.raises(kinatlas.Error, match="refusing to write"):
            kray.build_shards("tiny", 4, tmp_path / "set.toml")
        if os.path.isdir(files[2]) and not os.path.islink(files[2]):
            os.rmdir(files[2])
        else:
            os.remove(files[2])
    with pytest.raises(kinatlas.Error, match="it is a file that is not a shard-set manifest"):
        ray_build.save(text)
    assert text.read_text() == "not a library"
    # Over an earlier save, and over empty files, the set is written again.
    open(files[0], "w").close()
    written = ray_build.save(tmp_path / "set.toml")
    assert written == ray_build.save(tmp_path / "set.toml")
    assert [os.path.getsize(f) for f in files] == ray_build.bytes
    assert not any(p.name.endswith(".partial") for p in tmp_path.iterdir())


def test_a_failing_shard_build_names_the_shard(runtime, tmp_path):
    # A yield table of another preset: every shard task refuses it.
    table = kinatlas.merge_yields("default", [kinatlas.count_yields("default", "circle")])
    with pytest.raises(
        kinatlas.Error, match=r"the build of shard 1/2 of tiny: .*is for preset default"
    ):
        kray.build_shards("tiny", 2, yields=table)
    assert list(tmp_path.iterdir()) == []
