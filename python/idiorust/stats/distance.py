"""The distance from a set of runs to a published table (``docs/fit.md``, "The distance").

A *target* is a table in ``table5.csv``'s schema: one row per world and system with the number
of runs behind it and the means of T, sigma, mu (%), the good % and the bad % (and F, whose
order the rank term compares). The default target is the paper's Table 5
(:func:`paper_target`); :func:`read_target` reads any other (a researcher's own reference
runs, as ``idiorust reproduce`` writes them).

For every cell (world, system, metric) of the target that our runs cover::

    z = (our mean - target mean) / (s * sqrt(1 / n_ours + 1 / n_target))

with ``s`` a fixed scale: for T, sigma and mu the standard deviation of the metric in the
world in a *reference* set of our runs (:func:`reference_scale`; a fit's reference is the
documented model on the same seed blocks), pooled over its systems and floored at the
metric's published resolution, one unit; for the good and bad shares ``100 sqrt(p (1 - p))``
at the target's share, smoothed: ``p = (n_target share + 1/2) / (n_target + 1)``. The
target's mean is itself a draw of ``n_target`` runs, hence its term: a reconstruction that is
the target's model, with the reference's spread, has about ``E[z^2] = 1`` whatever our number
of runs. The scale is fixed so that no point can come closer by spreading its runs. Then::

    distance = sqrt(mean z^2) + RANK_WEIGHT * mean over worlds of (1 - tau)

where tau is Kendall's tau-b between the target's order of mean F and ours over the systems of
a world present in both (worlds with fewer than two such systems have no rank term).
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np
import pandas as pd
from scipy import stats as sps  # type: ignore[import-untyped]

from idiorust._utils.files import read_text_capped
from idiorust.errors import ConfigError
from idiorust.paper import TABLE5
from idiorust.stats.common import baseline_mask
from idiorust.stats.tables import add_fitness
from idiorust.systems import SYSTEMS

__all__ = [
    "DISTANCE_METRICS",
    "MAX_TARGET_BYTES",
    "PAPER_TARGET_RUNS",
    "RANK_WEIGHT",
    "TARGET_COLUMNS",
    "Distance",
    "distance",
    "paper_target",
    "read_target",
    "reference_scale",
    "target_from_frame",
]

#: The metrics compared (the target's column names; ours are computed from the runs).
DISTANCE_METRICS: Final = ("T", "sigma", "mu", "good_pct", "bad_pct")
#: The columns a target must have (``table5.csv``'s names).
TARGET_COLUMNS: Final = ("world", "system", "runs", *DISTANCE_METRICS, "F")
#: Runs behind each row of the paper's Table 5 (Section 4: 12 per system and world).
PAPER_TARGET_RUNS: Final = 12
#: The weight of the rank term against the root mean square z.
RANK_WEIGHT: Final = 1.0
#: The largest target file read.
MAX_TARGET_BYTES: Final = 4 * 1024 * 1024
#: The floor of our standard deviation per continuous metric: the published resolution.
_RESOLUTION: Final = {"T": 1.0, "sigma": 1.0, "mu": 1.0}
#: Share metrics: (our column of booleans, percent).
_SHARES: Final = {"good_pct": "good", "bad_pct": "bad"}
_BOUNDED: Final = ("mu", "good_pct", "bad_pct")


@dataclass(frozen=True)
class Distance:
    """A distance and its parts: ``rms_z`` over ``cells`` (one row per world, system and
    metric: ours, the target's, z), the rank term (``tau`` per world) and the total."""

    value: float
    rms_z: float
    rank: float
    cells: pd.DataFrame
    tau: dict[str, float]


def paper_target() -> pd.DataFrame:
    """The paper's Table 5 as a target (``runs`` = :data:`PAPER_TARGET_RUNS`)."""
    rows = [
        {
            "world": world,
            "system": system,
            "runs": PAPER_TARGET_RUNS,
            "T": r.T,
            "sigma": r.sigma,
            "mu": r.mu,
            "good_pct": r.good,
            "bad_pct": r.bad,
            "F": r.F,
        }
        for (world, system), r in TABLE5.items()
    ]
    return pd.DataFrame(rows, columns=list(TARGET_COLUMNS))


def _number(text: object, where: str) -> float:
    if isinstance(text, float | int) and not isinstance(text, bool):
        return float(text)
    s = str(text).strip()
    if s == "" or s.lower() == "nan":
        return math.nan
    try:
        value = float(s)
    except ValueError:
        raise ConfigError(f"{where}: not a number: {s[:40]!r}") from None
    if math.isnan(value):
        return math.nan
    return value


def check_target(frame: pd.DataFrame, where: str) -> pd.DataFrame:
    """``frame`` as a target (:data:`TARGET_COLUMNS`, RL baseline rows dropped): a
    :class:`~idiorust.errors.ConfigError` naming the row and column of anything wrong. An
    empty metric cell means the target does not publish it (the cell is not compared)."""
    missing = [c for c in TARGET_COLUMNS if c not in frame.columns]
    if missing:
        raise ConfigError(f"{where}: missing column(s) {', '.join(missing)}")
    if "baseline" in frame.columns:
        frame = frame[~baseline_mask(frame.assign(baseline=_flags(frame["baseline"], where)))]
    records = []
    seen: set[tuple[str, str]] = set()
    for i, row in enumerate(frame[list(TARGET_COLUMNS)].itertuples(index=False), start=2):
        here = f"{where}, line {i}"
        world, system = str(row[0]).strip(), str(row[1]).strip()
        if not world or len(world) > 100 or not world.isprintable():
            raise ConfigError(f"{here}: world must be a printable name of 1-100 characters")
        if system not in SYSTEMS:
            raise ConfigError(
                f"{here}: unknown system {system[:20]!r} (known: {', '.join(SYSTEMS)})"
            )
        if (world, system) in seen:
            raise ConfigError(f"{here}: a second row for {world} {system}")
        seen.add((world, system))
        runs = _number(row[2], f"{here}, runs")
        if not (math.isfinite(runs) and runs >= 2 and runs == int(runs) and runs <= 1e9):
            raise ConfigError(f"{here}, runs: must be an integer >= 2, got {row[2]!r}"[:200])
        values = {}
        for name, value in zip(TARGET_COLUMNS[3:], row[3:], strict=True):
            v = _number(value, f"{here}, {name}")
            if math.isinf(v) or v < 0 or (name in _BOUNDED and v > 100):
                bound = "in [0, 100]" if name in _BOUNDED else "finite and >= 0"
                raise ConfigError(f"{here}, {name}: must be {bound}, got {v!r}")
            values[name] = v
        records.append({"world": world, "system": system, "runs": int(runs), **values})
    if not records:
        raise ConfigError(f"{where}: no rows")
    return pd.DataFrame(records, columns=list(TARGET_COLUMNS))


def _flags(series: pd.Series, where: str) -> pd.Series:
    text = series.astype(str).str.strip().str.lower()
    bad = ~text.isin(["true", "false", "1", "0", "", "nan"])
    if bad.any():
        raise ConfigError(
            f"{where}, line {int(np.argmax(bad.to_numpy())) + 2}, baseline: must be True or False"
        )
    return text.isin(["true", "1"])


def read_target(path: str | Path) -> pd.DataFrame:
    """The target in the CSV file ``path`` (``table5.csv``'s schema; :func:`check_target`)."""
    where = f"target {str(path)!r}"
    text = read_text_capped(path, MAX_TARGET_BYTES, "target")
    try:
        frame = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, ValueError) as exc:
        first = str(exc).splitlines()[0][:120] if str(exc) else type(exc).__name__
        raise ConfigError(f"{where}: not a CSV table ({first})") from None
    return check_target(frame, where)


