"""Type stubs of the native module idiorust._core (checked against the build by the tests)."""

from collections.abc import Iterable, Sequence
from os import PathLike
from typing import Any, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "Controller",
    "Maze",
    "RunResult",
    "RunSpec",
    "Simulation",
    "__version__",
    "_panic_for_tests",
    "antibodies",
    "antigens",
    "builtin_mazes",
    "defaults",
    "load_paratope",
    "network_step",
    "run",
    "run_batch",
    "system_name",
    "systems",
]

_ParatopeLike = str | PathLike[str] | npt.ArrayLike

@final
class Controller:
    def __new__(
        cls,
        system: str,
        paratope: _ParatopeLike | None = None,
        seed: int = 0,
        *,
        b: float = ...,
        k1: float = ...,
        k2: float = ...,
        eta: float = ...,
        rl_magnitude: float | None = None,
        interval: float = ...,
        stall_epsilon: float = ...,
        mu_stall: float | None = None,
        mu_free: float | None = None,
    ) -> Controller: ...
    def step(self, summary: dict[str, Any]) -> dict[str, Any]: ...
    @property
    def system(self) -> str: ...
    @property
    def paratope(self) -> npt.NDArray[np.float64]: ...
    @property
    def concentrations(self) -> npt.NDArray[np.float64]: ...

@final
class Maze:
    @staticmethod
    def load(name_or_path: str | PathLike[str]) -> Maze: ...
    @staticmethod
    def from_string(text: str, name: str = "<string>") -> Maze: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def doors(self) -> int: ...
    @property
    def obstacles(self) -> int: ...
    def check_course(self) -> dict[str, Any]:
        """Prove the course completable (a path for the robot through every door in order, each
        passed door closed); raises ``MazeError`` naming the door that cannot be reached or passed
        (and the obstacle in the way). A maze without doors is an open world and passes. Keys:
        ``doors`` (int), ``open_world`` (bool), ``free_area_fraction`` (float), ``summary`` (str)."""
        ...
    def geometry(self) -> dict[str, Any]:
        """Plot geometry. Keys: ``bounds`` [xmin, ymin, xmax, ymax]; ``start`` [x, y, heading];
        ``walls`` [[x0, y0, x1, y1, thickness], ...] (centre lines); ``wall_corners`` (index-aligned
        with ``walls``) the four [x, y] corners of each wall's rectangle as the simulator builds it,
        square ends reaching thickness/2 past the end points; ``obstacles`` dicts with ``kind``
        "box" (``centre``, ``size``, ``heading``, ``corners``), "polygon" (``points``) or "disc"
        (``centre``, ``radius``); ``doors`` dicts with ``opening`` [x0, y0, x1, y1], ``marker``
        [x, y, size], ``closing`` [x0, y0, x1, y1, thickness] and ``closing_corners``. Numbers are
        rounded to 1e-9."""
        ...

@final
class RunSpec:
    def __new__(
        cls,
        maze: Maze,
        system: str,
        paratope: _ParatopeLike | None = None,
        seed: int = 0,
        *,
        b: float = ...,
        k1: float = ...,
        k2: float = ...,
        eta: float = ...,
        rl_magnitude: float | None = None,
        mu_stall: float | None = None,
        mu_free: float | None = None,
        interval: float = ...,
        substep: float = ...,
        t_max: float = ...,
        laser_noise: float = ...,
        sonar_noise: float = ...,
        pose_jitter_xy: float = ...,
        pose_jitter_theta: float = ...,
        stall_epsilon: float = ...,
        log: bool = False,
    ) -> RunSpec: ...
    def key(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def system(self) -> str: ...

@final
class RunResult:
    @property
    def summary(self) -> dict[str, Any]: ...
    @property
    def log(self) -> dict[str, Any] | None: ...

@final
class Simulation:
    def __new__(
        cls,
        maze: Maze,
        seed: int = 0,
        *,
        pose: tuple[float, float, float] | None = None,
        interval: float = ...,
        substep: float = ...,
        t_max: float = ...,
        laser_noise: float = ...,
        sonar_noise: float = ...,
        pose_jitter_xy: float = ...,
        pose_jitter_theta: float = ...,
        stall_epsilon: float = ...,
    ) -> Simulation: ...
    def reset(self, seed: int = 0, pose: tuple[float, float, float] | None = None) -> None: ...
    def sense(self) -> dict[str, Any]: ...
    def step(
        self, antibody: int | None = None, command: tuple[float, float] | None = None
    ) -> dict[str, Any]: ...
    @property
    def pose(self) -> tuple[float, float, float]: ...
    @property
    def time(self) -> float: ...
    @property
    def doors_passed(self) -> int: ...
    @property
    def doors_total(self) -> int: ...
    @property
    def completed(self) -> bool: ...

def network_step(
    paratope: _ParatopeLike,
    concentrations: npt.ArrayLike,
    presenting: Iterable[int],
    *,
    b: float = ...,
    k1: float = ...,
    k2: float = ...,
) -> dict[str, Any]: ...
def systems() -> list[str]: ...
def defaults() -> dict[str, float]: ...
def _panic_for_tests() -> None: ...
def system_name(name: str) -> str: ...
def load_paratope(name_or_path: _ParatopeLike) -> npt.NDArray[np.float64]: ...
def antigens() -> list[dict[str, Any]]: ...
def antibodies() -> list[dict[str, Any]]: ...
def builtin_mazes() -> list[str]: ...
def run(spec: RunSpec) -> RunResult: ...
def run_batch(specs: Sequence[RunSpec], threads: int | None = None) -> list[RunResult]: ...
