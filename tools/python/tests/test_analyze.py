"""The analysis from Python: the command line's document, for a mechanism file's contents
and for a path answer's mechanism."""

import json

import pytest

import kinatlas
from conftest import EXAMPLES, read_task

MECHANISM = EXAMPLES / "crank-rocker-mechanism.json"


def test_analyze_is_the_command_lines(cli):
    expected = cli("analyze", MECHANISM, "--load", "0,-10", "--tolerance", "0.01")
    got = kinatlas.analyze(json.loads(MECHANISM.read_text()), load=(0, -10), tolerance=0.01)
    assert got == expected
    assert got["tolerance"] and got == kinatlas.Mechanism(json.loads(MECHANISM.read_text())).analyze(
        load=(0, -10), tolerance=0.01
    )


def test_a_path_answers_mechanism_is_analysed(tiny):
    answer = tiny.query_path(read_task("table6.2-closed.csv"), k=2)
    mechanism = answer.results[0].mechanism
    assert "linkage" in mechanism
    analysis = mechanism.analyze(samples=180)
    assert analysis == kinatlas.analyze(dict(mechanism), samples=180)
    with pytest.raises(kinatlas.Error, match="samples"):
        mechanism.analyze(samples=3)
    with pytest.raises(TypeError, match="speeed"):
        kinatlas.analyze(dict(mechanism), speeed=1)
