"""Typed answers: the documents ``kinatlas ... --json`` prints, as dicts with attributes.

Every answer is a ``dict`` subclass holding exactly the JSON document (so ``answer["results"]``,
``answer == cli_document`` and ``json.dumps(answer)`` work as they did on plain dicts), with
typed attributes over its fields and methods that send its mechanisms back to the engine:
``answer.results[0].mechanism.curve(200)`` re-traces a path answer's mechanism,
``.frames(n)`` moves it, ``.to_svg()`` and ``.to_dxf()`` draw it as ``--svg`` and ``--dxf``
do. A motion answer's error maps (``maps=True``) are numpy arrays of the grid's shape
(``answer.maps.errors["circle"][iy, ix]``). ``.to_dict()`` is the plain JSON document.
"""

from __future__ import annotations

import json
from typing import Any, Dict, List, Optional

import numpy as np
import numpy.typing as npt

from . import _native

__all__ = [
    "Answer",
    "DescribeAnswer",
    "Mechanism",
    "MotionAnswer",
    "MotionMaps",
    "MotionResult",
    "PathAnswer",
    "PathResult",
    "SynthAnswer",
    "SynthResult",
]


class Answer(dict):  # type: ignore[type-arg]
    """A document of the engine: a ``dict`` equal to the JSON document, with attributes."""

    def to_dict(self) -> Dict[str, Any]:
        """The JSON document as plain dicts and lists (a copy)."""
        copy: Dict[str, Any] = json.loads(json.dumps(self))
        return copy

    @property
    def elapsed_ms(self) -> float:
        """Milliseconds the engine took."""
        return float(self["elapsed_ms"])

    def __repr__(self) -> str:
        return f"{type(self).__name__}({dict.__repr__(self)})"


class Mechanism(Answer):
    """An answer's mechanism document (``{"type": "four-bar", "ground": ..., ...}``): a path
    answer's, a synthesized design's or a motion result's. One with a ``linkage`` (every
    revolute one) is drawn from that general form alone by ``.to_svg()`` and ``.to_dxf()``;
    ``.curve()``, ``.frames()`` take a path answer's."""

    @property
    def type(self) -> str:
        """``four-bar``, ``crank``, ``rocker``, ``slider``, ``trammel`` or ``conic-generator``."""
        return str(self["type"])

    def _text(self) -> str:
        return json.dumps(self)

    def analyze(self, **options: Any) -> Answer:
        """:func:`kinatlas.analyze` of this mechanism (a revolute one: it has a
        ``linkage``, or is a four-bar), with its keyword ``options``."""
        from . import analyze

        answer: Answer = analyze(dict(self), **options)
        return answer

    def curve(self, samples: int = 200) -> npt.NDArray[np.float64]:
        """The curve the mechanism's point traces, about ``samples`` points, as an
        ``n × 2`` array (the engine's trace: a four-bar along its circuit)."""
        samples = _count("samples", samples, 2, 1_000_000)
        points, _closed = _native.mechanism_curve(self._text(), samples)
        return np.asarray(points, dtype=np.float64).reshape(-1, 2)

    def closed(self) -> bool:
        """Whether the mechanism's curve is closed (a four-bar's, crank's or trammel's)."""
        return bool(_native.mechanism_curve(self._text(), 8)[1])

    def frames(self, count: int = 120) -> Dict[str, Any]:
        """The mechanism at ``count`` inputs along its curve (2 to 2,000): every joint
        placed, as ``POST /api/mechanism/frames`` answers (``{"type", "links", "frames",
        ...}``)."""
        count = _count("count", count, 2, 2_000)
        body = json.dumps({"mechanism": self, "frames": count})
        frames: Dict[str, Any] = json.loads(_native.mechanism_frames(body))
        return frames

    def to_dxf(self, points: Any = None) -> str:
        """The mechanism for CAD, as ``--dxf`` writes it: link plates with pivot holes, one
        layer per link, its curve, and the task ``points`` (n × 2) on layer ``task`` when
        given."""
        document: Dict[str, Any] = {"mechanism": self}
        if points is not None:
            document["points"] = _points(points)
        text: str = json.loads(_native.mechanism_dxf(json.dumps(document)))["dxf"]
        return text

    def to_svg(
        self, points: Any = None, closed: Optional[bool] = None, label: Optional[str] = None
    ) -> str:
        """An SVG drawing of the mechanism and its curve (as ``--svg`` draws results), over
        the task ``points`` (n × 2) when given; ``closed`` says whether the task closes
        (default: as the mechanism's curve); ``label`` names it in the legend."""
        task = _points(points)
        if closed is None:
            closed = self.closed()
        return str(_native.path_drawing(task, bool(closed), [(label or self.type, self._text())]))


def _count(name: str, value: Any, low: int, high: int) -> int:
    from . import Error

    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise Error(f"{name} must be an integer, got {value!r}")
    if not low <= value <= high:
        raise Error(f"{name} must be between {low} and {high}, got {value}")
    return int(value)


