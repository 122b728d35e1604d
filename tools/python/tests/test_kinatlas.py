"""The Python package against the command line: the same tasks and options give the same
`--json` documents (timing fields aside), refusals raise kinatlas.Error with the command
line's message, and threads sharing a library query in parallel with unchanged answers."""

import json
import math
import threading
from pathlib import Path

import numpy as np
import pytest

import kinatlas
from conftest import EXAMPLES, read_task, without_timing

# (example, Python options, the same options on the command line)
PATH_CASES = [
    ("table6.2-closed.csv", {}, []),
    ("table6.2-open.csv", {}, []),
    ("table6.2-closed.csv", {"descriptor": "curvature", "k": 3}, ["--descriptor", "curvature", "-k", "3"]),
    ("table6.2-open.csv", {"closed": True, "k": 2}, ["--closed", "-k", "2"]),
]

MOTION_CASES = [
    ("ch7.6-crank-rocker-motion.csv", {"grid": 24}, ["--grid", "24"]),
    (
        "table8.2-control-positions.csv",
        {"bspline": 100, "region": (-6, -3, 6, 3), "grid": 20, "k": 4},
        ["--bspline", "100", "--region=-6,-3,6,3", "--grid", "20", "-k", "4"],
    ),
    ("ch10.6-tangent-lines-motion.csv", {"lines": True, "grid": 16}, ["--lines", "--grid", "16"]),
    (
        "table9.1-control-positions.csv",
        {"interpolate": 60, "grid": 12, "k": 3},
        ["--interpolate", "60", "--grid", "12", "-k", "3"],
    ),
]


def test_error_is_an_exception():
    assert issubclass(kinatlas.Error, Exception)
    assert kinatlas.Error.__module__ == "kinatlas"


def test_info_is_the_cli_document(tiny, tiny_file, cli):
    info = tiny.info()
    assert info == cli("info", "--library", tiny_file)
    assert Path(info["file"]) == tiny_file and Path(tiny.path) == tiny_file
    assert info["entries"] == sum(f["entries"] for f in info["families"]) > 0
    assert str(info["entries"]) in repr(tiny)


def test_build_equals_the_cli_build(tiny_file, tmp_path, cli):
    summary = cli("build", "--preset", "tiny", "--out", tmp_path / "cli.sqlite")
    ours = kinatlas.build("tiny", tmp_path / "python.sqlite", threads=1)
    assert ours["threads"] == 1
    drop = {"file", "threads"}
    assert {k: v for k, v in without_timing(ours).items() if k not in drop} == {
        k: v for k, v in without_timing(summary).items() if k not in drop
    }
    # Same entries, descriptors and trees: the two files describe themselves alike.
    theirs = cli("info", "--library", tmp_path / "cli.sqlite")
    mine = kinatlas.Library.open(tmp_path / "python.sqlite").info()
    assert without_timing({**mine, "file": None}) == without_timing({**theirs, "file": None})


@pytest.mark.parametrize("example,options,flags", PATH_CASES)
def test_query_path_equals_the_cli(tiny, tiny_file, cli, example, options, flags):
    points = read_task(example)
    answer = tiny.query_path(points, **options)
    expected = cli("query", "path", EXAMPLES / example, "--library", tiny_file, *flags)
    assert without_timing(answer) == without_timing(expected)
    assert answer["query"]["points"] == len(points)
    assert len(answer["results"]) == options.get("k", 5)
    assert answer["elapsed_ms"] >= 0


def test_query_path_takes_lists_and_float32(tiny):
    points = read_task("table6.2-closed.csv")
    from_array = without_timing(tiny.query_path(points))
    assert without_timing(tiny.query_path(points.tolist())) == from_array
    assert without_timing(tiny.query_path([tuple(p) for p in points])) == from_array
    # float32 input is widened, not refused; the rounded task fits nearly as well.
    answer = tiny.query_path(points.astype(np.float32))
    assert answer["results"][0]["fit_error"] == pytest.approx(
        from_array["results"][0]["fit_error"], abs=1e-3
    )


def test_query_path_finds_an_exact_circle(tiny):
    t = np.linspace(0.0, 2.0 * np.pi, 60, endpoint=False)
    answer = tiny.query_path(np.c_[5.0 + 2.0 * np.cos(t), 1.0 + 2.0 * np.sin(t)], k=3)
    best = answer["results"][0]
    assert best["mechanism"]["type"] == "crank"
    assert best["mechanism"]["center"] == pytest.approx([5.0, 1.0], abs=1e-6)
    assert best["mechanism"]["radius"] == pytest.approx(2.0, abs=1e-6)
    assert best["fit_error"] < 1e-6


@pytest.mark.parametrize("example,options,flags", MOTION_CASES)
def test_query_motion_equals_the_cli(tiny, tiny_file, cli, example, options, flags):
    answer = tiny.query_motion(read_task(example), **options)
    expected = cli("query", "motion", EXAMPLES / example, "--library", tiny_file, *flags)
    assert without_timing(answer) == without_timing(expected)
    assert answer["results"], "the examples have mechanisms"


