"""The sweep runner: every run of a :class:`~idiorust.plan.sweep.SweepSpec` through the runner
into a results store (resuming), as a tidy frame of one row per run."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from idiorust._utils.progress import Progress
from idiorust.engines.backend import Backend
from idiorust.engines.local import Engine
from idiorust.plan.plans import RunRequest
from idiorust.plan.sweep import SweepSpec
from idiorust.runs.runner import execute_requests
from idiorust.runs.store import ResultStore
from idiorust.summary import SUMMARY_FIELDS, Summary

__all__ = ["run_sweep"]


def run_sweep(
    spec: SweepSpec,
    backend: Backend,
    store: ResultStore,
    *,
    engine: Engine | None = None,
    threads: int | None = None,
    progress: Progress | bool = True,
) -> tuple[pd.DataFrame, int, int]:
    """Run ``spec`` into ``store`` (resuming) and return the tidy per-run frame,
    ``executed`` and ``reused``. The progress bar counts finished cells. Results are kept as
    one row of floats per run, so the client's memory grows only by a few hundred bytes per
    run."""
    requests = spec.requests()
    backend.load_maze(spec.maze)  # a bad maze fails before anything else
    index = {r: i for i, r in enumerate(requests)}
    values = np.full((len(requests), len(SUMMARY_FIELDS)), np.nan)
    columns = list(SUMMARY_FIELDS)
    per_cell = spec.runs  # the paratopes split a cell's runs between them
    remaining: dict[str, int] = {}
    for r in requests:
        remaining[r.world] = remaining.get(r.world, 0) + 1
    bar = (
        progress
        if isinstance(progress, Progress)
        else Progress(0, enabled=bool(progress), unit="cells")
    )
    bar.add_total(len(remaining))
    store.record_plan(str(spec.name), spec.to_dict())

    def done(request: RunRequest, key: str, summary: Summary) -> None:
        row = values[index[request]]
        for j, name in enumerate(columns):
            v = summary.get(name)
            row[j] = float("nan") if v is None else float(v)
        remaining[request.world] -= 1
        if remaining[request.world] == 0:
            bar.update()

    try:
        executed, reused = execute_requests(
            requests,
            backend,
            store,
            plan=str(spec.name),
            engine=engine,
            threads=threads,
            on_done=done,
        )
    finally:
        bar.close()
    frame = _runs_frame(spec, requests, values, columns, per_cell)
    return frame, executed, reused


def _runs_frame(
    spec: SweepSpec,
    requests: Sequence[RunRequest],
    values: np.ndarray,
    columns: Sequence[str],
    per_cell: int,
) -> pd.DataFrame:
    head: dict[str, Any] = {"cell": [i // per_cell for i in range(len(requests))]}
    for name in spec.axis_names:
        head[name] = [getattr(r.params, name) for r in requests]
    head["system"] = spec.system
    head["maze"] = spec.maze
    head["paratope"] = [r.paratope for r in requests]
    head["replicate"] = [r.replicate for r in requests]
    head["seed"] = [r.seed for r in requests]
    frame = pd.DataFrame(head)
    for j, name in enumerate(columns):
        col = pd.Series(values[:, j])
        kind = SUMMARY_FIELDS.get(name)
        if kind is bool:
            col = col.astype(bool)
        elif kind is int and col.notna().all():
            col = col.astype("int64")
        frame[name] = col
    return frame
