"""Ctrl-C stops a long call (a subprocess sent SIGINT exits within 2 s, leaving no file),
and builds report their progress."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

import kinatlas
from conftest import EXAMPLES

# The child prints "started" once its long call is under way.
BUILD = """
import sys, kinatlas
said = []
def progress(event):
    if not said:
        said.append(1)
        print("started", flush=True)
kinatlas.build("default", sys.argv[1], progress=progress)
print("finished", flush=True)
"""

OPEN_DEFAULT = """
import kinatlas
said = []
def progress(event):
    if not said:
        said.append(1)
        print("started", flush=True)
kinatlas.Library.open(progress=progress)
print("finished", flush=True)
"""

QUERY = """
import sys, kinatlas
lib = kinatlas.Library.open(sys.argv[1])
poses = kinatlas.read_task(sys.argv[2])
lib.query_motion(poses, grid=2, k=1)  # the trees loaded
print("started", flush=True)
lib.query_motion(poses, grid=1000, k=1)
print("finished", flush=True)
"""


def interrupt(script, *args, env=None, settle=0.5):
    """Runs ``script``, sends SIGINT ``settle`` s after it says it started, and answers how
    long it took to exit after the signal and its stderr."""
    child = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(script), *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, **(env or {})},
        # A shell runs background jobs with SIGINT ignored, and Python keeps an ignored
        # SIGINT ignored: the child gets the default disposition, as at a terminal.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        line = child.stdout.readline()
        assert line == "started\n", (line, child.stderr.read())
        time.sleep(settle)
        assert child.poll() is None, "the call finished before the signal"
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        try:
            child.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pytest.fail("still running 10 s after SIGINT")
        took = time.monotonic() - sent
        rest, stderr = child.communicate()
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert "finished" not in rest
    return took, stderr


def test_ctrl_c_stops_a_build_and_leaves_no_file(tmp_path):
    out = tmp_path / "default.sqlite"
    took, stderr = interrupt(BUILD, out)
    assert "KeyboardInterrupt" in stderr, stderr
    assert took < 2.0, f"{took:.2f} s after SIGINT"
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.endswith(".lock")) == []


def test_ctrl_c_stops_building_the_default_library_on_first_use(tmp_path):
    library = tmp_path / "data" / "default.sqlite"
    took, stderr = interrupt(OPEN_DEFAULT, env={"KINATLAS_LIBRARY": str(library)})
    assert "KeyboardInterrupt" in stderr and "building the default library" in stderr, stderr
    assert took < 2.0, f"{took:.2f} s after SIGINT"
    assert not library.exists()


def test_ctrl_c_stops_a_query(tiny_file):
    took, stderr = interrupt(QUERY, tiny_file, EXAMPLES / "ch7.6-crank-rocker-motion.csv")
    assert "KeyboardInterrupt" in stderr, stderr
    assert took < 2.0, f"{took:.2f} s after SIGINT"


def test_a_build_reports_its_progress(tmp_path, tiny_file):
    events = []
    summary = kinatlas.build("tiny", tmp_path / "t.sqlite", progress=events.append)
    assert all(isinstance(e, kinatlas.BuildProgress) for e in events)
    generated = [e for e in events if e.stage == "generate"]
    indexed = [e for e in events if e.stage == "index"]
    families = [f["name"] for f in summary["families"]]
    assert list(dict.fromkeys(e.name for e in generated)) == families
    for family in families:
        done = [e.done for e in generated if e.name == family]
        assert done == sorted(done) and done[0] == 0 and len(done) >= 2, (family, done)
    counted = {f["name"]: f["entries"] for f in summary["families"]}
    last = {e.name: e.done for e in generated}
    assert last == counted
    assert [e.done for e in indexed] == [0, 1, 2, 3] and {e.total for e in indexed} == {4}
    assert events.index(indexed[0]) > events.index(generated[-1])


def test_a_progress_callback_that_raises_stops_the_build(tmp_path):
    out = tmp_path / "t.sqlite"

    def refuse(event):
        if event.stage == "index":
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        kinatlas.build("tiny", out, progress=refuse)
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if not p.name.endswith(".lock")] == []
    with pytest.raises(kinatlas.Error, match="progress must be a callable"):
        kinatlas.build("tiny", out, progress="bar")


def test_the_default_bar_draws_on_stderr(tmp_path, capsys):
    kinatlas.count_yields("tiny", "four-bar", (0, 1), progress=True)
    drawn = capsys.readouterr().err
    assert "four-bar" in drawn and "\r" in drawn
    kinatlas.count_yields("tiny", "four-bar", (0, 1))
    assert capsys.readouterr().err == ""  # not a terminal: no bar
