"""Drawings from the general linkage form: any answer's mechanism with a ``linkage`` (a motion
result's circle-guided six-bar here) is drawn by the engine from that form alone, the DXF
read back with a reader of its own (group codes, not the engine's parser)."""

import math

import numpy as np
import pytest

from conftest import EXAMPLES


def dxf_entities(text):
    """Every entity of an ASCII DXF's ENTITIES section as ``(type, {code: [values]})``."""
    lines = [line.strip() for line in text.splitlines()]
    pairs = list(zip(lines[0::2], lines[1::2]))
    start = next(i for i, (c, v) in enumerate(pairs) if c == "2" and v == "ENTITIES")
    entities, current = [], None
    for code, value in pairs[start + 1:]:
        if code == "0":
            if current:
                entities.append(current)
            if value == "ENDSEC":
                break
            current = (value, {})
        elif current is not None:
            current[1].setdefault(code, []).append(value)
    return entities


@pytest.fixture(scope="module")
def six_bar(tiny):
    answer = tiny.query_motion(EXAMPLES / "ch7.6-crank-rocker-motion.csv", grid=40)
    found = [
        r for r in answer.results
        if r.type == "six-bar" and "linkage" in r.mechanism and len(r.mechanism["linkage"]["joints"]) == 8
    ]
    assert found, "a circle-guided six-bar with its linkage"
    return found[0].mechanism


def test_a_motion_six_bar_is_drawn_from_its_linkage_a_layer_per_link(six_bar):
    linkage = six_bar["linkage"]
    joints = np.asarray(linkage["joints"], dtype=float)
    entities = dxf_entities(six_bar.to_dxf())
    holes = {}
    outlines = {}
    for kind, fields in entities:
        layer = fields["8"][0]
        if kind == "CIRCLE":
            holes.setdefault(layer, []).append((float(fields["10"][0]), float(fields["20"][0])))
        elif kind == "LWPOLYLINE":
            outlines[layer] = outlines.get(layer, 0) + 1
    # [A0, B0, A, B, P, C, Q, O]: the crank A0 A, the coupler A B P, the rocker B0 B, the
    # moving body P Q O (a ternary plate) and the guide's link C Q.
    parts = {
        "ground": [0, 1, 5], "crank": [0, 2], "coupler": [2, 3, 4], "rocker": [1, 3],
        "coupler-2": [4, 6, 7], "rocker-2": [5, 6],
    }
    assert set(holes) == set(parts)
    assert set(outlines) == set(parts) - {"ground"} | {"coupler-curve"}
    for layer, ids in parts.items():
        assert len(holes[layer]) == len(ids), layer
        for i in ids:
            assert min(math.dist(h, joints[i]) for h in holes[layer]) < 1e-9, (layer, i)
    svg = six_bar.to_svg()
    assert svg.count('class="plate"') == 2 and svg.count('class="link"') == 3
    assert svg.count('class="tracer"') == 1


def test_a_drawing_of_a_broken_linkage_is_an_error_naming_it(six_bar):
    import kinatlas

    broken = kinatlas.results.Mechanism(dict(six_bar))
    broken["linkage"] = dict(six_bar["linkage"], crank=[2, 0])
    with pytest.raises(kinatlas.Error, match="linkage"):
        broken.to_dxf()
