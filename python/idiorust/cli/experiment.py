"""``idiorust experiment``: a plan file run into a store and a report; the machinery
``idiorust reproduce`` shares (the options, running a plan, the report's plots).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import IO, Any

from idiorust._utils.files import output_dir
from idiorust._utils.progress import Progress
from idiorust.cli.common import (
    allow_current_directory,
    engine_options,
    exact_option,
    log_arrays,
    make_engine,
    positive_int,
    variant_option,
    variant_overrides,
)
from idiorust.engines.backend import Backend
from idiorust.errors import MazeError
from idiorust.plan.plans import Plan, PlanError, load_plan
from idiorust.report.reproduction import LoggedRun, plot_requests, write_outputs
from idiorust.runs.runner import PlanResult, run_plan
from idiorust.runs.store import ResultStore

__all__ = ["add_parser", "command", "experiment_options", "run_experiment"]


def experiment_options(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument(
        "--out", type=Path, default=Path(default_out), help=f"output directory ({default_out})"
    )
    p.add_argument("--threads", type=positive_int, default=None, help="worker threads (all cores)")
    p.add_argument(
        "--runs",
        type=positive_int,
        default=None,
        help="runs per system in every world, split over its paratopes as evenly as possible, "
        "the first paratope taking the remainder (the paper: 12, 6 + 6)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the plots")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    exact_option(p)
    variant_option(p)
    engine_options(p)


def add_parser(sub: Any) -> None:
    """``idiorust experiment PLAN``."""
    p = sub.add_parser(
        "experiment",
        help="run a user-defined plan (TOML or JSON) and write its report",
        description="Run a plan file (see idiorust.experiments.plan_from_dict for the format).",
    )
    p.add_argument("plan", type=Path, help="plan file (.toml or .json)")
    p.add_argument(
        "--allow-python",
        action="store_true",
        help="let the plan name controllers written in Python (code that runs here, imported "
        "from the installed packages, PYTHONPATH or the current directory); refused without it",
    )
    experiment_options(p, "out-experiment")


#: The robustness table a report cites for a plan's runs in a directory, and its source.
Robustness = Callable[[Plan, Path], tuple[Any, str | None]]


def _no_robustness(plan: Plan, out: Path) -> tuple[Any, str | None]:
    return None, None


def run_experiment(
    args: argparse.Namespace,
    plan: Plan,
    backend: Backend,
    err: IO[str],
    robustness: Robustness = _no_robustness,
) -> int:
    """Run ``plan`` (with the options' runs, variants and exactness) into ``--out`` and write
    its report, citing the table ``robustness`` finds."""
    if args.runs is not None:
        plan = plan.with_runs(args.runs)
    overrides = variant_overrides(args.variant, args.preset)
    if args.exact:
        overrides["exact"] = True
    if overrides:
        plan = dataclasses.replace(plan, params=plan.params.with_overrides(overrides))
    # Every world's maze loads (and so validates) before the store is opened or anything runs.
    for world in plan.worlds:
        try:
            backend.load_maze(world.maze)
        except MazeError as exc:
            raise PlanError(f"plan {plan.name!r}, world {world.name!r}: {exc}") from exc
    out = output_dir(args.out)
    engine = make_engine(args)
    with contextlib.closing(engine), ResultStore(out / "results.sqlite") as store:
        result = run_plan(
            plan,
            backend,
            store,
            threads=args.threads,
            progress=Progress(0, stream=err, enabled=not args.quiet),
            engine=engine,
        )
    meta = {"Backend": backend.label, "Engine": engine.describe()}
    table, source = robustness(plan, out)
    logged, geometries = _plot_inputs(result, backend, args) if not args.no_plots else ([], {})
    outputs = write_outputs(
        result,
        out,
        logged=logged,
        geometries=geometries,
        make_plots=not args.no_plots,
        meta=meta,
        robustness=table,
        robustness_source=source,
    )
    print(f"report: {outputs.files['report.md']}")
    print(f"runs: {len(result.frame)} ({result.executed} executed, {result.reused} reused)")
    for f in outputs.analysis.findings:
        print(f"finding {f.number} ({f.world}): {f.verdict}")
    return 0


def _plot_inputs(
    result: PlanResult, backend: Backend, args: argparse.Namespace
) -> tuple[list[LoggedRun], dict[str, Mapping[str, Any]]]:
    """The logged runs and maze geometries the report's plots draw (the report runs
    nothing itself)."""
    requests = plot_requests(result)
    runs = backend.run_logged_many(requests, args.threads) if requests else []
    logged = [LoggedRun(r, s, log_arrays(log)) for r, (s, log) in zip(requests, runs, strict=True)]
    geometries: dict[str, Mapping[str, Any]] = {
        w.maze: backend.load_maze(w.maze).geometry for w in result.plan.worlds
    }
    return logged, geometries


def command(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    if args.allow_python:
        allow_current_directory()
    return run_experiment(args, load_plan(args.plan, trust=args.allow_python), backend, err)
