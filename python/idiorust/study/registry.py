"""The sections of ``idiorust study`` as data (:data:`STUDY_SECTIONS`): each section's name,
what it is, its function, its arguments (each a keyword of the function, with the function's
own default unless it has none to take, and how a command line reads it), the checks made
before anything runs and the lines that summarise its result. The command line builds its
``study`` subcommands from this registry; a program can run a section by name
(:meth:`Section.run`). The options every section shares are a
:class:`~idiorust.study.options.StudyOptions`.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, Literal

import pandas as pd

from idiorust.engines.backend import Backend
from idiorust.study.factors import FACTOR_COLUMNS, factor_table, select_factors
from idiorust.study.fit import FITS, SAMPLERS, fit_study
from idiorust.study.mu import mu_optimum_study, rm_optimum_study
from idiorust.study.options import SECTION_OPTIONS, StudyOptions
from idiorust.study.robustness import SYSTEM_SETS
from idiorust.study.screen import screen_study
from idiorust.study.sections import (
    DEFAULT_FAMILY,
    MazeFamily,
    StudyResult,
    mazes_study,
    mechanisms_study,
    robustness_study,
)
from idiorust.study.sensitivity import default_settings, select_settings, sensitivity_study

__all__ = ["STUDY_SECTIONS", "Argument", "Section"]

#: How a command line reads an argument's value: ``count`` an integer >= 1, ``float``,
#: ``seed`` a seed, ``text`` as given, ``names`` comma-separated names (a tuple), ``choice``
#: one of the argument's choices, ``flag`` present or not, ``repeat`` a repeatable value (a
#: tuple).
Kind = Literal["count", "float", "seed", "text", "names", "choice", "flag", "repeat"]


class _FromFunction:
    def __repr__(self) -> str:
        return "the function's default"


#: An argument's default is its function's default for the keyword of its name.
FROM_FUNCTION: Final = _FromFunction()


@dataclass(frozen=True)
class Argument:
    """One argument of a section: ``--NAME`` (``option`` when spelled otherwise) with a
    value of ``kind``. ``default`` is the section function's default of keyword ``name``
    unless given (an argument the section turns into another keyword, such as a maze
    family's layouts, gives it from that keyword's default)."""

    name: str
    help: str
    kind: Kind = "text"
    choices: tuple[str, ...] = ()
    option: str | None = None
    default: Any = FROM_FUNCTION

    @property
    def flag(self) -> str:
        return self.option or f"--{self.name.replace('_', '-')}"


def _same(values: Mapping[str, Any]) -> dict[str, Any]:
    return dict(values)


def _nothing(backend: Backend, values: Mapping[str, Any]) -> None:
    return None


def _no_text(values: Mapping[str, Any]) -> None:
    return None


def _load_maze(backend: Backend, values: Mapping[str, Any]) -> None:
    backend.load_maze(values["maze"])  # a bad maze fails before anything runs


@dataclass(frozen=True)
class Section:
    """One section of ``idiorust study``. ``keywords`` turns the arguments' values into the
    function's keywords; ``check`` refuses bad input before anything runs; ``conflict`` names
    arguments that do not go together (a usage error); ``listing`` gives lines to print
    instead of running (``sensitivity --settings list``); ``summary`` the lines that say
    what a result holds."""

    name: str
    help: str
    description: str
    function: Callable[..., StudyResult]
    arguments: tuple[Argument, ...]
    summary: Callable[[StudyResult], list[str]]
    keywords: Callable[[Mapping[str, Any]], dict[str, Any]] = _same
    check: Callable[[Backend, Mapping[str, Any]], None] = _nothing
    conflict: Callable[[Mapping[str, Any]], str | None] = _no_text
    listing: Callable[[Mapping[str, Any]], list[str] | None] = _no_text

    @property
    def reads(self) -> tuple[str, ...]:
        """The options beyond the common ones the section reads
        (:data:`~idiorust.study.options.SECTION_OPTIONS`)."""
        return SECTION_OPTIONS[self.name][0]

    def default(self, argument: Argument) -> Any:
        """The argument's default: its own, or the function's for its keyword."""
        if argument.default is not FROM_FUNCTION:
            return argument.default
        return inspect.signature(self.function).parameters[argument.name].default

    def defaults(self) -> dict[str, Any]:
        """Every argument's default, by name."""
        return {a.name: self.default(a) for a in self.arguments}

    def run(
        self,
        backend: Backend,
        out: str | Path,
        values: Mapping[str, Any],
        options: StudyOptions,
    ) -> StudyResult:
        """Run the section with the arguments' ``values`` (any left out take their
        defaults)."""
        given = {**self.defaults(), **values}
        return self.function(backend, out, **self.keywords(given), options=options)


