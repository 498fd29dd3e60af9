"""The ``idiorust`` command line (``python -m idiorust`` does the same).

Commands::
    idiorust reproduce [--out DIR] [--threads N] [--runs K] [--no-plots] [--quiet]
    idiorust experiment PLAN.toml [--out DIR] [--threads N] [--runs K] [--no-plots] [--quiet]
    idiorust run --system ID --maze m1 --paratope D1 --seed 3 [--plot FILE] [--log FILE]
                 [--variant NAME=VALUE ...]   (also on reproduce, experiment and sweep)
    idiorust sweep --system ID --maze m1 --b 1,2,5 --k1 0.5:0.7:0.025 [--param NAME=VALUES]
                   [--runs 12] [--engine dask [--scheduler ADDR]] --out DIR
    idiorust study robustness [--out DIR] [--blocks 20] [--size 12] [--systems all|paper]
    idiorust study mechanisms [--out DIR] [--runs 48] [--maze m1] [--world M1]
    idiorust study mazes [--out DIR] [--layouts chain,ring,grid] [--count 3] [--maze FILE ...]
    idiorust study mu [--out DIR] [--systems R7,R8,R9] [--mu-stall 0:100:5] [--free fixed|tied]
    idiorust study rm [--out DIR] [--mu-stall 0:100:10] [--weights ...] [--weight-values 0,1,...]
    idiorust study sensitivity [--out DIR] [--runs 48] [--settings all|NAME,...] [--no-family]
                                           (every study: --set NAME=X, --variant NAME=VALUE)
    idiorust replay LOG --out FILE.gif|.mp4|.html [--maze NAME] [--key KEY] [--speed 20]
    idiorust variants                      (the model's variants and ablations)
    idiorust mazes list | show NAME | validate FILE... [--no-course-check] [--allow-outside]
                   | render NAME [--out FILE]
                   | import FILE.world|FILE.png [--scale M_PER_PX --origin X Y] [--out FILE]
                     [--allow-outside]
                   | generate --layout ring --rooms 6 --seed 3 [--obstacles N | --free-fraction F]

Exit codes: 0 success; 1 input refused or a failure once the command line has parsed (an
unknown maze or paratope, a parameter out of range, a bad maze, plan, paratope or store file, a
simulation error, an I/O error); 2 the command line itself is malformed (argparse's checks: an
unknown command, option or system name, a value not of its option's form such as a seed outside
[0, 2**63); and options that do not go together); both with one line on stderr; 130
interrupted (finished runs are in the store: run again to resume); 141 the standard output
closed early (``| head``), silently. Set ``IDIORUST_DEBUG=1`` to get tracebacks instead of
one-line errors.

:func:`main` takes the backend as a parameter (default: the native simulator), so programs and
tests can run the command line on another implementation of
:class:`~idiorust.engines.backend.Backend`; the command line itself has no hidden options.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, Final, NoReturn

from idiorust import _core
from idiorust._utils.files import output_dir, safe_name
from idiorust._utils.progress import Progress
from idiorust.controllers import is_controller_name, resolve
from idiorust.engines import get_engine
from idiorust.engines.backend import Backend, NativeBackend
from idiorust.engines.local import ENGINES, Engine
from idiorust.errors import ConfigError, IdiorustError, MazeError
from idiorust.plan.plans import (
    VARIANT_CHOICES,
    Params,
    Plan,
    PlanError,
    RunRequest,
    load_plan,
    paper_protocol,
)
from idiorust.report.reproduction import LoggedRun, plot_requests, read_robustness, write_outputs
from idiorust.runs.runner import PlanResult, run_plan
from idiorust.runs.store import ResultStore
from idiorust.study import mu as study_mu
from idiorust.study import sections as study
from idiorust.study import sensitivity as study_sensitivity
from idiorust.sweep import (
    CLI_AXES,
    SweepError,
    parse_paratopes,
    spec_from_options,
    summary_lines,
    sweep,
)
from idiorust.systems import PARATOPES, SYSTEMS
from idiorust.viz import replay
from idiorust.viz.plots import plot_maze

if TYPE_CHECKING:
    import numpy as np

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
    """An integer seed, in the range the native module accepts (its rule, not a copy)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer seed, got {text!r}") from None
    try:
        _core.check_params(seed=value)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return value


def _system(text: str) -> str:
    """A system name as the API accepts it (any case, the alias I_D), canonical; or a
    controller written in Python, ``module:Class(key=value, ...)``, imported from the
    installed packages, PYTHONPATH or the current directory (as ``python -m`` would)."""
    if is_controller_name(text):
        if os.getcwd() not in sys.path and "" not in sys.path:
            sys.path.append(os.getcwd())
        try:
            return resolve(text).name
        except ConfigError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    try:
        return _core.system_name(text)
    except ConfigError:
        raise argparse.ArgumentTypeError(
            f"unknown system {text!r} (known: {', '.join(SYSTEMS)}, in any case)"
        ) from None


def _exact_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--exact",
        action="store_true",
        help="switch every source of noise off (sensor noise, start-pose jitter): the "
        "native SimParams::exact()",
    )


