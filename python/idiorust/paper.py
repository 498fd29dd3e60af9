"""The paper's published values, each number written exactly once.

Whitbrook, Aickelin and Garibaldi, "Mimicking the Behaviour of Idiotypic AIS Robot Controllers
Using Probabilistic Systems": Table 5 (means of T, sigma, F and mu with the percentage of good
and bad runs per system and world) and Table 6 (the "significant difference levels" of each
probabilistic system against the idiotypic system I_D), plus the few other figures of the text
that the report's findings quote (Table 4's theoretical stall mu rates and the idiotypic
difference rates of the discussion).

Everything else in the code base reads these values from here; nothing re-types them.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Final

__all__ = [
    "ABOUT_TOLERANCE",
    "EARLIER_OPTIMAL_B",
    "EARLIER_OPTIMAL_K1",
    "ID_DIFFERENCE_RATE",
    "ID_STALL_DIFFERENCE_RATE",
    "ID_STALL_DIFFERENCE_RATE_APPROX",
    "SIGNIFICANCE_LEVEL",
    "TABLE5",
    "TABLE6",
    "TARGET_MU",
    "WORLD_MAZES",
    "PaperLevels",
    "PaperRow",
    "is_paper_world",
    "paper_implied_phi",
    "paper_phi",
    "paper_recomputed_f",
    "paper_worlds",
    "significant_pairs",
]


@dataclass(frozen=True)
class PaperRow:
    """One row of Table 5: means of T (s), sigma (stalls), F, mu (%) and good / bad run shares."""

    T: float
    sigma: float
    F: float
    mu: float
    good: float
    bad: float


@dataclass(frozen=True)
class PaperLevels:
    """One row of Table 6: significant difference levels (%) for T, sigma and F against I_D."""

    T: float
    sigma: float
    F: float

    def get(self, metric: str) -> float:
        """The level for ``metric`` (``"T"``, ``"sigma"`` or ``"F"``)."""
        if metric not in ("T", "sigma", "F"):
            raise KeyError(metric)
        value: float = getattr(self, metric)
        return value


#: The paper's worlds and the mazes this project builds for them: its tables and findings
#: are about a world of that name run in that maze.
WORLD_MAZES: Final = MappingProxyType({"M1": "m1", "M2": "m2"})


def is_paper_world(world: str, mazes: set[str] | None = None) -> bool:
    """Whether ``world`` is one of the paper's worlds: its name, and, when the runs say which
    mazes it ran (``mazes``), exactly the paper's maze for it."""
    maze = WORLD_MAZES.get(world)
    return maze is not None and (mazes is None or mazes == {maze})


#: Table 5, keyed by (world, system).
TABLE5: Final = MappingProxyType(
    {
        ("M1", "ID"): PaperRow(T=218, sigma=21, F=180, mu=21, good=92, bad=0),
        ("M1", "R1"): PaperRow(T=414, sigma=62, F=419, mu=20, good=25, bad=25),
        ("M1", "R2"): PaperRow(T=317, sigma=39, F=293, mu=19, good=50, bad=0),
        ("M1", "R3"): PaperRow(T=295, sigma=55, F=335, mu=19, good=42, bad=17),
        ("M1", "R4"): PaperRow(T=290, sigma=45, F=298, mu=18, good=58, bad=17),
        ("M1", "R5"): PaperRow(T=296, sigma=43, F=296, mu=19, good=58, bad=8),
        ("M1", "R6"): PaperRow(T=313, sigma=54, F=342, mu=21, good=42, bad=17),
        ("M1", "R7"): PaperRow(T=302, sigma=42, F=296, mu=19, good=58, bad=8),
        ("M1", "R8"): PaperRow(T=259, sigma=39, F=263, mu=20, good=67, bad=8),
        ("M1", "R9"): PaperRow(T=293, sigma=48, F=312, mu=16, good=50, bad=8),
        ("M2", "ID"): PaperRow(T=339, sigma=18, F=258, mu=17, good=83, bad=0),
        ("M2", "R8"): PaperRow(T=398, sigma=46, F=479, mu=21, good=25, bad=33),
    }
)

