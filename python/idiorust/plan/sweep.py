"""The specification of a parameter sweep: one system on one maze over a grid of parameter
values (:class:`SweepSpec`), and the value lists of the command line (:func:`parse_values`).

Value lists are ``a,b,c`` or an inclusive ``start:stop:step`` (decimal arithmetic, so
``0.5:0.7:0.025`` gives exactly nine values ending at 0.7). Every cell is checked against the
native parameter rules, with the sweep's system, when the spec is made: a bad value fails
before any run is sent. The runner is :mod:`idiorust.runs.sweep_runner`, the outputs
:mod:`idiorust.report.sweep`, and :func:`idiorust.sweep.sweep` does both.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import Any, Final

from idiorust.controllers import is_controller_name, resolve
from idiorust.errors import ConfigError
from idiorust.plan.plans import VARIANT_CHOICES, Params, PlanError, RunRequest, crn_seed, split_runs
from idiorust.systems import PARATOPES, SYSTEMS

__all__ = [
    "CLI_AXES",
    "MAX_CELLS",
    "MAX_VALUES",
    "NETWORK_PARAMS",
    "AxisValue",
    "SweepError",
    "SweepSpec",
    "axis_text",
    "axis_value",
    "cell_label",
    "parse_param",
    "parse_paratopes",
    "parse_values",
    "spec_from_options",
]

#: At most this many values per axis and cells per sweep (a typo guard: 0:1000:0.0001).
MAX_VALUES: Final = 10_000
MAX_CELLS: Final = 100_000
#: Parameters that only the idiotypic network reads.
NETWORK_PARAMS: Final = ("b", "k1", "k2")
#: The parameters a sweep can vary: every field of :class:`~idiorust.plan.plans.Params` but
#: ``exact``, the categorical model variants (:data:`~idiorust.plan.plans.VARIANT_CHOICES`)
#: included.
_SWEEPABLE: Final = tuple(f.name for f in fields(Params) if f.name != "exact")

#: A value of a swept axis: a number, or a categorical variant's value name.
AxisValue = float | str


def axis_value(name: str, value: object) -> AxisValue:
    """``value`` as axis ``name`` holds it: the name of a categorical variant's value, else a
    float."""
    if name in VARIANT_CHOICES:
        return str(value)
    return float(value)  # type: ignore[arg-type]


def _choices(text: str, name: str) -> tuple[str, ...]:
    """``"a,b"`` for a categorical variant: its value names, in that order, no duplicates
    (whether each is accepted is the native rule, applied with every cell)."""
    where = f"--{name.replace('_', '-')}"
    items = tuple(p.strip() for p in text.split(","))
    if not text.strip() or any(not p for p in items):
        raise SweepError(
            f"{where}: empty item in {text!r} (values: {', '.join(VARIANT_CHOICES[name])})"
        )
    dup = sorted({v for v in items if items.count(v) > 1})
    if dup:
        raise SweepError(f"{where}: duplicate value(s) {', '.join(dup)}")
    return items


class SweepError(PlanError):
    """A bad sweep specification (a :class:`~idiorust.errors.ConfigError`, so a
    ``ValueError``); raised before any run is sent."""


def _decimal(text: str, where: str) -> Decimal:
    try:
        value = Decimal(text.strip())
    except InvalidOperation:
        raise SweepError(f"{where}: {text.strip()!r} is not a number") from None
    if not value.is_finite():
        raise SweepError(f"{where}: {text.strip()!r} is not a finite number")
    return value


def parse_values(text: str, name: str = "values") -> tuple[float, ...]:
    """``"a,b,c"`` (a list, in that order, no duplicates) or ``"start:stop:step"`` (inclusive
    of ``stop`` within a relative tolerance of 1e-9 steps; ``step > 0``, ``start <= stop``),
    computed in decimal so float steps do not drift: ``0.5:0.7:0.025`` is 0.5, 0.525, ...,
    0.7. Raises :class:`SweepError` for empty or malformed lists, non-finite values, bad
    steps, empty ranges, duplicates and more than :data:`MAX_VALUES` values."""
    where = f"--{name.replace('_', '-')}" if name != "values" else "values"
    if not isinstance(text, str) or not text.strip():
        raise SweepError(f"{where}: empty value list")
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise SweepError(f"{where}: a range is start:stop:step, got {text!r}")
        start, stop, step = (_decimal(p, where) for p in parts)
        if step <= 0:
            raise SweepError(f"{where}: the step must be > 0, got {parts[2].strip()}")
        if start > stop:
            raise SweepError(f"{where}: empty range {text!r} (start > stop)")
        span = (stop - start) / step
        count = int((span + Decimal("1e-9")).to_integral_value(rounding="ROUND_FLOOR")) + 1
        if count > MAX_VALUES:
            raise SweepError(f"{where}: {count} values, at most {MAX_VALUES}")
        values = tuple(float(start + i * step) for i in range(count))
        if abs(span - (count - 1)) <= Decimal("1e-9"):  # stop reached: use it exactly
            values = (*values[:-1], float(stop))
    else:
        items = [p for p in text.split(",")]
        if any(not p.strip() for p in items):
            raise SweepError(f"{where}: empty item in {text!r}")
        values = tuple(float(_decimal(p, where)) for p in items)
        if len(values) > MAX_VALUES:
            raise SweepError(f"{where}: {len(values)} values, at most {MAX_VALUES}")
        dup = sorted({v for v in values if values.count(v) > 1})
        if dup:
            raise SweepError(f"{where}: duplicate value(s) {', '.join(f'{v:g}' for v in dup)}")
    if not all(math.isfinite(v) for v in values):
        raise SweepError(f"{where}: values must be finite")
    return values


def parse_param(text: str) -> tuple[str, tuple[AxisValue, ...]]:
    """``"NAME=VALUES"`` (the generic ``--param`` option) -> ``(name, values)``; a
    categorical variant's values are names (``ties=lowest,random``)."""
    name, sep, values = text.partition("=")
    name = name.strip().replace("-", "_")
    if not sep or not name:
        raise SweepError(f"--param: expected NAME=VALUES, got {text!r}")
    if name not in _SWEEPABLE:
        raise SweepError(
            f"--param: unknown parameter {name!r} (sweepable: {', '.join(_SWEEPABLE)})"
        )
    if name in VARIANT_CHOICES:
        return name, _choices(values, name)
    return name, parse_values(values, name)


