"""Parameter sweeps: one system on one maze over a grid of parameter values.

A :class:`SweepSpec` names the system, the maze, the swept parameters (any numeric
:class:`~idiorust.experiments.Params` field: ``b``, ``k1``, ``k2``, ``eta``, R7-R9's
``mu_stall`` / ``mu_free``, ``t_max``, ...) with their values, the runs per cell and the
paratopes they are split over. :func:`sweep` runs every cell through an engine (local or Dask)
into a results store and writes:

* ``runs.csv``: one row per run (the cell's parameter values, paratope, replicate, seed, every
  summary field, F);
* ``cells.csv``: one row per cell (completion, mean and s.d. of T, sigma and F, the mu rate,
  i.e. for I_D the idiotypic difference rate, overall, in stall and free);
* heat maps of mean F and of the mu rate over the first two axes, with the earlier study's
  optimal region outlined when the axes are (b, k1) (one-axis sweeps get line plots);
* ``report.md``: the grid, the best cells and, for (b, k1) grids, whether the earlier study's
  optimal region and its ~20 % idiotypic difference rate hold here;
* ``results.sqlite``: the store (rerunning the same sweep resumes and executes nothing twice).

Value lists are ``a,b,c`` or an inclusive ``start:stop:step`` (:func:`parse_values`; decimal
arithmetic, so ``0.5:0.7:0.025`` gives exactly nine values ending at 0.7).

Seeds: replicate ``k`` of paratope ``p`` uses ``crn_seed(world, p, k)`` in **every** cell
(common random numbers across cells), with ``world`` the upper-cased maze name (``M1``), the
same seeds as the reproduction's M1 runs. F uses one phi for the whole sweep (mean T / mean
sigma over all its runs), so F is comparable across cells.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final, cast

from idiorust._markdown import md_table
from idiorust.experiments import (
    PARATOPES,
    SYSTEMS,
    Params,
    PlanError,
    Progress,
    RunRequest,
    crn_seed,
    execute_requests,
    split_runs,
)
from idiorust.paper import (
    ABOUT_TOLERANCE,
    EARLIER_OPTIMAL_B,
    EARLIER_OPTIMAL_K1,
    ID_DIFFERENCE_RATE,
    SIGNIFICANCE_LEVEL,
)

if TYPE_CHECKING:
    import numpy as np
    import pandas as pd

    from idiorust.backend import Backend, Summary
    from idiorust.engines import Engine
    from idiorust.store import ResultStore

__all__ = [
    "MAX_CELLS",
    "MAX_VALUES",
    "SweepError",
    "SweepResult",
    "SweepSpec",
    "cell_label",
    "cell_table",
    "parse_param",
    "parse_values",
    "sweep",
    "write_sweep_outputs",
]

#: At most this many values per axis and cells per sweep (a typo guard: 0:1000:0.0001).
MAX_VALUES: Final = 10_000
MAX_CELLS: Final = 100_000
#: The systems whose stall / free mu rates can be set.
STALL_SYSTEMS: Final = ("R7", "R8", "R9")
#: Parameters that only the idiotypic network reads.
NETWORK_PARAMS: Final = ("b", "k1", "k2")

_SWEEPABLE: Final = tuple(f.name for f in fields(Params))


class SweepError(PlanError):
    """A bad sweep specification (a :class:`~idiorust.errors.ConfigError`, so a
    ``ValueError``); raised before any run is sent."""


# -- value lists ----------------------------------------------------------------------------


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


def parse_param(text: str) -> tuple[str, tuple[float, ...]]:
    """``"NAME=VALUES"`` (the generic ``--param`` option) -> ``(name, values)``."""
    name, sep, values = text.partition("=")
    name = name.strip().replace("-", "_")
    if not sep or not name:
        raise SweepError(f"--param: expected NAME=VALUES, got {text!r}")
    if name not in _SWEEPABLE:
        raise SweepError(
            f"--param: unknown parameter {name!r} (sweepable: {', '.join(_SWEEPABLE)})"
        )
    return name, parse_values(values, name)


def _fmt(value: float) -> str:
    return f"{value:.12g}"


def cell_label(cell: Mapping[str, float]) -> str:
    """``"b=80,k1=0.65"``: the cell's name in the store and the tables."""
    return ",".join(f"{k}={_fmt(v)}" for k, v in cell.items())