#: Table 6, keyed by (world, system); the comparison is always against I_D of the same world.
TABLE6: Final = MappingProxyType(
    {
        ("M1", "R1"): PaperLevels(T=100.0, sigma=100.0, F=100.0),
        ("M1", "R2"): PaperLevels(T=99.9, sigma=99.5, F=99.8),
        ("M1", "R3"): PaperLevels(T=99.6, sigma=99.9, F=99.9),
        ("M1", "R4"): PaperLevels(T=99.1, sigma=99.2, F=99.3),
        ("M1", "R5"): PaperLevels(T=99.1, sigma=99.3, F=99.4),
        ("M1", "R6"): PaperLevels(T=99.6, sigma=99.9, F=99.9),
        ("M1", "R7"): PaperLevels(T=99.2, sigma=98.9, F=99.2),
        ("M1", "R8"): PaperLevels(T=94.0, sigma=98.5, F=98.1),
        ("M1", "R9"): PaperLevels(T=96.8, sigma=99.8, F=99.6),
        ("M2", "R8"): PaperLevels(T=97.6, sigma=100.0, F=100.0),
    }
)

#: Section 3 and 5: every probabilistic system aims at (and observes) an overall mu rate of
#: about this many percent; the idiotypic difference rate of I_D is about the same.
TARGET_MU: Final = 20.0
#: Section 2 (from the earlier paper): alpha != beta "approximately 20% of the time".
ID_DIFFERENCE_RATE: Final = TARGET_MU
#: Section 3: "the idiotypic difference rate tends to increase to around 30% during stall
#: conditions"; the discussion gives the measured mean as 31%.
ID_STALL_DIFFERENCE_RATE_APPROX: Final = 30.0
ID_STALL_DIFFERENCE_RATE: Final = 31.0

#: Significance threshold of the paper ("significant at the 99% level only").
SIGNIFICANCE_LEVEL: Final = 99.0
#: How this reproduction reads the paper's "about x %" and "approximately x %": within this
#: many percentage points.
ABOUT_TOLERANCE: Final = 5.0


def paper_worlds() -> tuple[str, ...]:
    """The worlds of Table 5 in order of appearance."""
    seen: dict[str, None] = {}
    for world, _system in TABLE5:
        seen.setdefault(world)
    return tuple(seen)


def paper_phi(world: str) -> float:
    """phi recomputed from the paper's own means: mean T / mean sigma over the world's rows.

    Every system ran 12 times, so the mean over all runs equals the mean of the system means.
    """
    rows = [row for (w, _s), row in TABLE5.items() if w == world]
    if not rows:
        raise KeyError(f"the paper has no world {world!r}")
    mean_t = sum(r.T for r in rows) / len(rows)
    mean_sigma = sum(r.sigma for r in rows) / len(rows)
    return mean_t / mean_sigma


def paper_recomputed_f(world: str, system: str) -> float:
    """The paper's F recomputed from its own T and sigma means: (T + phi * sigma) / 2."""
    row = TABLE5[(world, system)]
    return (row.T + paper_phi(world) * row.sigma) / 2.0


def paper_implied_phi(world: str, system: str) -> float:
    """The phi that the published F of a row implies: (2 F - T) / sigma."""
    row = TABLE5[(world, system)]
    return (2.0 * row.F - row.T) / row.sigma


def significant_pairs(world: str) -> dict[tuple[str, str], bool]:
    """(system, metric) -> whether the paper's level is significant (>= 99%)."""
    out: dict[tuple[str, str], bool] = {}
    for (w, system), levels in TABLE6.items():
        if w != world:
            continue
        for metric in ("T", "sigma", "F"):
            out[(system, metric)] = levels.get(metric) >= SIGNIFICANCE_LEVEL
    return out


#: The earlier study's best region of the idiotypic network's parameters (the paper, Section 3:
#: the best performance for b between about 40 and 160 and k1 between 0.575 and 0.650, with an
#: idiotypic difference rate of about :data:`ID_DIFFERENCE_RATE` percent). Inclusive bounds.
EARLIER_OPTIMAL_B: Final = (40.0, 160.0)
EARLIER_OPTIMAL_K1: Final = (0.575, 0.650)
