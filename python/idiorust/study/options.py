"""The run options every study takes (:class:`StudyOptions`): which runs (parameters,
paratopes, seed salt), where and how they run (threads, engine, progress, pictures) and the
bootstrap behind the intervals (resamples, seed). One home for their defaults; each section's
function (``robustness_study``, ``mechanisms_study``, ...) takes one ``options`` argument
instead of repeating them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Final

from idiorust.engines.local import Engine
from idiorust.errors import ConfigError
from idiorust.plan.plans import Params
from idiorust.stats.common import MAX_RESAMPLES

__all__ = [
    "COMMON_OPTIONS",
    "DEFAULT_OPTIONS",
    "MAX_BLOCKS",
    "MAX_MAZES",
    "MAX_RUNS",
    "OPTION_HELP",
    "SECTION_OPTIONS",
    "STUDY_PARATOPES",
    "STUDY_RESAMPLES",
    "StudyOptions",
    "study_options",
]

#: The bounds of a study's counts (docs/study.md): the most seed blocks, runs per system (of
#: a block, a cell, a maze or a setting) and generated mazes per layout. A count past its
#: bound is refused before any plan is built, so no count can run for ever or exhaust memory.
MAX_BLOCKS: Final = 1_000
MAX_RUNS: Final = 100_000
MAX_MAZES: Final = 1_000
#: The paratopes a study's runs are split over (the paper's M1 pair).
STUDY_PARATOPES: Final = ("D1", "D2")
#: Bootstrap resamples of the studies' intervals.
STUDY_RESAMPLES: Final = 1999


@dataclass(frozen=True)
class StudyOptions:
    """How a study's runs are drawn and run, and how its intervals are bootstrapped.

    ``params`` (default: :class:`~idiorust.plan.plans.Params`' defaults) applies to every run;
    ``paratopes`` and ``seed_salt`` draw the runs (``crn_seed``); ``threads`` (default: every
    core), ``engine`` (default: this machine's) and ``progress`` run them; ``make_plots``
    draws the pictures; ``n_resamples`` bootstrap resamples seeded by ``seed`` give the
    intervals; ``mcap`` also writes each logged run as an MCAP file (docs/mcap.md). A section
    that does not read an option refuses a value other than the default (:meth:`check`), so
    nothing given is silently ignored."""

    params: Params | None = None
    paratopes: tuple[str, ...] = STUDY_PARATOPES
    seed_salt: int = 0
    threads: int | None = None
    engine: Engine | None = None
    progress: bool = False
    make_plots: bool = True
    n_resamples: int = STUDY_RESAMPLES
    seed: int = 0
    mcap: bool = False

    def __post_init__(self) -> None:
        if self.params is not None and not isinstance(self.params, Params):
            raise ConfigError(f"study options: params must be a Params, got {self.params!r}")
        paratopes = self.paratopes
        if isinstance(paratopes, str) or not isinstance(paratopes, Sequence):
            raise ConfigError(
                f"study options: paratopes must be a sequence of names, got {paratopes!r}"
            )
        if not paratopes or not all(isinstance(p, str) and p for p in paratopes):
            raise ConfigError(
                f"study options: paratopes must be non-empty names, got {paratopes!r}"
            )
        object.__setattr__(self, "paratopes", tuple(paratopes))
        for name, low in (("seed_salt", None), ("n_resamples", 1), ("seed", 0)):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, int)
                or (low is not None and value < low)
            ):
                bound = "an int" if low is None else f"an int >= {low}"
                raise ConfigError(f"study options: {name} must be {bound}, got {value!r}")
        if self.n_resamples > MAX_RESAMPLES:
            raise ConfigError(
                f"study options: n_resamples must be at most {MAX_RESAMPLES:,}, "
                f"got {self.n_resamples!r}"
            )
        if self.threads is not None and (
            isinstance(self.threads, bool) or not isinstance(self.threads, int) or self.threads < 1
        ):
            raise ConfigError(f"study options: threads must be an int >= 1, got {self.threads!r}")
        for name in ("progress", "make_plots", "mcap"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(
                    f"study options: {name} must be True or False, got {getattr(self, name)!r}"
                )

    @property
    def plan_params(self) -> Params:
        """The runs' parameters: ``params``, or the defaults."""
        return self.params if self.params is not None else Params()

    def check(self, section: str) -> StudyOptions:
        """These options, for ``section``: a :class:`~idiorust.errors.ConfigError` if one
        the section does not read (:data:`SECTION_OPTIONS`) is not at its default."""
        reads, why = SECTION_OPTIONS[section]
        defaults = {f.name: f.default for f in fields(StudyOptions)}
        changed = [n for n in _OPTIONAL if n not in reads and getattr(self, n) != defaults[n]]
        reasons: dict[str, list[str]] = {}
        for name in changed:
            reasons.setdefault(_WHY_NOT.get(name, why), []).append(name)
        if reasons:
            raise ConfigError(
                f"study {section}: "
                + "; ".join(
                    f"option(s) {', '.join(names)} do not apply ({reason})"
                    for reason, names in reasons.items()
                )
            )
        return self


def study_options(options: object, section: str) -> StudyOptions:
    """``options`` checked for ``section`` (anything but a :class:`StudyOptions` is a
    :class:`~idiorust.errors.ConfigError`)."""
    if not isinstance(options, StudyOptions):
        raise ConfigError(f"study {section}: options must be a StudyOptions, got {options!r}")
    return options.check(section)


#: The default options.
DEFAULT_OPTIONS: Final = StudyOptions()

#: The options every section reads.
COMMON_OPTIONS: Final = ("params", "threads", "engine", "progress", "make_plots")
#: The options that draw the runs and bootstrap the intervals (sections with every one of
#: them read all but ``mcap``).
_DRAWING: Final = ("paratopes", "seed_salt", "n_resamples", "seed")
_OPTIONAL: Final = (*_DRAWING, "mcap")
_EVERY: Final = (_DRAWING, "")
#: Why a section does not read an option, where that is the option's and not the section's.
_WHY_NOT: Final = {"mcap": "only the mechanisms section logs its runs"}
#: Per section, the options beyond :data:`COMMON_OPTIONS` it reads (it refuses the others
#: when not at their defaults) and why it does not read the rest.
SECTION_OPTIONS: Final[dict[str, tuple[tuple[str, ...], str]]] = {
    "robustness": (("n_resamples", "seed"), "the protocol fixes its paratopes and seeds"),
    "mechanisms": (("paratopes", "seed_salt", "mcap"), "the section bootstraps no interval"),
    "mazes": _EVERY,
    "mu": _EVERY,
    "rm": _EVERY,
    "sensitivity": _EVERY,
    "screen": (("seed",), "the protocol fixes its paratopes and seeds; SALib its resamples"),
    "fit": (("n_resamples", "seed"), "the protocol fixes its paratopes and seeds"),
}

#: What each option is, in a few words (the command line's help).
OPTION_HELP: Final = {
    "paratopes": "paratopes the runs are split over",
    "seed_salt": "seed salt of the runs' seeds",
    "n_resamples": "bootstrap resamples",
    "mcap": "also write each logged run as an MCAP file (ROS 2 messages, idiorust[mcap]) "
    "in logs-mcap/",
}
