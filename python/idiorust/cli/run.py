"""``idiorust run``: one run of one controller on one maze; its summary as JSON, and
optionally its log, plot and replay.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from idiorust import _core
from idiorust.cli.common import (
    UsageError,
    escape_help,
    exact_option,
    log_arrays,
    replay_suffix,
    seed_type,
    start_option,
    system_type,
    variant_option,
    variant_overrides,
)
from idiorust.engines.backend import Backend
from idiorust.plan.plans import RUN_PARAMETERS, Params, PlanError, RunRequest, parameter_help
from idiorust.runs.logfile import LOG_FORMATS, write_log
from idiorust.runs.mcaplog import require_mcap
from idiorust.systems import PARATOPES, SYSTEMS
from idiorust.viz import replay
from idiorust.viz.plots import plot_maze

if TYPE_CHECKING:
    pass

__all__ = ["add_parser", "command"]


def _param_options(p: argparse.ArgumentParser) -> None:
    """``--NAME X`` for every number of the native list of run parameters, with its doc,
    unit, range and default as the help; the flag ``--exact``; the categorical ones through
    ``--variant``."""
    g = p.add_argument_group("parameters (the native RunSpec's keyword arguments)")
    for param in RUN_PARAMETERS:
        if param.kind != "number":
            continue
        g.add_argument(
            f"--{param.name.replace('_', '-')}",
            dest=f"param_{param.name}",
            type=float,
            default=None,
            metavar="X",
            help=escape_help(parameter_help(param)),
        )
    exact_option(p)
    variant_option(p)


def add_parser(sub: Any) -> None:
    """``idiorust run``: one run, its summary printed as JSON."""
    p = sub.add_parser(
        "run",
        help="one run; prints its summary as JSON",
        description="Run one controller on one maze and print the run's summary as JSON.",
    )
    p.add_argument(
        "--system",
        required=True,
        type=system_type,
        metavar="SYSTEM",
        help=f"controller: {', '.join(SYSTEMS)} (any case), or a controller written in "
        "Python, module:Class or module:Class(key=value, ...)",
    )
    p.add_argument("--maze", required=True, help="builtin maze name or maze file")
    start_option(p)
    p.add_argument(
        "--paratope", default="D1", help=f"{', '.join(PARATOPES)} or a paratope file (D1)"
    )
    p.add_argument("--seed", type=seed_type, default=0, help="run seed (0)")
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
        "--log",
        type=Path,
        help=f"write the per-iteration log ({', '.join(LOG_FORMATS)}; .mcap: ROS 2 messages "
        "with idiorust[mcap], docs/mcap.md)",
    )
    p.add_argument(
        "--log-level",
        choices=("basic", "full"),
        default=None,
        help="--log's columns: basic, or full (adds ranks, S1-S3, Sg, P[:, d], RL verdicts, the "
        "command); default basic, full for .mcap (which needs it; docs/mcap.md)",
    )
    _param_options(p)


def _json_value(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def command(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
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
    # the preset first: every option given on the command line overrides it
    overrides = {**variant_overrides((), args.preset), **overrides}
    overrides.update(variant_overrides(args.variant))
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
        start=None if args.start is None else (args.start[0], args.start[1], args.start[2]),
    )
    if args.replay is not None:
        if args.replay.suffix.lower() == ".mcap":
            raise UsageError("--replay: an .mcap file is a log: write it with --log run.mcap")
        replay_suffix(args.replay, "--replay")
        replay.check_rates(args.replay_speed, replay.DEFAULT_FPS)  # before the run, not after
    mcap = args.log is not None and args.log.suffix == ".mcap"
    if mcap and args.log_level == "basic":
        raise UsageError("--log-level basic: an .mcap log needs the full log (the command)")
    if mcap:
        require_mcap("--log")  # before the run, not after it
    if args.plot is not None or args.log is not None or args.replay is not None:
        full = args.log_level == "full" or mcap
        summary, columns = backend.run_logged(request, full=full)
        log = log_arrays(columns)
        # The maze the run had (a start given included), for the MCAP log and the replay.
        run_maze = (
            args.maze if request.start is None else _core.Maze.load(args.maze, start=request.start)
        )
        if args.log is not None:
            identity = {
                "maze": args.maze,
                "system": str(args.system),
                "paratope": args.paratope,
                "seed": args.seed,
            }
            if request.start is not None:
                identity["start"] = replay.start_text(request.start)
            maze = replay.load_native_maze(run_maze) if mcap else None
            write_log(log, args.log, maze=maze, identity=identity)
        if args.plot is not None:
            geometry = backend.load_maze(args.maze, request.start).geometry
            label = f"{args.system} {args.paratope} seed {args.seed}"
            plot_maze(geometry, args.plot, [(label, log["x"], log["y"])], title=label)
        if args.replay is not None:
            label = f"{args.system} {args.paratope} seed {args.seed}"
            replay.run_replay(log, run_maze, args.replay, title=label, speed=args.replay_speed)
            print(f"replay: {args.replay}", file=err)
    else:
        ((_, summary),) = list(backend.run_batch([request], threads=1))
    print(json.dumps({k: _json_value(v) for k, v in summary.items()}, indent=2))
    return 0
