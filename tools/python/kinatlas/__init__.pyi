"""Type stubs of kinatlas: the calls' keywords and defaults are the task layer's
(``kinatlas.task_options``); tests/test_typing.py checks these stubs against the package."""

import os
from pathlib import Path
from typing import Any, Callable, Dict, List, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from .results import (
    Answer as Answer,
    DescribeAnswer as DescribeAnswer,
    Mechanism as Mechanism,
    MotionAnswer as MotionAnswer,
    MotionMaps as MotionMaps,
    MotionResult as MotionResult,
    PathAnswer as PathAnswer,
    PathResult as PathResult,
    SynthAnswer as SynthAnswer,
    SynthResult as SynthResult,
)

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
Points = Union[npt.ArrayLike, Sequence[Sequence[float]], PathLike]
Box = Sequence[float]
Names = Union[str, Sequence[str]]

class Error(Exception): ...

class BuildProgress(NamedTuple):
    stage: str
    name: str
    done: int
    total: Optional[int]

Progress = Union[Callable[[BuildProgress], object], bool, None]

def task_options(task: str) -> List[Dict[str, Any]]: ...

class Library:
    @classmethod
    def open(cls, path: Optional[PathLike] = None, progress: Progress = None) -> "Library": ...
    @classmethod
    def from_shards(
        cls, path: PathLike, shards: Sequence[Any], manifest: Optional[PathLike] = None
    ) -> "Library": ...
    @property
    def path(self) -> Path: ...
    def info(self) -> Dict[str, Any]: ...
    def query_path(
        self,
        points: Points,
        *,
        open: Optional[bool] = None,
        closed: Optional[bool] = None,
        descriptor: str = "position",
        k: int = 5,
        max_link_ratio: Optional[float] = None,
        pivots_in: Optional[Box] = None,
        grashof: Optional[Names] = None,
        min_transmission: Optional[float] = None,
        types: Optional[Names] = None,
    ) -> PathAnswer: ...
    def query_motion(
        self,
        poses: Points,
        *,
        bspline: Optional[int] = None,
        interpolate: Optional[int] = None,
        open: Optional[bool] = None,
        closed: Optional[bool] = None,
        region: Optional[Box] = None,
        grid: int = 100,
        descriptor: str = "position",
        k: int = 10,
        lines: bool = False,
        max_link_ratio: Optional[float] = None,
        pivots_in: Optional[Box] = None,
        grashof: Optional[Names] = None,
        min_transmission: Optional[float] = None,
        types: Optional[Names] = None,
        maps: bool = False,
    ) -> MotionAnswer: ...
    def synth_fourbar(
        self,
        points: Points,
        *,
        open: Optional[bool] = None,
        closed: Optional[bool] = None,
        timing: str = "input-angle",
        range: Optional[float] = None,
        harmonics: Optional[int] = None,
        kmax: float = 5.0,
        method: str = "library",
        k: int = 5,
        seed: int = 1,
    ) -> SynthAnswer: ...

def read_task(path: PathLike, kind: Optional[str] = None) -> npt.NDArray[np.float64]: ...
def describe(
    points: Points,
    *,
    open: Optional[bool] = None,
    closed: Optional[bool] = None,
    samples: int = 256,
    harmonics: int = 8,
) -> DescribeAnswer: ...
def analyze(
    mechanism: Dict[str, Any],
    *,
    points: Optional[Points] = None,
    result: int = 1,
    speed: float = 60.0,
    load: Optional[Tuple[float, float]] = None,
    tolerance: Optional[float] = None,
    samples: int = 360,
) -> Answer: ...
def synth_fourbar(
    points: Points,
    library: Union[Library, PathLike, None] = None,
    *,
    open: Optional[bool] = None,
    closed: Optional[bool] = None,
    timing: str = "input-angle",
    range: Optional[float] = None,
    harmonics: Optional[int] = None,
    kmax: float = 5.0,
    method: str = "anneal",
    k: int = 5,
    seed: int = 1,
) -> SynthAnswer: ...

class ShardFile:
    @staticmethod
    def open(path: PathLike) -> "ShardFile": ...
    @property
    def path(self) -> Path: ...
    def info(self) -> str: ...
    def load(self, kind: str) -> int: ...
    def nearest(self, kind: str, query: Sequence[float], k: int) -> List[Tuple[int, float]]: ...
    def family_nearest(
        self, kind: str, family: str, query: Sequence[float], k: int
    ) -> List[Tuple[int, float]]: ...
    def nearest_many(
        self, kind: str, queries: Sequence[Sequence[float]], k: int
    ) -> List[List[Tuple[int, float]]]: ...
    def nearest_many_within(
        self, kind: str, queries: Sequence[Sequence[float]], k: int, radius: Sequence[float]
    ) -> List[List[Tuple[int, float]]]: ...
    def probe_many(self, kind: str, queries: Sequence[Sequence[float]]) -> List[float]: ...
    def family_nearest_many(
        self, kind: str, family: str, queries: Sequence[Sequence[float]], k: int
    ) -> List[List[Tuple[int, float]]]: ...
    def entries(self, ids: Sequence[int]) -> str: ...
    def vectors(self, kind: str) -> List[float]: ...
    def family_vectors(self, kind: str) -> List[Tuple[int, List[float]]]: ...

def build(
    preset: str,
    out: PathLike,
    shard: Optional[str] = None,
    threads: Optional[int] = None,
    yields: Optional[Dict[str, Any]] = None,
    progress: Progress = None,
) -> Dict[str, Any]: ...
def count_yields(
    preset: str,
    family: str,
    blocks: Optional[Tuple[int, int]] = None,
    threads: Optional[int] = None,
    progress: Progress = None,
) -> Dict[str, Any]: ...
def merge_yields(preset: str, tables: Sequence[Dict[str, Any]]) -> Dict[str, Any]: ...
def yield_plan(preset: str) -> Dict[str, Any]: ...
def write_shard_set(manifest: PathLike, files: Sequence[PathLike]) -> Dict[str, Any]: ...
def shard_set_files(manifest: PathLike) -> List[Path]: ...
def default_library() -> Path: ...