def test_a_task_file_path_stands_for_its_array(tiny):
    path = EXAMPLES / "table6.2-closed.csv"
    for given in (path, str(path)):
        assert without_timing(tiny.query_path(given, k=2)) == without_timing(
            tiny.query_path(read_task("table6.2-closed.csv"), k=2)
        )
    # Read as the command line reads it: a motion file's positions are a path, a path file
    # is no motion.
    with pytest.raises(kinatlas.Error, match="table6.2-closed.csv, line 1: .* no column `theta`"):
        tiny.query_motion(path)
    with pytest.raises(kinatlas.Error, match="no-such-task.csv"):
        tiny.query_motion("no-such-task.csv")


def test_query_motion_maps_are_grids(tiny):
    motion = read_task("ch7.6-crank-rocker-motion.csv")
    answer = tiny.query_motion(motion, grid=12, maps=True)
    maps = answer.pop("maps")
    assert without_timing(answer) == without_timing(tiny.query_motion(motion, grid=12))
    assert maps["grid"] == 12 and maps["region"] == answer["region"]
    assert len(maps["degenerate"]) == 12 * 12
    assert {"circle", "line", "ellipse", "four-bar"} <= set(maps["errors"])
    for family, errors in maps["errors"].items():
        assert len(errors) == 12 * 12, family
    # The coupler of a crank-rocker: its two pins follow circles, so the circle map has
    # deep valleys.
    circle = np.array([np.nan if e is None else e for e in maps["errors"]["circle"]])
    assert 0 <= np.nanmin(circle) < 0.25 * np.nanmedian(circle)


@pytest.mark.parametrize(
    "example,options,flags",
    [
        ("table6.2-closed.csv", {}, []),
        ("table6.2-open.csv", {"harmonics": 5, "samples": 128}, ["--harmonics", "5", "--samples", "128"]),
    ],
)
def test_describe_equals_the_cli(cli, example, options, flags):
    answer = kinatlas.describe(read_task(example), **options)
    assert without_timing(answer) == without_timing(cli("describe", EXAMPLES / example, *flags))


@pytest.mark.parametrize(
    "options,flags",
    [
        ({"method": "grid", "k": 2}, ["--method", "grid", "-k", "2"]),
        ({"method": "library", "k": 2}, ["--method", "library", "-k", "2"]),
    ],
)
def test_synth_fourbar_equals_the_cli(tiny, tiny_file, cli, options, flags):
    points = read_task("table6.2-closed.csv")
    expected = cli(
        "synth", "fourbar", EXAMPLES / "table6.2-closed.csv", "--library", tiny_file, *flags
    )
    answer = kinatlas.synth_fourbar(points, library=tiny_file, **options)
    assert without_timing(answer) == without_timing(expected)
    assert without_timing(tiny.synth_fourbar(points, **options)) == without_timing(expected)


# ---- refusals ----


def message(call):
    with pytest.raises(kinatlas.Error) as e:
        call()
    return str(e.value)


def test_bad_shapes_and_values_raise(tiny):
    points = read_task("table6.2-closed.csv")
    assert "n × 2" in message(lambda: tiny.query_path(points[:, :1]))
    assert "n × 2" in message(lambda: tiny.query_path(np.zeros((4, 3))))
    assert "n × 2" in message(lambda: tiny.query_path(points.ravel()))
    assert "n × 3" in message(lambda: tiny.query_motion(points))
    assert "numbers" in message(lambda: tiny.query_path([["a", "b"], ["c", "d"]]))
    assert "numbers" in message(lambda: tiny.query_path([[1.0, 2.0], [3.0]]))
    assert "n × 2" in message(lambda: tiny.query_path(None))
    for bad in (math.nan, math.inf, -math.inf):
        broken = points.copy()
        broken[7, 1] = bad
        m = message(lambda: tiny.query_path(broken))
        assert "points[7]y" in m and "finite" in m, m
    assert "finite" in message(lambda: kinatlas.describe(np.full((6, 2), np.nan)))


def test_degenerate_tasks_carry_the_cli_message(tiny, tiny_file, cli, tmp_path):
    same = np.ones((10, 2))
    m = message(lambda: tiny.query_path(same))
    problem = m.split(": ", 1)[1]
    file = tmp_path / "same.csv"
    file.write_text("x,y\n" + "1,1\n" * 10)
    stderr = cli.fails("query", "path", file, "--library", tiny_file)
    assert problem in stderr, (m, stderr)
    short = read_task("table6.2-closed.csv")[:3]
    assert "at least 5 points are needed, found 3" in message(lambda: tiny.query_path(short))


