"""The declared factor space of ``idiorust study screen`` and ``study fit`` (``docs/fit.md``,
"The factors"): every choice the paper leaves open that could move its published metrics, each
with a plausible range or level set and the reason for it. The ranges are priors: none is
chosen to reach the paper.

A factor is *shared* (the world, the stall count, the RL and the behaviours every system
executes) or *I_D's own* (the network and its concentrations). A :class:`Point` gives every
factor a value; :meth:`Point.params` turns it into the run parameters of a system, the shared
factors only for every system but I_D (so their runs do not depend on I_D's factors, and one
run serves every point that shares them).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Final, Literal

from idiorust import _core
from idiorust.errors import ConfigError
from idiorust.plan.plans import Params

__all__ = [
    "FACTORS",
    "FACTOR_COLUMNS",
    "OWN",
    "SHARED",
    "Factor",
    "Point",
    "default_point",
    "factor_table",
    "select_factors",
]

Scope = Literal["shared", "own"]
SHARED: Final = "shared"
OWN: Final = "own"

_NATIVE: Final = _core.defaults()


@dataclass(frozen=True)
class Factor:
    """One factor: its name, scope, the levels of a categorical factor (the first is the
    documented model's) or the range ``[low, high]`` of a numeric one (``log``: uniform in
    log space; ``integer``: rounded), its default and why its range is plausible. ``applies``
    names the factor and level it needs to matter (``steer_gain`` needs proportional
    steering), or is empty."""

    name: str
    scope: Scope
    why: str
    levels: tuple[str, ...] = ()
    low: float = math.nan
    high: float = math.nan
    default: float | str = math.nan
    log: bool = False
    integer: bool = False
    applies: tuple[str, str] | None = None

    @property
    def categorical(self) -> bool:
        return bool(self.levels)

    def from_unit(self, u: float) -> float | str:
        """The value at ``u`` in [0, 1]: a level by equal bins, or a number (log-uniform
        when ``log``, rounded when ``integer``)."""
        u = min(max(float(u), 0.0), 1.0)
        if self.categorical:
            return self.levels[min(int(u * len(self.levels)), len(self.levels) - 1)]
        if self.log:
            value = math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        else:
            value = self.low + u * (self.high - self.low)
        return float(round(value)) if self.integer else value

    def check(self, value: object, where: str) -> float | str:
        """``value`` as this factor's, or a :class:`~idiorust.errors.ConfigError`."""
        if self.categorical:
            if str(value) not in self.levels:
                raise ConfigError(
                    f"{where}: {self.name} must be one of {', '.join(self.levels)}, got "
                    f"{str(value)[:40]!r}"
                )
            return str(value)
        try:
            number = float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: {self.name} must be a number, got {value!r}") from None
        if not math.isfinite(number):
            raise ConfigError(f"{where}: {self.name} must be finite, got {value!r}")
        return float(round(number)) if self.integer else number

    def range_text(self) -> str:
        if self.categorical:
            return " / ".join(self.levels)
        scale = ", log" if self.log else ", integer" if self.integer else ""
        return f"[{self.low:g}, {self.high:g}]{scale}"


def _variant_levels(name: str) -> tuple[str, ...]:
    for v in _core.variants():
        if v["name"] == name:
            default = str(v["default"])
            return (default, *(str(x) for x in v["values"] if str(x) != default))
    raise ConfigError(f"factors: the native module has no variant {name!r}")


def _categorical(name: str, scope: Scope, why: str) -> Factor:
    levels = _variant_levels(name)
    return Factor(name, scope, why, levels=levels, default=levels[0])


def _default(name: str) -> float:
    return float(_NATIVE[name])


