"""``idiorust study SECTION``: the subcommands built from the registry of the sections
(``idiorust.study.registry``), every default the library's.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
from pathlib import Path
from typing import IO, Any, Final

from idiorust.cli.common import (
    UsageError,
    engine_options,
    escape_help,
    exact_option,
    fixed_params,
    make_engine,
    positive_int,
    seed_type,
    set_option,
    shown,
    variant_option,
)
from idiorust.engines.backend import Backend
from idiorust.plan.plans import Params
from idiorust.study.options import OPTION_HELP, StudyOptions
from idiorust.study.registry import STUDY_SECTIONS, Argument, Section
from idiorust.sweep import parse_paratopes

__all__ = ["add_parser", "command", "options_from_args", "section_values"]


def _study_common(q: argparse.ArgumentParser) -> None:
    q.add_argument(
        "--out",
        type=Path,
        default=Path("out"),
        help="output directory: the store DIR/results.sqlite (shared with `reproduce --out "
        "DIR`), the section's files in DIR/study/SECTION (out)",
    )
    q.add_argument("--threads", type=positive_int, default=None, help="worker threads (all cores)")
    q.add_argument("--no-plots", action="store_true", help="skip the pictures")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    exact_option(q)
    set_option(q, "every run of the study")
    variant_option(q)
    engine_options(q)


def _names(text: str) -> tuple[str, ...]:
    return tuple(x.strip() for x in text.split(",") if x.strip())


#: How the command line reads each kind of a study section's argument (``study.registry``).
_STUDY_TYPES: Final[dict[str, Any]] = {
    "count": positive_int,
    "float": float,
    "seed": seed_type,
    "text": str,
    "names": _names,
}


def _study_argument(q: argparse.ArgumentParser, section: Section, argument: Argument) -> None:
    default = section.default(argument)
    dest = f"arg_{argument.name}"
    if argument.kind == "flag":
        q.add_argument(
            argument.flag, dest=dest, action="store_true", help=escape_help(argument.help)
        )
        return
    help = escape_help(f"{argument.help} ({shown(default)})" if default != () else argument.help)
    if argument.kind == "repeat":
        q.add_argument(
            argument.flag, dest=dest, action="append", default=[], metavar="MAZE", help=help
        )
        return
    q.add_argument(
        argument.flag,
        dest=dest,
        type=_STUDY_TYPES.get(argument.kind, str),
        choices=argument.choices or None,
        default=default,
        metavar=None if argument.choices else argument.name.upper(),
        help=help,
    )


#: The command line's spelling and reading of each study option a section may read beyond
#: the common ones (``StudyOptions.seed``, the bootstrap seed, has none: the default is fixed);
#: an option read as ``None`` is a flag (given: ``True``).
_STUDY_OPTIONS: Final[dict[str, tuple[str, Any, str]]] = {
    "paratopes": ("--paratopes", str, "NAMES"),
    "seed_salt": ("--seed-salt", int, "N"),
    "n_resamples": ("--resamples", positive_int, "N"),
    "mcap": ("--mcap", None, ""),
}


def add_parser(sub: Any) -> None:
    """``idiorust study``: one subcommand per section of the registry."""
    p = sub.add_parser(
        "study",
        help="robustness, mechanism and maze-family studies (report, CSVs, pictures)",
        description="Studies beyond the single draw of `reproduce`, each resumable through "
        "the store DIR/results.sqlite and writing DIR/study/SECTION/report.md, its CSVs and "
        "pictures. See docs/study.md.",
    )
    ssub = p.add_subparsers(dest="study_section", required=True, metavar="SECTION")
    defaults = {f.name: f.default for f in dataclasses.fields(StudyOptions)}
    for section in STUDY_SECTIONS.values():
        q = ssub.add_parser(section.name, help=section.help, description=section.description)
        for argument in section.arguments:
            _study_argument(q, section, argument)
        for name in section.reads:
            if name not in _STUDY_OPTIONS:
                continue
            flag, kind, metavar = _STUDY_OPTIONS[name]
            if kind is None:
                q.add_argument(
                    flag,
                    dest=f"option_{name}",
                    action="store_true",
                    default=None,
                    help=escape_help(OPTION_HELP[name]),
                )
                continue
            q.add_argument(
                flag,
                dest=f"option_{name}",
                type=kind,
                default=None,
                metavar=metavar,
                help=escape_help(f"{OPTION_HELP[name]} ({shown(defaults[name])})"),
            )
        _study_common(q)


def section_values(args: argparse.Namespace, section: Section) -> dict[str, Any]:
    """The section's arguments as parsed, by name (a repeated one as a tuple)."""
    values = {a.name: getattr(args, f"arg_{a.name}") for a in section.arguments}
    return {
        a.name: tuple(values[a.name]) if a.kind == "repeat" else values[a.name]
        for a in section.arguments
    }


def options_from_args(args: argparse.Namespace) -> StudyOptions:
    """A study's options from the command line (the engine comes later, once the input is
    checked)."""
    overrides: dict[str, object] = dict(fixed_params(args.set, args.variant, preset=args.preset))
    if args.exact:
        overrides["exact"] = True
    given: dict[str, Any] = {
        "params": Params().with_overrides(overrides, "study") if overrides else None,
        "threads": args.threads,
        "progress": not args.quiet,
        "make_plots": not args.no_plots,
    }
    for name in _STUDY_OPTIONS:
        value = getattr(args, f"option_{name}", None)
        if value is not None:
            given[name] = parse_paratopes(value) if name == "paratopes" else value
    return StudyOptions(**given)


def command(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    section = STUDY_SECTIONS[args.study_section]
    values = section_values(args, section)
    problem = section.conflict(values)
    if problem is not None:
        raise UsageError(problem)
    listing = section.listing(values)
    if listing is not None:
        for line in listing:
            print(line)
        return 0
    options = options_from_args(args)
    section.check(backend, values)  # bad input fails before an engine starts
    engine = make_engine(args)
    with contextlib.closing(engine):
        result = section.run(backend, args.out, values, dataclasses.replace(options, engine=engine))
    for line in section.summary(result):
        print(line)
    return 0