def test_bad_options_raise(tiny):
    """Refusals name the keyword, never a command-line flag or a Rust type."""
    points = read_task("table6.2-closed.csv")
    # Keywords are explicit parameters: an unknown one is Python's TypeError, naming it.
    with pytest.raises(TypeError, match="unexpected keyword argument 'nonsense'"):
        tiny.query_path(points, nonsense=1)
    assert "k must be between 1 and 1000, got 0" in message(lambda: tiny.query_path(points, k=0))
    assert "k must be between 1 and 1000, got 1000000" in message(
        lambda: tiny.query_path(points, k=10**6)
    )
    assert "k must be a whole number, at least 0, got -1" in message(
        lambda: tiny.query_path(points, k=-1)
    )
    assert 'k must be a whole number, at least 0, got "five"' in message(
        lambda: tiny.query_path(points, k="five")
    )
    assert "descriptor must be one of position" in message(
        lambda: tiny.query_path(points, descriptor="fourier")
    )
    assert "contradict" in message(lambda: tiny.query_path(points, open=True, closed=True))
    assert "not a JSON value" in message(lambda: tiny.query_path(points, closed=object()))
    assert "options" in message(lambda: tiny.query_path(points, k=math.nan))
    motion = read_task("ch7.6-crank-rocker-motion.csv")
    assert "region takes four numbers X0,Y0,X1,Y1, got 2" in message(
        lambda: tiny.query_motion(motion, region=(1, 2))
    )
    assert "grid must be between 2" in message(lambda: tiny.query_motion(motion, grid=1))
    assert "samples must be between 8" in message(lambda: kinatlas.describe(points, samples=2))
    assert "method must be one of anneal, grid, library, got `guess`" in message(
        lambda: kinatlas.synth_fourbar(points, method="guess")
    )
    for m in (
        message(lambda: tiny.query_path(points, k=0)),
        message(lambda: tiny.query_motion(motion, grid=1)),
        message(lambda: kinatlas.describe(points, samples=2)),
    ):
        assert "--" not in m and "usize" not in m, m
    assert "library must be" in message(lambda: kinatlas.synth_fourbar(points, library=3))
    assert "library path" in message(
        lambda: kinatlas.synth_fourbar(points, method="library", library=3)
    )
    # numpy scalars are numbers, as in the command line.
    assert len(tiny.query_path(points, k=np.int64(2))["results"]) == 2


def test_libraries_that_cannot_be_used_raise(tmp_path, cli):
    missing = tmp_path / "none.sqlite"
    m = message(lambda: kinatlas.Library.open(missing))
    assert "no library there" in m and str(missing) in m
    assert m in cli.fails("info", "--library", missing)
    foreign = tmp_path / "foreign.sqlite"
    foreign.write_bytes(b"not a database at all" * 100)
    assert "not a kinatlas library" in message(lambda: kinatlas.Library.open(foreign))
    assert "library path" in message(lambda: kinatlas.Library.open(42))
    out = tmp_path / "x.sqlite"
    m = message(lambda: kinatlas.build("huge", out))
    assert "unknown preset `huge`" in m and m in cli.fails("build", "--preset", "huge", "--out", out)
    assert "threads" in message(lambda: kinatlas.build("tiny", out, threads=0))
    assert "out must be a file path" in message(lambda: kinatlas.build("tiny", 5))
    assert "preset must be" in message(lambda: kinatlas.build(None, out))
    m = message(lambda: kinatlas.build("tiny", out, shard="0/4"))
    assert "shard" in m and m in cli.fails("build", "--preset", "tiny", "--shard", "0/4", "--out", out)
    assert "shard must be" in message(lambda: kinatlas.build("tiny", out, shard=2))
    assert not out.exists()


def test_native_module_refuses_malformed_requests(tiny):
    native = tiny._native
    assert "JSON object" in message(lambda: native.query_path("[1, 2]"))
    assert "invalid request" in message(lambda: native.query_path("{"))
    assert "points" in message(lambda: native.query_path("{}"))
    assert "points[0]" in message(lambda: native.query_path(json.dumps({"points": [[1, None]]})))
    assert "poses" in message(lambda: native.query_motion(json.dumps({"points": [[1, 2]]})))


# ---- threads ----


def test_threads_sharing_a_library_give_the_same_answers(tiny):
    tasks = [read_task("table6.2-closed.csv"), read_task("table6.2-open.csv")]
    expected = [without_timing(tiny.query_path(t)) for t in tasks]
    answers = {}
    errors = []

    def worker(name, order):
        try:
            answers[name] = [(i, without_timing(tiny.query_path(tasks[i]))) for i in order * 3]
        except Exception as e:  # reported below
            errors.append(e)

    threads = [
        threading.Thread(target=worker, args=("a", [0, 1])),
        threading.Thread(target=worker, args=("b", [1, 0])),
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for name in ("a", "b"):
        assert len(answers[name]) == 6
        for i, answer in answers[name]:
            assert answer == expected[i]


def test_queries_release_the_gil(tiny):
    # While a query computes in another thread, this thread keeps running Python: with the
    # GIL held through the query it could not count at all until the query returned.
    motion = read_task("ch7.6-crank-rocker-motion.csv")
    started = threading.Event()
    done = threading.Event()

    def query():
        started.set()
        tiny.query_motion(motion, grid=60)
        done.set()

    thread = threading.Thread(target=query)
    thread.start()
    started.wait()
    counted = 0
    while not done.is_set():
        counted += 1
    thread.join()
    assert counted > 1000, counted