#: The factor space, shared factors first. Numeric defaults are the native ones; the variants'
#: levels are the native list's (``idiorust variants``).
FACTORS: Final[tuple[Factor, ...]] = (
    _categorical("rl_scheme", SHARED, "the earlier paper's RL score is not given in full"),
    Factor(
        "rl_magnitude",
        SHARED,
        "the fixed score's size is not given: a factor 4 either side of the default eta",
        low=0.025,
        high=0.4,
        default=_default("eta"),
        log=True,
        applies=("rl_scheme", "fixed"),
    ),
    Factor(
        "eta",
        SHARED,
        "the RL magnitude is not given: a factor 4 either side of the default",
        low=0.025,
        high=0.4,
        default=_default("eta"),
        log=True,
    ),
    _categorical("open_space", SHARED, "the RL success rule in open space is not given"),
    Factor(
        "progress_k",
        SHARED,
        "how far back progress is measured is not given: a factor 4 either side",
        low=1.0,
        high=16.0,
        default=_default("progress_k"),
        integer=True,
        applies=("open_space", "progress"),
    ),
    Factor(
        "turn_limit",
        SHARED,
        "how sharp a turn may count as progress: up to the antibodies' 90 deg/s cap",
        low=10.0,
        high=90.0,
        default=_default("turn_limit"),
        applies=("open_space", "progress_turn"),
    ),
    _categorical("steering", SHARED, "Table 2 gives only the turn cap of antibodies 11-13"),
    Factor(
        "steer_gain",
        SHARED,
        "how hard 'turn toward' turns: a factor 4 either side of the default gain",
        low=0.5,
        high=8.0,
        default=_default("steer_gain"),
        log=True,
        applies=("steering", "proportional"),
    ),
    _categorical("away", SHARED, "'wander away from Z_min' has two readings"),
    _categorical("ties", SHARED, "the paper names no tie-break of alpha and beta"),
    Factor(
        "stall_epsilon",
        SHARED,
        "the displacement that counts as a stall is not given: a factor 4 either side",
        low=0.0025,
        high=0.04,
        default=_default("stall_epsilon"),
        log=True,
    ),
    Factor(
        "noise",
        SHARED,
        "the laser's and the sonars' range noise (one sigma, m): from none to 3x the default",
        low=0.0,
        high=0.03,
        default=_default("laser_noise"),
    ),
    Factor(
        "pose_jitter",
        SHARED,
        "the start pose's jitter, as a multiple of the default (0.05 m, 3 deg): none to 2x",
        low=0.0,
        high=2.0,
        default=1.0,
    ),
    _categorical("stall_count", SHARED, "what the paper's sigma counts is not defined"),
    Factor(
        "b",
        OWN,
        "the concentration memory: the b sweep's range (docs/sweeps.md)",
        low=1.0,
        high=320.0,
        default=_default("b"),
        log=True,
    ),
    Factor(
        "k1",
        OWN,
        "the suppression weight: the b-k1 sweep's range (docs/sweeps.md)",
        low=0.5,
        high=0.7,
        default=_default("k1"),
    ),
    Factor(
        "k2",
        OWN,
        "the death rate of Farmer's equation: from none to 4x the default",
        low=0.0,
        high=0.2,
        default=_default("k2"),
    ),
    Factor(
        "epsilon",
        OWN,
        "an exploration rate of I_D: from none to one choice in ten",
        low=0.0,
        high=0.1,
        default=_default("epsilon"),
    ),
    _categorical("idiotypic_sums", OWN, "Eqs. (7)-(8) may sum over the presenting antigens"),
    _categorical("concentration_total", OWN, "'normalise' may mean a total of 1"),
    _categorical("competitors", OWN, "the set H of Eq. (8) has two readings"),
    _categorical("stimulation", OWN, "the no-stimulation ablation"),
    _categorical("memory", OWN, "the no-memory ablation"),
)

_BY_NAME: Final = {f.name: f for f in FACTORS}


