"""Execution backends of the experiment runner.

A backend turns :class:`~idiorust.experiments.RunRequest` objects into run summaries. The
runner only needs the small :class:`Backend` protocol, so it can be tested without the native
module:

* :class:`NativeBackend` runs the real simulator through ``idiorust._core`` (imported lazily).
* :class:`FakeBackend` produces deterministic synthetic summaries, logs and maze geometry from
  the request alone. It exists for tests and for trying the pipeline without a build; nothing
  it reports is a simulation result. The CLI selects it with the hidden option
  ``--backend fake``; the environment variables ``IDIORUST_FAKE_DELAY`` (seconds slept per
  run) and ``IDIORUST_FAKE_EXEC_LOG`` (a file that gets one line per executed run) let tests
  slow it down and count its executions.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final, Protocol

import numpy as np

if TYPE_CHECKING:
    from idiorust import _core
    from idiorust.experiments import RunRequest

__all__ = [
    "SUMMARY_FIELDS",
    "Backend",
    "FakeBackend",
    "MazeInfo",
    "NativeBackend",
    "RunLog",
    "Summary",
    "get_backend",
    "normalise_summary",
]

#: One run's summary, as the native module reports it.
Summary = dict[str, float | int | bool]
#: One run's per-iteration log: name -> array with one row per iteration.
RunLog = dict[str, np.ndarray]

#: The summary keys and their Python types (the store restores these dtypes on load).
SUMMARY_FIELDS: Final[dict[str, type]] = {
    "completed": bool,
    "T": float,
    "sigma": int,
    "stalled_iterations": int,
    "longest_stall": int,
    "iterations": int,
    "mu_rate": float,
    "mu_rate_stall": float,
    "mu_rate_stall_recent": float,
    "mu_rate_free": float,
    "stall_share": float,
    "rl_success_alpha": float,
    "rl_success_alt": float,
    "rl_success_alt_stall": float,
    "rl_success_alt_free": float,
    "rl_success_alpha_stall": float,
    "rl_success_alpha_free": float,
    "distance": float,
    "doors_passed": int,
    "doors_total": int,
    "marker_visible_share": float,
}


def normalise_summary(raw: dict[str, Any]) -> Summary:
    """Plain Python scalars (numpy scalars converted); unknown keys kept as they are."""
    out: Summary = {}
    for k, v in raw.items():
        kind = SUMMARY_FIELDS.get(k)
        if v is None:
            out[k] = float("nan")
        elif kind is bool or isinstance(v, bool | np.bool_):
            out[k] = bool(v)
        elif kind is int or (kind is None and isinstance(v, int | np.integer)):
            out[k] = int(v)
        else:
            out[k] = float(v)
    return out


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

    def run_logged(self, request: RunRequest) -> tuple[Summary, RunLog]:
        """Run one request with the per-iteration log."""
        ...

    def run_logged_many(
        self, requests: Sequence[RunRequest], threads: int | None = None
    ) -> list[tuple[Summary, RunLog]]:
        """:meth:`run_logged` for several requests (in parallel where possible), in order."""
        ...

    def systems(self) -> list[str]: ...

    def maze_names(self) -> list[str]: ...

    def load_maze(self, maze: str) -> MazeInfo:
        """Load (and so validate) a builtin maze or a maze file."""
        ...


class NativeBackend:
    """The real simulator (``idiorust._core``, imported when the backend is created).

    ``run_batch`` keeps ``threads`` workers busy, each calling the native ``run_batch`` on one
    spec with one thread (the GIL is released inside), so every run is reported (and
    committed) as soon as it finishes and long runs never hold up a whole chunk.
    """

    name = "native"
    label = "native"

    def __init__(self) -> None:
        from idiorust import _core

        self._core = _core
        self._mazes: dict[str, _core.Maze] = {}

    def _maze(self, maze: str) -> _core.Maze:
        if maze not in self._mazes:
            self._mazes[maze] = self._core.Maze.load(maze)
        return self._mazes[maze]

    def spec(self, request: RunRequest, log: bool = False) -> _core.RunSpec:
        """The native ``RunSpec`` of a request."""
        return self._core.RunSpec(
            self._maze(request.maze),
            request.system,
            request.paratope,
            request.seed,
            log=log,
            **request.params.as_dict(),
        )

    def key(self, request: RunRequest) -> str:
        return self.spec(request).key()

    def _run_one(self, spec: _core.RunSpec) -> Summary:
        (result,) = self._core.run_batch([spec], threads=1)
        return normalise_summary(result.summary)

    def run_batch(
        self, requests: Sequence[RunRequest], threads: int | None = None
    ) -> Iterator[tuple[RunRequest, Summary]]:
        specs = [self.spec(r) for r in requests]  # invalid specs fail before anything runs
        workers = max(1, threads if threads is not None else (os.cpu_count() or 1))
        pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="idiorust-run")
        pending: dict[Future[Summary], RunRequest] = {}
        queue = list(zip(requests, specs, strict=True))
        queue.reverse()
        try:
            while queue or pending:
                while queue and len(pending) < 2 * workers:
                    request, spec = queue.pop()
                    pending[pool.submit(self._run_one, spec)] = request
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    request = pending.pop(fut)
                    yield request, fut.result()
        finally:
            pool.shutdown(wait=False, cancel_futures=True)

    def run_logged(self, request: RunRequest) -> tuple[Summary, RunLog]:
        return self.run_logged_many([request], threads=1)[0]

    def run_logged_many(
        self, requests: Sequence[RunRequest], threads: int | None = None
    ) -> list[tuple[Summary, RunLog]]:
        specs = [self.spec(r, log=True) for r in requests]
        out = []
        for result in self._core.run_batch(specs, threads=threads):
            log = result.log or {}
            out.append(
                (normalise_summary(result.summary), {k: np.asarray(v) for k, v in log.items()})
            )
        return out

    def systems(self) -> list[str]:
        return list(self._core.systems())

    def maze_names(self) -> list[str]:
        return list(self._core.builtin_mazes())

    def load_maze(self, maze: str) -> MazeInfo:
        m = self._maze(maze)
        return MazeInfo(name=m.name, geometry=dict(m.geometry()))


# ---------------------------------------------------------------------------------------------
# Fake backend (tests only)

#: How good each system is in the fake world (0 best): an arbitrary ranking, not a result.
_FAKE_QUALITY: Final = {
    "ID": 0.0,
    "R8": 1.0,
    "R5": 2.0,
    "R4": 2.5,
    "R7": 3.0,
    "R2": 3.5,
    "R9": 4.0,
    "R3": 5.0,
    "R6": 5.5,
    "R1": 8.0,
    "RL": 7.0,
}
_FAKE_STALL_MU: Final = {"ID": 0.31, "R7": 0.33, "R8": 0.5, "R9": 0.75, "RL": 0.0}


def _fake_geometry(name: str) -> dict[str, Any]:
    rooms = 2 if name == "m1" else 3
    width = 8.0 * rooms
    walls: list[list[float]] = [
        [0.0, 0.0, width, 0.0, 0.1],
        [width, 0.0, width, 6.0, 0.1],
        [width, 6.0, 0.0, 6.0, 0.1],
        [0.0, 6.0, 0.0, 0.0, 0.1],
    ]
    doors = []
    for i in range(1, rooms + 1):
        x = 8.0 * i - (0.0 if i < rooms else 0.5)
        if i < rooms:
            walls.append([x, 0.0, x, 2.5, 0.1])
            walls.append([x, 3.5, x, 6.0, 0.1])
        doors.append(
            {
                "opening": [x, 2.5, x, 3.5],
                "marker": [x, 3.0, 0.3],
                "closing": [x, 2.5, x, 3.5, 0.1],
            }
        )
    obstacles: list[dict[str, Any]] = [
        {"kind": "box", "centre": [4.0, 1.5], "size": [1.0, 0.6], "heading": 0.3},
        {"kind": "disc", "centre": [5.0, 4.5], "radius": 0.4},
        {"kind": "polygon", "points": [[10.0, 1.0], [11.0, 1.2], [10.4, 2.0]]},
    ]
    return {
        "bounds": [0.0, 0.0, width, 6.0],
        "walls": walls,
        "obstacles": obstacles,
        "doors": doors,
        "start": [1.0, 3.0, 0.0],
    }


class FakeBackend:
    """Deterministic synthetic runs for tests (no simulation happens).

    Summaries are a function of the request's spec only. ``delay`` seconds are slept per run;
    ``exec_log``, if given, gets the key of every executed run appended (one line each).
    """

    name = "fake"
    label = "fake (synthetic test data, not simulation results)"
    mazes: Final = ("m1", "m2")

    def __init__(self, delay: float = 0.0, exec_log: str | Path | None = None) -> None:
        self.delay = delay
        self.exec_log = Path(exec_log) if exec_log is not None else None

    @classmethod
    def from_env(cls) -> FakeBackend:
        delay = float(os.environ.get("IDIORUST_FAKE_DELAY", "0") or 0)
        return cls(delay=delay, exec_log=os.environ.get("IDIORUST_FAKE_EXEC_LOG") or None)

    def key(self, request: RunRequest) -> str:
        self.load_maze(request.maze)
        self._check_system(request.system)
        return json.dumps({"fake": 1, **request.spec_dict()}, sort_keys=True)

    def _check_system(self, system: str) -> None:
        if system not in _FAKE_QUALITY:
            from idiorust.experiments import PlanError

            raise PlanError(f"unknown system {system!r}")

    def _rng(self, request: RunRequest) -> np.random.Generator:
        digest = hashlib.sha256(self.key(request).encode()).digest()
        return np.random.default_rng(int.from_bytes(digest[:8], "little"))

    def summary(self, request: RunRequest) -> Summary:
        """The synthetic summary of a request (pure function of its spec)."""
        rng = self._rng(request)
        q = _FAKE_QUALITY[request.system]
        scale = 1.0 if request.maze == "m1" else 1.4
        t_max = request.params.t_max
        interval = request.params.interval
        course = float(scale * (200.0 + 20.0 * q + rng.normal(0.0, 25.0)))
        course = round(max(course, 30.0) / interval) * interval
        completed = course < t_max
        course = min(course, t_max)
        sigma = int(max(0, round(scale * (18.0 + 4.0 * q + rng.normal(0.0, 4.0)))))
        iterations = int(course / interval)
        stalled = min(iterations, int(sigma * (2 + rng.integers(0, 4))))
        is_prob = request.system not in ("ID", "RL")
        mu = 0.0 if request.system == "RL" else float(np.clip(rng.normal(0.2, 0.02), 0, 1))
        mu_stall = _FAKE_STALL_MU.get(request.system, 0.2 if is_prob else 0.0)
        mu_stall = float(np.clip(mu_stall + rng.normal(0.0, 0.03), 0.0, 1.0)) if mu > 0 else 0.0
        alt_stall = float(rng.uniform(0.2, 0.6)) if mu > 0 and stalled else float("nan")
        doors_total = 2 if request.maze == "m1" else 3
        return {
            "completed": completed,
            "T": course,
            "sigma": sigma,
            "stalled_iterations": stalled,
            "longest_stall": min(stalled, 3 + int(rng.integers(0, 10))),
            "iterations": iterations,
            "mu_rate": mu,
            "mu_rate_stall": mu_stall if stalled else float("nan"),
            "mu_rate_stall_recent": mu_stall if stalled else float("nan"),
            "mu_rate_free": mu,
            "stall_share": stalled / max(iterations, 1),
            "rl_success_alpha": float(rng.uniform(0.3, 0.7)),
            "rl_success_alt": float(rng.uniform(0.2, 0.6)) if mu > 0 else float("nan"),
            "rl_success_alt_stall": alt_stall,
            "rl_success_alt_free": float(rng.uniform(0.2, 0.6)) if mu > 0 else float("nan"),
            "rl_success_alpha_stall": float(rng.uniform(0.1, 0.5)) if stalled else float("nan"),
            "rl_success_alpha_free": float(rng.uniform(0.3, 0.7)),
            "distance": float(course * 0.4),
            "doors_passed": doors_total if completed else doors_total - 1,
            "doors_total": doors_total,
            "marker_visible_share": float(rng.uniform(0.05, 0.09)),
        }

    def _execute(self, request: RunRequest) -> Summary:
        if self.delay > 0:
            time.sleep(self.delay)
        summary = self.summary(request)
        if self.exec_log is not None:
            with self.exec_log.open("a", encoding="utf-8") as fh:
                fh.write(self.key(request).replace("\n", " ") + "\n")
        return summary

    def run_batch(
        self, requests: Sequence[RunRequest], threads: int | None = None
    ) -> Iterator[tuple[RunRequest, Summary]]:
        for r in requests:
            self.key(r)  # validate everything first, like the native backend
        for r in requests:
            yield r, self._execute(r)

    def run_logged(self, request: RunRequest) -> tuple[Summary, RunLog]:
        summary = self._execute(request)
        rng = self._rng(request)
        n = max(2, min(int(summary["iterations"]), 400))
        geometry = self.load_maze(request.maze).geometry
        xmin, ymin, xmax, ymax = geometry["bounds"]
        t = np.arange(n) * request.params.interval
        x = np.clip(geometry["start"][0] + np.cumsum(rng.normal(0.05, 0.1, n)), xmin, xmax)
        y = np.clip(geometry["start"][1] + np.cumsum(rng.normal(0.0, 0.1, n)), ymin, ymax)
        theta = np.cumsum(rng.normal(0.0, 0.2, n))
        conc = rng.gamma(1.0, 1.0, size=(n, 16))
        conc *= 16.0 / conc.sum(axis=1, keepdims=True)
        alpha = rng.integers(0, 16, n)
        executed = np.where(rng.random(n) < summary["mu_rate"], conc.argmax(axis=1), alpha)
        presenting = (rng.random((n, 8)) < 0.3) @ (1 << np.arange(8))  # bitmask, as native
        log: RunLog = {
            "t": t,
            "x": x,
            "y": y,
            "theta": theta,
            "presenting": presenting.astype(np.uint8),
            "dominant": rng.integers(0, 8, n),
            "alpha": alpha,
            "executed": executed,
            "tau": rng.normal(0.0, 0.05, n),
            "concentrations": conc,
        }
        return summary, log

    def run_logged_many(
        self, requests: Sequence[RunRequest], threads: int | None = None
    ) -> list[tuple[Summary, RunLog]]:
        return [self.run_logged(r) for r in requests]

    def systems(self) -> list[str]:
        return list(_FAKE_QUALITY)

    def maze_names(self) -> list[str]:
        return list(self.mazes)

    def load_maze(self, maze: str) -> MazeInfo:
        if maze in self.mazes:
            return MazeInfo(name=maze, geometry=_fake_geometry(maze))
        path = Path(maze)
        from idiorust.experiments import PlanError

        if not path.is_file():
            raise PlanError(f"unknown maze {maze!r} (builtin: {', '.join(self.mazes)})")
        import tomllib

        try:
            tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise PlanError(f"{maze}: invalid maze file: {exc}") from exc
        return MazeInfo(name=path.stem, geometry=_fake_geometry("m1"))


def get_backend(name: str = "native") -> Backend:
    """``"native"`` (the simulator) or ``"fake"`` (synthetic, for tests)."""
    if name == "native":
        return NativeBackend()
    if name == "fake":
        return FakeBackend.from_env()
    raise ValueError(f"unknown backend {name!r} (known: native, fake)")