# -- the specification ----------------------------------------------------------------------


def _axes_tuple(axes: object) -> tuple[tuple[str, tuple[float, ...]], ...]:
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
    axes: tuple[tuple[str, tuple[float, ...]], ...]
    maze: str = "m1"
    runs: int = 12
    paratopes: tuple[str, ...] = ("D1", "D2")
    params: Params = field(default_factory=Params)
    seed_salt: int = 0
    world: str | None = None
    name: str | None = None

    def __post_init__(self) -> None:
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
        if self.system not in SYSTEMS:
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
                if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                    raise SweepError(f"{n}: {v!r} is not a finite number")
            if len(set(values)) != len(values):
                raise SweepError(f"{n}: duplicate values")
        stall = {"mu_stall", "mu_free"} & (
            set(names) | {k for k in ("mu_stall", "mu_free") if getattr(self.params, k) is not None}
        )
        if stall and self.system not in STALL_SYSTEMS:
            raise SweepError(
                f"{', '.join(sorted(stall))} apply to {', '.join(STALL_SYSTEMS)} only, "
                f"not to {self.system}"
            )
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
        for cell in self.cells():  # every value against the parameter rules
            try:
                self.params.with_overrides(cell, f"cell {cell_label(cell)}")
            except PlanError as exc:
                raise SweepError(f"sweep {self.name}: {exc}") from None

    @property
    def axis_names(self) -> tuple[str, ...]:
        return tuple(n for n, _ in self.axes)

    def cell_count(self) -> int:
        return math.prod(len(v) for _, v in self.axes)

    def cells(self) -> Iterable[dict[str, float]]:
        """The cells in order (first axis slowest), each a name -> value mapping."""
        names = self.axis_names
        for combo in itertools.product(*(v for _, v in self.axes)):
            yield {n: float(v) for n, v in zip(names, combo, strict=True)}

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


# -- running --------------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepResult:
    """What :func:`sweep` returns: the per-run and per-cell tables, the files written, and
    how many runs were executed and reused from the store."""

    spec: SweepSpec
    runs: pd.DataFrame
    cells: pd.DataFrame
    phi: float
    executed: int
    reused: int
    files: dict[str, Path]


def run_sweep(
    spec: SweepSpec,
    backend: Backend,
    store: ResultStore,
    *,
    engine: Engine | None = None,
    threads: int | None = None,
    progress: Progress | bool = True,
) -> tuple[pd.DataFrame, int, int]:
    """Run ``spec`` into ``store`` (resuming) and return the tidy per-run frame,
    ``executed`` and ``reused``. The progress bar counts finished cells. Results are kept as
    one row of floats per run, so the client's memory grows only by a few hundred bytes per
    run."""
    import numpy as np

    from idiorust.backend import SUMMARY_FIELDS

    requests = spec.requests()
    backend.load_maze(spec.maze)  # a bad maze fails before anything else
    index = {r: i for i, r in enumerate(requests)}
    values = np.full((len(requests), len(SUMMARY_FIELDS)), np.nan)
    columns = list(SUMMARY_FIELDS)
    per_cell = spec.runs  # the paratopes split a cell's runs between them
    remaining: dict[str, int] = {}
    for r in requests:
        remaining[r.world] = remaining.get(r.world, 0) + 1
    bar = (
        progress
        if isinstance(progress, Progress)
        else Progress(0, enabled=bool(progress), unit="cells")
    )
    bar.add_total(len(remaining))
    store.record_plan(str(spec.name), spec.to_dict())

    def done(request: RunRequest, key: str, summary: Summary) -> None:
        row = values[index[request]]
        for j, name in enumerate(columns):
            v = summary.get(name)
            row[j] = float("nan") if v is None else float(v)
        remaining[request.world] -= 1
        if remaining[request.world] == 0:
            bar.update()

    try:
        executed, reused = execute_requests(
            requests,
            backend,
            store,
            plan=str(spec.name),
            engine=engine,
            threads=threads,
            on_done=done,
        )
    finally:
        bar.close()
    frame = _runs_frame(spec, requests, values, columns, per_cell)
    return frame, executed, reused