def _variant_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--variant",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="select a model variant (repeatable), e.g. --variant ties=random; "
        "`idiorust variants` lists them",
    )


def _variants(texts: Sequence[str]) -> dict[str, object]:
    """``--variant NAME=VALUE`` options as Params overrides (the values are checked by the
    native rules when the Params is made)."""
    out: dict[str, object] = {}
    for text in texts:
        name, sep, value = text.partition("=")
        name = name.strip().replace("-", "_")
        if not sep or not name or not value.strip():
            raise UsageError(f"--variant: expected NAME=VALUE, got {text!r}")
        if name not in VARIANT_CHOICES:
            raise UsageError(
                f"--variant: unknown variant {name!r} (categorical variants: "
                f"{', '.join(VARIANT_CHOICES)}; numbers such as epsilon are --NAME X on run "
                "and --param / --set on sweep)"
            )
        if name in out:
            raise UsageError(f"--variant: {name} given twice")
        out[name] = value.strip()
    return out


def _set_option(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=X",
        help=f"fix a parameter for {what} (repeatable), e.g. --set t_max=600 or --set ties=random",
    )


def _fixed_params(
    set_texts: Sequence[str], variant_texts: Sequence[str], error: type[Exception] = UsageError
) -> dict[str, float | str]:
    """``--set NAME=X`` (a number, or a categorical variant's value) and ``--variant
    NAME=VALUE`` options as parameter overrides; the native rules check them when the
    Params is made."""
    fixed: dict[str, float | str] = {}
    for text in set_texts:
        name, _, value = text.partition("=")
        name = name.strip().replace("-", "_")
        if name in fixed:
            raise UsageError(f"--set: {name} given twice")
        if name in VARIANT_CHOICES:
            fixed[name] = value.strip()
            continue
        try:
            fixed[name] = float(value)
        except ValueError:
            raise error(f"--set: expected NAME=NUMBER, got {text!r}") from None
    for variant, choice in _variants(variant_texts).items():
        if variant in fixed:
            raise UsageError(f"{variant} given by both --set and --variant")
        fixed[variant] = str(choice)
    return fixed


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
    _exact_option(p)
    _variant_option(p)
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
    options: dict[str, Any] = {}
    if args.engine == "dask":
        options = {"n_workers": args.workers, "batch_size": args.batch_size}
    elif args.workers is not None or args.batch_size is not None:
        raise UsageError("--workers and --batch-size apply to --engine dask only")
    return get_engine(args.engine, args.scheduler, **options)


