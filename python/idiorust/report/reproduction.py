"""The reproduction report: Tables 5 and 6 ours vs the paper's, the paper's eight findings
tested one by one with explicit criteria, the plots, and where our results differ.

:func:`classify_findings` applies the criteria (each :class:`Finding` carries its rule as
text, printed in the report, and as code); :func:`render_report` writes the Markdown;
:func:`write_outputs` writes everything ``idiorust reproduce`` leaves in its directory.

Common rules of the criteria
----------------------------
* A finding needs every system it names in the world with at least :data:`MIN_RUNS` runs;
  otherwise it is *inconclusive*.
* "Significant" means a Student's one-tailed level >= 99.0 (the paper's test and threshold);
  Welch's level is shown beside it. An n/a level (zero variance on both sides) makes a
  criterion that needs it *inconclusive*, unless another part already fails.
* "About x%" means within :data:`MU_TOLERANCE` percentage points of x.
* Findings 1-5 are claims about one of the paper's worlds (1-4: M1, 5: M2) and are evaluated
  on that world only: a world is the paper's when it has the paper's name and runs the
  paper's maze (M1 in ``m1``, M2 in ``m2``, the builtins). There they are decided whatever
  else the world runs (a missing named system makes them *inconclusive*); a plan without
  that world does not get them. Findings 6-8 are claims about systems and are evaluated on
  every world running the systems they name; the paper's figures are quoted beside ours on
  the paper's worlds only.
* The report only reads runs: the logged runs behind the maze and concentration plots are
  chosen here (:func:`plot_requests`) but run by the caller and passed in
  (:class:`LoggedRun`).
"""

from __future__ import annotations

import datetime as _dt
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Final

import pandas as pd

from idiorust._utils.files import output_path, safe_name
from idiorust._utils.markdown import fixed, md_table, published, published_level
from idiorust.build import build_line
from idiorust.errors import ConfigError
from idiorust.paper import (
    ABOUT_TOLERANCE,
    ID_DIFFERENCE_RATE,
    ID_STALL_DIFFERENCE_RATE,
    ID_STALL_DIFFERENCE_RATE_APPROX,
    SIGNIFICANCE_LEVEL,
    TABLE5,
    TABLE6,
    TARGET_MU,
    WORLD_MAZES,
    PaperRow,
    is_paper_world,
    paper_implied_phi,
    paper_phi,
    significant_pairs,
)
from idiorust.plan.plans import PAPER_RUNS
from idiorust.stats import inference
from idiorust.stats import tables as stats
from idiorust.stats.common import ALPHA, METRICS
from idiorust.stats.labels import LABELS
from idiorust.systems import PROBABILISTIC_SYSTEMS, STALL_MU_THEORETICAL, STALL_SYSTEMS
from idiorust.viz import plots

if TYPE_CHECKING:
    import numpy as np

    from idiorust.plan.plans import RunRequest
    from idiorust.runs.runner import PlanResult

__all__ = [
    "FINDINGS",
    "MIN_RUNS",
    "MU_TOLERANCE",
    "PAPER_MAZES",
    "POWER_EFFECTS",
    "ROBUSTNESS_REQUIRED",
    "Analysis",
    "Finding",
    "FindingResult",
    "LoggedRun",
    "Outputs",
    "Verdict",
    "classify_findings",
    "plot_requests",
    "read_robustness",
    "render_report",
    "write_outputs",
]

#: Fewest runs per named system for a finding to be decided.
MIN_RUNS: Final = 2
#: "About x%" = within this many percentage points.
MU_TOLERANCE: Final = ABOUT_TOLERANCE
TEN_SYSTEMS: Final = ("ID", *PROBABILISTIC_SYSTEMS)
#: The paper's worlds and their mazes: a world of ours is the paper's when both match.
PAPER_MAZES: Final[Mapping[str, str]] = WORLD_MAZES
#: The true effects (Cohen's d) whose power the report states for one draw.
POWER_EFFECTS: Final = (0.5, 0.8, 1.2)
#: The effect and the power the report sizes a design for.
DESIGN_EFFECT: Final = 0.8
DESIGN_POWER: Final = 0.8
#: The columns of a robustness table (``idiorust.study.robustness.robustness``) the report reads.
ROBUSTNESS_REQUIRED: Final = (
    "finding",
    "world",
    "blocks",
    "holds_blocks",
    "share",
    "pooled_verdict",
    "label",
)
#: How to get a robustness table, for a report without one.
ROBUSTNESS_HOWTO: Final = (
    "No robustness study is cited: `idiorust study robustness --out DIR` runs the protocol "
    "in disjoint seed blocks and writes `DIR/study/robustness/robustness.csv`; "
    "`idiorust reproduce --robustness FILE` cites its labels beside each verdict."
)


class Verdict(StrEnum):
    HOLDS = "holds"
    DOES_NOT_HOLD = "does not hold"
    INCONCLUSIVE = "inconclusive"


@dataclass(frozen=True)
class FindingResult:
    """One finding on one world."""

    number: int
    world: str
    verdict: Verdict
    ours: str
    paper: str