def _runs_frame(
    spec: SweepSpec,
    requests: Sequence[RunRequest],
    values: np.ndarray,
    columns: Sequence[str],
    per_cell: int,
) -> pd.DataFrame:
    import pandas as pd

    from idiorust.backend import SUMMARY_FIELDS

    head: dict[str, Any] = {"cell": [i // per_cell for i in range(len(requests))]}
    for name in spec.axis_names:
        head[name] = [getattr(r.params, name) for r in requests]
    head["system"] = spec.system
    head["maze"] = spec.maze
    head["paratope"] = [r.paratope for r in requests]
    head["replicate"] = [r.replicate for r in requests]
    head["seed"] = [r.seed for r in requests]
    frame = pd.DataFrame(head)
    for j, name in enumerate(columns):
        col = pd.Series(values[:, j])
        kind = SUMMARY_FIELDS.get(name)
        if kind is bool:
            col = col.astype(bool)
        elif kind is int and col.notna().all():
            col = col.astype("int64")
        frame[name] = col
    return frame


def add_sweep_fitness(frame: pd.DataFrame) -> tuple[pd.DataFrame, float]:
    """F per run with one phi over the whole sweep (phi = mean T / mean sigma of all runs;
    mean sigma 0: F = T / 2 and phi NaN)."""
    import numpy as np

    out = frame.copy()
    t = out["T"].to_numpy(dtype=float)
    sigma = out["sigma"].to_numpy(dtype=float)
    mean_sigma = float(np.mean(sigma)) if sigma.size else float("nan")
    phi = float(np.mean(t)) / mean_sigma if sigma.size and mean_sigma > 0 else float("nan")
    out["F"] = t / 2.0 if math.isnan(phi) else (t + phi * sigma) / 2.0
    return out, phi


def _in_region(b: float, k1: float) -> bool:
    tol = 1e-9
    return (
        EARLIER_OPTIMAL_B[0] - tol <= b <= EARLIER_OPTIMAL_B[1] + tol
        and EARLIER_OPTIMAL_K1[0] - tol <= k1 <= EARLIER_OPTIMAL_K1[1] + tol
    )


def cell_table(spec: SweepSpec, runs: pd.DataFrame) -> pd.DataFrame:
    """One row per cell: its parameter values, runs, completion %, mean and s.d. of T, sigma
    and F, the mean mu rate in percent (for I_D: the idiotypic difference rate) overall, in
    stall (stalled now), in stall now or at the previous iteration, and free, the stall share,
    and ``in_region`` (inside the earlier study's optimal region; (b, k1) sweeps only)."""
    import pandas as pd

    rows = []
    for cell, group in runs.groupby("cell", sort=True):
        first = group.iloc[0]
        row: dict[str, Any] = {"cell": int(str(cell))}
        for name in spec.axis_names:
            row[name] = float(first[name])
        row["label"] = cell_label({n: float(first[n]) for n in spec.axis_names})
        row["runs"] = int(group.shape[0])
        row["completed_pct"] = 100.0 * float(group["completed"].astype(float).mean())
        for metric in ("T", "sigma", "F"):
            row[f"{metric}_mean"] = float(group[metric].astype(float).mean())
            row[f"{metric}_sd"] = float(group[metric].astype(float).std(ddof=1))
        for column, out in (
            ("mu_rate", "mu_pct"),
            ("mu_rate_stall", "mu_stall_pct"),
            ("mu_rate_stall_recent", "mu_stall_recent_pct"),
            ("mu_rate_free", "mu_free_pct"),
            ("stall_share", "stall_share_pct"),
        ):
            row[out] = 100.0 * float(group[column].astype(float).mean())
        if {"b", "k1"} <= set(spec.axis_names):
            row["in_region"] = _in_region(row["b"], row["k1"])
        rows.append(row)
    return pd.DataFrame(rows)


def sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    backend: Backend | None = None,
    engine: Engine | str | None = None,
    scheduler: str | None = None,
    threads: int | None = None,
    progress: Progress | bool = True,
    make_plots: bool = True,
    meta: Mapping[str, str] | None = None,
) -> SweepResult:
    """Run ``spec`` into ``out/results.sqlite`` (resuming) and write ``runs.csv``,
    ``cells.csv``, the heat maps and ``report.md`` into ``out``.

    ``engine``: an :class:`~idiorust.engines.Engine`, or ``"local"`` (default) / ``"dask"``
    (with ``scheduler``: a Dask scheduler address; none: a LocalCluster, closed at the end).
    """
    from idiorust.backend import NativeBackend
    from idiorust.engines import get_engine
    from idiorust.store import ResultStore

    runner = backend if backend is not None else NativeBackend()
    owned = None
    if engine is None or isinstance(engine, str):
        owned = get_engine(engine or "local", scheduler)
        chosen: Engine = owned
    else:
        chosen = engine
    target = Path(out)
    target.mkdir(parents=True, exist_ok=True)
    try:
        with ResultStore(target / "results.sqlite") as store:
            frame, executed, reused = run_sweep(
                spec, runner, store, engine=chosen, threads=threads, progress=progress
            )
    finally:
        if owned is not None:
            owned.close()
    info = {"Backend": runner.label, "Engine": chosen.describe(), **(meta or {})}
    return write_sweep_outputs(
        spec, frame, target, executed=executed, reused=reused, make_plots=make_plots, meta=info
    )


# -- outputs --------------------------------------------------------------------------------


def _grid(cells: pd.DataFrame, x: str, y: str, column: str) -> tuple[Any, list[float], list[float]]:
    import numpy as np

    xs = sorted({float(v) for v in cells[x]})
    ys = sorted({float(v) for v in cells[y]})
    grid = np.full((len(ys), len(xs)), np.nan)
    means = cells.groupby([y, x], sort=True)[column].mean()  # averaged over any other axes
    for pair, value in means.items():
        yv, xv = cast(tuple[float, float], pair)
        grid[ys.index(float(yv)), xs.index(float(xv))] = float(value)
    return grid, xs, ys


def _plots(spec: SweepSpec, cells: pd.DataFrame, out: Path) -> dict[str, Path]:
    from idiorust.plots import _new_figure, plot_heatmap, save_figure

    files: dict[str, Path] = {}
    names = spec.axis_names
    metrics = (("F_mean", "mean F", "F"), ("mu_pct", "mu rate (%)", "mu"))
    if spec.system == "ID":
        metrics = (metrics[0], ("mu_pct", "idiotypic difference rate (%)", "mu"))
    if len(names) >= 2:
        x, y = ("b", "k1") if {"b", "k1"} <= set(names) else (names[0], names[1])
        region = (EARLIER_OPTIMAL_B, EARLIER_OPTIMAL_K1) if (x, y) == ("b", "k1") else None
        others = [n for n in names if n not in (x, y)]
        note = f" (mean over {', '.join(others)})" if others else ""
        for column, label, stem in metrics:
            grid, xs, ys = _grid(cells, x, y, column)
            paths = plot_heatmap(
                out / f"heatmap-{stem}",
                grid,
                xs,
                ys,
                x_label=x,
                y_label=y,
                title=f"{spec.system} on {spec.maze}: {label}{note}",
                colour_label=label,
                region=region,
            )
            for p in paths:
                files[p.name] = p
    else:
        (x,) = names
        fig = _new_figure(8.0, 3.2)
        fig.subplots_adjust(left=0.08, right=0.98, bottom=0.16, top=0.88, wspace=0.25)
        for i, (column, label, _) in enumerate(metrics):
            ax = fig.add_subplot(1, 2, i + 1)
            ax.plot(cells[x], cells[column], marker="o")
            ax.set_xlabel(x)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        fig.suptitle(f"{spec.system} on {spec.maze}: sweep over {x}")
        for p in save_figure(fig, out / f"sweep-{x}"):
            files[p.name] = p
    return files


def _pct(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.1f}%"


def _num(value: float, digits: int = 1) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.{digits}f}"