def _param_options(p: argparse.ArgumentParser) -> None:
    defaults = Params()
    g = p.add_argument_group("parameters (the native RunSpec's keyword arguments)")
    for f in dataclasses.fields(Params):
        if f.name == "exact" or f.name in VARIANT_CHOICES:  # the categorical: --variant
            continue
        value = getattr(defaults, f.name)
        g.add_argument(
            f"--{f.name.replace('_', '-')}",
            dest=f"param_{f.name}",
            type=float,
            default=None,
            metavar="X",
            help="default: native" if value is None else f"default {value:g}",
        )
    _exact_option(p)
    _variant_option(p)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description="Idiotypic network robot controllers vs probabilistic systems: "
        "a reproduction of Whitbrook, Aickelin and Garibaldi.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "reproduce",
        help="run the paper's protocol and write Tables 5 and 6 and the report",
        description="Run the paper's protocol (M1: I_D, R1-R9 and the RL baseline; M2: I_D, "
        "R8 and M1's best probabilistic system), storing every finished run, then write "
        "DIR/report.md, the CSVs, the plots and DIR/results.sqlite. Rerunning resumes.",
    )
    _experiment_options(p, "out")
    p.add_argument(
        "--robustness",
        type=Path,
        default=None,
        metavar="FILE",
        help="a robustness table (robustness.csv of `idiorust study robustness`) whose label "
        "the report cites beside each finding (default: DIR/study/robustness/robustness.csv "
        "when it exists and was made with the same parameters and model)",
    )

    p = sub.add_parser(
        "experiment",
        help="run a user-defined plan (TOML or JSON) and write its report",
        description="Run a plan file (see idiorust.experiments.plan_from_dict for the format).",
    )
    p.add_argument("plan", type=Path, help="plan file (.toml or .json)")
    _experiment_options(p, "out-experiment")

    p = sub.add_parser(
        "run",
        help="one run; prints its summary as JSON",
        description="Run one controller on one maze and print the run's summary as JSON.",
    )
    p.add_argument(
        "--system",
        required=True,
        type=_system,
        metavar="SYSTEM",
        help=f"controller: {', '.join(SYSTEMS)} (any case), or a controller written in "
        "Python, module:Class or module:Class(key=value, ...)",
    )
    p.add_argument("--maze", required=True, help="builtin maze name or maze file")
    p.add_argument(
        "--paratope", default="D1", help=f"{', '.join(PARATOPES)} or a paratope file (D1)"
    )
    p.add_argument("--seed", type=_seed, default=0, help="run seed (0)")
    p.add_argument("--plot", type=Path, help="write the maze with the trajectory (.png, .svg)")
    p.add_argument(
        "--replay",
        type=Path,
        help="write a replay of the run from its log (.gif, .mp4 with idiorust[video], .html)",
    )
    p.add_argument(
        "--replay-speed",
        type=float,
        default=replay.DEFAULT_SPEED,
        help=f"simulated seconds per replay second ({replay.DEFAULT_SPEED:g})",
    )
    p.add_argument(
        "--log", type=Path, help=f"write the per-iteration log ({', '.join(LOG_FORMATS)})"
    )
    p.add_argument(
        "--log-level",
        choices=("basic", "full"),
        default="basic",
        help="--log's columns: basic, or full (adds ranks, S1-S3, Sg, P[:, d], RL verdicts)",
    )
    _param_options(p)

    _sweep_parser(sub)
    _study_parser(sub)
    _replay_parser(sub)

    sub.add_parser(
        "variants",
        help="list the model's variants and ablations",
        description="List every model variant (name, accepted values, default, what it changes, "
        "why each alternative is plausible) and the network ablations. Select one with "
        "--variant NAME=VALUE (run, reproduce, experiment, sweep), a number with --NAME X "
        "(run) or --param / --set (sweep), or in a plan's [params] table. See docs/model.md.",
    )

    p = sub.add_parser(
        "mazes",
        help="list, show, validate and render mazes",
        description="Builtin mazes and maze files.",
    )
    msub = p.add_subparsers(dest="maze_command", required=True, metavar="ACTION")
    msub.add_parser("list", help="builtin maze names", description="List the builtins.")
    q = msub.add_parser(
        "show",
        help="print a maze's geometry as JSON",
        description="Print a maze's geometry as JSON.",
    )
    q.add_argument("maze", help="builtin maze name or maze file")
    q = msub.add_parser(
        "validate",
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
    _allow_outside_option(q)
    q = msub.add_parser(
        "import",
        help="import a Stage world (.world) or a PNG floorplan as a maze file",
        description=(
            "Import a Stage world (Stage 2.x or 3-4: includes, macros, floorplan / map bitmaps, "
            "blocks and polygons; the first robot's pose is the start) or a PNG floorplan (with "
            "--scale and --origin) and write the equivalent maze file, which reloads to the same "
            "maze. Models that cannot be mapped are listed as warnings on stderr. Add doors to the "
            "written file to make a course (docs/stage.md); without doors a run lasts until t_max."
        ),
    )
    q.add_argument("source", type=Path, help="FILE.world or FILE.png")
    q.add_argument(
        "--scale", type=float, default=None, help="metres per pixel (PNG only; required there)"
    )
    q.add_argument(
        "--origin",
        type=float,
        nargs=2,
        metavar=("X", "Y"),
        default=None,
        help="world position of the image's bottom-left corner (PNG only; default 0 0)",
    )
    q.add_argument("--out", type=Path, default=None, help="write the maze here (default: stdout)")
    _allow_outside_option(q)
    q = msub.add_parser(
        "render",
        help="draw a maze (PNG / SVG)",
        description="Draw a maze. A path without a suffix gets both .png and .svg.",
    )
    q.add_argument("maze", help="builtin maze name or maze file")
    q.add_argument("--out", type=Path, default=None, help="output file (maze-NAME.png/.svg)")
    _generate_parser(msub)
    return parser


def _rooms(text: str) -> tuple[int, int | None]:
    """``--rooms``: a count (``6``) or, for a grid, rows x cols (``2x3``)."""
    parts = text.lower().split("x")
    try:
        numbers = [int(part) for part in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a room count (6) or rows x cols (2x3), got {text!r}"
        ) from None
    if len(numbers) == 1:
        return numbers[0], None
    if len(numbers) == 2:
        return numbers[0] * numbers[1], numbers[0]
    raise argparse.ArgumentTypeError(
        f"expected a room count (6) or rows x cols (2x3), got {text!r}"
    )


def _generate_parser(msub: Any) -> None:
    q = msub.add_parser(
        "generate",
        help="generate a seeded maze whose course passes the completability check",
        description=(
            "Generate a maze: rectangular rooms sharing walls in a chain (one row), a ring (round "
            "the rim of a rectangle) or a grid (rows x cols, the course a serpentine), a doorway "
            "with a cyan marker in each wall the course crosses, the start in the first room and "
            "obstacles (boxes, discs, convex polygons) placed at random. Every maze printed "
            "passes the course check; the same options give the same bytes. Prints the TOML (or "
            "writes --out) and one summary line on stderr."
        ),
    )
    q.add_argument("--layout", choices=("chain", "ring", "grid"), required=True)
    q.add_argument(
        "--rooms", type=_rooms, required=True, help="room count, or ROWSxCOLS for a grid"
    )
    q.add_argument("--seed", type=_seed, default=0, help="generator seed (0)")
    amount = q.add_mutually_exclusive_group()
    amount.add_argument("--obstacles", type=int, help="obstacle count (two per room)")
    amount.add_argument(
        "--free-fraction",
        type=float,
        help="target free-area fraction, as the course check measures it",
    )
    q.add_argument(
        "--room-size",
        type=float,
        nargs=2,
        metavar=("MIN", "MAX"),
        help="room side range in metres (4 6)",
    )
    q.add_argument("--door-width", type=float, help="doorway width in metres (1.0)")
    q.add_argument(
        "--kinds",
        help="obstacle kinds, comma-separated, each entry weighs 1 (boxes,discs,polygons)",
    )
    q.add_argument("--name", help="maze name (the --out file's stem, else gen-LAYOUT-ROOMS-sSEED)")
    q.add_argument("--out", type=Path, default=None, help="write the maze here (default: stdout)")


def _allow_outside_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--allow-outside",
        action="store_true",
        help="let a Stage world include or read bitmaps outside its folder (absolute paths, "
        "`..` out of it, symbolic links out of it); refused by default",
    )


