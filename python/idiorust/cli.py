"""The ``idiorust`` command line (``python -m idiorust`` does the same).

Commands::

    idiorust reproduce [--out DIR] [--threads N] [--runs K] [--no-plots] [--quiet]
    idiorust experiment PLAN.toml [--out DIR] [--threads N] [--runs K] [--no-plots] [--quiet]
    idiorust run --system ID --maze m1 --paratope D1 --seed 3 [--plot FILE] [--log FILE]
    idiorust sweep --system ID --maze m1 --b 1,2,5 --k1 0.5:0.7:0.025 [--param NAME=VALUES]
                   [--runs 12] [--engine dask [--scheduler ADDR]] --out DIR
    idiorust mazes list | show NAME | validate FILE... [--no-course-check]
                   | render NAME [--out FILE]

Exit codes: 0 success; 1 failure (a simulation error, an invalid maze in ``mazes validate``,
an I/O error); 2 bad usage or input (unknown system or maze, bad parameter), with one line on
stderr; 130 interrupted (finished runs are in the store: run again to resume). Set
``IDIORUST_DEBUG=1`` to get tracebacks instead of one-line errors.

Every command takes the hidden option ``--backend fake`` (default ``native``): synthetic runs
for the test suite, see :mod:`idiorust.backend`. Its results are not simulations.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, NoReturn

from idiorust.engines import ENGINES
from idiorust.errors import IdiorustError
from idiorust.experiments import PARATOPES, SYSTEMS, Params, PlanError

if TYPE_CHECKING:
    import numpy as np

    from idiorust.backend import Backend
    from idiorust.engines import Engine
    from idiorust.experiments import Plan

__all__ = ["build_parser", "main"]

PROG = "idiorust"
LOG_FORMATS = (".csv", ".npz", ".parquet")


class UsageError(Exception):
    """A usage error found after parsing (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("idiorust")
    except Exception:  # not installed
        return "unknown"


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer seed, got {text!r}") from None
    if not 0 <= value < 2**63:
        raise argparse.ArgumentTypeError(f"the seed must be in [0, 2**63), got {value}")
    return value


def _common() -> _Parser:
    common = _Parser(add_help=False)
    common.add_argument(
        "--backend", choices=("native", "fake"), default="native", help=argparse.SUPPRESS
    )
    return common


def _experiment_options(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument(
        "--out", type=Path, default=Path(default_out), help=f"output directory ({default_out})"
    )
    p.add_argument("--threads", type=_positive_int, default=None, help="worker threads (all cores)")
    p.add_argument(
        "--runs",
        type=_positive_int,
        default=None,
        help="runs per system in every world, split over its paratopes as evenly as possible, "
        "the first paratope taking the remainder (the paper: 12, 6 + 6)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the plots")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _engine_options(p)


def _engine_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("execution engine")
    g.add_argument(
        "--engine",
        choices=ENGINES,
        default="local",
        help="local: this machine's cores (default); dask: Dask distributed (needs "
        "idiorust[dask]), a LocalCluster unless --scheduler is given",
    )
    g.add_argument(
        "--scheduler",
        metavar="ADDR",
        default=None,
        help="Dask scheduler address, e.g. tcp://head:8786 (SSH, SLURM, Kubernetes clusters)",
    )
    g.add_argument(
        "--workers",
        type=_positive_int,
        default=None,
        help="worker processes of the local Dask cluster (default: one per core)",
    )
    g.add_argument(
        "--batch-size",
        type=_positive_int,
        default=None,
        help="runs per Dask task (default: guided, shrinking batches)",
    )


def _make_engine(args: argparse.Namespace) -> Engine:
    from idiorust.engines import get_engine

    options: dict[str, Any] = {}
    if args.engine == "dask":
        options = {"n_workers": args.workers, "batch_size": args.batch_size}
    elif args.workers is not None or args.batch_size is not None:
        raise UsageError("--workers and --batch-size apply to --engine dask only")
    return get_engine(args.engine, args.scheduler, **options)


def _param_options(p: argparse.ArgumentParser) -> None:
    from dataclasses import fields

    defaults = Params()
    g = p.add_argument_group("parameters (the native RunSpec's keyword arguments)")
    for f in fields(Params):
        value = getattr(defaults, f.name)
        g.add_argument(
            f"--{f.name.replace('_', '-')}",
            dest=f"param_{f.name}",
            type=float,
            default=None,
            metavar="X",
            help="default: native" if value is None else f"default {value:g}",
        )


def build_parser() -> argparse.ArgumentParser:
    common = _common()
    parser = _Parser(
        prog=PROG,
        description="Idiotypic network robot controllers vs probabilistic systems: "
        "a reproduction of Whitbrook, Aickelin and Garibaldi.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "reproduce",
        parents=[common],
        help="run the paper's protocol and write Tables 5 and 6 and the report",
        description="Run the paper's protocol (M1: I_D, R1-R9 and the RL baseline; M2: I_D, "
        "R8 and M1's best probabilistic system), storing every finished run, then write "
        "DIR/report.md, the CSVs, the plots and DIR/results.sqlite. Rerunning resumes.",
    )
    _experiment_options(p, "out")

    p = sub.add_parser(
        "experiment",
        parents=[common],
        help="run a user-defined plan (TOML or JSON) and write its report",
        description="Run a plan file (see idiorust.experiments.plan_from_dict for the format).",
    )
    p.add_argument("plan", type=Path, help="plan file (.toml or .json)")
    _experiment_options(p, "out-experiment")

    p = sub.add_parser(
        "run",
        parents=[common],
        help="one run; prints its summary as JSON",
        description="Run one controller on one maze and print the run's summary as JSON.",
    )
    p.add_argument("--system", required=True, choices=SYSTEMS, help="controller")
    p.add_argument("--maze", required=True, help="builtin maze name or maze file")
    p.add_argument(
        "--paratope", default="D1", help=f"{', '.join(PARATOPES)} or a paratope file (D1)"
    )
    p.add_argument("--seed", type=_seed, default=0, help="run seed (0)")
    p.add_argument("--plot", type=Path, help="write the maze with the trajectory (.png, .svg)")
    p.add_argument(
        "--log", type=Path, help=f"write the per-iteration log ({', '.join(LOG_FORMATS)})"
    )
    _param_options(p)

    _sweep_parser(sub, common)

    p = sub.add_parser(
        "mazes",
        help="list, show, validate and render mazes",
        description="Builtin mazes and maze files.",
    )
    msub = p.add_subparsers(dest="maze_command", required=True, metavar="ACTION")
    msub.add_parser(
        "list", parents=[common], help="builtin maze names", description="List the builtins."
    )
    q = msub.add_parser(
        "show",
        parents=[common],
        help="print a maze's geometry as JSON",
        description="Print a maze's geometry as JSON.",
    )
    q.add_argument("maze", help="builtin maze name or maze file")
    q = msub.add_parser(
        "validate",
        parents=[common],
        help="check maze files",
        description=(
            "Load each maze and report it valid or not (exit code 1 if one is not): the file, "
            "its geometry, and that the course can be completed (a path for the robot through "
            "every door in order). A maze without doors is an open world: valid, a run lasts "
            "until t_max."
        ),
    )
    q.add_argument("mazes", nargs="+", help="maze files or builtin names")
    q.add_argument(
        "--no-course-check",
        action="store_true",
        help="skip the search for a path through the doors (the file and geometry are checked)",
    )
    q = msub.add_parser(
        "render",
        parents=[common],
        help="draw a maze (PNG / SVG)",
        description="Draw a maze. A path without a suffix gets both .png and .svg.",
    )
    q.add_argument("maze", help="builtin maze name or maze file")
    q.add_argument("--out", type=Path, default=None, help="output file (maze-NAME.png/.svg)")
    return parser


def _sweep_parser(sub: Any, common: argparse.ArgumentParser) -> None:
    from idiorust.sweep import CLI_AXES

    p = sub.add_parser(
        "sweep",
        parents=[common],
        help="sweep parameters of one system over a grid (heat maps, report)",
        description="Run one system on one maze over the Cartesian product of parameter "
        "values; write DIR/runs.csv (one row per run), DIR/cells.csv (one row per cell), heat "
        "maps of mean F and of the mu rate (the idiotypic difference rate for ID), "
        "DIR/report.md and DIR/results.sqlite. A value list is a,b,c or an inclusive "
        "start:stop:step. Rerunning resumes.",
    )
    p.add_argument("--system", required=True, choices=SYSTEMS, help="controller")
    p.add_argument("--maze", default="m1", help="builtin maze name or maze file (m1)")
    g = p.add_argument_group("swept parameters (VALUES: a,b,c or start:stop:step)")
    for name in CLI_AXES:
        g.add_argument(
            f"--{name.replace('_', '-')}",
            dest=f"axis_{name}",
            metavar="VALUES",
            default=None,
            help=f"values of {name}" + (" (percent)" if name.startswith("mu_") else ""),
        )
    g.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUES",
        help="sweep any numeric parameter (repeatable), e.g. --param t_max=600,1200",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=X",
        help="fix a parameter for every cell (repeatable), e.g. --set t_max=600",
    )
    p.add_argument("--runs", type=_positive_int, default=12, help="runs per cell (12)")
    p.add_argument("--paratopes", default="D1,D2", help="paratopes the runs are split over (D1,D2)")
    p.add_argument("--seed-salt", type=int, default=0, help="seed salt (0)")
    p.add_argument("--name", default=None, help="sweep name in the store")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--threads", type=_positive_int, default=None, help="local worker threads")
    p.add_argument("--no-plots", action="store_true", help="skip the plots")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _engine_options(p)


def _cmd_sweep(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    from idiorust.experiments import Progress
    from idiorust.sweep import (
        CLI_AXES,
        SweepError,
        parse_paratopes,
        spec_from_options,
        summary_lines,
        sweep,
    )

    axes = [(n, getattr(args, f"axis_{n}")) for n in CLI_AXES if getattr(args, f"axis_{n}")]
    for text in args.param:
        name, sep, values = text.partition("=")
        if not sep:
            raise SweepError(f"--param: expected NAME=VALUES, got {text!r}")
        axes.append((name.strip().replace("-", "_"), values))
    fixed: dict[str, float] = {}
    for text in args.set:
        name, _, value = text.partition("=")
        name = name.strip().replace("-", "_")
        try:
            fixed[name] = float(value)
        except ValueError:
            raise SweepError(f"--set: expected NAME=NUMBER, got {text!r}") from None
    spec = spec_from_options(
        system=args.system,
        maze=args.maze,
        axes=axes,
        runs=args.runs,
        paratopes=parse_paratopes(args.paratopes),
        fixed=fixed,
        seed_salt=args.seed_salt,
        name=args.name,
    )
    backend.load_maze(spec.maze)
    engine = _make_engine(args)  # dask missing: a clear error before anything runs
    with contextlib.closing(engine):
        result = sweep(
            spec,
            args.out,
            backend=backend,
            engine=engine,
            threads=args.threads,
            progress=Progress(0, stream=err, enabled=not args.quiet, unit="cells"),
            make_plots=not args.no_plots,
        )
    for line in summary_lines(result):
        print(line)
    return 0


# -- commands --------------------------------------------------------------------------------


def _experiment(args: argparse.Namespace, plan: Plan, backend: Backend, err: IO[str]) -> int:
    from idiorust.experiments import Progress, run_plan
    from idiorust.report import write_outputs
    from idiorust.store import ResultStore

    if args.runs is not None:
        plan = plan.with_runs(args.runs)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    engine = _make_engine(args)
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
    outputs = write_outputs(
        result,
        out,
        backend=backend,
        make_plots=not args.no_plots,
        meta=meta,
        threads=args.threads,
    )
    print(f"report: {outputs.files['report.md']}")
    print(f"runs: {len(result.frame)} ({result.executed} executed, {result.reused} reused)")
    for f in outputs.analysis.findings:
        print(f"finding {f.number} ({f.world}): {f.verdict}")
    return 0


def _cmd_reproduce(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    from idiorust.experiments import paper_protocol

    return _experiment(args, paper_protocol(), backend, err)


def _cmd_experiment(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    from idiorust.experiments import load_plan

    return _experiment(args, load_plan(args.plan), backend, err)


def _json_value(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_log(log: dict[str, np.ndarray], path: Path) -> None:
    """Write a per-iteration log as CSV / Parquet (2-D arrays become columns ``name_j``) or
    as a compressed ``.npz`` of the arrays."""
    import numpy as np

    if path.suffix == ".npz":
        arrays: dict[str, Any] = {k: np.asarray(v) for k, v in log.items()}
        np.savez_compressed(path, **arrays)
        return
    import pandas as pd

    columns: dict[str, np.ndarray] = {}
    for name, values in log.items():
        arr = np.asarray(values)
        if arr.ndim == 1:
            columns[name] = arr
        elif arr.ndim == 2:
            for j in range(arr.shape[1]):
                columns[f"{name}_{j}"] = arr[:, j]
    frame = pd.DataFrame(columns)
    if path.suffix == ".csv":
        frame.to_csv(path, index=False)
    else:
        frame.to_parquet(path, index=False, engine="pyarrow")


def _cmd_run(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    from idiorust.experiments import RunRequest

    for option in ("plot", "log"):
        target: Path | None = getattr(args, option)
        if target is not None and option == "log" and target.suffix not in LOG_FORMATS:
            raise UsageError(f"--log: unsupported format {target.suffix!r} (use {LOG_FORMATS})")
        if (
            target is not None
            and option == "plot"
            and target.suffix not in ("", ".png", ".svg", ".pdf")
        ):
            raise UsageError(f"--plot: unsupported format {target.suffix!r} (.png, .svg, .pdf)")
    overrides = {
        k.removeprefix("param_"): v
        for k, v in vars(args).items()
        if k.startswith("param_") and v is not None
    }
    params = Params().with_overrides(overrides, "run")
    if args.paratope not in PARATOPES and not Path(args.paratope).is_file():
        raise PlanError(f"unknown paratope {args.paratope!r} (known: {', '.join(PARATOPES)})")
    request = RunRequest(
        world="cli",
        maze=args.maze,
        system=args.system,
        paratope=args.paratope,
        replicate=0,
        seed=args.seed,
        params=params,
    )
    if args.plot is not None or args.log is not None:
        summary, log = backend.run_logged(request)
        if args.log is not None:
            write_log(log, args.log)
        if args.plot is not None:
            from idiorust.plots import plot_maze

            geometry = backend.load_maze(args.maze).geometry
            label = f"{args.system} {args.paratope} seed {args.seed}"
            plot_maze(geometry, args.plot, [(label, log["x"], log["y"])], title=label)
    else:
        ((_, summary),) = list(backend.run_batch([request], threads=1))
    print(json.dumps({k: _json_value(v) for k, v in summary.items()}, indent=2))
    return 0


def _cmd_mazes(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    action = args.maze_command
    if action == "list":
        for name in backend.maze_names():
            print(name)
        return 0
    if action == "show":
        info = backend.load_maze(args.maze)
        print(json.dumps({"name": info.name, **info.geometry}, indent=2))
        return 0
    if action == "validate":
        from idiorust import _core

        failed = 0
        for maze in args.mazes:
            try:
                loaded = _core.Maze.load(maze)
                course = (
                    "course not checked"
                    if args.no_course_check
                    else loaded.check_course()["summary"]
                )
            except ValueError as exc:
                failed += 1
                print(f"{maze}: invalid: {_one_line(exc)}")
            else:
                print(f"{maze}: ok ({loaded.name}): {course}")
        return 1 if failed else 0
    if action == "render":
        from idiorust.plots import plot_maze

        info = backend.load_maze(args.maze)
        out = args.out if args.out is not None else Path(f"maze-{info.name}")
        for path in plot_maze(info.geometry, out, title=info.name):
            print(path)
        return 0
    raise UsageError(f"unknown mazes action {action!r}")


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``idiorust`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    err = sys.stderr
    debug = os.environ.get("IDIORUST_DEBUG", "") not in ("", "0")
    commands = {
        "reproduce": _cmd_reproduce,
        "experiment": _cmd_experiment,
        "run": _cmd_run,
        "sweep": _cmd_sweep,
        "mazes": _cmd_mazes,
    }
    prog = f"{PROG} {args.command}"
    try:
        from idiorust.backend import get_backend

        backend = get_backend(args.backend)
        return commands[args.command](args, backend, err)
    except KeyboardInterrupt:
        err.write(f"{prog}: interrupted; finished runs are stored, run again to resume\n")
        return 130
    except (UsageError, ValueError) as exc:  # bad input: unknown names, bad values, bad mazes
        if debug:
            raise
        err.write(f"{prog}: error: {_one_line(exc)}\n")
        return 2
    except ImportError as exc:
        if debug:
            raise
        err.write(
            f"{prog}: error: {_one_line(exc)} (is the native module idiorust._core built? "
            "try `pip install -e .`)\n"
        )
        return 1
    except (OSError, IdiorustError) as exc:
        if debug:
            raise
        err.write(f"{prog}: error: {_one_line(exc)}\n")
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
