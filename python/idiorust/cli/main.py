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

One module per command (:mod:`.run`, :mod:`.reproduce`, :mod:`.experiment`, :mod:`.sweep`,
:mod:`.study`, :mod:`.replay`, :mod:`.variants`, :mod:`.mazes`), each with its
``add_parser(sub)`` and ``command(args, backend, err)``; what they share is in
:mod:`.common`; this module builds the parser from them and runs :func:`main`.

:func:`main` takes the backend as a parameter (default: the native simulator), so programs and
tests can run the command line on another implementation of
:class:`~idiorust.engines.backend.Backend`; the command line itself has no hidden options.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import IO, Any, Final, NoReturn, Protocol

from idiorust.build import build_line
from idiorust.cli import experiment, mazes, replay, reproduce, run, study, sweep, variants
from idiorust.cli.common import UsageError, one_line
from idiorust.engines.backend import Backend, NativeBackend
from idiorust.errors import IdiorustError

__all__ = ["build_parser", "main"]

PROG = "idiorust"


class Command(Protocol):
    """A command's module: it adds its parser and runs it."""

    def add_parser(self, sub: Any) -> None: ...

    def command(self, args: argparse.Namespace, backend: Backend, err: IO[str]) -> int: ...


#: The commands in the order ``--help`` lists them.
COMMANDS: Final[dict[str, Command]] = {
    "reproduce": reproduce,
    "experiment": experiment,
    "run": run,
    "sweep": sweep,
    "study": study,
    "replay": replay,
    "variants": variants,
    "mazes": mazes,
}


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description="Idiotypic network robot controllers vs probabilistic systems: "
        "a reproduction of Whitbrook, Aickelin and Garibaldi.",
    )
    parser.add_argument("--version", action="version", version=build_line())
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMANDS.values():
        module.add_parser(sub)
    return parser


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
    prog = f"{PROG} {args.command}"
    try:
        if backend is None:
            backend = NativeBackend()
        code = COMMANDS[args.command].command(args, backend, err)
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
        err.write(f"{prog}: error: {one_line(exc)}\n")
        return 2
    except ImportError as exc:
        if debug:
            raise
        err.write(
            f"{prog}: error: {one_line(exc)} (is the native module idiorust._core built? "
            "try `pip install -e .`)\n"
        )
        return 1
    except (OSError, ValueError, IdiorustError) as exc:  # refused input, failed runs
        if debug:
            raise
        err.write(f"{prog}: error: {one_line(exc)}\n")
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