def select_factors(names: Sequence[str] | None, where: str = "factors") -> tuple[Factor, ...]:
    """The factors named (all when ``None``), in the space's order; an unknown name is a
    :class:`~idiorust.errors.ConfigError` listing the known ones."""
    if names is None:
        return FACTORS
    unknown = [n for n in names if n not in _BY_NAME]
    if unknown:
        shown = ", ".join(repr(n[:40]) for n in unknown[:5])
        raise ConfigError(f"{where}: unknown factor(s) {shown} (known: {', '.join(_BY_NAME)})")
    if not names:
        raise ConfigError(f"{where}: no factors")
    return tuple(f for f in FACTORS if f.name in set(names))


@dataclass(frozen=True)
class Point:
    """A value for every factor (those not given take their defaults)."""

    values: Mapping[str, float | str]

    def __post_init__(self) -> None:
        given = dict(self.values)
        unknown = [n for n in given if n not in _BY_NAME]
        if unknown:
            select_factors(unknown, "point")
        full = {f.name: f.check(given.get(f.name, f.default), "point") for f in FACTORS}
        object.__setattr__(self, "values", full)

    def __hash__(self) -> int:
        return hash(tuple(sorted(self.values.items())))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Point) and dict(self.values) == dict(other.values)

    def with_values(self, values: Mapping[str, float | str]) -> Point:
        return Point({**self.values, **values})

    def overrides(self, scope: Scope | None = None) -> dict[str, Any]:
        """The run parameters this point sets (``scope`` only, or all), as overrides of
        :class:`~idiorust.plan.plans.Params`: a factor whose ``applies`` condition fails is
        left at its default (it changes nothing then, and its runs are the same runs)."""
        out: dict[str, Any] = {}
        for f in FACTORS:
            if scope is not None and f.scope != scope:
                continue
            value = self.values[f.name]
            if f.applies is not None and self.values[f.applies[0]] not in _applying(f):
                continue
            if value == f.default:
                continue
            if f.name == "noise":
                out["laser_noise"] = out["sonar_noise"] = float(value)
            elif f.name == "pose_jitter":
                scale = float(value)
                out["pose_jitter_xy"] = scale * _default("pose_jitter_xy")
                out["pose_jitter_theta"] = scale * _default("pose_jitter_theta")
            elif f.name == "rl_magnitude":
                out["rl_magnitude"] = float(value)
            else:
                out[f.name] = value
        if self.values["rl_scheme"] == "fixed" and (scope in (None, SHARED)):
            out.setdefault("rl_magnitude", float(self.values["rl_magnitude"]))
        return out

    def params(self, system: str, base: Params | None = None) -> Params:
        """The run parameters of ``system`` at this point: every factor for I_D, the shared
        ones for every other system."""
        start = base if base is not None else Params()
        scope: Scope | None = None if system == "ID" else "shared"
        return start.with_overrides(self.overrides(scope), "point")

    def text(self, factors: Sequence[Factor] = FACTORS) -> str:
        return ", ".join(f"{f.name}={_show(self.values[f.name])}" for f in factors)


def _applying(f: Factor) -> tuple[str, ...]:
    """The levels of the factor ``f`` needs for it to matter."""
    assert f.applies is not None
    name, level = f.applies
    if name == "open_space" and level == "progress":
        return ("progress", "progress_turn")  # both net-progress rules look back progress_k
    return (level,)


def _show(value: float | str) -> str:
    return value if isinstance(value, str) else f"{value:.4g}"


def default_point() -> Point:
    """The documented model."""
    return Point({})


#: The columns of :func:`factor_table`.
FACTOR_COLUMNS: Final = ("factor", "scope", "range", "default", "applies", "why")


def factor_table() -> list[list[str]]:
    """``--list-factors``: name, scope, levels or range, default, condition and why."""
    return [
        [
            f.name,
            f.scope,
            f.range_text(),
            _show(f.default),
            f"{f.applies[0]}={f.applies[1]}" if f.applies else "",
            f.why,
        ]
        for f in FACTORS
    ]
