"""Parameter sweeps: one system on one maze over a grid of parameter values.

A :class:`SweepSpec` names the system, the maze, the swept parameters (any numeric
:class:`~idiorust.experiments.Params` field: ``b``, ``k1``, ``k2``, ``eta``, R7-R9's
``mu_stall`` / ``mu_free``, ``t_max``, ...) with their values, the runs per cell and the
paratopes they are split over. :func:`sweep` runs every cell through an engine (local or Dask)
into a results store and writes:

* ``runs.csv``: one row per run (the cell's parameter values, paratope, replicate, seed, every
  summary field, F);
* ``cells.csv``: one row per cell (completion, mean and s.d. of T, sigma and F, the mu rate,
  i.e. for I_D the idiotypic difference rate, overall, in stall and free);
* heat maps of mean F and of the mu rate over the first two axes, with the earlier study's
  optimal region outlined when the axes are (b, k1) (one-axis sweeps get line plots);
* ``report.md``: the grid, the best cells and, for (b, k1) grids, whether the earlier study's
  optimal region and its ~20 % idiotypic difference rate hold here;
* ``results.sqlite``: the store (rerunning the same sweep resumes and executes nothing twice).

Value lists are ``a,b,c`` or an inclusive ``start:stop:step`` (:func:`parse_values`; decimal
arithmetic, so ``0.5:0.7:0.025`` gives exactly nine values ending at 0.7).

The spec, its value lists and the command line's helpers are :mod:`idiorust.plan.sweep`, the
runner :mod:`idiorust.runs.sweep_runner`, the outputs :mod:`idiorust.report.sweep`; this module
runs and writes in one call (:func:`sweep`) and re-exports the rest.

Seeds: replicate ``k`` of paratope ``p`` uses ``crn_seed(world, p, k)`` in **every** cell
(common random numbers across cells), with ``world`` the upper-cased maze name (``M1``), the
same seeds as the reproduction's M1 runs. F uses one phi for the whole sweep (mean T / mean
sigma over all its runs), so F is comparable across cells.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from idiorust._utils.files import output_dir
from idiorust._utils.progress import Progress
from idiorust.engines import get_engine
from idiorust.engines.backend import Backend, NativeBackend
from idiorust.engines.local import Engine
from idiorust.plan.sweep import (
    CLI_AXES,
    MAX_CELLS,
    MAX_VALUES,
    SweepError,
    SweepSpec,
    cell_label,
    parse_param,
    parse_paratopes,
    parse_values,
    spec_from_options,
)
from idiorust.report.sweep import (
    SweepResult,
    add_sweep_fitness,
    cell_table,
    region_findings,
    render_sweep_report,
    summary_lines,
    write_sweep_outputs,
)
from idiorust.runs.store import ResultStore
from idiorust.runs.sweep_runner import run_sweep

__all__ = [
    "CLI_AXES",
    "MAX_CELLS",
    "MAX_VALUES",
    "SweepError",
    "SweepResult",
    "SweepSpec",
    "add_sweep_fitness",
    "cell_label",
    "cell_table",
    "parse_param",
    "parse_paratopes",
    "parse_values",
    "region_findings",
    "render_sweep_report",
    "run_sweep",
    "spec_from_options",
    "summary_lines",
    "sweep",
    "write_sweep_outputs",
]


def sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    backend: Backend | None = None,
    engine: Engine | str | None = None,
    scheduler: str | None = None,
    threads: int | None = None,
    progress: Progress | bool = True,
    make_plots: bool = True,
    meta: Mapping[str, str] | None = None,
) -> SweepResult:
    """Run ``spec`` into ``out/results.sqlite`` (resuming) and write ``runs.csv``,
    ``cells.csv``, the heat maps and ``report.md`` into ``out``.

    ``engine``: an :class:`~idiorust.engines.Engine`, or ``"local"`` (default) / ``"dask"``
    (with ``scheduler``: a Dask scheduler address; none: a LocalCluster, closed at the end).
    """
    target = output_dir(out)
    runner = backend if backend is not None else NativeBackend()
    owned = None
    if engine is None or isinstance(engine, str):
        owned = get_engine(engine or "local", scheduler)
        chosen: Engine = owned
    else:
        chosen = engine
    try:
        with ResultStore(target / "results.sqlite") as store:
            frame, executed, reused = run_sweep(
                spec, runner, store, engine=chosen, threads=threads, progress=progress
            )
    finally:
        if owned is not None:
            owned.close()
    info = {"Backend": runner.label, "Engine": chosen.describe(), **(meta or {})}
    return write_sweep_outputs(
        spec, frame, target, executed=executed, reused=reused, make_plots=make_plots, meta=info
    )