def _head(result: StudyResult) -> list[str]:
    return [
        f"report: {result.files['report.md']}",
        f"runs: {result.executed} executed, {result.reused} reused",
    ]


def _claims(result: StudyResult) -> list[str]:
    labels = result.tables.get("claims")
    if labels is None:
        return []
    return [f"claim {r['claim']} ({r['world']}): {r['label']}" for _, r in labels.iterrows()]


def _robustness_summary(result: StudyResult) -> list[str]:
    findings = [
        f"finding {r['finding']} ({r['world']}): {r['label']}"
        for _, r in result.tables["robustness"].iterrows()
    ]
    return [*_head(result), *findings, *_claims(result)]


def _claims_summary(result: StudyResult) -> list[str]:
    return [*_head(result), *_claims(result)]


def _mu_summary(result: StudyResult) -> list[str]:
    optima = [
        f"optimum {r['system']}: mu_stall {r['best']:g} [{r['low']:g}, {r['high']:g}]"
        for _, r in result.tables["optimum"].iterrows()
    ]
    return [*_head(result), *_claims(result), *optima]


def _rm_summary(result: StudyResult) -> list[str]:
    optima = [
        f"optimum {r['system']}: {r['best']:g} [{r['low']:g}, {r['high']:g}]"
        for name in ("mu-optimum", "weight-optimum")
        for _, r in result.tables[name].iterrows()
    ]
    return [*_head(result), *_claims(result), *optima]


def _sensitivity_summary(result: StudyResult) -> list[str]:
    flipped = [
        f"flipped: finding {r['finding']} ({r['world']}) under {r['setting']}: "
        f"{r['baseline_verdict']} -> {r['verdict']}"
        for _, r in result.tables["findings"].iterrows()
        if bool(r["flipped"])
    ]
    return [*_head(result), *flipped]


#: A generated maze family's arguments (mazes, sensitivity), defaults from the functions'
#: default family.
_FAMILY: Final = (
    Argument("layouts", "generated layouts", "names", default=DEFAULT_FAMILY.layouts),
    Argument("count", "mazes per layout", "count", default=DEFAULT_FAMILY.count),
    Argument("family_seed", "first generator seed", "seed", default=DEFAULT_FAMILY.seed),
)


def _family(values: Mapping[str, Any]) -> MazeFamily | None:
    if values["no_family"]:
        return None
    return MazeFamily(layouts=values["layouts"], count=values["count"], seed=values["family_seed"])


def _mazes_keywords(values: Mapping[str, Any]) -> dict[str, Any]:
    return {"family": _family(values), "mazes": values["mazes"], "runs": values["runs"]}


def _mazes_check(backend: Backend, values: Mapping[str, Any]) -> None:
    for maze in values["mazes"]:
        backend.load_maze(maze)


def _mazes_conflict(values: Mapping[str, Any]) -> str | None:
    if values["no_family"] and not values["mazes"]:
        return "--no-family needs at least one --maze"
    return None


def _settings(values: Mapping[str, Any]) -> list[str] | None:
    """``--settings``: ``all`` is every setting (None), else the names given."""
    text = str(values["settings"]).strip()
    return None if text == "all" else [x.strip() for x in text.split(",") if x.strip()]


def _sensitivity_keywords(values: Mapping[str, Any]) -> dict[str, Any]:
    return {"settings": _settings(values), "runs": values["runs"], "family": _family(values)}


def _sensitivity_check(backend: Backend, values: Mapping[str, Any]) -> None:
    names = _settings(values)
    if names is not None:
        select_settings(names)  # unknown names fail before anything runs


def _sensitivity_listing(values: Mapping[str, Any]) -> list[str] | None:
    if str(values["settings"]).strip() != "list":
        return None
    return [f"{s.name}\t{s.kind}\t{s.why}" for s in default_settings()]


def _target_check(backend: Backend, values: Mapping[str, Any]) -> None:
    from idiorust.stats.distance import read_target

    if values.get("target") is not None:
        read_target(values["target"])  # a bad target fails before anything runs


def _screen_keywords(values: Mapping[str, Any]) -> dict[str, Any]:
    return dict(values)