def region_findings(spec: SweepSpec, runs: pd.DataFrame, cells: pd.DataFrame) -> list[str]:
    """The report's paragraphs on the earlier study's optimal region, its ~20 % rate and the
    b axis; empty unless the sweep has both ``b`` and ``k1`` axes."""
    import numpy as np

    from idiorust.stats import one_tailed_test

    if not {"b", "k1"} <= set(spec.axis_names) or cells.empty:
        return []
    (b0, b1), (k0, k1) = EARLIER_OPTIMAL_B, EARLIER_OPTIMAL_K1
    region = f"b {b0:g}..{b1:g}, k1 {k0:g}..{k1:g}"
    inside_cells = cells[cells["in_region"]]
    outside_cells = cells[~cells["in_region"]]
    mask = np.array([_in_region(b, k) for b, k in zip(runs["b"], runs["k1"], strict=True)])
    out: list[str] = []
    if inside_cells.empty:
        return [f"**Optimal region** ({region}): no cell of this grid lies inside it."]
    best = cells.sort_values(["F_mean", "cell"]).iloc[0]
    test = one_tailed_test(runs.loc[~mask, "F"], runs.loc[mask, "F"], equal_var=False)
    reason = f"; {test.reason}" if test.reason else ""
    if not test.available:
        verdict = "inconclusive"
    elif test.level >= SIGNIFICANCE_LEVEL:
        verdict = "holds"
    elif best["in_region"]:
        verdict = "inconclusive"
    else:
        verdict = "does not hold"
    out.append(
        f"**Optimal region ({region}): {verdict}.** Mean F inside the region "
        f"{_num(float(inside_cells['F_mean'].mean()))} ({len(inside_cells)} cells, "
        f"{int(mask.sum())} runs) against {_num(float(outside_cells['F_mean'].mean()))} "
        f"outside; Welch's one-tailed test that the runs outside are worse: level "
        f"{_num(test.level)}% (holds at >= {SIGNIFICANCE_LEVEL:g}%; does not hold if the "
        f"region's best cell is not the grid's best and the level is below that{reason}). "
        f"The best cell by mean F is {best['label']} (F {_num(float(best['F_mean']))}), "
        f"{'inside' if best['in_region'] else 'outside'} the region; the region's best cell "
        f"ranks {int(cells['F_mean'].rank(method='min')[inside_cells.index].min())} of "
        f"{len(cells)}."
    )
    rate_in = float(inside_cells["mu_pct"].mean())
    lo, hi = float(inside_cells["mu_pct"].min()), float(inside_cells["mu_pct"].max())
    stall_in = float(inside_cells["mu_stall_pct"].mean())
    holds = math.isfinite(rate_in) and abs(rate_in - ID_DIFFERENCE_RATE) <= ABOUT_TOLERANCE
    what = "idiotypic difference rate" if spec.system == "ID" else "mu rate"
    out.append(
        f"**~{ID_DIFFERENCE_RATE:g}% {what} in the region: "
        f"{'holds' if holds else 'does not hold'}** (within {ABOUT_TOLERANCE:g} points): "
        f"{_pct(rate_in)} on average over the region's cells (range {_pct(lo)}..{_pct(hi)}), "
        f"{_pct(stall_in)} in stall."
    )
    # The b axis: how much the rate moves along b (b >= 10) against along k1.
    big_b = cells[cells["b"] >= 10.0]
    if big_b["b"].nunique() >= 2 and cells["k1"].nunique() >= 2:
        along_b = big_b.groupby("k1")["mu_pct"].agg(lambda s: s.max() - s.min()).mean()
        along_k1 = cells.groupby("b")["mu_pct"].agg(lambda s: s.max() - s.min()).mean()
        f_along_b = big_b.groupby("k1")["F_mean"].agg(lambda s: s.max() - s.min()).mean()
        f_along_k1 = cells.groupby("b")["F_mean"].agg(lambda s: s.max() - s.min()).mean()
        per_b = cells.groupby("b")["mu_pct"].mean()
        listing = ", ".join(f"b={b:g}: {v:.1f}%" for b, v in per_b.items())
        flat = along_b < 0.5 * along_k1
        out.append(
            f"**The b axis {'is flat' if flat else 'is not flat'} above b = 10** (flat: b moves "
            f"the rate less than half as much as k1 does): across "
            f"b >= 10 the {what} moves by {_num(float(along_b))} points on average at fixed "
            f"k1, against {_num(float(along_k1))} points across k1 at fixed b (mean F: "
            f"{_num(float(f_along_b))} vs {_num(float(f_along_k1))}). Mean {what} per b "
            f"(over k1): {listing}. Expected: with concentrations rescaled to total N, b * Sg "
            "dominates the memory term once b exceeds about 10, so k1 should move the rate far "
            "more than b (a numpy check of the network alone: 12-13% for every b from 10 to "
            "320, 18% at b = 5)."
        )
    return out


