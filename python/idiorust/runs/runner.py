"""The runner: executes run requests (a plan's or a sweep's) into a results store.

:func:`execute_requests` builds the keys of the requests, skips those already in the store
(resume), executes the rest through an engine and commits every finished run to the store in
its own transaction as soon as it is reported. :func:`run_plan` does that for a
:class:`~idiorust.plan.plans.Plan`, world by world, resolving each world's ``best_of`` system from
the data of the earlier world.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import pandas as pd

from idiorust._utils.progress import Progress
from idiorust.engines.backend import Backend
from idiorust.engines.local import Engine, LocalEngine
from idiorust.plan.plans import Plan, RunRequest
from idiorust.runs.store import ResultStore
from idiorust.stats.tables import best_probabilistic_system
from idiorust.summary import SUMMARY_FIELDS, Summary

__all__ = ["PlanResult", "execute_requests", "run_plan", "run_requests"]


@dataclass(frozen=True)
class PlanResult:
    """What :func:`run_plan` returns: one row per run request of the plan (its place in the
    plan, its spec, its key and its summary) and the systems each world ended up running."""

    plan: Plan
    frame: pd.DataFrame
    systems: Mapping[str, tuple[str, ...]]
    executed: int
    reused: int


def _resolve_best(best_of: str, rows: list[dict[str, Any]]) -> str | None:
    """The best probabilistic system of world ``best_of`` by mean F, from its rows."""
    if not rows:
        return None
    return best_probabilistic_system(pd.DataFrame(rows), best_of)


def execute_requests(
    requests: Sequence[RunRequest],
    backend: Backend,
    store: ResultStore,
    *,
    plan: str,
    engine: Engine | None = None,
    threads: int | None = None,
    on_done: Callable[[RunRequest, str, Summary], None] | None = None,
) -> tuple[int, int]:
    """Run every request whose key is not in ``store`` through ``engine`` (default: the local
    engine) and commit each run in its own transaction as soon as the engine reports it;
    requests already stored (or sharing the key of an earlier request) are reused. Every
    request is recorded as a member of ``plan``. ``on_done(request, key, summary)`` is called
    once per request, stored or executed. All keys are computed (so every spec is validated)
    before anything runs. Returns ``(executed, reused)``.
    """
    runner = engine if engine is not None else LocalEngine()
    keys = [backend.key(r) for r in requests]
    stored = store.get_many(keys)
    members = [(r, k) for r, k in zip(requests, keys, strict=True) if k in stored]
    store.add_members(plan, members)
    reused = len(members)
    if on_done is not None:
        for r, k in members:
            on_done(r, k, stored[k])
    stored_keys = set(stored)
    del members, stored
    todo: list[RunRequest] = []
    todo_keys: dict[RunRequest, str] = {}
    twins: dict[str, list[RunRequest]] = {}  # requests with the key of an earlier one
    for r, k in zip(requests, keys, strict=True):
        if k in stored_keys:
            continue
        if k in twins:
            twins[k].append(r)
        else:
            twins[k] = []
            todo.append(r)
            todo_keys[r] = k
    executed = 0
    if todo:
        stream = runner.run(backend, todo, threads=threads)
        try:
            for request, summary in stream:
                key = todo_keys[request]
                store.put(key, request, summary, backend=backend.name, plan=plan)
                executed += 1
                if on_done is not None:
                    on_done(request, key, summary)
                for twin in twins.get(key, []):
                    store.add_member(plan, twin, key)
                    reused += 1
                    if on_done is not None:
                        on_done(twin, key, summary)
        finally:
            close = getattr(stream, "close", None)
            if close is not None:  # stop the engine's work now (cancel pending batches)
                close()
    return executed, reused


def run_plan(
    plan: Plan,
    backend: Backend,
    store: ResultStore,
    *,
    threads: int | None = None,
    progress: Progress | bool = True,
    engine: Engine | None = None,
) -> PlanResult:
    """Execute ``plan``: every run not yet in ``store`` runs through ``engine`` (default: the
    local engine, i.e. ``backend``'s own batch path) and is committed as soon as it finishes;
    stored runs are reused (resume).

    Worlds without ``best_of`` run together in the first stage (so the workers stay busy);
    a world's ``best_of`` system is resolved from the data of the earlier world and run in a
    second stage. Interrupting (Ctrl-C, kill) loses no committed run.
    """
    plan.validate()
    stage1: list[RunRequest] = []
    for world in plan.worlds:
        stage1.extend(plan.requests(world))
    bar = progress if isinstance(progress, Progress) else Progress(0, enabled=bool(progress))
    bar.add_total(len(stage1))
    store.record_plan(plan.name, plan.to_dict())

    keys: dict[RunRequest, str] = {}
    summaries: dict[str, Summary] = {}
    done: list[RunRequest] = []
    executed = reused = 0

    def collect(request: RunRequest, key: str, summary: Summary) -> None:
        keys[request] = key
        summaries[key] = summary
        bar.update()

    def execute(requests: list[RunRequest]) -> None:
        nonlocal executed, reused
        ran, shared = execute_requests(
            requests,
            backend,
            store,
            plan=plan.name,
            engine=engine,
            threads=threads,
            on_done=collect,
        )
        executed += ran
        reused += shared
        done.extend(requests)

    systems: dict[str, tuple[str, ...]] = {w.name: w.systems + w.baselines for w in plan.worlds}
    try:
        execute(stage1)
        pending: list[RunRequest] = []
        for world in plan.worlds:
            if world.best_of is None:
                continue
            if any(r.world == world.best_of for r in pending):  # a chain of best_of worlds
                execute(pending)
                pending = []
            rows = [_row(r, keys[r], summaries[keys[r]]) for r in done if r.world == world.best_of]
            best = _resolve_best(world.best_of, rows)
            if best is not None and best not in world.systems:
                systems[world.name] = (*world.systems, best, *world.baselines)
                extra = plan.requests(world, [best])
                bar.add_total(len(extra))
                pending.extend(extra)
        if pending:
            execute(pending)
    finally:
        bar.close()

    world_index = {w.name: i for i, w in enumerate(plan.worlds)}

    def order(r: RunRequest) -> tuple[int, int, int, int]:
        w = plan.world(r.world)
        return (
            world_index[r.world],
            systems[r.world].index(r.system),
            w.paratopes.index(r.paratope),
            r.replicate,
        )

    done.sort(key=order)
    frame = pd.DataFrame([_row(r, keys[r], summaries[keys[r]]) for r in done])
    return PlanResult(plan=plan, frame=frame, systems=systems, executed=executed, reused=reused)


def run_requests(
    requests: Sequence[RunRequest],
    backend: Backend,
    store: ResultStore,
    *,
    plan: str,
    engine: Engine | None = None,
    threads: int | None = None,
    progress: Progress | bool = False,
) -> tuple[pd.DataFrame, int, int]:
    """:func:`execute_requests` for requests that need not come from one plan (each with its
    own parameters: the points of a screen or a fit, batched into one native batch), as
    ``(frame, executed, reused)``: the frame has one row per request, in their order, with
    :func:`run_plan`'s columns. ``plan`` names the membership recorded in the store."""
    store.record_plan(plan, {"name": plan, "requests": "ad hoc"})
    bar = progress if isinstance(progress, Progress) else Progress(0, enabled=bool(progress))
    bar.add_total(len(requests))
    got: dict[RunRequest, tuple[str, Summary]] = {}

    def collect(request: RunRequest, key: str, summary: Summary) -> None:
        got[request] = (key, summary)
        bar.update()

    try:
        executed, reused = execute_requests(
            requests, backend, store, plan=plan, engine=engine, threads=threads, on_done=collect
        )
    finally:
        if not isinstance(progress, Progress):
            bar.close()
    frame = pd.DataFrame([_row(r, *got[r]) for r in requests])
    return frame, executed, reused


def _row(request: RunRequest, key: str, summary: Summary) -> dict[str, Any]:
    return {
        "world": request.world,
        "maze": request.maze,
        "system": request.system,
        "baseline": request.baseline,
        "paratope": request.paratope,
        "replicate": request.replicate,
        "seed": request.seed,
        "key": key,
        **{k: summary[k] for k in SUMMARY_FIELDS if k in summary},
        **{k: summary[k] for k in sorted(summary) if k not in SUMMARY_FIELDS},
    }