def _fit_keywords(values: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in values.items() if k != "list_factors"}


def _fit_check(backend: Backend, values: Mapping[str, Any]) -> None:
    _target_check(backend, values)
    if values.get("factors") is not None:
        select_factors(values["factors"], "--factors")


def _fit_listing(values: Mapping[str, Any]) -> list[str] | None:
    if not values.get("list_factors"):
        return None
    return ["\t".join(row) for row in [list(FACTOR_COLUMNS), *factor_table()]]


def _fit_summary(result: StudyResult) -> list[str]:
    lines = _head(result)
    for s in result.meta.get("summary", []):
        if "distance" in s:
            lines.append(f"fit {s['fit']}: distance {s['distance']:.3g} at {s['point']}")
        else:
            lines.append(f"fit {s['fit']}: {s['note']}")
    return lines


def _screen_summary(result: StudyResult) -> list[str]:
    table = result.tables["morris"]
    lines = _head(result)
    for output in pd.unique(table["output"]):
        hot = table[(table["output"] == output) & table["influential"]]["factor"]
        lines.append(f"{output}: influential {', '.join(map(str, hot)) or 'none'}")
    return lines


_MAZE: Final = Argument("maze", "builtin maze name or maze file")
_WORLD: Final = Argument("world", "world name in the store")

