"""Fixtures: a tiny library built by the package, the command line to compare with, and
the shipped example tasks read by an independent CSV reader."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import kinatlas

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "library" / "examples"

# Fields that measure time, different on every run.
TIMING_FIELDS = {"elapsed_ms", "seconds", "build_seconds"}


def without_timing(doc):
    """``doc`` with every timing field removed, at any depth."""
    if isinstance(doc, dict):
        return {k: without_timing(v) for k, v in doc.items() if k not in TIMING_FIELDS}
    if isinstance(doc, list):
        return [without_timing(v) for v in doc]
    return doc


def read_task(name):
    """An example task file as an n × columns array: comments and the header skipped, every
    number parsed by Python's own float()."""
    rows = []
    for line in (EXAMPLES / name).read_text().splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        fields = line.split(",")
        try:
            rows.append([float(f) for f in fields])
        except ValueError:
            assert not rows, f"{name}: a second header line: {line}"
            assert "theta_deg" not in line, f"{name}: degrees; these tests take radians"
    return np.array(rows)


def _built_binary():
    """A kinatlas binary already built in the repository's target folder (or
    ``$CARGO_TARGET_DIR``), the release one first."""
    targets = [Path(os.environ["CARGO_TARGET_DIR"])] if "CARGO_TARGET_DIR" in os.environ else []
    targets.append(ROOT / "target")
    for target in targets:
        for profile in ("release", "debug"):
            candidate = target / profile / "kinatlas"
            if candidate.is_file():
                return candidate
    return None


def _cli_binary(config):
    """The command line the tests compare with: ``$KINATLAS_BIN``; else one built in the
    repository's target folder; else built here, once, with ``cargo build``, its progress
    shown past pytest's capture (the first build of a fresh clone takes minutes)."""
    given = os.environ.get("KINATLAS_BIN")
    if given:
        binary = Path(given)
        if not binary.is_file():
            pytest.fail(f"KINATLAS_BIN={given}: no such file", pytrace=False)
        return binary
    found = _built_binary()
    if found is not None:
        return found
    if shutil.which("cargo") is None:
        pytest.fail(
            "no kinatlas binary to compare with and no cargo to build one: install a Rust "
            "toolchain, run `cargo build` in the repository, or set KINATLAS_BIN",
            pytrace=False,
        )
    capture = config.pluginmanager.getplugin("capturemanager")
    with capture.global_and_fixture_disabled():
        print(
            f"\nkinatlas tests: no kinatlas command line found (KINATLAS_BIN, target/); "
            f"building it once with `cargo build --bin kinatlas` in {ROOT} "
            f"(minutes on a fresh clone) ...",
            file=sys.stderr,
            flush=True,
        )
        done = subprocess.run(["cargo", "build", "--bin", "kinatlas"], cwd=ROOT)
    if done.returncode != 0:
        pytest.fail("cargo build --bin kinatlas failed (its messages are above)", pytrace=False)
    found = _built_binary()
    if found is None:
        pytest.fail("cargo build --bin kinatlas left no target/debug/kinatlas", pytrace=False)
    return found


@pytest.fixture(scope="session")
def cli(pytestconfig):
    """Runs the kinatlas command line with ``--json`` and answers its document."""
    binary = _cli_binary(pytestconfig)

    def run(*args):
        done = subprocess.run(
            [str(binary), *map(str, args), "--json"], capture_output=True, text=True
        )
        assert done.returncode == 0, f"kinatlas {' '.join(map(str, args))}: {done.stderr}"
        return json.loads(done.stdout)

    def fails(*args):
        """The command line's error message for a command that must fail."""
        done = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        assert done.returncode != 0, f"kinatlas {' '.join(map(str, args))} succeeded"
        return done.stderr

    run.fails = fails
    run.binary = binary
    return run


@pytest.fixture(scope="session")
def tiny_file(tmp_path_factory):
    """A tiny library built by ``kinatlas.build``."""
    path = tmp_path_factory.mktemp("library") / "tiny.sqlite"
    summary = kinatlas.build("tiny", path)
    assert summary["preset"] == "tiny" and summary["entries"] > 0
    assert Path(summary["file"]) == path and path.is_file()
    return path


@pytest.fixture(scope="session")
def tiny(tiny_file):
    return kinatlas.Library.open(tiny_file)
