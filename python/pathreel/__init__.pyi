from os import PathLike
from typing import Any, Callable, Mapping, Optional, Protocol, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

Pose = Tuple[float, float, float]
WheelSpeeds = Tuple[float, float]

class ControllerObject(Protocol):
    def step(self, t: float, pose: Pose, plan: "Plan") -> Optional[WheelSpeeds]: ...

ControllerLike = Union[Callable[[float, Pose, "Plan"], Optional[WheelSpeeds]], ControllerObject]
ScenarioValue = Union[float, int, bool, str, Sequence[Any], Mapping[str, Any]]

class Scenario:
    """One experiment: the map, planner, controller, physics, sensing, robot and runs."""
    @staticmethod
    def article() -> "Scenario": ...
    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> "Scenario": ...
    def set(self, key: str, value: ScenarioValue) -> "Scenario": ...
    def to_toml(self) -> str: ...
    @property
    def tread_m(self) -> float: ...
    @property
    def footprint_m(self) -> Tuple[float, float]: ...
    def plan(self) -> "Plan": ...
    def run(
        self,
        robot: str = "husky",
        mode: str = "closed",
        set: Optional[Union[Mapping[str, ScenarioValue], Sequence[str]]] = None,
        controller: Optional[ControllerLike] = None,
        label: Optional[str] = None,
    ) -> "Run": ...
    def runs(self) -> list["Run"]: ...

class Plan:
    cells: int
    cost: float
    expanded: int
    path: list[Tuple[int, int]]
    waypoints: npt.NDArray[np.float64]

class Run:
    label: str
    robot: str
    mode: str
    metrics: dict[str, Any]
    trace: dict[str, npt.NDArray[np.float64]]
    plan: Plan
    def to_csv(self) -> str: ...
    def to_pandas(self) -> Any: ...

class Frame(np.ndarray):
    def png(self) -> bytes: ...
    def save(self, path: Union[str, PathLike[str]]) -> None: ...
    def _repr_png_(self) -> bytes: ...

class Clip(dict):
    def _repr_html_(self) -> str: ...

class Comparison:
    duration: float
    size: Tuple[int, int]
    def __init__(
        self,
        runs: Sequence[Run],
        layout: Optional[str] = None,
        width: Optional[int] = None,
        height: Optional[int] = None,
    ) -> None: ...
    def frame(self, t: float) -> Frame: ...
    def render(
        self,
        out: Union[str, PathLike[str]],
        fps: float = 30,
        speed: float = 5,
        mp4: str = "auto",
        gif: bool = True,
        frames: bool = True,
    ) -> Clip: ...

class CompareResult(dict):
    matches: bool
    mean: float
    at_percentile: float
    max: float
    differing_pixels: int
    diff: npt.NDArray[np.uint8]

def compare(
    expected: Union[str, PathLike[str], npt.NDArray[np.uint8]],
    actual: Union[str, PathLike[str], npt.NDArray[np.uint8]],
    *,
    mean: float = ...,
    percentile: float = ...,
    percentile_max: float = ...,
) -> CompareResult: ...

class Replay:
    html: str
    def save(self, path: Union[str, PathLike[str]]) -> None: ...
    def _repr_html_(self) -> str: ...

def replay(
    runs: Union[Scenario, Sequence[Run]], fps: float = ..., max_mb: float = ...
) -> Replay: ...