def target_from_frame(frame: pd.DataFrame) -> pd.DataFrame:
    """Our runs as a target (their Table 5 means and counts), as ``--target`` would read
    the ``table5.csv`` of the same runs."""
    table = _ours(frame)
    rows = [
        {
            "world": w,
            "system": s,
            "runs": int(c["n"]),
            **{m: c[m] for m in (*DISTANCE_METRICS, "F")},
        }
        for (w, s), c in table.items()
    ]
    return pd.DataFrame(rows, columns=list(TARGET_COLUMNS))


def _ours(frame: pd.DataFrame) -> dict[tuple[str, str], dict[str, float]]:
    """Per (world, system) of the table runs: n, each metric's mean, sd and (shares) count."""
    runs = add_fitness(frame)
    runs = runs[~baseline_mask(runs)]
    out: dict[tuple[str, str], dict[str, float]] = {}
    for (world, system), rows in runs.groupby(["world", "system"], sort=False):
        cell: dict[str, float] = {"n": float(len(rows)), "F": float(rows["F"].mean())}
        per_metric = {
            "T": rows["T"].to_numpy(dtype=float),
            "sigma": rows["sigma"].to_numpy(dtype=float),
            "mu": rows["mu_rate"].to_numpy(dtype=float) * 100.0,
        }
        for metric, values in per_metric.items():
            values = values[np.isfinite(values)]
            cell[metric] = float(values.mean()) if values.size else math.nan
            cell[f"{metric}_n"] = float(values.size)
            cell[f"{metric}_sd"] = float(values.std(ddof=1)) if values.size > 1 else math.nan
        for metric, column in _SHARES.items():
            k = float(rows[column].astype(bool).sum())
            n = float(len(rows))
            cell[metric] = 100.0 * k / n
            cell[f"{metric}_n"] = n
        out[(str(world), str(system))] = cell
    return out


