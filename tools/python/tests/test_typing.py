"""The calls' keywords are the task layer's (names and defaults), in the package, in its
docstrings and in its stubs; the stubs pass ``mypy --strict`` on an example script and
catch a wrong one."""

import ast
import inspect
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import kinatlas

PACKAGE = Path(kinatlas.__file__).parent

# Each call over a task, and the keywords it adds to the task layer's.
CALLS = [
    ("Library.query_path", kinatlas.Library.query_path, "query path", {}),
    ("Library.query_motion", kinatlas.Library.query_motion, "query motion", {"maps": False}),
    ("describe", kinatlas.describe, "describe", {}),
    ("synth_fourbar", kinatlas.synth_fourbar, "synth fourbar", {}),
    ("Library.synth_fourbar", kinatlas.Library.synth_fourbar, "synth fourbar", {}),
    ("analyze", kinatlas.analyze, "analyze", {"points": None}),
]


def keywords(signature):
    return {
        p.name: p.default
        for p in signature.parameters.values()
        if p.kind is inspect.Parameter.KEYWORD_ONLY
    }


def stub_keywords(name):
    """The keyword-only parameters of ``name`` in ``__init__.pyi`` and their defaults."""
    tree = ast.parse((PACKAGE / "__init__.pyi").read_text())
    scope = tree.body
    *owner, function = name.split(".")
    for part in owner:
        scope = next(n for n in scope if isinstance(n, ast.ClassDef) and n.name == part).body
    node = next(n for n in scope if isinstance(n, ast.FunctionDef) and n.name == function)
    args = node.args
    return {a.arg: ast.literal_eval(d) for a, d in zip(args.kwonlyargs, args.kw_defaults)}


@pytest.mark.parametrize("name,call,task,extra", CALLS, ids=[c[0] for c in CALLS])
def test_keywords_are_the_task_layers(name, call, task, extra):
    options = kinatlas.task_options(task)
    declared = {o["keyword"]: o["default"] for o in options}
    if name == "Library.synth_fourbar":
        # This library's synthesis seeds from it by default.
        declared["method"] = "library"
    declared.update(extra)
    assert keywords(inspect.signature(call)) == declared
    assert stub_keywords(name) == declared
    doc = inspect.getdoc(call)
    for option in options:
        assert f"``{option['keyword']}``" in doc, option
        assert " ".join(option["help"].split())[:40] in " ".join(doc.split()), option


def test_task_options_come_from_the_task_layer():
    path = {o["keyword"]: o for o in kinatlas.task_options("query path")}
    assert path["k"]["default"] == 5 and path["k"]["help"].startswith("Number of results")
    assert path["max_link_ratio"]["value"] == "K" and path["max_link_ratio"]["default"] is None
    with pytest.raises(kinatlas.Error, match="task must be one of"):
        kinatlas.task_options("query everything")


def test_unknown_keywords_are_refused_by_name(tiny):
    with pytest.raises(TypeError, match="nonsense"):
        tiny.query_path([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]], nonsense=1)


GOOD = """
import numpy as np
import numpy.typing as npt
import kinatlas

lib: kinatlas.Library = kinatlas.Library.open(LIBRARY)
points = kinatlas.read_task(EXAMPLE)
answer = lib.query_path(points, k=3, descriptor="curvature", max_link_ratio=8.0)
best: kinatlas.PathResult = answer.results[0]
curve: npt.NDArray[np.float64] = best.mechanism.curve(200)
error: float = best.fit_error
svg: str = answer.to_svg()
dxf: str = best.mechanism.to_dxf()
frames = best.mechanism.frames(30)["frames"]
motion = lib.query_motion(np.zeros((10, 3)), grid=20, maps=True, region=(-1, -1, 1, 1))
if motion.maps is not None:
    circle: npt.NDArray[np.float64] = motion.maps.errors["circle"]
described = kinatlas.describe(points, harmonics=5).to_dict()
events: list[kinatlas.BuildProgress] = []
summary = kinatlas.build("tiny", "t.sqlite", progress=events.append)
try:
    kinatlas.synth_fourbar(points, method="grid", k=2)
except kinatlas.Error as e:
    print(e)
"""

BAD = """
import kinatlas

lib = kinatlas.Library.open()
lib.query_path([[0.0, 0.0]], k="five")
kinatlas.describe([[0.0, 0.0]], sample=3)
x: int = lib.query_path([[0.0, 0.0]]).results[0].fit_error
"""


def mypy(tmp_path, script):
    file = tmp_path / "example.py"
    file.write_text(textwrap.dedent(script))
    done = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--no-incremental", str(file)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    return done.returncode, done.stdout + done.stderr


def test_stubs_pass_mypy_strict_on_an_example(tmp_path):
    code, said = mypy(tmp_path, "LIBRARY = 'tiny.sqlite'\nEXAMPLE = 'path.csv'\n" + GOOD)
    assert code == 0, said
    assert "Success" in said


def test_mypy_strict_catches_wrong_calls(tmp_path):
    code, said = mypy(tmp_path, BAD)
    assert code == 1, said
    assert '"k"' in said and "str" in said, said
    assert '"sample"' in said, said
    assert "float" in said and "int" in said, said
