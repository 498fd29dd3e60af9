"""Test doubles: a backend of synthetic runs (on the real builtin mazes) and a backend that
kills its Dask worker once.

Nothing here is a simulation. The fake's numbers are a hash of the run's spec with no ranking
of the systems built in: a test that needs one system to be better than the others says so
with ``favour=`` (that system's runs get a short course and few stalls), so no verdict that
the product reports can hold on fake data by construction.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np

import idiorust
from idiorust.engines.backend import MazeInfo, RunLog
from idiorust.experiments import SYSTEMS, PlanError, RunRequest
from idiorust.summary import Summary

#: How often a waiting fake looks at what it waits for (the client's progress record, a
#: marker file), and for how long at most: only a broken test waits that long (a hang guard).
_POLL: Final = 0.01
_PATIENCE: Final = 120.0


def fake_geometry(name: str) -> dict[str, Any]:
    """The real geometry of builtin maze ``name`` (the fake's runs are synthetic, its mazes
    are not: the drawing code gets what the simulator builds)."""
    return dict(idiorust.Maze.load(name).geometry())


class FakeBackend:
    """Deterministic synthetic runs (no simulation happens).

    Summaries are a function of the request's spec only. ``delay`` seconds are slept per run;
    ``exec_log``, if given, gets the key of every executed run appended (one line each), so a
    test can count executions across processes. ``favour`` names systems whose runs are made
    clearly better (T and sigma a third of the others'), for tests of the runner's choices.
    ``hold_after`` (with ``exec_log``): once the log holds that many runs, a run about to
    start waits (until its process is killed, or the hang guard), so a test can stop a
    process known to be mid-experiment, however fast or slow the machine.
    """

    name = "fake"
    label = "fake (synthetic test data, not simulation results)"
    mazes: Final = ("m1", "m2")

    def __init__(
        self,
        delay: float = 0.0,
        exec_log: str | Path | None = None,
        favour: Sequence[str] = (),
        hold_after: int | None = None,
    ) -> None:
        self.delay = delay
        self.exec_log = Path(exec_log) if exec_log is not None else None
        self.hold_after = hold_after
        self.favour = tuple(favour)

    def key(self, request: RunRequest) -> str:
        self.load_maze(request.maze)
        if request.system not in SYSTEMS:
            raise PlanError(f"unknown system {request.system!r}")
        return json.dumps({"fake": 1, **request.spec_dict()}, sort_keys=True)

    def _rng(self, request: RunRequest) -> np.random.Generator:
        digest = hashlib.sha256(self.key(request).encode()).digest()
        return np.random.default_rng(int.from_bytes(digest[:8], "little"))

    def summary(self, request: RunRequest) -> Summary:
        """The synthetic summary of a request (pure function of its spec)."""
        rng = self._rng(request)
        scale = (1.0 if request.maze == "m1" else 1.4) / (
            3.0 if request.system in self.favour else 1.0
        )
        t_max = request.params.t_max
        interval = request.params.interval
        course = float(scale * (250.0 + rng.normal(0.0, 40.0)))
        course = round(max(course, 30.0) / interval) * interval
        completed = course < t_max
        course = min(course, t_max)
        sigma = int(max(0, round(scale * (25.0 + rng.normal(0.0, 6.0)))))
        iterations = int(course / interval)
        stalled = min(iterations, int(sigma * (2 + rng.integers(0, 4))))
        mu = 0.0 if request.system == "RL" else float(rng.uniform(0.0, 0.5))
        mu_stall = float(rng.uniform(0.0, 1.0)) if mu > 0 and stalled else float("nan")
        doors_total = 2 if request.maze == "m1" else 3
        return {
            "completed": completed,
            "T": course,
            "sigma": sigma,
            "stalled_iterations": stalled,
            "longest_stall": min(stalled, 3 + int(rng.integers(0, 10))),
            # Not drawn from rng, so the other fields keep their values.
            "contacts": sigma // 2,
            "iterations": iterations,
            "mu_rate": mu,
            "mu_rate_stall": mu_stall,
            "mu_rate_stall_recent": mu_stall,
            "mu_rate_free": mu,
            "stall_share": stalled / max(iterations, 1),
            "rl_success_alpha": float(rng.uniform(0.3, 0.7)),
            "rl_success_alt": float(rng.uniform(0.2, 0.6)) if mu > 0 else float("nan"),
            "rl_success_alt_stall": float(rng.uniform(0.2, 0.6)) if mu > 0 else float("nan"),
            "rl_success_alt_free": float(rng.uniform(0.2, 0.6)) if mu > 0 else float("nan"),
            "rl_success_alpha_stall": float(rng.uniform(0.1, 0.5)) if stalled else float("nan"),
            "rl_success_alpha_free": float(rng.uniform(0.3, 0.7)),
            "distance": float(course * 0.4),
            "doors_passed": doors_total if completed else doors_total - 1,
            "doors_total": doors_total,
            "marker_visible_share": float(rng.uniform(0.05, 0.09)),
        }

    def executed(self) -> int:
        """The runs in ``exec_log`` so far (in every process writing to it)."""
        if self.exec_log is None or not self.exec_log.exists():
            return 0
        return len(self.exec_log.read_text(encoding="utf-8").splitlines())

    def _execute(self, request: RunRequest) -> Summary:
        if self.hold_after is not None and self.executed() >= self.hold_after:
            time.sleep(_PATIENCE)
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

    def run_logged(self, request: RunRequest, full: bool = False) -> tuple[Summary, RunLog]:
        # The basic columns only, whatever ``full`` says.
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
        self, requests: Sequence[RunRequest], threads: int | None = None, full: bool = False
    ) -> list[tuple[Summary, RunLog]]:
        return [self.run_logged(r, full=full) for r in requests]

    def systems(self) -> list[str]:
        return list(SYSTEMS)

    def maze_names(self) -> list[str]:
        return list(self.mazes)

    def load_maze(self, maze: str, start: tuple[float, float, float] | None = None) -> MazeInfo:
        if maze in self.mazes:
            return MazeInfo(name=maze, geometry=fake_geometry(maze))
        raise PlanError(f"unknown maze {maze!r} (the fake backend knows {', '.join(self.mazes)})")


class DyingBackend(FakeBackend):
    """A fake whose Dask worker dies in the middle of batch ``batch_index``, once.

    If ``marker`` does not exist yet, the worker running that batch runs the first half of
    it, creates ``marker``, waits until the client has recorded those runs (the engine's
    per-batch progress variable: a node that crashes some time after its last result) and
    kills its own process (``os._exit``), as a crashing node would. The retried attempt finds
    the marker and runs normally. Relies on the Dask engine's task and variable names.
    """

    def __init__(self, marker: str | Path, batch_index: int, **options: Any) -> None:
        super().__init__(**options)
        self.marker = Path(marker)
        self.batch_index = batch_index

    def run_batch(
        self, requests: Sequence[RunRequest], threads: int | None = None
    ) -> Iterator[tuple[RunRequest, Summary]]:
        import distributed

        task = str(distributed.get_worker().get_current_task())
        channel, _, index = task.rpartition("-batch-")
        dying = int(index) == self.batch_index and not self.marker.exists()
        stop_after = max(1, len(requests) // 2)
        for n, item in enumerate(super().run_batch(requests, threads), 1):
            yield item
            if dying and n == stop_after:
                self.marker.write_text(f"{os.getpid()}\n", encoding="utf-8")
                progress = distributed.Variable(f"{channel}-done-{index}")
                deadline = time.monotonic() + _PATIENCE
                while time.monotonic() < deadline:
                    try:
                        if len(progress.get(timeout=0)) >= n:
                            break
                    except Exception:  # not recorded yet
                        pass
                    time.sleep(_POLL)
                os._exit(17)


class FirstRunFirst(FakeBackend):
    """A fake whose runs after the first wait until ``marker`` exists (or the hang guard), so
    a test that creates ``marker`` when the first run reaches the client knows that run
    travelled while its batch was still running. Needs ``exec_log`` (shared by the worker
    processes)."""

    def __init__(self, marker: str | Path, **options: Any) -> None:
        super().__init__(**options)
        self.marker = Path(marker)

    def _execute(self, request: RunRequest) -> Summary:
        if self.executed() >= 1:
            deadline = time.monotonic() + _PATIENCE
            while not self.marker.exists():
                if time.monotonic() > deadline:
                    self.marker.touch()  # the later runs wait no more: the test fails
                time.sleep(_POLL)
        return super()._execute(request)