def reference_scale(frame: pd.DataFrame) -> dict[tuple[str, str], float]:
    """The scale of each (world, continuous metric): the standard deviation of the metric in
    ``frame``'s runs of the world, pooled over its systems, floored at the metric's published
    resolution. A fit takes it once, from the documented model's runs, so that every point is
    measured with the same yardstick (a point cannot come closer by spreading its runs)."""
    cells = _ours(frame)
    out: dict[tuple[str, str], float] = {}
    for world in dict.fromkeys(w for w, _ in cells):
        here = [c for (w, _), c in cells.items() if w == world]
        for metric, floor in _RESOLUTION.items():
            dof = [(c[f"{metric}_n"] - 1.0, c[f"{metric}_sd"]) for c in here]
            dof = [(d, sd) for d, sd in dof if d > 0 and math.isfinite(sd)]
            total = sum(d for d, _ in dof)
            pooled = math.sqrt(sum(d * sd * sd for d, sd in dof) / total) if total else 0.0
            out[(world, metric)] = max(pooled, floor)
    return out


def distance(
    frame: pd.DataFrame,
    target: pd.DataFrame,
    *,
    systems: Sequence[str] | None = None,
    scale: Mapping[tuple[str, str], float] | None = None,
) -> Distance:
    """The distance (module docstring) from the runs of ``frame`` (one row per run, the
    columns of a plan's frame) to ``target`` (:func:`check_target`'s schema), over the target's
    rows of ``systems`` (default: all). A target row without runs of ours is a
    :class:`~idiorust.errors.ConfigError`: the protocol must run what the target publishes."""
    ours = _ours(frame)
    yardstick = reference_scale(frame) if scale is None else scale
    rows = target if systems is None else target[target["system"].isin(list(systems))]
    if rows.empty:
        raise ConfigError(f"target: no rows for the systems {', '.join(systems or ())}")
    cells = []
    t: Any
    for t in rows.itertuples(index=False):
        key = (str(t.world), str(t.system))
        if key not in ours:
            raise ConfigError(f"target: {key[0]} {key[1]} has no runs of ours")
        cell = ours[key]
        for metric in DISTANCE_METRICS:
            published = float(getattr(t, metric))
            mean = cell[metric]
            if not (math.isfinite(published) and math.isfinite(mean)):
                continue
            if metric in _RESOLUTION:
                if (key[0], metric) not in yardstick:
                    raise ConfigError(f"scale: no {metric} scale for world {key[0]}")
                sd = yardstick[(key[0], metric)]
            else:  # a share: its spread under the target, smoothed
                n_t = float(t.runs)
                p = (published / 100.0 * n_t + 0.5) / (n_t + 1.0)
                sd = 100.0 * math.sqrt(p * (1.0 - p))
            se = sd * math.sqrt(1.0 / cell[f"{metric}_n"] + 1.0 / float(t.runs))
            cells.append(
                {
                    "world": key[0],
                    "system": key[1],
                    "metric": metric,
                    "ours": mean,
                    "target": published,
                    "n": int(cell[f"{metric}_n"]),
                    "n_target": int(t.runs),
                    "se": se,
                    "z": (mean - published) / se,
                }
            )
    table = pd.DataFrame(
        cells, columns=["world", "system", "metric", "ours", "target", "n", "n_target", "se", "z"]
    )
    rms = float(np.sqrt(np.mean(table["z"].to_numpy() ** 2))) if len(table) else math.nan
    tau: dict[str, float] = {}
    for world, w_rows in rows.groupby("world", sort=False):
        f_rows: Any = w_rows
        pairs = [
            (float(r.F), ours[(str(world), str(r.system))]["F"])
            for r in f_rows.itertuples(index=False)
            if math.isfinite(float(r.F))
        ]
        if len(pairs) < 2:
            continue
        value = sps.kendalltau([a for a, _ in pairs], [b for _, b in pairs]).statistic
        tau[str(world)] = float(value) if math.isfinite(value) else 0.0
    rank = float(np.mean([1.0 - v for v in tau.values()])) if tau else 0.0
    return Distance(rms + RANK_WEIGHT * rank, rms, rank, table, tau)
