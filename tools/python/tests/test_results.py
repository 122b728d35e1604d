"""The typed answers: each equal to its JSON document, its mechanisms re-traced, moved and
drawn by the engine as the command line draws them, its error maps arrays of the grid's
shape."""

import json
import pickle

import numpy as np
import pytest

import kinatlas
from conftest import EXAMPLES, read_task, without_timing


def plain(doc):
    """Whether ``doc`` is made of plain dicts, lists and scalars only."""
    if isinstance(doc, dict):
        return type(doc) is dict and all(plain(v) for v in doc.values())
    if isinstance(doc, list):
        return type(doc) is list and all(plain(v) for v in doc)
    return doc is None or type(doc) in (str, int, float, bool)


def point_to_curve_rms(points, curve, closed):
    """RMS distance from ``points`` to the polyline ``curve`` (closed or not), in numpy."""
    ends = np.roll(curve, -1, axis=0) if closed else curve[1:]
    starts = curve if closed else curve[:-1]
    d = ends - starts
    length2 = np.maximum((d**2).sum(axis=1), 1e-300)
    rel = points[:, None, :] - starts[None, :, :]
    t = np.clip((rel * d[None]).sum(axis=2) / length2[None], 0.0, 1.0)
    foot = starts[None] + t[..., None] * d[None]
    distance = np.sqrt(((points[:, None, :] - foot) ** 2).sum(axis=2)).min(axis=1)
    return float(np.sqrt((distance**2).mean()))


def dxf_content(text):
    """A DXF file's lines with what differs on every write masked: the header's times
    (``$TD...``) and identifiers (``$...GUID``)."""
    lines = text.split("\r\n")
    for i, line in enumerate(lines[:-2]):
        if line.startswith("$TD") or (line.startswith("$") and line.endswith("GUID")):
            lines[i + 2] = "(varies)"
    return lines


@pytest.fixture(scope="module")
def path_case(tiny, tiny_file, cli):
    points = kinatlas.read_task(EXAMPLES / "table6.2-closed.csv")
    answer = tiny.query_path(points, k=4)
    doc = cli("query", "path", EXAMPLES / "table6.2-closed.csv", "-k", 4, "--library", tiny_file)
    return points, answer, doc


def test_path_answer_is_typed_and_equal_to_its_document(path_case):
    _, answer, doc = path_case
    assert isinstance(answer, kinatlas.PathAnswer) and isinstance(answer, dict)
    as_dict = answer.to_dict()
    assert plain(as_dict) and not plain(answer)
    assert without_timing(as_dict) == without_timing(doc)
    assert without_timing(answer) == without_timing(doc)
    assert answer.query == doc["query"] and answer.descriptor == doc["descriptor"]
    assert answer.library == doc["library"]
    assert len(answer.results) == len(doc["results"]) == 4
    for result, expected in zip(answer.results, doc["results"]):
        assert isinstance(result, kinatlas.PathResult) and result == expected
        assert result.rank == expected["rank"] and result.family == expected["family"]
        assert result.fit_error == expected["fit_error"]
        assert result.shape_error == expected["shape_error"]
        assert result.criterion == expected["criterion"]
        assert result.library_entry == expected["library_entry"]
        assert isinstance(result.mechanism, kinatlas.Mechanism)
        assert result.mechanism == expected["mechanism"]
        assert result.mechanism.type == expected["mechanism"]["type"]
        assert result.mechanism.to_dict() == expected["mechanism"]
        assert result.cognates == expected.get("cognates", [])
        assert all(isinstance(c, kinatlas.Mechanism) for c in result.cognates)
    # The old dict access is the same document.
    assert answer["results"][0]["mechanism"] is answer.results[0].mechanism


def test_curve_retraces_the_reported_fit(path_case):
    points, answer, _ = path_case
    radius = np.sqrt(((points - points.mean(axis=0)) ** 2).sum(axis=1).mean())
    for result in answer.results:
        curve = result.mechanism.curve(4096)
        assert curve.ndim == 2 and curve.shape[1] == 2 and len(curve) >= 1000
        fit = point_to_curve_rms(points, curve, result.mechanism.closed()) / radius
        assert abs(fit - result.fit_error) <= 0.02 * result.fit_error + 1e-6, (
            result.rank,
            fit,
            result.fit_error,
        )
    # A wrong curve does not: the best mechanism's curve moved by a tenth of the radius.
    best = answer.results[0]
    moved = best.mechanism.curve(4096) + [0.1 * radius, 0.0]
    fit = point_to_curve_rms(points, moved, True) / radius
    assert fit > 10 * best.fit_error + 0.01