def _mazes_generate(args: argparse.Namespace, err: IO[str]) -> int:
    rooms, rows = args.rooms
    name = args.name if args.name is not None else (args.out.stem if args.out else None)
    kinds = None if args.kinds is None else [k for k in args.kinds.split(",") if k.strip()]
    text, maze = _core.Maze.generate(
        args.layout,
        rooms,
        args.seed,
        rows=rows,
        room_size=args.room_size,
        door_width=args.door_width,
        obstacles=args.obstacles,
        free_fraction=args.free_fraction,
        kinds=kinds,
        name=name,
    )
    course = maze.check_course()
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text, encoding="utf-8")
    print(
        f"{maze.name}: {rooms} rooms, {maze.doors} doors, {maze.obstacles} obstacles, "
        f"free-area fraction {course['free_area_fraction']:.3f}",
        file=err,
    )
    return 0


def _sweep_parser(sub: Any) -> None:
    p = sub.add_parser(
        "sweep",
        help="sweep parameters of one system over a grid (heat maps, report)",
        description="Run one system on one maze over the Cartesian product of parameter "
        "values; write DIR/runs.csv (one row per run), DIR/cells.csv (one row per cell), heat "
        "maps of mean F and of the mu rate (the idiotypic difference rate for ID), "
        "DIR/report.md and DIR/results.sqlite. A value list is a,b,c or an inclusive "
        "start:stop:step. Rerunning resumes.",
    )
    p.add_argument(
        "--system",
        required=True,
        type=_system,
        metavar="SYSTEM",
        help=f"controller: {', '.join(SYSTEMS)} (any case), or a controller written in "
        "Python, module:Class or module:Class(key=value, ...)",
    )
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
        help="sweep any parameter (repeatable), e.g. --param t_max=600,1200, or a "
        "categorical variant's values, --param ties=lowest,random",
    )
    _set_option(p, "every cell")
    p.add_argument("--runs", type=_positive_int, default=12, help="runs per cell (12)")
    p.add_argument("--paratopes", default="D1,D2", help="paratopes the runs are split over (D1,D2)")
    p.add_argument("--seed-salt", type=int, default=0, help="seed salt (0)")
    p.add_argument("--name", default=None, help="sweep name in the store")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--threads", type=_positive_int, default=None, help="local worker threads")
    p.add_argument("--no-plots", action="store_true", help="skip the plots")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _exact_option(p)
    _variant_option(p)
    _engine_options(p)


def _replay_parser(sub: Any) -> None:
    p = sub.add_parser(
        "replay",
        help="replay a logged run as a GIF, an MP4 or an interactive HTML page",
        description="Replay a logged run from its log alone (nothing is simulated again): a "
        "log file written by `idiorust run --log` (.npz, .parquet, .csv; give --maze) or a run "
        "of a log dataset directory (--key; its maze is in the dataset). See docs/replay.md.",
    )
    p.add_argument("log", type=Path, help="a log file or a log dataset directory")
    p.add_argument(
        "--out", type=Path, required=True, help=f"output file ({', '.join(replay.REPLAY_FORMATS)})"
    )
    p.add_argument("--maze", default=None, help="the run's maze (builtin name or maze file)")
    p.add_argument("--key", default=None, help="the run's key in a log dataset")
    p.add_argument(
        "--speed",
        type=float,
        default=replay.DEFAULT_SPEED,
        help=f"simulated seconds per replay second ({replay.DEFAULT_SPEED:g})",
    )
    p.add_argument(
        "--fps",
        type=float,
        default=replay.DEFAULT_FPS,
        help=f"frames per second ({replay.DEFAULT_FPS:g})",
    )


def _replay_suffix(path: Path, option: str) -> None:
    if path.suffix.lower() not in replay.REPLAY_FORMATS:
        raise UsageError(
            f"{option}: unsupported format {path.suffix!r} ({', '.join(replay.REPLAY_FORMATS)})"
        )