def render_sweep_report(
    spec: SweepSpec,
    runs: pd.DataFrame,
    cells: pd.DataFrame,
    *,
    phi: float,
    executed: int,
    reused: int,
    files: Mapping[str, Path],
    meta: Mapping[str, str] | None = None,
) -> str:
    lines = [f"# Sweep: {spec.system} on {spec.maze}", ""]
    header = {
        "Sweep": str(spec.name),
        "Axes": "; ".join(f"{n} = {', '.join(_fmt(v) for v in vals)}" for n, vals in spec.axes),
        "Cells": str(spec.cell_count()),
        "Runs per cell": f"{spec.runs} over {', '.join(spec.paratopes)} "
        f"({' + '.join(map(str, split_runs(spec.runs, len(spec.paratopes))))})",
        "Runs": f"{len(runs)} ({executed} executed, {reused} reused from the store)",
        "Fixed parameters": ", ".join(
            f"{k}={_fmt(v)}" for k, v in spec.params.as_dict().items() if k not in spec.axis_names
        ),
        "phi (whole sweep)": _num(phi, 3),
        **(meta or {}),
    }
    lines += [f"- **{k}**: {v}" for k, v in header.items()]
    ignored = [n for n in spec.axis_names if n in NETWORK_PARAMS and spec.system != "ID"]
    if ignored:
        lines += [
            "",
            f"Note: {', '.join(ignored)} only affect I_D's network; {spec.system} ignores them.",
        ]
    lines += ["", "## Findings", ""]
    findings = region_findings(spec, runs, cells)
    if findings:
        for paragraph in findings:
            lines += [paragraph, ""]
    else:
        lines += ["(The optimal-region checks need both b and k1 axes.)", ""]
    incomplete = int((~runs["completed"].astype(bool)).sum())
    if incomplete:
        lines += [
            f"{incomplete} of {len(runs)} runs did not complete within t_max: their T is "
            "t_max (completion per cell in the table below).",
            "",
        ]
    lines += ["## Cells (best mean F first)", ""]
    ordered = cells.sort_values(["F_mean", "cell"])
    headers = [
        *spec.axis_names,
        "runs",
        "done %",
        "T",
        "sigma",
        "F",
        "F sd",
        "mu %",
        "mu stall %",
        "mu free %",
    ]
    rows = []
    for _, c in ordered.iterrows():
        rows.append(
            [
                *(_fmt(float(c[n])) for n in spec.axis_names),
                str(int(c["runs"])),
                _num(float(c["completed_pct"]), 0),
                _num(float(c["T_mean"])),
                _num(float(c["sigma_mean"])),
                _num(float(c["F_mean"])),
                _num(float(c["F_sd"])),
                _num(float(c["mu_pct"])),
                _num(float(c["mu_stall_pct"])),
                _num(float(c["mu_free_pct"])),
            ]
        )
    lines += [md_table(headers, rows), ""]
    plots = [p for name, p in files.items() if name.endswith(".png")]
    if plots:
        lines += ["## Plots", ""]
        lines += [f"![{p.stem}]({p.name})" for p in plots]
        lines += [""]
    lines += [
        "Definitions: F = (T + phi sigma) / 2 with one phi over the whole sweep; mu % = the "
        "share of iterations whose executed antibody differs from alpha (for I_D the idiotypic "
        "difference rate), mean over the cell's runs; stall = stalled now; seeds are shared "
        "by every cell (common random numbers).",
        "",
    ]
    return "\n".join(lines)