def test_mechanism_drawings_are_the_command_lines(path_case, tiny_file, cli, tmp_path):
    _, answer, _ = path_case
    svg, dxf = tmp_path / "answer.svg", tmp_path / "answer.dxf"
    cli(
        "query", "path", EXAMPLES / "table6.2-closed.csv", "-k", 4, "--library", tiny_file,
        "--svg", svg, "--dxf", dxf,
    )
    assert answer.to_svg() == svg.read_text()
    written = dxf_content(dxf.read_bytes().decode())
    assert "(varies)" in written and len(written) > 1000
    assert dxf_content(answer.to_dxf()) == written
    mechanism = answer.results[0].mechanism
    assert dxf_content(mechanism.to_dxf(answer.points)) == written
    # Without the task's points: no `task` layer and no POINT entities.
    alone = dxf_content(mechanism.to_dxf())
    assert "task" in written and "task" not in alone
    assert written.count("POINT") == len(answer.points) and "POINT" not in alone
    alone = answer.results[0].mechanism.to_svg(label="best")
    assert alone.startswith("<svg") and "best" in alone


def test_mechanism_frames_move_it_along_its_curve(path_case):
    _, answer, _ = path_case
    mechanism = answer.results[0].mechanism
    moving = mechanism.frames(40)
    assert moving["type"] == mechanism.type
    assert 2 <= len(moving["frames"]) <= 40
    with pytest.raises(kinatlas.Error, match="count must be between 2 and 2000, got 1"):
        mechanism.frames(1)
    with pytest.raises(kinatlas.Error, match="samples must be an integer"):
        mechanism.curve("many")
    broken = kinatlas.Mechanism({"type": "four-bar", "crank": -1})
    with pytest.raises(kinatlas.Error, match="mechanism"):
        broken.curve(10)


def test_motion_answer_maps_are_arrays_of_the_grid_shape(tiny):
    motion = read_task("ch7.6-crank-rocker-motion.csv")
    answer = tiny.query_motion(motion, grid=12, maps=True, k=3)
    assert isinstance(answer, kinatlas.MotionAnswer)
    raw = answer.to_dict()
    assert plain(raw) and raw == answer
    maps = answer.maps
    assert isinstance(maps, kinatlas.MotionMaps)
    assert maps.grid == 12 and maps.region == raw["maps"]["region"] == answer.region
    assert maps.degenerate.shape == (12, 12) and maps.degenerate.dtype == bool
    assert maps.degenerate.ravel().tolist() == raw["maps"]["degenerate"]
    assert set(maps.errors) == set(raw["maps"]["errors"])
    for family, grid in maps.errors.items():
        assert grid.shape == (12, 12), family
        listed = np.array([np.nan if e is None else e for e in raw["maps"]["errors"][family]])
        assert np.array_equal(grid.ravel(), listed, equal_nan=True), family
        # Row iy, column ix is the grid's point iy * grid + ix.
        assert np.array_equal(grid[3, 5], listed[3 * 12 + 5], equal_nan=True)
    assert np.allclose(maps.xs, np.linspace(answer.region[0], answer.region[2], 12))
    assert np.allclose(maps.ys, np.linspace(answer.region[1], answer.region[3], 12))
    assert tiny.query_motion(motion, grid=12, k=3).maps is None
    for result, expected in zip(answer.results, raw["results"]):
        assert isinstance(result, kinatlas.MotionResult) and result == expected
        assert result.error == expected["error"] and result.type == expected["type"]
        assert result.constraints == expected["constraints"]
        assert result.passed == expected["passed"]


def test_motion_result_frames_follow_its_task(tiny):
    motion = read_task("ch7.6-crank-rocker-motion.csv")
    answer = tiny.query_motion(motion, grid=12, k=2)
    moving = answer.results[0].frames()
    assert len(moving["frames"]) == len(motion)
    assert any(f is not None for f in moving["frames"])
    alone = kinatlas.MotionResult(answer.results[0].to_dict())
    with pytest.raises(kinatlas.Error, match="does not know its task"):
        alone.frames()


def test_other_answers_are_typed(tiny):
    points = read_task("table6.2-closed.csv")
    described = kinatlas.describe(points, harmonics=5)
    assert isinstance(described, kinatlas.DescribeAnswer) and plain(described.to_dict())
    synthesis = kinatlas.synth_fourbar(points, method="grid", k=2)
    assert isinstance(synthesis, kinatlas.SynthAnswer)
    assert plain(synthesis.to_dict()) and synthesis.to_dict() == synthesis
    for result, expected in zip(synthesis.results, synthesis.to_dict()["results"]):
        assert isinstance(result, kinatlas.SynthResult)
        assert result.fit_error == expected["fit_error"] and result.rank == expected["rank"]
        assert result.mechanism == expected["mechanism"]


def test_typed_answers_survive_pickling(path_case, tiny):
    _, answer, _ = path_case
    again = pickle.loads(pickle.dumps(answer))
    assert type(again) is kinatlas.PathAnswer and again == answer
    assert again.to_svg() == answer.to_svg()
    assert isinstance(again.results[0].mechanism, kinatlas.Mechanism)
    motion = read_task("ch7.6-crank-rocker-motion.csv")
    moving = tiny.query_motion(motion, grid=12, k=1)
    again = pickle.loads(pickle.dumps(moving))
    assert again == moving and again.results[0].frames() == moving.results[0].frames()
    assert json.loads(json.dumps(answer)) == answer.to_dict()