#: Every section of ``idiorust study``, in the order ``make study`` runs them.
STUDY_SECTIONS: Final[dict[str, Section]] = {
    s.name: s
    for s in (
        Section(
            "robustness",
            help="the protocol in disjoint seed blocks: each finding's share, pooled verdict, "
            "label",
            description="Run the paper's protocol in --blocks disjoint seed blocks of --size runs "
            "per system and world (block 0: the protocol's own seeds) and label each finding "
            "robust, fragile, refuted or inconclusive; effect sizes per block and pooled.",
            function=robustness_study,
            arguments=(
                Argument("blocks", "seed blocks", "count"),
                Argument("size", "runs per system per block", "count"),
                Argument(
                    "systems",
                    "all: every system in both worlds; paper: the protocol's systems only",
                    "choice",
                    choices=SYSTEM_SETS,
                ),
            ),
            summary=_robustness_summary,
        ),
        Section(
            "mechanisms",
            help="full logs of every system: alternative ranks, limit cycles, lock-ins, memory",
            description="Run --runs full-logged runs per system in one world, stream the logs "
            "to DIR/study/mechanisms/logs (Parquet) and analyse them: the S1 rank of the "
            "alternatives by condition with their RL success rate, limit cycles, lock-ins, the "
            "concentration memory, per paratope and per course segment.",
            function=mechanisms_study,
            arguments=(
                Argument("runs", "runs per system", "count"),
                _MAZE,
                _WORLD,
                Argument("cycle_k", "limit-cycle window", "count"),
                Argument("lock_k", "lock-in length", "count"),
                Argument("decay", "usage trace decay", "float"),
            ),
            check=_load_maze,
            summary=_claims_summary,
        ),
        Section(
            "mazes",
            help="M1's design on a family of generated mazes: each claim per maze and pooled",
            description="Generate --count mazes of each --layouts (seeded; every one passes the "
            "course check), add any --maze given, run every system --runs times on each and "
            "report each claim per maze and pooled over the mazes.",
            function=mazes_study,
            arguments=(
                *_FAMILY,
                Argument("no_family", "only the --maze mazes", "flag", default=False),
                Argument(
                    "mazes",
                    "a builtin maze or maze file to add (repeatable)",
                    "repeat",
                    option="--maze",
                ),
                Argument("runs", "runs per system", "count"),
            ),
            keywords=_mazes_keywords,
            check=_mazes_check,
            conflict=_mazes_conflict,
            summary=_claims_summary,
        ),
        Section(
            "mu",
            help="the stall mu optimum of R7-R9: a sweep of the stall mu rate, the optimum's "
            "interval",
            description="Sweep the stall mu rate of each system (the free rate fixed, or tied so "
            "the overall rate stays at the paper's 20%), --runs runs per cell, and locate the "
            "optimum of mean F with a bootstrap interval. See docs/optimum.md.",
            function=mu_optimum_study,
            arguments=(
                Argument("systems", "systems swept", "names"),
                Argument("mu_stall", "stall mu rates, percent: a,b,c or start:stop:step"),
                Argument("free", "free mu rate", "choice", choices=("fixed", "tied")),
                Argument("runs", "runs per cell", "count"),
                _MAZE,
                _WORLD,
            ),
            check=_load_maze,
            summary=_mu_summary,
        ),
        Section(
            "rm",
            help="RM's optimum: its stall mu rate with and without memory and similarity, its "
            "weights",
            description="Sweep RM's stall mu rate as built and without memory and similarity "
            "(their weights 0), and each of its weights with the others at their defaults, "
            "--runs runs per cell; locate each sweep's optimum of mean F with a bootstrap "
            "interval. See docs/optimum.md.",
            function=rm_optimum_study,
            arguments=(
                Argument("mu_stall", "stall mu rates, percent: a,b,c or start:stop:step"),
                Argument("weights", "the weights swept one at a time", "names"),
                Argument("weight_values", "each weight's values: a,b,c or start:stop:step"),
                Argument("runs", "runs per cell", "count"),
                _MAZE,
                _WORLD,
            ),
            check=_load_maze,
            summary=_rm_summary,
        ),
        Section(
            "sensitivity",
            help="each variant and ablation against I_D vs R8 / best R and findings 1, 5, 8",
            description="Run the same design under every model variant's alternative, the "
            "network's ablations and a few numeric settings (`--settings list` names them): "
            "every table system --runs times in M1 and M2 and at least --runs times over a "
            "family of generated mazes; report I_D against R8 and the best R (A12, mean F "
            "difference, Holm-corrected p) and whether findings 1, 5 and 8 flip. See "
            "docs/study.md.",
            function=sensitivity_study,
            arguments=(
                Argument("runs", "runs per system", "count"),
                Argument(
                    "settings",
                    "comma-separated setting names, all, or list to print them",
                    default="all",
                ),
                *_FAMILY,
                Argument("no_family", "M1 and M2 only", "flag", default=False),
            ),
            keywords=_sensitivity_keywords,
            check=_sensitivity_check,
            listing=_sensitivity_listing,
            summary=_sensitivity_summary,
        ),
        Section(
            "screen",
            help="Morris screening of the open choices: mu* and sigma per factor, the noise floor",
            description="Run Morris elementary effects (SALib) over the declared factor space "
            "(`idiorust study fit --list-factors`): --trajectories trajectories, each point the "
            "paper's protocol in --blocks disjoint seed blocks; mu* and sigma of each factor for "
            "the distance to the target, I_D vs R8's A12 in M1 and M2, I_D's mean T and phi, "
            "against the noise floor. Needs the fit extra. See docs/fit.md.",
            function=screen_study,
            arguments=(
                Argument("trajectories", "Morris trajectories", "count"),
                Argument("levels", "grid levels", "count"),
                Argument("blocks", "seed blocks per point (>= 2)", "count"),
                Argument("size", "runs per system and world per block", "count"),
                Argument("target", "a CSV in table5.csv's schema (default: the paper's Table 5)"),
            ),
            keywords=_screen_keywords,
            check=_target_check,
            summary=_screen_summary,
        ),
        Section(
            "fit",
            help="calibrate the open choices to a published table (Optuna), confirm on "
            "held-out seeds",
            description="Search the factor space for the points closest to the target with "
            "Optuna (successive halving over seed blocks), in three fits: the shared factors "
            "against R1-R9's rows, I_D's own against I_D's rows, and all jointly; then label "
            "findings 1-8 and the claims at each best point on held-out seed blocks. Resumable "
            "(DIR/fit.sqlite). Needs the fit extra. See docs/fit.md.",
            function=fit_study,
            arguments=(
                Argument(
                    "fits",
                    f"comma-separated fits among {', '.join(n for n, _, _ in FITS)}",
                    "names",
                ),
                Argument("trials", "trials per fit", "count"),
                Argument("factors", "comma-separated factors searched (default: all)", "names"),
                Argument("target", "a CSV in table5.csv's schema (default: the paper's Table 5)"),
                Argument("sampler", "Optuna's sampler", "choice", choices=SAMPLERS),
                Argument("size", "runs per system and world per block", "count"),
                Argument("confirm_blocks", "held-out seed blocks of the confirmation", "count"),
                Argument("list_factors", "print the factor space and stop", "flag", default=False),
            ),
            keywords=_fit_keywords,
            check=_fit_check,
            listing=_fit_listing,
            summary=_fit_summary,
        ),
    )
}
