"""The execution backend of the experiment runner: the native simulator.

A backend turns :class:`~idiorust.experiments.RunRequest` objects into run summaries. The
runner, the engines, the CLI and the report only need the small :class:`Backend` protocol;
:class:`NativeBackend` is the one implementation in the package (the test suite brings its
own doubles). A backend is picklable: the Dask engine ships it to its workers.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Final, Literal, Protocol

import numpy as np

from idiorust import _core
from idiorust.summary import Summary, normalise_summary

if TYPE_CHECKING:
    from idiorust.plan.plans import RunRequest

__all__ = [
    "Backend",
    "MazeInfo",
    "NativeBackend",
    "RunLog",
]

#: One run's per-iteration log: name -> array with one row per iteration (the columns of
#: ``_core.RunLog``); ``concentrations`` is None for systems without a network.
RunLog = dict[str, np.ndarray | None]

#: How many specs a backend keeps between ``key`` and ``run_batch`` (built once, run once).
_SPEC_CACHE_SIZE: Final = 1 << 16


@dataclass(frozen=True)
class MazeInfo:
    """A loaded maze: its name and its geometry (the native ``Maze.geometry()`` dict)."""

    name: str
    geometry: dict[str, Any]


class Backend(Protocol):
    """What the runner, the CLI and the report need from a simulator."""

    name: str
    #: How reports name the backend.
    label: str

    def key(self, request: RunRequest) -> str:
        """The store key of the request's spec (the same spec gives the same key)."""
        ...

    def run_batch(
        self, requests: Sequence[RunRequest], threads: int | None = None
    ) -> Iterator[tuple[RunRequest, Summary]]:
        """Run the requests, yielding each (request, summary) as soon as it has finished,
        in any order."""
        ...

    def run_logged(self, request: RunRequest, full: bool = False) -> tuple[Summary, RunLog]:
        """Run one request with the per-iteration log (``full``: every column, ``log="full"``)."""
        ...

    def run_logged_many(
        self, requests: Sequence[RunRequest], threads: int | None = None, full: bool = False
    ) -> list[tuple[Summary, RunLog]]:
        """:meth:`run_logged` for several requests (in parallel where possible), in order."""
        ...

    def systems(self) -> list[str]: ...

    def maze_names(self) -> list[str]: ...

    def load_maze(self, maze: str, start: tuple[float, float, float] | None = None) -> MazeInfo:
        """Load (and so validate) a builtin maze or a maze file (started at ``start``, x, y
        and heading, when given)."""
        ...


class NativeBackend:
    """The real simulator (``idiorust._core``, imported when the backend is created).

    ``run_batch`` hands the specs to the native pool (``_core.run_stream``: one long-lived
    pool, the GIL released while it waits, Ctrl-C checked between waits) and yields each run
    the moment it finishes, so every run is committed as soon as it is done and a long run
    never holds up the others. A request's spec is built once: :meth:`key` keeps the spec it
    built (validated) for :meth:`run_batch` to run.
    """

    name = "native"
    label = "native"

    def __init__(self) -> None:
        self._open()

    def _open(self) -> None:
        self._core = _core
        self._mazes: dict[tuple[str, tuple[float, float, float] | None], _core.Maze] = {}
        self._specs: dict[RunRequest, _core.RunSpec] = {}

    # Pickled as nothing: the native handles (the module, loaded mazes) are re-created on the
    # other side, so the Dask engine can ship the backend object itself to its workers.
    def __getstate__(self) -> dict[str, object]:
        return {}

    def __setstate__(self, state: dict[str, object]) -> None:
        self._open()

    def _maze(self, maze: str, start: tuple[float, float, float] | None = None) -> _core.Maze:
        if (maze, start) not in self._mazes:
            self._mazes[maze, start] = self._core.Maze.load(maze, start=start)
        return self._mazes[maze, start]

    def spec(self, request: RunRequest, log: bool | Literal["full"] = False) -> _core.RunSpec:
        """The native ``RunSpec`` of a request (built, and so validated, once)."""
        if not log and (cached := self._specs.get(request)) is not None:
            return cached
        params: dict[str, Any] = dict(request.params.as_dict())
        spec = self._core.RunSpec(
            self._maze(request.maze, request.start),
            request.system,
            request.paratope,
            request.seed,
            log=log,
            **params,
        )
        if not log:
            if len(self._specs) >= _SPEC_CACHE_SIZE:
                del self._specs[next(iter(self._specs))]
            self._specs[request] = spec
        return spec

    def key(self, request: RunRequest) -> str:
        return self.spec(request).key()

    def run_batch(
        self, requests: Sequence[RunRequest], threads: int | None = None
    ) -> Iterator[tuple[RunRequest, Summary]]:
        requests = list(requests)
        specs = [self.spec(r) for r in requests]  # invalid specs fail before anything runs
        for r in requests:
            self._specs.pop(r, None)  # run once: the stream holds them now
        # Closing the generator (an error, Ctrl-C) drops the stream: runs not started are
        # cancelled.
        for index, result in self._core.run_stream(specs, threads=threads):
            yield requests[index], normalise_summary(result.summary)

    def run_logged(self, request: RunRequest, full: bool = False) -> tuple[Summary, RunLog]:
        return self.run_logged_many([request], threads=1, full=full)[0]

    def run_logged_many(
        self, requests: Sequence[RunRequest], threads: int | None = None, full: bool = False
    ) -> list[tuple[Summary, RunLog]]:
        specs = [self.spec(r, log="full" if full else True) for r in requests]
        out = []
        for result in self._core.run_batch(specs, threads=threads):
            log: RunLog = (
                {}
                if result.log is None
                else {k: None if v is None else np.asarray(v) for k, v in result.log.items()}
            )
            out.append((normalise_summary(result.summary), log))
        return out

    def systems(self) -> list[str]:
        return list(self._core.systems())

    def maze_names(self) -> list[str]:
        return list(self._core.builtin_mazes())

    def load_maze(self, maze: str, start: tuple[float, float, float] | None = None) -> MazeInfo:
        m = self._maze(maze, start)
        return MazeInfo(name=m.name, geometry=dict(m.geometry()))