def _points(points: Any) -> List[List[float]]:
    from . import _rows  # type: ignore[attr-defined]  # the package's own reader, not in its stubs

    if points is None:
        return []
    rows: List[List[float]] = _rows(points, "points", ("x", "y"))
    return rows


class PathResult(Answer):
    """One result of a path query."""

    def __init__(self, doc: Dict[str, Any]) -> None:
        super().__init__(doc)
        self["mechanism"] = Mechanism(self["mechanism"])
        if isinstance(self.get("cognates"), list):
            self["cognates"] = [Mechanism(c) for c in self["cognates"]]

    @property
    def rank(self) -> int:
        return int(self["rank"])

    @property
    def family(self) -> str:
        """The library family whose entry matched."""
        return str(self["family"])

    @property
    def shape_error(self) -> float:
        """Descriptor distance of the match."""
        return float(self["shape_error"])

    @property
    def fit_error(self) -> float:
        """RMS distance from the task points to the mechanism's curve over the points' RMS
        radius."""
        return float(self["fit_error"])

    @property
    def criterion(self) -> Dict[str, Any]:
        """The ranking criterion (``{"name", "value", ...}``)."""
        criterion: Dict[str, Any] = self["criterion"]
        return criterion

    @property
    def mechanism(self) -> Mechanism:
        """The mechanism, placed in the task's coordinates."""
        mechanism: Mechanism = self["mechanism"]
        return mechanism

    @property
    def cognates(self) -> List[Mechanism]:
        """A four-bar's two Roberts cognates (the same curve), else none."""
        cognates: List[Mechanism] = self.get("cognates") or []
        return cognates

    @property
    def library_entry(self) -> Optional[int]:
        entry = self.get("library_entry")
        return None if entry is None else int(entry)

    @property
    def design(self) -> Dict[str, Any]:
        """The design figures (link ratio, pivots, Grashof class, transmission)."""
        design: Dict[str, Any] = self.get("design") or {}
        return design


class PathAnswer(Answer):
    """The answer of :meth:`kinatlas.Library.query_path`: ``kinatlas query path --json``."""

    def __init__(self, doc: Dict[str, Any], points: Any = None) -> None:
        super().__init__(doc)
        self["results"] = [PathResult(r) for r in self["results"]]
        self.__dict__["points"] = None if points is None else np.asarray(points, dtype=np.float64)

    @property
    def query(self) -> Dict[str, Any]:
        """What was asked: ``{"kind", "points", "closed", "closure_detected"}``."""
        query: Dict[str, Any] = self["query"]
        return query

    @property
    def descriptor(self) -> str:
        return str(self["descriptor"])

    @property
    def library(self) -> Dict[str, Any]:
        library: Dict[str, Any] = self["library"]
        return library

    @property
    def results(self) -> List[PathResult]:
        """The mechanisms, best first."""
        results: List[PathResult] = self["results"]
        return results

    def to_svg(self) -> str:
        """The drawing ``kinatlas query path --svg`` writes: the task points and the three
        best results, labelled with rank, type and fit."""
        drawn = [
            (
                f"{r.rank} {r.mechanism.type} fit {100.0 * r.fit_error:.3f}%",
                r.mechanism._text(),
            )
            for r in self.results[:3]
        ]
        task = _points(self.__dict__.get("points"))
        return str(_native.path_drawing(task, bool(self.query["closed"]), drawn))

    def to_dxf(self) -> str:
        """The best result's mechanism for CAD with the task's points, as ``kinatlas query
        path --dxf`` writes it."""
        from . import Error

        if not self.results:
            raise Error("this answer has no mechanism to export")
        return self.results[0].mechanism.to_dxf(self.__dict__.get("points"))


class MotionMaps:
    """A motion query's error maps (``maps=True``) as arrays of the grid's shape: index
    ``[iy, ix]`` is the body point ``(xs[ix], ys[iy])``; NaN where the point is degenerate,
    its trajectory could not be described, or no entry of the family was a candidate (the
    JSON's ``null``)."""

    __slots__ = ("grid", "region", "descriptor", "errors", "degenerate")

    def __init__(self, doc: Dict[str, Any]) -> None:
        self.grid: int = int(doc["grid"])
        self.region: List[float] = [float(v) for v in doc["region"]]
        self.descriptor: str = str(doc["descriptor"])
        shape = (self.grid, self.grid)
        self.errors: Dict[str, npt.NDArray[np.float64]] = {
            family: np.array(
                [np.nan if e is None else e for e in values], dtype=np.float64
            ).reshape(shape)
            for family, values in doc["errors"].items()
        }
        self.degenerate: npt.NDArray[np.bool_] = np.asarray(doc["degenerate"], dtype=bool).reshape(shape)

    @property
    def xs(self) -> npt.NDArray[np.float64]:
        """The body x of each grid column, corner to corner of the region."""
        return np.linspace(self.region[0], self.region[2], self.grid)

    @property
    def ys(self) -> npt.NDArray[np.float64]:
        """The body y of each grid row."""
        return np.linspace(self.region[1], self.region[3], self.grid)

    def __repr__(self) -> str:
        return f"MotionMaps(grid={self.grid}, families={sorted(self.errors)})"