def _cmd_replay(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    _replay_suffix(args.out, "--out")
    path = replay.cli_replay(
        args.log, args.out, maze=args.maze, key=args.key, speed=args.speed, fps=args.fps
    )
    print(path)
    return 0


def _study_common(q: argparse.ArgumentParser) -> None:
    q.add_argument(
        "--out",
        type=Path,
        default=Path("out"),
        help="output directory: the store DIR/results.sqlite (shared with `reproduce --out "
        "DIR`), the section's files in DIR/study/SECTION (out)",
    )
    q.add_argument("--threads", type=_positive_int, default=None, help="worker threads (all cores)")
    q.add_argument("--no-plots", action="store_true", help="skip the pictures")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    _exact_option(q)
    _set_option(q, "every run of the study")
    _variant_option(q)
    _engine_options(q)


def _cell_study_options(q: argparse.ArgumentParser) -> None:
    """The options of the studies that sweep cells in one world (mu, rm)."""
    q.add_argument("--runs", type=_positive_int, default=48, help="runs per cell (48)")
    q.add_argument("--maze", default="m1", help="builtin maze name or maze file (m1)")
    q.add_argument("--world", default="M1", help="world name in the store (M1)")
    q.add_argument("--paratopes", default="D1,D2", help="paratopes the runs are split over")
    q.add_argument("--seed-salt", type=int, default=0, help="seed salt (0)")
    q.add_argument(
        "--resamples", type=_positive_int, default=1999, help="bootstrap resamples (1999)"
    )
    _study_common(q)


def _family_options(q: argparse.ArgumentParser) -> None:
    """The generated maze family's options (mazes, sensitivity)."""
    q.add_argument("--layouts", default="chain,ring,grid", help="generated layouts")
    q.add_argument("--count", type=_positive_int, default=3, help="mazes per layout (3)")
    q.add_argument("--family-seed", type=_seed, default=0, help="first generator seed (0)")


def _family(args: argparse.Namespace) -> study.MazeFamily | None:
    if args.no_family:
        return None
    layouts = tuple(x.strip() for x in args.layouts.split(",") if x.strip())
    return study.MazeFamily(layouts=layouts, count=args.count, seed=args.family_seed)


def _study_parser(sub: Any) -> None:
    p = sub.add_parser(
        "study",
        help="robustness, mechanism and maze-family studies (report, CSVs, pictures)",
        description="Studies beyond the single draw of `reproduce`, each resumable through "
        "the store DIR/results.sqlite and writing DIR/study/SECTION/report.md, its CSVs and "
        "pictures. See docs/study.md.",
    )
    ssub = p.add_subparsers(dest="study_section", required=True, metavar="SECTION")
    q = ssub.add_parser(
        "robustness",
        help="the protocol in disjoint seed blocks: each finding's share, pooled verdict, label",
        description="Run the paper's protocol in --blocks disjoint seed blocks of --size runs "
        "per system and world (block 0: the protocol's own seeds) and label each finding "
        "robust, fragile, refuted or inconclusive; effect sizes per block and pooled.",
    )
    q.add_argument("--blocks", type=_positive_int, default=20, help="seed blocks (20)")
    q.add_argument("--size", type=_positive_int, default=12, help="runs per system per block (12)")
    q.add_argument(
        "--systems",
        choices=("all", "paper"),
        default="all",
        help="all: every system in both worlds (default); paper: the protocol's systems only",
    )
    q.add_argument(
        "--resamples", type=_positive_int, default=1999, help="bootstrap resamples (1999)"
    )
    _study_common(q)
    q = ssub.add_parser(
        "mechanisms",
        help="full logs of every system: alternative ranks, limit cycles, lock-ins, memory",
        description="Run --runs full-logged runs per system in one world, stream the logs to "
        "DIR/study/mechanisms/logs (Parquet) and analyse them: the S1 rank of the "
        "alternatives by condition with their RL success rate, limit cycles, lock-ins, the "
        "concentration memory, per paratope and per course segment.",
    )
    q.add_argument("--runs", type=_positive_int, default=48, help="runs per system (48)")
    q.add_argument("--maze", default="m1", help="builtin maze name or maze file (m1)")
    q.add_argument("--world", default="M1", help="world name in the store (M1)")
    q.add_argument("--paratopes", default="D1,D2", help="paratopes the runs are split over")
    q.add_argument("--seed-salt", type=int, default=0, help="seed salt (0)")
    q.add_argument("--cycle-k", type=_positive_int, default=5, help="limit-cycle window (5)")
    q.add_argument("--lock-k", type=_positive_int, default=20, help="lock-in length (20)")
    q.add_argument("--decay", type=float, default=0.9, help="usage trace decay (0.9)")
    _study_common(q)
    q = ssub.add_parser(
        "mazes",
        help="M1's design on a family of generated mazes: each claim per maze and pooled",
        description="Generate --count mazes of each --layouts (seeded; every one passes the "
        "course check), add any --maze given, run every system --runs times on each and "
        "report each claim per maze and pooled over the mazes.",
    )
    _family_options(q)
    q.add_argument("--no-family", action="store_true", help="only the --maze mazes")
    q.add_argument(
        "--maze",
        action="append",
        default=[],
        dest="mazes",
        metavar="MAZE",
        help="a builtin maze or maze file to add (repeatable)",
    )
    q.add_argument("--runs", type=_positive_int, default=12, help="runs per system (12)")
    q.add_argument("--paratopes", default="D1,D2", help="paratopes the runs are split over")
    q.add_argument("--seed-salt", type=int, default=0, help="seed salt (0)")
    q.add_argument(
        "--resamples", type=_positive_int, default=1999, help="bootstrap resamples (1999)"
    )
    _study_common(q)
    q = ssub.add_parser(
        "mu",
        help="the stall mu optimum of R7-R9: a sweep of the stall mu rate, the optimum's interval",
        description="Sweep the stall mu rate of each system (the free rate fixed, or tied so "
        "the overall rate stays at the paper's 20%%), --runs runs per cell, and locate the "
        "optimum of mean F with a bootstrap interval. See docs/optimum.md.",
    )
    q.add_argument("--systems", default="R7,R8,R9", help="systems swept (R7,R8,R9)")
    q.add_argument(
        "--mu-stall", default="0:100:5", help="stall mu rates, percent: a,b,c or start:stop:step"
    )
    q.add_argument("--free", choices=("fixed", "tied"), default="fixed", help="free mu rate")
    _cell_study_options(q)
    q = ssub.add_parser(
        "rm",
        help="RM's optimum: its stall mu rate with and without memory and similarity, its weights",
        description="Sweep RM's stall mu rate as built and without memory and similarity "
        "(their weights 0), and each of its weights with the others at their defaults, "
        "--runs runs per cell; locate each sweep's optimum of mean F with a bootstrap "
        "interval. See docs/optimum.md.",
    )
    q.add_argument("--mu-stall", default="0:100:10", help="stall mu rates, percent (0:100:10)")
    q.add_argument(
        "--weights",
        default="memory_weight,match_weight,similarity_weight",
        help="the weights swept one at a time",
    )
    q.add_argument(
        "--weight-values", default="0,0.5,1,2,4,8", help="each weight's values (0,0.5,1,2,4,8)"
    )
    _cell_study_options(q)
    q = ssub.add_parser(
        "sensitivity",
        help="each variant and ablation against I_D vs R8 / best R and findings 1, 5, 8",
        description="Run the same design under every model variant's alternative, the "
        "network's ablations and a few numeric settings (`--settings list` names them): every "
        "table system --runs times in M1 and M2 and at least --runs times over a family of "
        "generated mazes; report I_D against R8 and the best R (A12, mean F difference, "
        "Holm-corrected p) and whether findings 1, 5 and 8 flip. See docs/study.md.",
    )
    q.add_argument("--runs", type=_positive_int, default=48, help="runs per system (48)")
    q.add_argument(
        "--settings",
        default="all",
        help="comma-separated setting names, `all` (default) or `list` to print them",
    )
    _family_options(q)
    q.add_argument("--no-family", action="store_true", help="M1 and M2 only")
    q.add_argument("--paratopes", default="D1,D2", help="paratopes the runs are split over")
    q.add_argument("--seed-salt", type=int, default=0, help="seed salt (0)")
    q.add_argument(
        "--resamples", type=_positive_int, default=1999, help="bootstrap resamples (1999)"
    )
    _study_common(q)


def _sensitivity(args: argparse.Namespace, backend: Backend, common: dict[str, Any]) -> Any:
    if args.settings.strip() == "list":
        for s in study_sensitivity.default_settings():
            print(f"{s.name}\t{s.kind}\t{s.why}")
        return None
    names = None
    if args.settings.strip() != "all":
        names = [x.strip() for x in args.settings.split(",") if x.strip()]
        study_sensitivity.select_settings(names)  # unknown names fail before anything runs
    family = _family(args)
    engine = _make_engine(args)
    with contextlib.closing(engine):
        return study_sensitivity.sensitivity_study(
            backend,
            args.out,
            settings=names,
            runs=args.runs,
            family=family,
            paratopes=parse_paratopes(args.paratopes),
            seed_salt=args.seed_salt,
            n_resamples=args.resamples,
            engine=engine,
            **common,
        )


def _cmd_study(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    overrides: dict[str, object] = dict(_fixed_params(args.set, args.variant))
    if args.exact:
        overrides["exact"] = True
    params = Params().with_overrides(overrides, "study") if overrides else None
    common: dict[str, Any] = {
        "threads": args.threads,
        "progress": not args.quiet,
        "make_plots": not args.no_plots,
        "params": params,
    }
    section = args.study_section
    if section == "sensitivity":
        result = _sensitivity(args, backend, common)
        if result is None:
            return 0
        print(f"report: {result.files['report.md']}")
        print(f"runs: {result.executed} executed, {result.reused} reused")
        for _, row in result.tables["findings"].iterrows():
            if bool(row["flipped"]):
                print(
                    f"flipped: finding {row['finding']} ({row['world']}) under "
                    f"{row['setting']}: {row['baseline_verdict']} -> {row['verdict']}"
                )
        return 0
    if section == "mechanisms":
        paratopes = parse_paratopes(args.paratopes)
        backend.load_maze(args.maze)
    elif section == "mazes":
        paratopes = parse_paratopes(args.paratopes)
        if args.no_family and not args.mazes:
            raise UsageError("--no-family needs at least one --maze")
        for maze in args.mazes:
            backend.load_maze(maze)
    elif section in ("mu", "rm"):
        paratopes = parse_paratopes(args.paratopes)
        backend.load_maze(args.maze)
    engine = _make_engine(args)
    with contextlib.closing(engine):
        if section == "mu":
            result = study_mu.mu_optimum_study(
                backend,
                args.out,
                systems=args.systems,
                mu_stall=args.mu_stall,
                free=args.free,
                runs=args.runs,
                maze=args.maze,
                world=args.world,
                paratopes=paratopes,
                seed_salt=args.seed_salt,
                n_resamples=args.resamples,
                engine=engine,
                **common,
            )
        elif section == "rm":
            result = study_mu.rm_optimum_study(
                backend,
                args.out,
                mu_stall=args.mu_stall,
                weights=tuple(w.strip() for w in args.weights.split(",") if w.strip()),
                weight_values=args.weight_values,
                runs=args.runs,
                maze=args.maze,
                world=args.world,
                paratopes=paratopes,
                seed_salt=args.seed_salt,
                n_resamples=args.resamples,
                engine=engine,
                **common,
            )
        elif section == "robustness":
            result = study.robustness_study(
                backend,
                args.out,
                blocks=args.blocks,
                size=args.size,
                systems=args.systems,
                engine=engine,
                n_resamples=args.resamples,
                **common,
            )
        elif section == "mechanisms":
            result = study.mechanisms_study(
                backend,
                args.out,
                runs=args.runs,
                world=args.world,
                maze=args.maze,
                paratopes=paratopes,
                seed_salt=args.seed_salt,
                cycle_k=args.cycle_k,
                lock_k=args.lock_k,
                decay=args.decay,
                engine=engine,
                **common,
            )
        else:
            result = study.mazes_study(
                backend,
                args.out,
                family=_family(args),
                mazes=args.mazes,
                runs=args.runs,
                paratopes=paratopes,
                seed_salt=args.seed_salt,
                engine=engine,
                n_resamples=args.resamples,
                **common,
            )
    print(f"report: {result.files['report.md']}")
    print(f"runs: {result.executed} executed, {result.reused} reused")
    labels = result.tables.get("claims")
    if section == "robustness":
        for _, row in result.tables["robustness"].iterrows():
            print(f"finding {row['finding']} ({row['world']}): {row['label']}")
    if labels is not None:
        for _, row in labels.iterrows():
            print(f"claim {row['claim']} ({row['world']}): {row['label']}")
    if section == "rm":
        for name in ("mu-optimum", "weight-optimum"):
            for _, row in result.tables[name].iterrows():
                print(f"optimum {row['system']}: {row['best']:g} [{row['low']:g}, {row['high']:g}]")
    if section == "mu":
        for _, row in result.tables["optimum"].iterrows():
            print(
                f"optimum {row['system']}: mu_stall {row['best']:g} "
                f"[{row['low']:g}, {row['high']:g}]"
            )
    return 0


def _cmd_sweep(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    axes = [(n, getattr(args, f"axis_{n}")) for n in CLI_AXES if getattr(args, f"axis_{n}")]
    for text in args.param:
        name, sep, values = text.partition("=")
        if not sep:
            raise SweepError(f"--param: expected NAME=VALUES, got {text!r}")
        axes.append((name.strip().replace("-", "_"), values))
    fixed = _fixed_params(args.set, args.variant, SweepError)
    spec = spec_from_options(
        system=args.system,
        maze=args.maze,
        axes=axes,
        runs=args.runs,
        paratopes=parse_paratopes(args.paratopes),
        fixed=fixed,
        seed_salt=args.seed_salt,
        name=args.name,
        exact=args.exact,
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


def _robustness_table(
    args: argparse.Namespace, plan: Plan, out: Path, err: IO[str]
) -> tuple[Any, str | None]:
    """The robustness table the reproduce report cites, and its source: ``--robustness``, or
    the study's table in ``out`` when its ``meta.json`` says it was made with this plan's
    parameters and the current model (a table of another model or parameters is no evidence
    about these runs)."""
    explicit: Path | None = args.robustness
    path = explicit or study.section_path(out, "robustness") / "robustness.csv"
    if explicit is None and not path.is_file():
        return None, None
    meta_path = path.parent / "meta.json"
    problem = study.robustness_mismatch(meta_path, plan.params)
    if problem is not None:
        if explicit is None:
            err.write(f"note: not citing {path}: {problem}\n")
            return None, None
        err.write(f"warning: {path}: {problem}\n")
    return read_robustness(path), str(path)


def _experiment(args: argparse.Namespace, plan: Plan, backend: Backend, err: IO[str]) -> int:
    if args.runs is not None:
        plan = plan.with_runs(args.runs)
    overrides = _variants(args.variant)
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
    table, source = (
        _robustness_table(args, plan, out, err) if args.command == "reproduce" else (None, None)
    )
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
    logged = [LoggedRun(r, s, _arrays(log)) for r, (s, log) in zip(requests, runs, strict=True)]
    geometries: dict[str, Mapping[str, Any]] = {
        w.maze: backend.load_maze(w.maze).geometry for w in result.plan.worlds
    }
    return logged, geometries


def _arrays(log: Mapping[str, np.ndarray | None]) -> dict[str, np.ndarray]:
    """A log's columns that exist for this run (``concentrations`` is None without a
    network: such a column is left out, not written as an empty object)."""
    return {name: column for name, column in log.items() if column is not None}


def _cmd_reproduce(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    return _experiment(args, paper_protocol(), backend, err)


def _cmd_experiment(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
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
    overrides: dict[str, object] = {
        k.removeprefix("param_"): v
        for k, v in vars(args).items()
        if k.startswith("param_") and v is not None
    }
    if args.exact:
        overrides["exact"] = True
    overrides.update(_variants(args.variant))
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
    if args.replay is not None:
        _replay_suffix(args.replay, "--replay")
    if args.plot is not None or args.log is not None or args.replay is not None:
        summary, columns = backend.run_logged(request, full=args.log_level == "full")
        log = _arrays(columns)
        if args.log is not None:
            write_log(log, args.log)
        if args.plot is not None:
            geometry = backend.load_maze(args.maze).geometry
            label = f"{args.system} {args.paratope} seed {args.seed}"
            plot_maze(geometry, args.plot, [(label, log["x"], log["y"])], title=label)
        if args.replay is not None:
            label = f"{args.system} {args.paratope} seed {args.seed}"
            replay.run_replay(log, args.maze, args.replay, title=label, speed=args.replay_speed)
            print(f"replay: {args.replay}", file=err)
    else:
        ((_, summary),) = list(backend.run_batch([request], threads=1))
    print(json.dumps({k: _json_value(v) for k, v in summary.items()}, indent=2))
    return 0


def _cmd_variants(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    """The native list of variants (one home, ``_core.variants()``) and the ablations."""
    for v in _core.variants():
        values = ", ".join(v["values"]) if v["values"] else "a number"
        print(f"{v['name']}: {values} (default {v['default']})")
        print(f"    changes: {v['changes']}")
        for alternative, why in v["alternatives"]:
            print(f"    {alternative}: {why}")
    print("ablations:")
    for name, setting, what in _core.ablations():
        print(f"    {name}: {setting} ({what})")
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
        failed = 0
        for maze in args.mazes:
            try:
                loaded = _core.Maze.load(maze, allow_outside=args.allow_outside)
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
    if action == "generate":
        return _mazes_generate(args, err)
    if action == "import":
        return _mazes_import(args, err)
    if action == "render":
        info = backend.load_maze(args.maze)
        out = args.out if args.out is not None else Path(f"maze-{safe_name(info.name)}")
        for path in plot_maze(info.geometry, out, title=info.name):
            print(path)
        return 0
    raise UsageError(f"unknown mazes action {action!r}")


def _mazes_import(args: argparse.Namespace, err: IO[str]) -> int:
    source: Path = args.source
    if source.suffix.lower() == ".png":
        if args.scale is None:
            raise UsageError("a PNG floorplan needs --scale M_PER_PX (and --origin X Y)")
        maze, text, warnings = _core.Maze.import_png(source, args.scale, args.origin)
    else:
        if args.scale is not None or args.origin is not None:
            raise UsageError("--scale and --origin are for PNG floorplans only")
        maze, text, warnings = _core.Maze.import_world(source, allow_outside=args.allow_outside)
    for warning in warnings:
        print(f"warning: {warning}", file=err)
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text, encoding="utf-8")
    where = f"; wrote {args.out}" if args.out is not None else ""
    print(f"{maze.name}: imported {maze.obstacles} obstacles, {maze.doors} doors{where}", file=err)
    return 0


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


#: Exit code after a broken pipe: 128 + SIGPIPE, what a shell reports for a Unix tool the
#: signal stopped (``seq 100000 | head -1``).
BROKEN_PIPE_EXIT: Final = 141


def _stdout_to_devnull() -> None:
    """Point the standard output at /dev/null, so that flushing it at exit (the unwritten
    rest of the buffer) does not raise again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
    except OSError:
        return
    try:
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout replaced by an object without a descriptor
        pass
    finally:
        os.close(devnull)


def main(argv: Sequence[str] | None = None, backend: Backend | None = None) -> int:
    """Entry point of the ``idiorust`` console script; returns the exit code. ``backend``
    runs the commands (default: a :class:`~idiorust.engines.backend.NativeBackend`)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    err = sys.stderr
    debug = os.environ.get("IDIORUST_DEBUG", "") not in ("", "0")
    commands = {
        "reproduce": _cmd_reproduce,
        "experiment": _cmd_experiment,
        "run": _cmd_run,
        "sweep": _cmd_sweep,
        "study": _cmd_study,
        "replay": _cmd_replay,
        "variants": _cmd_variants,
        "mazes": _cmd_mazes,
    }
    prog = f"{PROG} {args.command}"
    try:
        if backend is None:
            backend = NativeBackend()
        code = commands[args.command](args, backend, err)
        sys.stdout.flush()  # a reader gone early shows here, not in the interpreter's exit
        return code
    except BrokenPipeError:  # `idiorust ... | head`: stop quietly, as Unix tools do
        _stdout_to_devnull()
        return BROKEN_PIPE_EXIT
    except KeyboardInterrupt:
        err.write(f"{prog}: interrupted; finished runs are stored, run again to resume\n")
        return 130
    except UsageError as exc:  # the command line is malformed (argparse says so with 2 too)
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
    except (OSError, ValueError, IdiorustError) as exc:  # refused input, failed runs
        if debug:
            raise
        err.write(f"{prog}: error: {_one_line(exc)}\n")
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
