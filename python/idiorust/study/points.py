"""The paper's protocol at many points of the factor space at once (``docs/fit.md``).

:func:`protocol_frames` runs, for every point and seed block, the protocol of
:func:`~idiorust.plan.plans.paper_protocol` (M1: I_D, R1-R9 and the RL-only baseline; M2: I_D,
R8 and M1's best probabilistic system) with ``size`` runs per system, seed block ``b`` being
the protocol's seeds with ``seed_salt = b`` (as in the robustness study). All the points'
runs go to the engine as one batch per stage (M1 and M2's fixed systems, then M2's best-of
systems), so the workers stay busy whatever the number of points. Every system but I_D gets
only the point's shared factors (:meth:`~idiorust.study.factors.Point.params`): points that
share them share those runs, which the store then serves.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Final

import pandas as pd

from idiorust._utils.progress import Progress
from idiorust.engines.backend import Backend
from idiorust.engines.local import Engine
from idiorust.plan.plans import PAPER_RUNS, Params, Plan, RunRequest, paper_protocol
from idiorust.runs.runner import run_requests
from idiorust.runs.store import ResultStore
from idiorust.stats.common import check_count
from idiorust.stats.distance import reference_scale
from idiorust.stats.tables import best_probabilistic_system
from idiorust.study.factors import Point
from idiorust.study.options import MAX_RUNS

__all__ = ["Evaluation", "Protocol", "documented_scale", "protocol_frames"]

#: The most (point, block) cells one call runs: a bound on the work asked at once.
MAX_CELLS: Final = 100_000


@dataclass(frozen=True)
class Protocol:
    """What each (point, block) runs: the paper's protocol with ``size`` runs per system and
    world, ``extra`` systems per world beside it (those a target publishes that the protocol
    would not run), from ``base`` parameters."""

    size: int = PAPER_RUNS
    extra: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    base: Params | None = None

    def __post_init__(self) -> None:
        check_count("size (runs per system and world)", self.size, MAX_RUNS)

    def plan(self, block: int) -> Plan:
        return replace(paper_protocol(self.size, self.base), seed_salt=block)


@dataclass(frozen=True)
class Evaluation:
    """The runs of every (point index, block): one frame each (the columns of a plan's
    frame plus ``block``), and how many runs were executed and reused."""

    frames: dict[tuple[int, int], pd.DataFrame]
    executed: int
    reused: int


def _at(point: Point, requests: list[RunRequest], base: Params | None) -> list[RunRequest]:
    params = {s: point.params(s, base) for s in {r.system for r in requests}}
    return [replace(r, params=params[r.system]) for r in requests]


def protocol_frames(
    points: Sequence[Point],
    blocks: Sequence[int],
    backend: Backend,
    store: ResultStore,
    *,
    protocol: Protocol | None = None,
    name: str = "points",
    engine: Engine | None = None,
    threads: int | None = None,
    progress: Progress | bool = False,
) -> Evaluation:
    """Run the protocol at every point in every block (module docstring) into ``store``
    (stored runs are reused) under the store's plan ``name``."""
    with warnings.catch_warnings():
        # rl_scheme = fixed is a level of the space, chosen knowingly: its warning (an
        # unbounded score) would repeat for every run of every point.
        warnings.filterwarnings("ignore", message="the fixed-magnitude RL score")
        return _protocol_frames(
            points, blocks, backend, store, protocol, name, engine, threads, progress
        )


def _protocol_frames(
    points: Sequence[Point],
    blocks: Sequence[int],
    backend: Backend,
    store: ResultStore,
    protocol: Protocol | None,
    name: str,
    engine: Engine | None,
    threads: int | None,
    progress: Progress | bool,
) -> Evaluation:
    proto = protocol if protocol is not None else Protocol()
    cells = [(i, b) for i in range(len(points)) for b in blocks]
    if len(cells) > MAX_CELLS:
        check_count("points x blocks", len(cells), MAX_CELLS)
    plans = {b: proto.plan(b) for b in dict.fromkeys(blocks)}
    stage1: list[RunRequest] = []
    owner: list[tuple[int, int]] = []
    for i, b in cells:
        plan = plans[b]
        for world in plan.worlds:
            systems = [*world.systems, *world.baselines]
            systems += [s for s in proto.extra.get(world.name, ()) if s not in systems]
            reqs = _at(points[i], plan.requests(world, systems), proto.base)
            stage1 += reqs
            owner += [(i, b)] * len(reqs)
    frame1, executed, reused = run_requests(
        stage1, backend, store, plan=name, engine=engine, threads=threads, progress=progress
    )
    frame1["_cell"] = owner
    by_cell: dict[Any, pd.DataFrame] = {
        cell: rows.drop(columns="_cell") for cell, rows in frame1.groupby("_cell", sort=False)
    }
    stage2: list[RunRequest] = []
    owner2: list[tuple[int, int]] = []
    for i, b in cells:
        plan = plans[b]
        rows = by_cell[(i, b)]
        for world in plan.worlds:
            if world.best_of is None:
                continue
            best = best_probabilistic_system(rows[rows["world"] == world.best_of], world.best_of)
            present = set(rows.loc[rows["world"] == world.name, "system"])
            if best is not None and best not in present:
                reqs = _at(points[i], plan.requests(world, [best]), proto.base)
                stage2 += reqs
                owner2 += [(i, b)] * len(reqs)
    if stage2:
        frame2, ran, shared = run_requests(
            stage2, backend, store, plan=name, engine=engine, threads=threads, progress=progress
        )
        executed, reused = executed + ran, reused + shared
        frame2["_cell"] = owner2
        for cell, rows in frame2.groupby("_cell", sort=False):
            by_cell[cell] = pd.concat([by_cell[cell], rows.drop(columns="_cell")])
    order = {w.name: k for k, w in enumerate(next(iter(plans.values())).worlds)}
    frames: dict[tuple[int, int], pd.DataFrame] = {}
    for i, b in cells:
        rows = by_cell[(i, b)]
        rows = rows.sort_values("world", key=lambda s: s.map(order), kind="stable")
        frames[(i, b)] = rows.reset_index(drop=True).assign(block=b)
    return Evaluation(frames, executed, reused)


def documented_scale(
    blocks: Sequence[int],
    backend: Backend,
    store: ResultStore,
    *,
    protocol: Protocol | None = None,
    name: str = "points",
    engine: Engine | None = None,
    threads: int | None = None,
) -> tuple[dict[tuple[str, str], float], Evaluation]:
    """The distance's yardstick (:func:`~idiorust.stats.distance.reference_scale`) from the
    documented model's runs of the protocol in ``blocks``, and those runs."""
    got = protocol_frames(
        [Point({})],
        blocks,
        backend,
        store,
        protocol=protocol,
        name=name,
        engine=engine,
        threads=threads,
    )
    return reference_scale(pd.concat(got.frames.values(), ignore_index=True)), got