# The options of a motion query that say how its poses become the task motion.
_MOTION_OPTIONS = ("bspline", "interpolate", "open", "closed")


class MotionResult(Answer):
    """One result of a motion query: a mechanism made of two identified constraints."""

    def __init__(self, doc: Dict[str, Any]) -> None:
        super().__init__(doc)
        if isinstance(self.get("mechanism"), dict):
            self["mechanism"] = Mechanism(self["mechanism"])

    @property
    def rank(self) -> int:
        return int(self["rank"])

    @property
    def type(self) -> str:
        return str(self["type"])

    @property
    def error(self) -> float:
        return float(self["error"])

    @property
    def constraints(self) -> List[Dict[str, Any]]:
        constraints: List[Dict[str, Any]] = self["constraints"]
        return constraints

    @property
    def mechanism(self) -> Mechanism:
        """The mechanism: its dimensions, and its ``linkage`` when it is revolute (a
        four-bar, a circle-guided six-bar), which ``.to_svg()`` and ``.to_dxf()`` draw."""
        mechanism: Mechanism = self["mechanism"]
        return mechanism

    @property
    def passed(self) -> bool:
        """Whether the mechanism passed verification along the whole task."""
        return bool(self["passed"])

    @property
    def failures(self) -> List[Any]:
        failures: List[Any] = self.get("failures") or []
        return failures

    def frames(self) -> Dict[str, Any]:
        """The mechanism at every pose of the task it answers, every joint placed by the
        engine (``POST /api/motion/frames``): ``{"type", "links", "frames"}``, a frame
        ``None`` where it does not assemble."""
        from . import Error

        request = self.__dict__.get("request")
        if request is None:
            raise Error("this result does not know its task: ask it through query_motion")
        # The motion's own options: how the poses become the task motion.
        options = {
            k: v for k, v in request["options"].items() if k in _MOTION_OPTIONS
        }
        body = {"poses": request["poses"], "options": options, "result": self}
        frames: Dict[str, Any] = json.loads(_native.motion_frames(json.dumps(body)))
        return frames


class MotionAnswer(Answer):
    """The answer of :meth:`kinatlas.Library.query_motion`: ``kinatlas query motion --json``
    (with ``maps`` when asked)."""

    def __init__(self, doc: Dict[str, Any], request: Optional[Dict[str, Any]] = None) -> None:
        super().__init__(doc)
        results = []
        for r in self["results"]:
            result = MotionResult(r)
            result.__dict__["request"] = request
            results.append(result)
        self["results"] = results

    @property
    def query(self) -> Dict[str, Any]:
        query: Dict[str, Any] = self["query"]
        return query

    @property
    def region(self) -> List[float]:
        return [float(v) for v in self["region"]]

    @property
    def grid(self) -> int:
        return int(self["grid"])

    @property
    def descriptor(self) -> str:
        return str(self["descriptor"])

    @property
    def library(self) -> Dict[str, Any]:
        library: Dict[str, Any] = self["library"]
        return library

    @property
    def identified(self) -> List[Dict[str, Any]]:
        """The constraints identified on the error maps."""
        identified: List[Dict[str, Any]] = self["identified"]
        return identified

    @property
    def results(self) -> List[MotionResult]:
        results: List[MotionResult] = self["results"]
        return results

    @property
    def noise(self) -> Optional[float]:
        noise = self.get("noise")
        return None if noise is None else float(noise)

    @property
    def notes(self) -> List[str]:
        notes: List[str] = self.get("notes") or []
        return notes

    @property
    def maps(self) -> Optional[MotionMaps]:
        """The error maps as arrays (``maps=True``), else ``None``."""
        maps = self.get("maps")
        return None if maps is None else MotionMaps(maps)


class DescribeAnswer(Answer):
    """The answer of :func:`kinatlas.describe`: ``kinatlas describe --json``."""


class SynthResult(Answer):
    """One design of a four-bar synthesis."""

    @property
    def rank(self) -> int:
        return int(self["rank"])

    @property
    def fit_error(self) -> float:
        return float(self["fit_error"])

    @property
    def mechanism(self) -> Dict[str, Any]:
        """The four-bar's document (a synthesis's: its ``branch`` is the result's, not a
        circuit, so it is not a path answer's :class:`Mechanism`)."""
        mechanism: Dict[str, Any] = self["mechanism"]
        return mechanism


class SynthAnswer(Answer):
    """The answer of :func:`kinatlas.synth_fourbar`: ``kinatlas synth fourbar --json``."""

    def __init__(self, doc: Dict[str, Any]) -> None:
        super().__init__(doc)
        self["results"] = [SynthResult(r) for r in self["results"]]

    @property
    def results(self) -> List[SynthResult]:
        results: List[SynthResult] = self["results"]
        return results
