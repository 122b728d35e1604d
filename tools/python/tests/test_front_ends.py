"""One question, one answer: every case of ``tests/data/front-ends.json`` asked through
Python (the task read by :func:`kinatlas.read_task`) gives the command line's document, and
a bad option is refused in the command line's words, naming the keyword."""

import json

import numpy as np
import pytest

import kinatlas

from conftest import EXAMPLES, ROOT, without_timing

TABLE = json.loads((ROOT / "tests" / "data" / "front-ends.json").read_text())


def flags(options):
    """The command line's flags for request options (as the Rust test writes them)."""
    args = []
    for key, value in options.items():
        flag = f"-{key}" if len(key) == 1 else "--" + key.replace("_", "-")
        if value is True:
            args.append(flag)
            continue
        text = ",".join(map(json.dumps, value)) if isinstance(value, list) else value
        text = text if isinstance(text, str) else json.dumps(text)
        args += [flag, text] if len(key) == 1 else [f"{flag}={text}"]
    return args


def ask(tiny, task, array, options):
    if task == "query path":
        return tiny.query_path(array, **options)
    if task == "query motion":
        return tiny.query_motion(array, **options)
    if task == "describe":
        return kinatlas.describe(array, **options)
    if task == "synth fourbar":
        return kinatlas.synth_fourbar(array, **options)
    raise AssertionError(task)


def cli_args(task, example, options, tiny_file):
    args = [*task.split(" "), EXAMPLES / example, *flags(options)]
    return args + (["--library", tiny_file] if task.startswith("query") else [])


def kind(task):
    return "motion" if task == "query motion" else "path"


@pytest.mark.parametrize("case", TABLE["cases"], ids=lambda c: f"{c['task']}:{c['example']}")
def test_every_example_gets_the_cli_answer(tiny, tiny_file, cli, case):
    task, example, options = case["task"], case["example"], case["options"]
    array = kinatlas.read_task(EXAMPLES / example, kind(task))
    args = cli_args(task, example, options, tiny_file)
    try:
        got = ask(tiny, task, array, options)
    except kinatlas.Error as e:
        assert str(e).removeprefix("invalid option: ") in cli.fails(*args), e
        return
    assert without_timing(got) == without_timing(cli(*args))


def test_read_task_applies_the_angle_unit():
    poses = kinatlas.read_task(EXAMPLES / "ch4.4-bezier-gripper.csv")
    assert poses.shape == (4, 3)
    assert np.allclose(poses[:, 2], np.radians([0, 30, 75, 120]), atol=1e-15)
    points = kinatlas.read_task(EXAMPLES / "table6.2-closed.csv")
    assert points.ndim == 2 and points.shape[1] == 2
    with pytest.raises(kinatlas.Error, match="kind must be"):
        kinatlas.read_task(EXAMPLES / "table6.2-closed.csv", "curve")
    with pytest.raises(kinatlas.Error, match="table6.2-closed.csv"):
        kinatlas.read_task(EXAMPLES / "table6.2-closed.csv", "motion")


@pytest.mark.parametrize("case", TABLE["errors"], ids=lambda c: f"{c['task']}:{c['option']}")
def test_bad_options_are_refused_in_the_cli_words(tiny, tiny_file, cli, case):
    task, key, says = case["task"], case["option"], case["says"]
    example = "ch7.6-crank-rocker-motion.csv" if task == "query motion" else "table6.2-closed.csv"
    array = kinatlas.read_task(EXAMPLES / example, kind(task))
    options = {key: case["value"]}
    with pytest.raises(kinatlas.Error) as e:
        ask(tiny, task, array, options)
    m = str(e.value)
    assert says in m and f"{key} " in m and "--" not in m, m
    assert says in cli.fails(*cli_args(task, example, options, tiny_file))