def write_sweep_outputs(
    spec: SweepSpec,
    frame: pd.DataFrame,
    out: Path,
    *,
    executed: int = 0,
    reused: int = 0,
    make_plots: bool = True,
    meta: Mapping[str, str] | None = None,
) -> SweepResult:
    """Write ``runs.csv``, ``cells.csv``, the plots and ``report.md`` into ``out``."""
    runs, phi = add_sweep_fitness(frame)
    cells = cell_table(spec, runs)
    files: dict[str, Path] = {}
    files["runs.csv"] = out / "runs.csv"
    runs.to_csv(files["runs.csv"], index=False)
    files["cells.csv"] = out / "cells.csv"
    cells.to_csv(files["cells.csv"], index=False)
    if make_plots:
        files.update(_plots(spec, cells, out))
    report = render_sweep_report(
        spec, runs, cells, phi=phi, executed=executed, reused=reused, files=files, meta=meta
    )
    files["report.md"] = out / "report.md"
    files["report.md"].write_text(report, encoding="utf-8")
    return SweepResult(
        spec=spec,
        runs=runs,
        cells=cells,
        phi=phi,
        executed=executed,
        reused=reused,
        files=files,
    )


#: ``--NAME`` convenience flags of the command line (the generic one is ``--param``).
CLI_AXES: Final = ("b", "k1", "k2", "eta", "mu_stall", "mu_free")