def axis_text(value: AxisValue) -> str:
    """An axis value as the store and the tables name it: text as is, a number in ``%.12g``."""
    return value if isinstance(value, str) else f"{value:.12g}"


def cell_label(cell: Mapping[str, AxisValue]) -> str:
    """``"b=80,k1=0.65"``: the cell's name in the store and the tables."""
    return ",".join(f"{k}={axis_text(v)}" for k, v in cell.items())


def _axes_tuple(axes: object) -> tuple[tuple[str, tuple[AxisValue, ...]], ...]:
    items: Iterable[Any]
    if isinstance(axes, Mapping):
        items = axes.items()
    elif isinstance(axes, Iterable) and not isinstance(axes, str):
        items = axes
    else:
        raise SweepError("axes must be a mapping of parameter name -> values")
    out = []
    for item in items:
        try:
            name, values = item
        except (TypeError, ValueError):
            raise SweepError(f"bad axis {item!r}: expected (name, values)") from None
        if isinstance(values, str):
            if str(name) in VARIANT_CHOICES:
                values = _choices(values, str(name))
            else:
                values = parse_values(values, str(name))
        elif isinstance(values, int | float):
            values = (values,)
        if not isinstance(values, Iterable):
            raise SweepError(f"axis {name!r}: values must be a sequence of numbers")
        out.append((str(name), tuple(values)))
    return tuple(out)


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: ``system`` on ``maze`` over the grid ``axes`` (parameter name -> values; the
    cells are the Cartesian product, the first axis varying slowest), ``runs`` runs per cell
    split over ``paratopes`` (:func:`~idiorust.experiments.split_runs`), every cell's other
    parameters from ``params``. ``world`` names the seed stream (default: the upper-cased maze
    name). Everything is validated on construction, before any run is sent."""

    system: str
    axes: tuple[tuple[str, tuple[AxisValue, ...]], ...]
    maze: str = "m1"
    runs: int = 12
    paratopes: tuple[str, ...] = ("D1", "D2")
    params: Params = field(default_factory=Params)
    seed_salt: int = 0
    world: str | None = None
    name: str | None = None

    def __post_init__(self) -> None:
        if is_controller_name(self.system):  # its canonical name, as the store keeps it
            try:
                object.__setattr__(self, "system", resolve(self.system).name)
            except ConfigError as exc:
                raise SweepError(str(exc)) from None
        object.__setattr__(self, "axes", _axes_tuple(self.axes))
        if isinstance(self.paratopes, str) or not isinstance(self.paratopes, Iterable):
            raise SweepError("paratopes must be a sequence of names")
        object.__setattr__(self, "paratopes", tuple(self.paratopes))
        if self.world is None:
            object.__setattr__(self, "world", Path(str(self.maze)).stem.upper() or "SWEEP")
        if self.name is None:
            object.__setattr__(self, "name", self.default_name())
        self.validate()

    def default_name(self) -> str:
        axes = ",".join(name for name, _ in self.axes)
        return f"sweep-{self.system}-{Path(str(self.maze)).stem}-{axes}"

    def validate(self) -> None:
        if is_controller_name(self.system):
            try:
                resolve(self.system)
            except ConfigError as exc:
                raise SweepError(str(exc)) from None
        elif self.system not in SYSTEMS:
            raise SweepError(f"unknown system {self.system!r} (known: {', '.join(SYSTEMS)})")
        if not isinstance(self.maze, str) or not self.maze.strip():
            raise SweepError("maze must be a builtin maze name or a maze file")
        if not isinstance(self.params, Params):
            raise SweepError("params must be a Params")
        if not self.axes:
            raise SweepError("nothing to sweep: give at least one parameter with values")
        names = [n for n, _ in self.axes]
        for n in names:
            if n not in _SWEEPABLE:
                raise SweepError(f"unknown parameter {n!r} (sweepable: {', '.join(_SWEEPABLE)})")
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise SweepError(f"parameter(s) swept twice: {', '.join(dup)}")
        for n, values in self.axes:
            if not values:
                raise SweepError(f"{n}: no values")
            for v in values:
                if n in VARIANT_CHOICES:
                    if not isinstance(v, str):
                        raise SweepError(
                            f"{n}: {v!r} is not a value name ({', '.join(VARIANT_CHOICES[n])})"
                        )
                elif isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                    raise SweepError(f"{n}: {v!r} is not a finite number")
            if len(set(values)) != len(values):
                raise SweepError(f"{n}: duplicate values")
        if self.cell_count() > MAX_CELLS:
            raise SweepError(f"{self.cell_count()} cells, at most {MAX_CELLS}")
        if isinstance(self.runs, bool) or not isinstance(self.runs, int) or self.runs < 1:
            raise SweepError(f"runs (per cell) must be an int >= 1, got {self.runs!r}")
        if not self.paratopes:
            raise SweepError("paratopes is empty")
        for p in self.paratopes:
            if not isinstance(p, str) or (p not in PARATOPES and not Path(p).is_file()):
                raise SweepError(
                    f"unknown paratope {p!r} (known: {', '.join(PARATOPES)}, or a paratope file)"
                )
        if len(set(self.paratopes)) != len(self.paratopes):
            raise SweepError(f"duplicate paratopes {self.paratopes}")
        if isinstance(self.seed_salt, bool) or not isinstance(self.seed_salt, int):
            raise SweepError("seed_salt must be an int")
        for cell in self.cells():  # every value against the native rules, with the system
            try:
                self.params.with_overrides(cell, f"cell {cell_label(cell)}").check(self.system)
            except ConfigError as exc:
                raise SweepError(f"sweep {self.name}: {exc}") from None

    @property
    def axis_names(self) -> tuple[str, ...]:
        return tuple(n for n, _ in self.axes)

    def cell_count(self) -> int:
        return math.prod(len(v) for _, v in self.axes)

    def cells(self) -> Iterable[dict[str, AxisValue]]:
        """The cells in order (first axis slowest), each a name -> value mapping."""
        names = self.axis_names
        for combo in itertools.product(*(v for _, v in self.axes)):
            yield {n: axis_value(n, v) for n, v in zip(names, combo, strict=True)}

    def requests(self) -> list[RunRequest]:
        """Every run: cell-major, then paratope, then replicate."""
        out: list[RunRequest] = []
        per = split_runs(self.runs, len(self.paratopes))
        world = str(self.world)
        seeds = {
            (p, k): crn_seed(world, p, k, self.seed_salt)
            for p, n in zip(self.paratopes, per, strict=True)
            for k in range(n)
        }
        for cell in self.cells():
            params = self.params.with_overrides(cell)
            label = cell_label(cell)
            for p, n in zip(self.paratopes, per, strict=True):
                for k in range(n):
                    out.append(
                        RunRequest(
                            world=label,
                            maze=self.maze,
                            system=self.system,
                            paratope=p,
                            replicate=k,
                            seed=seeds[(p, k)],
                            params=params,
                        )
                    )
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": "sweep",
            "name": self.name,
            "system": self.system,
            "maze": self.maze,
            "world": self.world,
            "runs": self.runs,
            "paratopes": list(self.paratopes),
            "seed_salt": self.seed_salt,
            "params": self.params.as_dict(),
            "axes": {n: list(v) for n, v in self.axes},
        }


#: ``--NAME`` convenience flags of the command line (the generic one is ``--param``).
CLI_AXES: Final = ("b", "k1", "k2", "eta", "mu_stall", "mu_free")


def spec_from_options(
    *,
    system: str,
    maze: str,
    axes: Sequence[tuple[str, str]],
    runs: int,
    paratopes: Sequence[str],
    fixed: Mapping[str, float | str],
    seed_salt: int = 0,
    name: str | None = None,
    exact: bool = False,
) -> SweepSpec:
    """A :class:`SweepSpec` from command-line text: ``axes`` are ``(name, values text)``
    pairs, ``fixed`` the non-swept parameter overrides, ``exact`` switches the noise off."""
    parsed: list[tuple[str, tuple[AxisValue, ...]]] = []
    for axis, text in axes:
        parsed.append(parse_param(f"{axis}={text}"))
    swept = {n for n, _ in parsed}
    both = sorted(swept & set(fixed))
    if both:
        raise SweepError(f"{', '.join(both)} both swept and fixed")
    params = Params(exact=exact).with_overrides(dict(fixed), "sweep parameters")
    return SweepSpec(
        system=system,
        maze=maze,
        axes=tuple(parsed),
        runs=runs,
        paratopes=tuple(paratopes),
        params=params,
        seed_salt=seed_salt,
        name=name,
    )


_PARATOPE_LIST: Final = re.compile(r"\s*,\s*")


def parse_paratopes(text: str) -> tuple[str, ...]:
    """``"D1,D2"`` -> ``("D1", "D2")``."""
    items = tuple(p for p in _PARATOPE_LIST.split(text.strip()) if p)
    if not items:
        raise SweepError("--paratopes: empty list")
    return items