@dataclass
class Analysis:
    """Everything the findings and the report need, computed once from a frame of runs."""

    frame: pd.DataFrame
    runs: pd.DataFrame = field(init=False)
    summary: pd.DataFrame = field(init=False)
    tests: pd.DataFrame = field(init=False)
    mechanism: pd.DataFrame = field(init=False)
    worlds: pd.DataFrame = field(init=False)
    t5: pd.DataFrame = field(init=False)
    t6: pd.DataFrame = field(init=False)
    _findings: list[FindingResult] | None = field(init=False, default=None, repr=False)
    _indexes: dict[str, dict[tuple[object, ...], int]] = field(
        init=False, default_factory=dict, repr=False
    )
    _table_systems: dict[str, list[str]] = field(init=False, default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self.runs = stats.add_fitness(self.frame)
        self.summary = stats.system_summary(self.runs)
        self.tests = stats.significance_tests(self.runs)
        self.mechanism = stats.mechanism_table(self.runs)
        self.worlds = stats.world_table(self.runs)
        self.t5 = stats.table5(self.runs)
        self.t6 = stats.table6_from_tests(self.tests)

    def world_names(self) -> list[str]:
        return [str(w) for w in pd.unique(self.runs["world"])]

    def paper_world(self, world: str) -> str | None:
        """``world`` if it is one of the paper's worlds (its name, and its maze when the
        frame says, see :data:`PAPER_MAZES`), else ``None``."""
        mazes = None
        if "maze" in self.runs.columns:
            mazes = set(self.runs.loc[self.runs["world"] == world, "maze"].astype(str))
        return world if is_paper_world(world, mazes) else None

    @property
    def findings(self) -> list[FindingResult]:
        """:func:`classify_findings` of this analysis (computed once)."""
        if self._findings is None:
            self._findings = classify_findings(self)
        return self._findings

    # The findings look rows up thousands of times: by position through indexes built once
    # (the first row of each key, as a boolean selection's first match would be).
    def _index(
        self, name: str, frame: pd.DataFrame, keys: Sequence[str]
    ) -> dict[tuple[object, ...], int]:
        if name not in self._indexes:
            index: dict[tuple[object, ...], int] = {}
            for i, key in enumerate(zip(*(frame[k].tolist() for k in keys), strict=True)):
                index.setdefault(key, i)
            self._indexes[name] = index
        return self._indexes[name]

    def _at(
        self,
        name: str,
        frame: pd.DataFrame,
        keys: Sequence[str],
        key: tuple[object, ...],
        column: str,
    ) -> float:
        i = self._index(name, frame, keys).get(key)
        return math.nan if i is None else float(frame[column].iat[i])

    def table_systems(self, world: str) -> list[str]:
        if world not in self._table_systems:
            rows = self.summary[(self.summary["world"] == world) & ~self.summary["baseline"]]
            self._table_systems[world] = [str(s) for s in rows["system"]]
        return list(self._table_systems[world])

    def runs_of(self, world: str, system: str) -> int:
        runs = self._at("summary", self.summary, ("world", "system"), (world, system), "runs")
        return 0 if math.isnan(runs) else int(runs)

    def mean(self, world: str, system: str, column: str) -> float:
        return self._at("summary", self.summary, ("world", "system"), (world, system), column)

    def mech(self, world: str, system: str, column: str) -> float:
        return self._at("mechanism", self.mechanism, ("world", "system"), (world, system), column)

    def level(self, world: str, system: str, metric: str, test: str = "student") -> float:
        keys = ("world", "system", "metric")
        return self._at("tests", self.tests, keys, (world, system, metric), f"{test}_level")

    def missing(self, world: str, systems: Sequence[str]) -> list[str]:
        """Named systems absent from the world's table systems or with too few runs."""
        present = set(self.table_systems(world))
        return [s for s in systems if s not in present or self.runs_of(world, s) < MIN_RUNS]


def _num(value: object) -> float:
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return math.nan


Evaluate = Callable[[Analysis, str], tuple[Verdict, str, str]]


@dataclass(frozen=True)
class Finding:
    """One of the paper's findings. With a ``paper_world`` it is evaluated on that world of
    the paper only; without, on every world ``applies`` accepts."""

    number: int
    claim: str
    criterion: str
    paper_world: str | None
    evaluate: Evaluate
    applies: Callable[[Analysis, str], bool] | None = None


def _inconclusive_missing(missing: Sequence[str]) -> tuple[Verdict, str, str]:
    return (
        Verdict.INCONCLUSIVE,
        f"not enough data: {', '.join(missing)} missing or with fewer than {MIN_RUNS} runs",
        "",
    )


def _paper_row(a: Analysis, world: str, system: str) -> PaperRow | None:
    """The paper's Table 5 row for ``system`` in ``world`` if ``world`` is the paper's."""
    paper = a.paper_world(world)
    return None if paper is None else TABLE5.get((paper, system))


# -- finding 1 -------------------------------------------------------------------------------


def _f1(a: Analysis, world: str) -> tuple[Verdict, str, str]:
    if missing := a.missing(world, TEN_SYSTEMS):
        return _inconclusive_missing(missing)
    parts, paper_parts, ok = [], [], True
    others = [s for s in TEN_SYSTEMS if s != "ID"]
    prow = {s: TABLE5.get((world, s)) for s in TEN_SYSTEMS}
    for metric in ("T", "sigma", "F"):
        mine = a.mean(world, "ID", metric)
        best = min(others, key=lambda s: a.mean(world, s, metric))
        other = a.mean(world, best, metric)
        ok = ok and mine < other
        parts.append(f"{metric}: I_D {fixed(mine)} vs best other {best} {fixed(other)}")
        if all(prow.values()):
            pbest = min(others, key=lambda s: getattr(prow[s], metric))
            paper_parts.append(
                f"{metric}: I_D {published(getattr(prow['ID'], metric))} vs {pbest} "
                f"{published(getattr(prow[pbest], metric))}"
            )
    verdict = Verdict.HOLDS if ok else Verdict.DOES_NOT_HOLD
    return verdict, "; ".join(parts), "; ".join(paper_parts)


# -- finding 2 -------------------------------------------------------------------------------


def _f2(a: Analysis, world: str) -> tuple[Verdict, str, str]:
    if missing := a.missing(world, TEN_SYSTEMS):
        return _inconclusive_missing(missing)
    claimed = significant_pairs(world)
    sig = [pair for pair, s in claimed.items() if s]
    exceptions = [pair for pair, s in claimed.items() if not s]
    failed, na = [], []
    for system, metric in sig:
        level = a.level(world, system, metric)
        if math.isnan(level):
            na.append(f"{system} {metric}")
        elif level < SIGNIFICANCE_LEVEL:
            failed.append(f"{system} {metric} {fixed(level)}")
    welch_ok = sum(a.level(world, s, m, "welch") >= SIGNIFICANCE_LEVEL for s, m in sig)
    exc_text = ", ".join(
        f"{s} {m} {fixed(a.level(world, s, m))}"
        + (" (significant here)" if a.level(world, s, m) >= SIGNIFICANCE_LEVEL else "")
        for s, m in exceptions
    )
    n_ok = len(sig) - len(failed) - len(na)
    ours = (
        f"{n_ok} of the {len(sig)} pairs the paper finds significant are significant here "
        f"(Student; Welch: {welch_ok})"
    )
    if failed:
        ours += f"; not significant: {', '.join(failed)}"
    if na:
        ours += f"; n/a: {', '.join(na)}"
    ours += f"; the paper's exceptions: {exc_text}"
    paper = "exceptions: " + ", ".join(
        f"{s} {m} {published_level(TABLE6[(world, s)].get(m))}" for s, m in exceptions
    )
    if failed:
        return Verdict.DOES_NOT_HOLD, ours, paper
    if na:
        return Verdict.INCONCLUSIVE, ours, paper
    return Verdict.HOLDS, ours, paper


# -- finding 3 -------------------------------------------------------------------------------


def _f3(a: Analysis, world: str) -> tuple[Verdict, str, str]:
    if missing := a.missing(world, TEN_SYSTEMS):
        return _inconclusive_missing(missing)
    good = a.mean(world, "ID", "good_pct")
    bad = a.mean(world, "ID", "bad_pct")
    others = [s for s in a.table_systems(world) if s != "ID"]
    best = max(others, key=lambda s: a.mean(world, s, "good_pct"))
    best_good = a.mean(world, best, "good_pct")
    ok = good >= best_good and bad == 0.0
    tie = " (tied)" if good == best_good else ""
    ours = (
        f"I_D good {fixed(good, 0)}%, bad {fixed(bad, 0)}%; most good runs among the others: "
        f"{best} {fixed(best_good, 0)}%{tie}"
    )
    p = TABLE5[(world, "ID")]
    paper = f"I_D good {published(p.good)}%, bad {published(p.bad)}%"
    return (Verdict.HOLDS if ok else Verdict.DOES_NOT_HOLD), ours, paper


# -- finding 4 -------------------------------------------------------------------------------


def _rank_by_f(a: Analysis, world: str) -> list[str]:
    return sorted(a.table_systems(world), key=lambda s: a.mean(world, s, "F"))


def _f4(a: Analysis, world: str) -> tuple[Verdict, str, str]:
    if missing := a.missing(world, TEN_SYSTEMS):
        return _inconclusive_missing(missing)
    best = stats.best_probabilistic_system(a.runs, world)
    ranking = _rank_by_f(a, world)
    r8_rank = ranking.index("R8") + 1
    ours = (
        f"best probabilistic system by mean F: {best} (F {fixed(a.mean(world, str(best), 'F'))});"
        f" R8 F {fixed(a.mean(world, 'R8', 'F'))}, rank {r8_rank} of {len(ranking)} overall"
    )
    paper_rank = sorted(TEN_SYSTEMS, key=lambda s: TABLE5[(world, s)].F)
    paper = (
        f"R8 F {published(TABLE5[(world, 'R8')].F)}, rank {paper_rank.index('R8') + 1} of "
        f"{len(paper_rank)}"
    )
    return (Verdict.HOLDS if best == "R8" else Verdict.DOES_NOT_HOLD), ours, paper


# -- finding 5 -------------------------------------------------------------------------------


def _f5(a: Analysis, world: str) -> tuple[Verdict, str, str]:
    if missing := a.missing(world, ("ID", "R8")):
        return _inconclusive_missing(missing)
    levels = {m: a.level(world, "R8", m) for m in ("T", "sigma", "F")}
    welch = {m: a.level(world, "R8", m, "welch") for m in ("T", "sigma", "F")}
    id_good, id_bad = a.mean(world, "ID", "good_pct"), a.mean(world, "ID", "bad_pct")
    r8_good = a.mean(world, "R8", "good_pct")
    ours = (
        f"levels T {fixed(levels['T'])}, sigma {fixed(levels['sigma'])}, F {fixed(levels['F'])} "
        f"(Welch {fixed(welch['T'])}, {fixed(welch['sigma'])}, {fixed(welch['F'])}); I_D good "
        f"{fixed(id_good, 0)}% (R8 {fixed(r8_good, 0)}%), bad {fixed(id_bad, 0)}%"
    )
    pl, pid, pr8 = TABLE6[(world, "R8")], TABLE5[(world, "ID")], TABLE5[(world, "R8")]
    paper = (
        f"levels T {published_level(pl.T)}, sigma {published_level(pl.sigma)}, "
        f"F {published_level(pl.F)}; I_D good {published(pid.good)}% "
        f"(R8 {published(pr8.good)}%), bad {published(pid.bad)}%"
    )
    checks = [
        levels["sigma"] >= SIGNIFICANCE_LEVEL,
        levels["F"] >= SIGNIFICANCE_LEVEL,
        id_bad == 0.0,
        id_good > r8_good,
    ]
    if all(checks):
        return Verdict.HOLDS, ours, paper
    if (math.isnan(levels["sigma"]) or math.isnan(levels["F"])) and all(checks[2:]):
        return Verdict.INCONCLUSIVE, ours, paper
    return Verdict.DOES_NOT_HOLD, ours, paper


# -- finding 6 -------------------------------------------------------------------------------


def _f6(a: Analysis, world: str) -> tuple[Verdict, str, str]:
    systems = [s for s in a.table_systems(world) if s in PROBABILISTIC_SYSTEMS]
    systems = [s for s in systems if a.runs_of(world, s) >= MIN_RUNS]
    if not systems:
        return _inconclusive_missing(["every probabilistic system"])
    mus = {s: a.mean(world, s, "mu") for s in systems}
    outside = [s for s, v in mus.items() if math.isnan(v) or abs(v - TARGET_MU) > MU_TOLERANCE]
    ours = ", ".join(f"{s} {fixed(v)}%" for s, v in mus.items())
    paper_rows = [(s, _paper_row(a, world, s)) for s in systems]
    paper = ", ".join(f"{s} {published(r.mu)}%" for s, r in paper_rows if r is not None)
    if outside:
        return Verdict.DOES_NOT_HOLD, ours + f" (outside: {', '.join(outside)})", paper
    return Verdict.HOLDS, ours, paper


# -- finding 7 -------------------------------------------------------------------------------


def _f7(a: Analysis, world: str) -> tuple[Verdict, str, str]:
    if missing := a.missing(world, ("ID",)):
        return _inconclusive_missing(missing)
    overall = a.mech(world, "ID", "mu")
    stall = a.mech(world, "ID", "mu_stall_pct")
    recent = a.mech(world, "ID", "mu_stall_recent_pct")
    ours = (
        f"overall {fixed(overall)}%, in stall {fixed(stall)}% (stalled now or at the previous "
        f"iteration: {fixed(recent)}%)"
    )
    prow = _paper_row(a, world, "ID")
    paper = (
        f"overall {published(prow.mu) if prow else '~' + published(TARGET_MU)}%, in stall "
        f"~{published(ID_STALL_DIFFERENCE_RATE_APPROX)}% ({published(ID_STALL_DIFFERENCE_RATE)}%)"
    )
    if math.isnan(stall):
        return Verdict.INCONCLUSIVE, ours + " (no stall iterations)", paper
    ok = (
        abs(overall - TARGET_MU) <= MU_TOLERANCE
        and abs(stall - ID_STALL_DIFFERENCE_RATE_APPROX) <= MU_TOLERANCE
    )
    return (Verdict.HOLDS if ok else Verdict.DOES_NOT_HOLD), ours, paper


# -- finding 8 -------------------------------------------------------------------------------


def _f8(a: Analysis, world: str) -> tuple[Verdict, str, str]:
    trio = STALL_SYSTEMS
    if missing := a.missing(world, trio):
        return _inconclusive_missing(missing)
    f = {s: a.mean(world, s, "F") for s in trio}
    mu = {s: a.mech(world, s, "mu_stall_recent_pct") for s in trio}
    ours = "; ".join(
        f"{s} F {fixed(f[s])} (stall mu {fixed(mu[s])}%, "
        f"Table 4: {published(STALL_MU_THEORETICAL[s])}%)"
        for s in trio
    )
    prows = {s: _paper_row(a, world, s) for s in trio}
    paper = (
        "; ".join(f"{s} F {published(r.F)}" for s, r in prows.items() if r is not None)
        if all(prows.values())
        else ""
    )
    ok = f["R8"] < f["R7"] < f["R9"]
    return (Verdict.HOLDS if ok else Verdict.DOES_NOT_HOLD), ours, paper


def _with(*systems: str) -> Callable[[Analysis, str], bool]:
    def applies(a: Analysis, world: str) -> bool:
        return set(systems) <= set(a.table_systems(world))

    return applies


FINDINGS: Final = (
    Finding(
        1,
        "M1: I_D has the lowest mean T, sigma and F of the ten systems.",
        "holds if I_D's mean T, mean sigma and mean F are each strictly below those of every "
        "one of R1-R9; does not hold otherwise.",
        "M1",
        _f1,
    ),
    Finding(
        2,
        "M1: I_D is better than every R system at >= 99% on T, sigma and F, except R8 (all "
        "three), R7 (sigma) and R9 (T).",
        "holds if every (system, metric) pair with a Table 6 level >= 99% has a Student's "
        "level >= 99.0 here; does not hold if one of them is below; inconclusive if one is "
        "n/a. The paper's exceptions are listed with our levels but do not decide the verdict.",
        "M1",
        _f2,
    ),
    Finding(
        3,
        f"M1: I_D has the most good runs (paper {TABLE5[('M1', 'ID')].good:g}%) and no bad runs.",
        "holds if I_D's share of good runs is at least every other table system's (ties "
        "allowed, and said) and I_D has no bad run; does not hold otherwise.",
        "M1",
        _f3,
    ),
    Finding(
        4,
        "M1: R8 is the best probabilistic system by mean F (second overall).",
        "holds if R8 has the lowest mean F of R1-R9 (ties to the earlier system); the overall "
        "rank is reported; does not hold otherwise.",
        "M1",
        _f4,
    ),
    Finding(
        5,
        f"M2: I_D beats R8 at >= {SIGNIFICANCE_LEVEL:g}% on sigma and F (T almost: "
        f"{TABLE6[('M2', 'R8')].T:.1f}%); I_D {TABLE5[('M2', 'ID')].good:g}% good, "
        f"{TABLE5[('M2', 'ID')].bad:g}% bad.",
        "holds if R8 vs I_D has Student's levels >= 99.0 on sigma and on F, I_D has no bad "
        "run and a larger share of good runs than R8; inconclusive if a level is n/a and the "
        "rest holds; does not hold otherwise. The T level is reported.",
        "M2",
        _f5,
    ),
    Finding(
        6,
        f"Every R system's observed mu rate is about {TARGET_MU:g}%.",
        f"holds if every probabilistic system's mean mu rate is within {MU_TOLERANCE:g} "
        f"points of {TARGET_MU:g}%; does not hold otherwise.",
        None,
        _f6,
        lambda a, w: any(s in PROBABILISTIC_SYSTEMS for s in a.table_systems(w)),
    ),
    Finding(
        7,
        f"I_D's idiotypic difference rate is about {ID_DIFFERENCE_RATE:g}% overall and about "
        f"{ID_STALL_DIFFERENCE_RATE_APPROX:g}% ({ID_STALL_DIFFERENCE_RATE:g}%) in stall.",
        f"holds if I_D's mean mu rate is within {MU_TOLERANCE:g} points of {TARGET_MU:g}% "
        f"and its mean mu rate over stalled iterations (stalled now) within {MU_TOLERANCE:g} "
        f"points of {ID_STALL_DIFFERENCE_RATE_APPROX:g}%; inconclusive without stall "
        "iterations; does not hold otherwise.",
        None,
        _f7,
        _with("ID"),
    ),
    Finding(
        8,
        f"R7 ({STALL_MU_THEORETICAL['R7']:g}% stall mu) is worse than R8 "
        f"({STALL_MU_THEORETICAL['R8']:g}%), and R9 ({STALL_MU_THEORETICAL['R9']:g}%) is worse "
        "than both: the stall mu rate has an optimum for these schemes.",
        "holds if mean F orders R8 < R7 < R9; does not hold otherwise. The observed stall mu "
        "(stalled now or at the previous iteration, R7-R9's condition) is reported.",
        None,
        _f8,
        _with(*STALL_SYSTEMS),
    ),
)


def _applies(finding: Finding, a: Analysis, world: str) -> bool:
    if finding.paper_world is not None:
        return a.paper_world(world) == finding.paper_world
    return finding.applies is None or finding.applies(a, world)


def classify_findings(analysis: Analysis | pd.DataFrame) -> list[FindingResult]:
    """Every finding on every world it applies to: findings 1-5 on the paper's world they
    are about (whatever else it runs), findings 6-8 on every world running their systems."""
    a = analysis if isinstance(analysis, Analysis) else Analysis(analysis)
    out: list[FindingResult] = []
    for finding in FINDINGS:
        for world in a.world_names():
            if _applies(finding, a, world):
                verdict, ours, paper = finding.evaluate(a, world)
                out.append(FindingResult(finding.number, world, verdict, ours, paper))
    return out


# -- rendering --------------------------------------------------------------------------------


def _sys_label(system: str, baseline: bool) -> str:
    return f"{system} (baseline)" if baseline else system


def _table5_md(t5: pd.DataFrame) -> str:
    headers = [
        "World",
        "System",
        "Runs",
        "Completed %",
        "T",
        "T paper",
        "sigma",
        "sigma paper",
        "F",
        "F paper",
        "F paper recomputed",
        "mu %",
        "mu % paper",
        "Good %",
        "Good % paper",
        "Bad %",
        "Bad % paper",
    ]
    rows = []
    for r in t5.itertuples(index=False):
        rows.append(
            [
                str(r.world),
                _sys_label(str(r.system), bool(r.baseline)),
                str(r.runs),
                fixed(r.completed_pct, 0),
                fixed(r.T),
                published(r.T_paper),
                fixed(r.sigma),
                published(r.sigma_paper),
                fixed(r.F),
                published(r.F_paper),
                published_level(r.F_paper_recomputed),
                fixed(r.mu),
                published(r.mu_paper),
                fixed(r.good_pct, 0),
                published(r.good_pct_paper),
                fixed(r.bad_pct, 0),
                published(r.bad_pct_paper),
            ]
        )
    return md_table(headers, rows)


def _table6_md(t6: pd.DataFrame) -> str:
    headers = ["World", "System", "T", "T paper", "sigma", "sigma paper", "F", "F paper"]
    rows = []
    for r in t6.to_dict("records"):
        row = [str(r["world"]), str(r["system"])]
        for m in METRICS:
            row += [f"{fixed(r[m])} ({fixed(r[f'{m}_welch'])})", published_level(r[f"{m}_paper"])]
        rows.append(row)
    return md_table(headers, rows)


def _mechanism_md(mech: pd.DataFrame) -> str:
    headers = [
        "World",
        "System",
        "Stall share %",
        "Stalled iterations",
        "mu %",
        "mu stall %",
        "mu stall now/prev %",
        "mu free %",
        "RL success alt, stall %",
        "RL success alt, free %",
        "RL success alpha, stall %",
        "RL success alpha, free %",
    ]
    rows = [
        [
            str(r.world),
            str(r.system),
            fixed(r.stall_share),
            fixed(r.stalled_iterations),
            fixed(r.mu),
            fixed(r.mu_stall_pct),
            fixed(r.mu_stall_recent_pct),
            fixed(r.mu_free_pct),
            fixed(r.rl_success_alt_stall),
            fixed(r.rl_success_alt_free),
            fixed(r.rl_success_alpha_stall),
            fixed(r.rl_success_alpha_free),
        ]
        for r in mech.itertuples(index=False)
    ]
    return md_table(headers, rows)


def _worlds_md(worlds: pd.DataFrame) -> str:
    headers = [
        "World",
        "Table runs",
        "Mean T",
        "Mean sigma",
        "phi",
        "phi paper (recomputed)",
        "Mean F",
        "90th pct F",
        "Good",
        "Bad",
    ]
    rows = []
    for r in worlds.itertuples(index=False):
        phi = "undefined (mean sigma = 0: F = T/2)" if r.sigma_zero else fixed(r.phi, 3)
        rows.append(
            [
                str(r.world),
                str(r.runs),
                fixed(r.mean_T),
                fixed(r.mean_sigma),
                phi,
                fixed(r.phi_paper_recomputed, 3),
                fixed(r.mean_F),
                fixed(r.p90_F),
                str(r.good),
                str(r.bad),
            ]
        )
    return md_table(headers, rows)


def differences(a: Analysis, findings: Sequence[FindingResult]) -> list[str]:
    """Plain statements of where our results differ from the paper's, one per topic."""
    out: list[str] = []
    for f in findings:
        if f.verdict != Verdict.HOLDS:
            out.append(f"Finding {f.number} {f.verdict} on {f.world}: {f.ours}.")
    claimed_worlds = {w for w, _ in TABLE6}
    for world in a.world_names():
        paper_world = a.paper_world(world)
        if paper_world in claimed_worlds:
            here_only: list[str] = []
            paper_only: list[str] = []
            pairs = significant_pairs(world)
            for (system, metric), paper_sig in pairs.items():
                level = a.level(world, system, metric)
                if math.isnan(level) or (level >= SIGNIFICANCE_LEVEL) == paper_sig:
                    continue
                paper_level = TABLE6[(world, system)].get(metric)
                text = f"{system} {metric} ({fixed(level)} vs {published_level(paper_level)})"
                (paper_only if paper_sig else here_only).append(text)
            if here_only or paper_only:
                parts = []
                if paper_only:
                    parts.append(f"significant in the paper only: {', '.join(paper_only)}")
                if here_only:
                    parts.append(f"significant here only: {', '.join(here_only)}")
                out.append(
                    f"{world}: {len(here_only) + len(paper_only)} of the {len(pairs)} "
                    f"comparisons with I_D differ in significance from Table 6 (ours vs the "
                    f"paper's level); {'; '.join(parts)}."
                )
        ours_rank = _rank_by_f(a, world)
        paper_systems = [s for s in ours_rank if paper_world and (paper_world, s) in TABLE5]
        if len(paper_systems) >= 2:
            ours_order = [s for s in ours_rank if s in paper_systems]
            paper_order = sorted(paper_systems, key=lambda s: TABLE5[(world, s)].F)
            if ours_order != paper_order:
                out.append(
                    f"{world}, ranking by mean F: {' < '.join(ours_order)} here, "
                    f"{' < '.join(paper_order)} in the paper."
                )
        rows = a.summary[(a.summary["world"] == world)]
        incomplete = [
            f"{r.system} {fixed(_num(r.completed_pct), 0)}%"
            for r in rows.itertuples(index=False)
            if _num(r.completed_pct) < 100.0
        ]
        if incomplete:
            out.append(
                f"{world}: not every run completed the course (completion: "
                f"{', '.join(incomplete)}); the paper reports no incomplete run. Incomplete "
                "runs count with T = T_max."
            )
    for r in a.worlds.itertuples(index=False):
        if bool(r.sigma_zero):
            out.append(f"{r.world}: no stall at all, so phi is undefined and F = T / 2.")
    return out


def _skipped_note(skipped: Sequence[Finding]) -> str:
    """Which findings this data does not evaluate, and why."""
    parts = []
    for world in dict.fromkeys(f.paper_world for f in skipped if f.paper_world is not None):
        numbers = ", ".join(str(f.number) for f in skipped if f.paper_world == world)
        parts.append(
            f"{numbers} (about the paper's world {world}, maze {PAPER_MAZES[world]}, which "
            "these runs do not include)"
        )
    general = [str(f.number) for f in skipped if f.paper_world is None]
    if general:
        parts.append(f"{', '.join(general)} (no world runs the systems they name)")
    return "Not evaluated: findings " + "; ".join(parts) + "."


# -- robustness and power ---------------------------------------------------------------------


@dataclass(frozen=True)
class _Robustness:
    """A robustness table checked and indexed by (finding, world)."""

    source: str
    blocks: int
    size: int | None
    cells: Mapping[tuple[int, str], str]


def _source_name(source: str | None) -> str:
    return "robustness table" if source is None else f"robustness table {source}"


def _whole(value: object, what: str, where: str) -> int:
    x = _num(value)
    if math.isnan(x) or x != int(x) or x < 0:
        raise ConfigError(f"{where}: {what} must be a whole number >= 0, got {value!r}")
    return int(x)


def _one_value(table: pd.DataFrame, column: str, where: str) -> int:
    values = {_whole(v, column, where) for v in table[column]}
    if len(values) != 1:
        raise ConfigError(f"{where}: {column} must be one value in every row, got {sorted(values)}")
    value = values.pop()
    if value < 1:
        raise ConfigError(f"{where}: {column} must be >= 1, got {value}")
    return value


def _text(value: object) -> str:
    """A cell as text; an empty cell (NaN once a CSV is read back) is ``""``."""
    return "" if value is None or (isinstance(value, float) and math.isnan(value)) else str(value)


def _check_robustness(table: pd.DataFrame, source: str | None) -> _Robustness:
    """The robustness table's cells for the findings table, or a ConfigError naming what is
    wrong and where the table came from."""
    where = _source_name(source)
    if not isinstance(table, pd.DataFrame):
        raise ConfigError(f"{where}: must be a DataFrame, got {type(table).__name__}")
    missing = [c for c in ROBUSTNESS_REQUIRED if c not in table.columns]
    if missing:
        raise ConfigError(f"{where}: missing column(s) {', '.join(missing)}")
    if table.empty:
        raise ConfigError(f"{where}: no rows")
    blocks = _one_value(table, "blocks", where)
    size = _one_value(table, "size", where) if "size" in table.columns else None
    cells: dict[tuple[int, str], str] = {}
    for i, row in enumerate(table.to_dict("records")):
        at = f"{where}, row {i}"
        key = (_whole(row["finding"], "finding", at), _text(row["world"]))
        if key in cells:
            raise ConfigError(f"{at}: a second row for finding {key[0]} on {key[1]}")
        label = _text(row["label"])
        if label not in LABELS:
            raise ConfigError(f"{at}: label must be one of {', '.join(LABELS)}, got {label!r}")
        holds = _whole(row["holds_blocks"], "holds_blocks", at)
        if holds > blocks:
            raise ConfigError(f"{at}: holds_blocks {holds} exceeds blocks {blocks}")
        pooled = _text(row["pooled_verdict"]) or "not decided"
        cells[key] = f"{label}: holds in {holds} of {blocks} blocks, pooled: {pooled}"
    return _Robustness(where if source is None else source, blocks, size, cells)


def read_robustness(path: str | Path) -> pd.DataFrame:
    """A robustness table's CSV (as ``idiorust.study.robustness.robustness`` writes it) read back,
    for :func:`render_report`'s ``robustness``; a file that cannot be read is a ConfigError
    naming it (the columns are checked by the report)."""
    try:
        return pd.read_csv(path)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as e:
        raise ConfigError(f"robustness table {path}: cannot be read as CSV: {e}") from e


def _robustness_header(r: _Robustness) -> str:
    return (
        f"Robustness ({r.blocks} blocks x {r.size})"
        if r.size
        else f"Robustness ({r.blocks} blocks)"
    )


def _findings_md(findings: Sequence[FindingResult], r: _Robustness | None) -> str:
    headers = ["Finding", "World", "Verdict (one draw)"]
    if r is not None:
        headers.append(_robustness_header(r))
    rows = []
    for f in findings:
        row = [str(f.number), f.world, str(f.verdict)]
        if r is not None:
            row.append(r.cells.get((f.number, f.world), "-"))
        rows.append(row)
    return md_table(headers, rows)


def _robustness_note(r: _Robustness) -> str:
    design = (
        f"{r.blocks} disjoint seed blocks of {r.size} runs per system"
        if r.size
        else f"{r.blocks} disjoint seed blocks"
    )
    labels = "; ".join(f"*{k}*: {v}" for k, v in LABELS.items())
    return (
        f"Robustness: from {r.source}, the protocol run in {design} (block 0 the protocol's "
        "seeds), each finding decided in every block and on the pooled runs. "
        f"The labels, the first that applies: {labels}. A dash: no row for that finding and "
        "world. Definitions in docs/robustness.md."
    )


def _design_sizes(a: Analysis) -> dict[int, list[str]]:
    """Runs per system -> the worlds with a system of that many runs (table and baseline)."""
    out: dict[int, list[str]] = {}
    for world, runs in zip(a.summary["world"], a.summary["runs"], strict=True):
        worlds = out.setdefault(int(runs), [])
        if str(world) not in worlds:
            worlds.append(str(world))
    return dict(sorted(out.items()))


def _one_draw_md(a: Analysis, has_robustness: bool) -> list[str]:
    """The section on what one draw of n runs per system can and cannot show: every number
    from :mod:`idiorust.stats.inference` and the report's own runs and tests."""
    sizes = _design_sizes(a)
    if not sizes:
        return []
    ns = list(sizes)
    title = f"{ns[0]}" if len(ns) == 1 else f"{ns[0]}-{ns[-1]}"
    lines = [f"## What one draw of {title} can and cannot show", ""]
    where = "; ".join(
        f"{n} runs per system in {', '.join(worlds)}"
        + (" (the paper's design)" if n == PAPER_RUNS else "")
        for n, worlds in sizes.items()
    )
    lines.append(f"Every verdict above comes from one draw of seeds: {where}.")
    level = f"{ALPHA:.0%}"
    for n in ns:
        if n < 2:
            lines.append(f"With {n} run per system no test is possible.")
            continue
        powers = [f"{inference.power(d, n, alpha=ALPHA):.3f}" for d in POWER_EFFECTS]
        effects = [f"{d:g}" for d in POWER_EFFECTS]
        detects = ", ".join(
            f"d = {d} with probability {p}" for d, p in zip(effects, powers, strict=True)
        )
        mde = inference.minimum_detectable_effect(n, power=DESIGN_POWER, alpha=ALPHA)
        lines.append(
            f"With {n} runs per group, the paper's one-tailed t-test at the {level} level "
            f"detects a true effect of Cohen's {detects}; the smallest d it finds "
            f"{DESIGN_POWER:.0%} of the time is {mde:.2f}."
        )
    need = inference.n_per_group(DESIGN_EFFECT, power=DESIGN_POWER, alpha=ALPHA)
    lines[-1] += (
        f" {DESIGN_POWER:.0%} power at d = {DESIGN_EFFECT:g} needs {math.ceil(need)} runs per "
        f"group ({need:.2f}). These assume the t-test's model (normal data, equal variances)."
    )
    defined = a.tests["student_p"].notna()
    m = int(defined.sum())
    na = len(a.tests) - m
    if m:
        fwer = 1.0 - (1.0 - ALPHA) ** m
        na_text = f" ({na} more n/a)" if na else ""
        lines.append(
            f"Table 6 here makes {m} tests at the {level} level{na_text}: if no effect were "
            f"real, the chance of at least one 'significant' entry is 1 - (1 - {ALPHA:g})^{m} "
            f"= {fwer:.2f}, assuming independent tests."
        )
    study = (
        "the robustness study cited above"
        if has_robustness
        else "the robustness study (`idiorust study robustness`)"
    )
    lines += [
        "",
        "- **Can show**: a large effect, and the direction of a big difference.",
        "- **Cannot show**: that a *does not hold* means no effect; a small or moderate "
        "effect; that a ranking is stable (another draw of seeds can reorder close systems).",
        f"- For those, {study} repeats the protocol on disjoint seed blocks and pools them "
        "(docs/robustness.md).",
        "",
    ]
    return lines


def _relative(path: Path, base: Path | None) -> Path:
    return path.relative_to(base) if base is not None and path.is_relative_to(base) else path


def render_report(
    analysis: Analysis | pd.DataFrame,
    *,
    plots: Mapping[str, Sequence[Path]] | None = None,
    base: Path | None = None,
    meta: Mapping[str, str] | None = None,
    notes: Sequence[str] = (),
    robustness: pd.DataFrame | None = None,
    robustness_source: str | None = None,
) -> str:
    """The report as Markdown. ``plots`` maps a caption to files (links relative to
    ``base``); ``meta`` adds lines to the header; ``notes`` adds warnings. ``robustness``
    (the table of ``idiorust.study.robustness.robustness``, or its CSV read back by
    :func:`read_robustness`) puts each finding's robustness label beside its verdict;
    ``robustness_source`` names where it came from (a path). A table without the columns of
    :data:`ROBUSTNESS_REQUIRED` is a ConfigError naming the column and the source."""
    cited = None if robustness is None else _check_robustness(robustness, robustness_source)
    a = analysis if isinstance(analysis, Analysis) else Analysis(analysis)
    findings = a.findings
    paper_worlds = [w for w in a.world_names() if a.paper_world(w) is not None]
    if paper_worlds:
        lines: list[str] = ["# Reproduction report: idiotypic vs probabilistic controllers", ""]
        lines += [
            "Whitbrook, Aickelin and Garibaldi, *Mimicking the Behaviour of Idiotypic AIS Robot "
            "Controllers Using Probabilistic Systems*: Tables 5 and 6 recomputed with this "
            "project's simulator, beside the published values.",
            "",
        ]
    else:
        lines = ["# Experiment report: idiotypic vs probabilistic controllers", ""]
        lines += [
            "Tables 5 and 6 of Whitbrook, Aickelin and Garibaldi, *Mimicking the Behaviour of "
            "Idiotypic AIS Robot Controllers Using Probabilistic Systems*, computed for this "
            "plan's worlds with this project's simulator. None of them is one of the paper's "
            "worlds, so the paper's findings about M1 and M2 are not evaluated.",
            "",
        ]
    for k, v in (meta or {}).items():
        lines.append(f"- **{k}**: {v}")
    if meta:
        lines.append("")
    for note in notes:
        lines.append(f"> **Note**: {note}")
        lines.append("")

    lines += ["## Worlds, phi and the good / bad thresholds", "", _worlds_md(a.worlds), ""]
    implied = [paper_implied_phi(w, s) for (w, s) in TABLE5 if w == "M1"]
    lines += [
        "F = (T + phi sigma) / 2 with phi = mean T / mean sigma over the world's table runs "
        "(the RL baseline excluded). Good: F below the world's mean F; bad: F at or above its 90th "
        "percentile (ties included). The paper's own F cannot all be recomputed from its T "
        f"and sigma: the phi its rows imply ranges {min(implied):.2f}-{max(implied):.2f} in M1 "
        f"against mean T / mean sigma = {paper_phi('M1'):.2f}, so Table 5 shows the paper's F "
        "recomputed beside the published one. Nothing here is tuned to match.",
        "",
    ]
    lines += ["## Table 5: means, mu rate and good / bad runs", "", _table5_md(a.t5), ""]
    lines += [
        "T in simulated seconds (incomplete runs count with T = T_max), sigma = stall episodes, "
        "mu = share of iterations whose executed antibody differs from alpha (for I_D the "
        "idiotypic difference rate). Percentages are per system.",
        "",
    ]
    lines += [
        "## Table 6: significant difference levels against I_D",
        "",
        _table6_md(a.t6),
        "",
        "Level = (1 - p) x 100 of the one-tailed two-sample t-test that the system's mean is "
        "greater (worse) than I_D's: Student's (the paper's test), Welch's in brackets. "
        "Significant at >= 99.0; below 50 the system beat I_D; n/a = zero variance on both "
        "sides or fewer than two runs.",
        "",
    ]
    lines += [
        "## Mechanism: stall and mu rates, and what the alternatives to alpha earn",
        "",
        _mechanism_md(a.mechanism),
        "",
        "RL success = share of iterations whose executed antibody was scored a success; "
        "'alt' = executed antibody != alpha. Means over runs, runs without a sample skipped.",
        "",
    ]
    lines += ["## The paper's findings", ""]
    lines += [
        f"General rules: a finding needs every system it names with at least {MIN_RUNS} runs; "
        f"'significant' = Student's level >= {SIGNIFICANCE_LEVEL:g}; 'about x%' = within "
        f"{MU_TOLERANCE:g} points.",
        "",
    ]
    evaluated = {r.number for r in findings}
    skipped = [f for f in FINDINGS if f.number not in evaluated]
    if skipped:
        lines += [_skipped_note(skipped), ""]
    if findings:
        lines += [_findings_md(findings, cited), ""]
        if cited is not None:
            lines += [_robustness_note(cited), ""]
        elif paper_worlds:
            lines += [ROBUSTNESS_HOWTO, ""]
    for finding in FINDINGS:
        if finding.number not in evaluated:
            continue
        lines.append(f"{finding.number}. **{finding.claim}**  ")
        lines.append(f"   *Criterion*: {finding.criterion}")
        for r in (r for r in findings if r.number == finding.number):
            paper = f" Paper: {r.paper}." if r.paper else ""
            lines.append(f"   - **{r.world}: {r.verdict}**. Ours: {r.ours}.{paper}")
        lines.append("")
    lines += _one_draw_md(a, cited is not None)
    lines += ["## Where our results differ from the paper's", ""]
    lines += [
        "Absolute values are not expected to match: the paper ran Player/Stage 2.0.3 in mazes "
        "whose figures are missing, and this project's simulator, mazes and RL scheme are "
        "reconstructions (see the project's docs). The statements below are generated from "
        "the data.",
        "",
    ]
    diffs = differences(a, findings)
    lines += [f"- {d}" for d in diffs] if diffs else ["- No difference in the tested claims."]
    lines.append("")
    if plots:
        lines += ["## Plots", ""]
        for caption, files in plots.items():
            links = []
            for p in files:
                rel = _relative(p, base)
                links.append(f"[{p.suffix.lstrip('.').upper()}]({rel.as_posix()})")
            png = next((p for p in files if p.suffix == ".png"), None)
            lines.append(f"### {caption}")
            lines.append("")
            if png is not None:
                lines.append(f"![{caption}]({_relative(png, base).as_posix()})")
                lines.append("")
            lines.append(" · ".join(links))
            lines.append("")
    return "\n".join(lines).rstrip() + "\n"


# -- the reproduce directory ------------------------------------------------------------------


@dataclass(frozen=True)
class LoggedRun:
    """One logged run for the plots: the request, its summary and its per-iteration log
    (``x``, ``y``, ``concentrations``, ...), run by the caller (see :func:`plot_requests`)."""

    request: RunRequest
    summary: Mapping[str, object]
    log: Mapping[str, np.ndarray]


def plot_requests(result: PlanResult) -> list[RunRequest]:
    """The runs whose logs the maze and concentration plots draw, per world: replicate 0 of
    the first paratope of I_D and of the world's best probabilistic system by mean F."""
    runs = stats.add_fitness(result.frame)
    requests: list[RunRequest] = []
    for world in result.plan.worlds:
        systems = [s for s in result.systems[world.name] if s not in world.baselines]
        best = stats.best_probabilistic_system(runs, world.name)
        chosen = [s for s in ("ID", best) if s is not None and s in systems]
        requests += [
            r
            for r in result.plan.requests(world, chosen)
            if r.replicate == 0 and r.paratope == world.paratopes[0]
        ]
    return requests


def _logged_plots(
    result: PlanResult,
    logged: Sequence[LoggedRun],
    geometries: Mapping[str, Mapping[str, object]],
    plot_dir: Path,
) -> tuple[dict[str, list[Path]], list[str]]:
    """Maze + trajectories and a concentrations heat map per world, from the logged runs;
    a note for every logged run whose T differs from the stored one."""
    out: dict[str, list[Path]] = {}
    notes: list[str] = []
    f = result.frame
    stored_t = {
        (str(w), str(s), str(p), int(i)): _num(t)
        for w, s, p, i, t in zip(
            f["world"], f["system"], f["paratope"], f["replicate"], f["T"], strict=True
        )
    }
    for world in result.plan.worlds:
        stem = safe_name(world.name)
        trajectories = []
        for run in logged:
            request, summary, log = run.request, run.summary, run.log
            if request.world != world.name:
                continue
            logged_t = _num(summary.get("T"))
            stored = stored_t.get(
                (request.world, request.system, request.paratope, request.replicate)
            )
            if stored is not None and stored != logged_t:
                notes.append(
                    f"the logged re-run of {world.name} {request.system} seed {request.seed} "
                    f"gave T = {summary.get('T')} against {stored} stored: runs are not "
                    "reproducible"
                )
            if "x" in log and "y" in log:
                trajectories.append((f"{request.system} (seed {request.seed})", log["x"], log["y"]))
            if request.system == "ID" and "concentrations" in log:
                out[f"{world.name}: I_D concentrations, {request.paratope} seed {request.seed}"] = (
                    plots.plot_concentrations(
                        log,
                        output_path(plot_dir, f"{stem}-ID-concentrations"),
                        title=f"{world.name} I_D {request.paratope} seed {request.seed}",
                    )
                )
        geometry = geometries.get(world.maze)
        if geometry is None:
            continue
        out[f"{world.name}: maze {world.maze} with trajectories"] = plots.plot_maze(
            geometry,
            output_path(plot_dir, f"{stem}-maze"),
            trajectories,
            title=f"{world.name} ({world.maze})",
        )
    return out, notes


@dataclass(frozen=True)
class Outputs:
    """What :func:`write_outputs` wrote, and the analysis it wrote it from."""

    files: dict[str, Path]
    plots: dict[str, list[Path]]
    analysis: Analysis


def write_outputs(
    result: PlanResult,
    out_dir: str | Path,
    *,
    logged: Sequence[LoggedRun] = (),
    geometries: Mapping[str, Mapping[str, object]] | None = None,
    make_plots: bool = True,
    meta: Mapping[str, str] | None = None,
    robustness: pd.DataFrame | None = None,
    robustness_source: str | None = None,
) -> Outputs:
    """Write the CSVs, Parquet, plots and ``report.md`` of a finished plan into ``out_dir``:
    ``runs.csv`` / ``runs.parquet`` (one row per run, with F, good and bad), ``table5.csv``,
    ``table6.csv``, ``mechanism.csv``, ``worlds.csv``, ``tests.csv`` (every t-test),
    ``findings.csv``, ``plots/`` and ``report.md``. Nothing is simulated here: the maze
    plots draw ``geometries`` (maze name -> native ``Maze.geometry()``) with the
    trajectories of ``logged`` (the runs of :func:`plot_requests`, run by the caller), the
    concentration plots come from ``logged`` too. Every file lands under ``out_dir``: world
    names become file names through :func:`~idiorust._utils.files.safe_name`. ``robustness`` and
    ``robustness_source`` go to :func:`render_report` (checked before anything is written);
    only ``report.md`` depends on them."""
    if robustness is not None:
        _check_robustness(robustness, robustness_source)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    analysis = Analysis(result.frame)
    files: dict[str, Path] = {}
    analysis.runs.to_csv(out / "runs.csv", index=False)
    analysis.runs.to_parquet(out / "runs.parquet", index=False, engine="pyarrow")
    files["runs.csv"] = out / "runs.csv"
    files["runs.parquet"] = out / "runs.parquet"
    for name, frame in (
        ("table5", analysis.t5),
        ("table6", analysis.t6),
        ("mechanism", analysis.mechanism),
        ("worlds", analysis.worlds),
        ("tests", analysis.tests),
    ):
        path = out / f"{name}.csv"
        frame.to_csv(path, index=False)
        files[path.name] = path
    findings = analysis.findings
    fpath = out / "findings.csv"
    pd.DataFrame([vars(f) | {"verdict": str(f.verdict)} for f in findings]).to_csv(
        fpath, index=False
    )
    files[fpath.name] = fpath

    plot_files: dict[str, list[Path]] = {}
    notes: list[str] = []
    if make_plots:
        plot_dir = output_path(out, "plots")
        for world in analysis.world_names():
            stem = safe_name(world)
            plot_files[f"{world}: T, sigma and F per system"] = plots.plot_boxplots(
                analysis.runs, world, output_path(plot_dir, f"{stem}-boxplots")
            )
            plot_files[f"{world}: mu in stall vs free"] = plots.plot_mu_rates(
                analysis.runs, world, output_path(plot_dir, f"{stem}-mu-rates")
            )
        if logged or geometries:
            drawn, notes = _logged_plots(result, logged, geometries or {}, plot_dir)
            plot_files.update(drawn)
    info = dict(meta or {})
    info.setdefault(
        "Plan",
        f"{result.plan.name}: "
        + "; ".join(
            f"{w.name} = maze {w.maze}, {', '.join(result.systems[w.name])}, {w.runs} runs per "
            f"system over {', '.join(w.paratopes)}"
            for w in result.plan.worlds
        ),
    )
    info.setdefault(
        "Runs",
        f"{len(result.frame)} ({result.executed} executed now, "
        f"{result.reused} reused from the store)",
    )
    info.setdefault("Generated", _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"))
    info.setdefault("Build", build_line())
    report = render_report(
        analysis,
        plots=plot_files,
        base=out,
        meta=info,
        notes=notes,
        robustness=robustness,
        robustness_source=robustness_source,
    )
    rpath = out / "report.md"
    rpath.write_text(report, encoding="utf-8")
    files["report.md"] = rpath
    return Outputs(files=files, plots=plot_files, analysis=analysis)
