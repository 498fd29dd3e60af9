"""What the commands of ``idiorust`` share: the usage error, the argument types (a
positive count, a seed, a system), the options of the run parameters, variants and engines,
and small helpers.
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from idiorust import _core
from idiorust.controllers import is_controller_name, resolve
from idiorust.engines import get_engine
from idiorust.engines.local import ENGINES, Engine
from idiorust.errors import ConfigError
from idiorust.plan.plans import RUN_PARAMETERS, VARIANT_CHOICES
from idiorust.plan.presets import PRESETS, preset_overrides
from idiorust.systems import SYSTEMS
from idiorust.viz import replay

if TYPE_CHECKING:
    import numpy as np

__all__ = [
    "UsageError",
    "allow_current_directory",
    "engine_options",
    "escape_help",
    "exact_option",
    "fixed_params",
    "log_arrays",
    "make_engine",
    "one_line",
    "parameter",
    "positive_int",
    "replay_suffix",
    "seed_type",
    "set_option",
    "shown",
    "start_option",
    "system_type",
    "variant_option",
    "variant_overrides",
]


class UsageError(Exception):
    """A usage error found after parsing (exit code 2)."""


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def seed_type(text: str) -> int:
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


def allow_current_directory() -> None:
    """Let a controller named on the command line be found in the current directory, as
    ``python -m`` would: only once the user has named one (``--system``) or allowed a plan's
    (``--allow-python``), never for a plan that is only read."""
    if os.getcwd() not in sys.path and "" not in sys.path:
        sys.path.append(os.getcwd())


def start_option(p: argparse.ArgumentParser) -> None:
    """``--start X Y HEADING``: the start pose instead of the maze's (a Stage world without
    one needs it); the native loader validates it."""
    p.add_argument(
        "--start",
        type=float,
        nargs=3,
        metavar=("X", "Y", "HEADING"),
        default=None,
        help="start pose instead of the maze's: x, y (m) and heading (radians), in the maze's "
        "frame; a Stage world whose robot overlaps the geometry has none and needs it",
    )


def system_type(text: str) -> str:
    """A system name as the API accepts it (any case, the alias I_D), canonical; or a
    controller written in Python, ``module:Class(key=value, ...)``, imported from the
    installed packages, PYTHONPATH or the current directory (as ``python -m`` would)."""
    if is_controller_name(text):
        allow_current_directory()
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


def parameter(name: str) -> _core.RunParameter:
    """Run parameter ``name`` of the native list (its doc, unit and range for a help text)."""
    return next(p for p in RUN_PARAMETERS if p.name == name)


def escape_help(text: str) -> str:
    return text.replace("%", "%%")  # argparse formats help texts with %


def exact_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--exact", action="store_true", help=escape_help(parameter("exact").doc))


def variant_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        default=None,
        help="start from a named preset of parameters (docs/fit.md); --set and --variant "
        "override it",
    )
    p.add_argument(
        "--variant",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="select a model variant (repeatable), e.g. --variant ties=random; "
        "`idiorust variants` lists them",
    )


def variant_overrides(texts: Sequence[str], preset: str | None = None) -> dict[str, object]:
    """``--preset NAME`` and then ``--variant NAME=VALUE`` options as Params overrides (the
    values are checked by the native rules when the Params is made)."""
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
    return {**preset_overrides(preset), **out}


def set_option(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=X",
        help=f"fix a parameter for {what} (repeatable), e.g. --set t_max=600 or --set ties=random",
    )


def fixed_params(
    set_texts: Sequence[str],
    variant_texts: Sequence[str],
    error: type[Exception] = UsageError,
    preset: str | None = None,
) -> dict[str, float | str]:
    """``--preset NAME``, then ``--set NAME=X`` (a number, or a categorical variant's value)
    and ``--variant NAME=VALUE`` options as parameter overrides; the native rules check them
    when the Params is made."""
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
    for variant, choice in variant_overrides(variant_texts).items():
        if variant in fixed:
            raise UsageError(f"{variant} given by both --set and --variant")
        fixed[variant] = str(choice)
    return {**preset_overrides(preset), **fixed}


def engine_options(p: argparse.ArgumentParser) -> None:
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
        type=positive_int,
        default=None,
        help="worker processes of the local Dask cluster (default: one per core)",
    )
    g.add_argument(
        "--batch-size",
        type=positive_int,
        default=None,
        help="runs per Dask task (default: guided, shrinking batches)",
    )


def make_engine(args: argparse.Namespace) -> Engine:
    options: dict[str, Any] = {}
    if args.engine == "dask":
        options = {"n_workers": args.workers, "batch_size": args.batch_size}
    elif args.workers is not None or args.batch_size is not None:
        raise UsageError("--workers and --batch-size apply to --engine dask only")
    return get_engine(args.engine, args.scheduler, **options)


def log_arrays(log: Mapping[str, np.ndarray | None]) -> dict[str, np.ndarray]:
    """A log's columns that exist for this run (``concentrations`` is None without a
    network: such a column is left out, not written as an empty object)."""
    return {name: column for name, column in log.items() if column is not None}


def replay_suffix(path: Path, option: str) -> None:
    if path.suffix.lower() not in replay.REPLAY_FORMATS:
        raise UsageError(
            f"{option}: unsupported format {path.suffix!r} ({', '.join(replay.REPLAY_FORMATS)})"
        )


def shown(value: object) -> str:
    """A default as the command line would spell it: ``0:100:5`` for an even grid of three
    or more numbers, ``a,b`` for other sequences."""
    if isinstance(value, tuple | list):
        numbers = [v for v in value if isinstance(v, int | float) and not isinstance(v, bool)]
        if len(numbers) == len(value) >= 3:
            step = numbers[1] - numbers[0]
            if step > 0 and all(math.isclose(b - a, step) for a, b in itertools.pairwise(numbers)):
                return f"{numbers[0]:g}:{numbers[-1]:g}:{step:g}"
        return ",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__
