"""``idiorust sweep``: one system over a grid of parameter values, into a store, a
report and heat maps.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
from pathlib import Path
from typing import IO, Any, Final

from idiorust._utils.progress import Progress
from idiorust.cli.common import (
    engine_options,
    escape_help,
    exact_option,
    fixed_params,
    make_engine,
    parameter,
    positive_int,
    set_option,
    shown,
    system_type,
    variant_option,
)
from idiorust.engines.backend import Backend
from idiorust.plan.sweep import SweepSpec
from idiorust.sweep import (
    CLI_AXES,
    SweepError,
    parse_paratopes,
    spec_from_options,
    summary_lines,
    sweep,
)
from idiorust.systems import SYSTEMS

__all__ = ["DEFAULTS", "add_parser", "command"]

#: The sweep's defaults, from their one home (``SweepSpec``'s fields).
DEFAULTS: Final = {
    f.name: f.default for f in dataclasses.fields(SweepSpec) if f.default is not dataclasses.MISSING
}


def _unit(name: str) -> str:
    """A number's unit and range, ``percent, [0, 100]``."""
    param = parameter(name)
    return f"{param.unit}, {param.range}" if param.unit else param.range


def add_parser(sub: Any) -> None:
    """``idiorust sweep``."""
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
        type=system_type,
        metavar="SYSTEM",
        help=f"controller: {', '.join(SYSTEMS)} (any case), or a controller written in "
        "Python, module:Class or module:Class(key=value, ...)",
    )
    p.add_argument(
        "--maze",
        default=DEFAULTS["maze"],
        help=f"builtin maze name or maze file ({shown(DEFAULTS['maze'])})",
    )
    g = p.add_argument_group("swept parameters (VALUES: a,b,c or start:stop:step)")
    for name in CLI_AXES:
        g.add_argument(
            f"--{name.replace('_', '-')}",
            dest=f"axis_{name}",
            metavar="VALUES",
            default=None,
            help=escape_help(f"values of {name}: {parameter(name).doc}; {_unit(name)}"),
        )
    g.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUES",
        help="sweep any parameter (repeatable), e.g. --param t_max=600,1200, or a "
        "categorical variant's values, --param ties=lowest,random",
    )
    set_option(p, "every cell")
    p.add_argument(
        "--runs",
        type=positive_int,
        default=DEFAULTS["runs"],
        help=f"runs per cell ({shown(DEFAULTS['runs'])})",
    )
    p.add_argument(
        "--paratopes",
        default=shown(DEFAULTS["paratopes"]),
        help=f"paratopes the runs are split over ({shown(DEFAULTS['paratopes'])})",
    )
    p.add_argument(
        "--seed-salt",
        type=int,
        default=DEFAULTS["seed_salt"],
        help=f"seed salt ({shown(DEFAULTS['seed_salt'])})",
    )
    p.add_argument("--name", default=None, help="sweep name in the store")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--threads", type=positive_int, default=None, help="local worker threads")
    p.add_argument("--no-plots", action="store_true", help="skip the plots")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    exact_option(p)
    variant_option(p)
    engine_options(p)


def command(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    axes = [(n, getattr(args, f"axis_{n}")) for n in CLI_AXES if getattr(args, f"axis_{n}")]
    for text in args.param:
        name, sep, values = text.partition("=")
        if not sep:
            raise SweepError(f"--param: expected NAME=VALUES, got {text!r}")
        axes.append((name.strip().replace("-", "_"), values))
    fixed = fixed_params(args.set, args.variant, SweepError, preset=args.preset)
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
    engine = make_engine(args)  # dask missing: a clear error before anything runs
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