def spec_from_options(
    *,
    system: str,
    maze: str,
    axes: Sequence[tuple[str, str]],
    runs: int,
    paratopes: Sequence[str],
    fixed: Mapping[str, float],
    seed_salt: int = 0,
    name: str | None = None,
) -> SweepSpec:
    """A :class:`SweepSpec` from command-line text: ``axes`` are ``(name, values text)``
    pairs, ``fixed`` the non-swept parameter overrides."""
    parsed: list[tuple[str, tuple[float, ...]]] = []
    for axis, text in axes:
        parsed.append(parse_param(f"{axis}={text}"))
    swept = {n for n, _ in parsed}
    both = sorted(swept & set(fixed))
    if both:
        raise SweepError(f"{', '.join(both)} both swept and fixed")
    params = Params().with_overrides(dict(fixed), "sweep parameters")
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


def summary_lines(result: SweepResult) -> list[str]:
    """The command line's closing lines."""
    best = result.cells.sort_values(["F_mean", "cell"]).iloc[0]
    return [
        f"report: {result.files['report.md']}",
        f"cells: {len(result.cells)}, runs: {len(result.runs)} "
        f"({result.executed} executed, {result.reused} reused)",
        f"best cell by mean F: {best['label']} (F {best['F_mean']:.1f}, mu {best['mu_pct']:.1f}%)",
    ]
