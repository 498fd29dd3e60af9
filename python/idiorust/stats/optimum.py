"""The location of the optimum of a metric over one swept parameter, with its uncertainty.

A sweep gives each value of a parameter (a *cell*) a set of runs. :func:`optimum` says which
cell has the lowest mean metric (lower F is better), how sure that is, and which cells cannot
be told apart from it; :func:`cell_means` gives every cell's mean with its interval. Both are
computed per group of ``by`` (e.g. per system) from the same bootstrap (``docs/optimum.md``):

* **Resampling.** In each of ``n_resamples`` resamples the runs of every cell are drawn with
  replacement, independently of every other cell, and every cell's mean is recomputed.
* **Argmin and ties.** The best cell is the one with the lowest mean; means equal up to
  floating-point rounding (relative :data:`TIE_TOLERANCE`) tie. On the data a tie goes to
  the lowest parameter value; in a resample a tie splits that resample's vote equally
  between the tied cells, so identical cells share the votes instead of the first taking all.
* **The optimum's interval.** ``share`` of a cell is its share of the resamples' votes; the
  interval ``[low, high]`` of the optimum's location is the percentile interval of that
  discrete distribution over the parameter values: ``low`` the smallest value whose
  cumulative share reaches ``(1 - confidence) / 2``, ``high`` the smallest value whose
  cumulative share reaches ``1 - (1 - confidence) / 2``.
* **Not distinguishable from the best.** A cell is *indistinguishable* from the best when it
  is at least as good as the best (a lower or tied mean) in at least ``(1 - confidence) / 2``
  of the resamples, i.e. the percentile interval of ``mean(cell) - mean(best)`` reaches 0.
  Every cell the resamples ever choose often enough to matter (a share of at least
  ``(1 - confidence) / 2``) is in the set; the best always is. No correction for the number
  of cells is made, so the set errs on the generous side.
* **Cell intervals.** ``low`` / ``high`` of a cell's mean are the percentile interval of its
  resampled means at ``confidence``.

The random draws come from ``numpy.random.default_rng`` seeded by ``seed`` and the group's
key, so a group's answer does not depend on which other groups the frame holds. Bad input
raises a :class:`~idiorust.errors.ConfigError` naming the column, group or argument.
"""

from __future__ import annotations

import math
import numbers
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
import pandas as pd

from idiorust.errors import ConfigError
from idiorust.stats.common import MAX_RESAMPLES, is_integer

__all__ = [
    "CELL_COLUMNS",
    "N_RESAMPLES",
    "OPTIMUM_COLUMNS",
    "TIE_TOLERANCE",
    "cell_means",
    "optimum",
]

#: Default number of bootstrap resamples.
N_RESAMPLES: Final = 1999
#: Means whose difference is at most this times max(1, |best|) tie.
TIE_TOLERANCE: Final = 1e-12
#: The columns of :func:`cell_means` after the ``by`` columns.
CELL_COLUMNS: Final = (
    "parameter",
    "value",
    "metric",
    "n",
    "mean",
    "sd",
    "low",
    "high",
    "share",
    "at_least_as_good",
    "best",
    "indistinguishable",
)
#: The columns of :func:`optimum` after the ``by`` columns.
OPTIMUM_COLUMNS: Final = (
    "parameter",
    "metric",
    "cells",
    "runs",
    "best",
    "best_mean",
    "best_mean_low",
    "best_mean_high",
    "best_share",
    "low",
    "high",
    "indistinguishable",
    "indistinguishable_low",
    "indistinguishable_high",
    "confidence",
    "n_resamples",
    "seed",
)


@dataclass(frozen=True)
class _Group:
    key: tuple[Any, ...]
    values: np.ndarray  # the cells' parameter values, ascending
    samples: list[np.ndarray]  # each cell's metric values


@dataclass(frozen=True)
class _Boot:
    means: np.ndarray  # (cells,) the data's means
    sds: np.ndarray
    low: np.ndarray
    high: np.ndarray
    share: np.ndarray  # (cells,) share of the resamples' votes
    as_good: np.ndarray  # (cells,) share of resamples at least as good as the best
    best: int
    loc_low: float
    loc_high: float


def _check_args(n_resamples: int, confidence: float, seed: int) -> None:
    if not is_integer(n_resamples) or not 1 <= n_resamples <= MAX_RESAMPLES:
        raise ConfigError(
            f"n_resamples: must be an integer >= 1 and at most {MAX_RESAMPLES:,}, "
            f"got {n_resamples!r}"
        )
    if (
        not isinstance(confidence, numbers.Real)
        or isinstance(confidence, bool)
        or not 0.0 < float(confidence) < 1.0
    ):
        raise ConfigError(f"confidence: must be a number in (0, 1), got {confidence!r}")
    if not is_integer(seed) or seed < 0:
        raise ConfigError(f"seed: must be a non-negative integer, got {seed!r}")


def _by_columns(by: Sequence[str] | str) -> tuple[str, ...]:
    if isinstance(by, str):
        return (by,)
    out = tuple(by)
    for name in out:
        if not isinstance(name, str):
            raise ConfigError(f"by: column names must be strings, got {name!r}")
    if len(set(out)) != len(out):
        raise ConfigError(f"by: a column named twice in {list(out)}")
    return out


def _numeric(runs: pd.DataFrame, column: str, what: str) -> np.ndarray:
    try:
        values = runs[column].to_numpy(dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{what} column {column!r}: not numeric ({exc})") from None
    return values


def _groups(runs: pd.DataFrame, parameter: str, metric: str, by: tuple[str, ...]) -> list[_Group]:
    if not isinstance(runs, pd.DataFrame):
        raise ConfigError(f"runs: must be a pandas DataFrame, got {type(runs).__name__}")
    if parameter in by or metric in by or parameter == metric:
        raise ConfigError(
            f"parameter {parameter!r}, metric {metric!r} and by {list(by)} must be "
            "different columns"
        )
    missing = [c for c in (parameter, metric, *by) if c not in runs.columns]
    if missing:
        raise ConfigError(
            f"runs: missing column(s) {', '.join(map(repr, missing))} "
            f"(columns: {', '.join(map(str, runs.columns))})"
        )
    if runs.empty:
        raise ConfigError("runs: no rows")
    params = _numeric(runs, parameter, "parameter")
    bad = ~np.isfinite(params)
    if bad.any():
        row = runs.index[int(np.flatnonzero(bad)[0])]
        raise ConfigError(f"parameter column {parameter!r}: not a finite number at row {row!r}")
    metrics = _numeric(runs, metric, "metric")
    frame = pd.DataFrame({"_p": params, "_m": metrics}, index=runs.index)
    for name in by:
        frame[f"_by_{name}"] = runs[name].to_numpy()
    keys = [f"_by_{name}" for name in by]
    out: list[_Group] = []
    grouped = frame.groupby(keys, sort=True, dropna=False) if keys else [((), frame)]
    for key, rows in grouped:
        key_tuple = key if isinstance(key, tuple) else (key,)
        where = _where(by, key_tuple)
        bad = ~np.isfinite(rows["_m"].to_numpy())
        if bad.any():
            row = rows.index[int(np.flatnonzero(bad)[0])]
            value = float(rows["_m"].to_numpy()[int(np.flatnonzero(bad)[0])])
            raise ConfigError(
                f"metric column {metric!r}{where}: {value} at row {row!r} "
                f"({parameter} = {rows.loc[row, '_p']:g})"
            )
        values = np.unique(rows["_p"].to_numpy(dtype=float))
        if values.size < 2:
            raise ConfigError(
                f"parameter {parameter!r}{where}: one value ({values[0]:g}); an optimum "
                "needs at least two cells"
            )
        samples = [rows.loc[rows["_p"] == v, "_m"].to_numpy(dtype=float) for v in values]
        out.append(_Group(tuple(key_tuple), values.astype(float), samples))
    return out


def _where(by: tuple[str, ...], key: tuple[Any, ...]) -> str:
    if not by:
        return ""
    return " (" + ", ".join(f"{n} = {v}" for n, v in zip(by, key, strict=True)) + ")"


def _mean(values: np.ndarray) -> float:
    # fsum: the same multiset of values gives the same mean in any order (ties stay ties)
    return math.fsum(values.tolist()) / values.size


def _rng(seed: int, key: tuple[Any, ...]) -> np.random.Generator:
    text = "\x1f".join(str(k) for k in key)
    return np.random.default_rng([seed, zlib.crc32(text.encode("utf-8"))])


def _tied(means: np.ndarray) -> np.ndarray:
    """Boolean mask of the entries tied with the minimum (along the last axis)."""
    best = means.min(axis=-1, keepdims=True)
    mask: np.ndarray = means <= best + TIE_TOLERANCE * np.maximum(1.0, np.abs(best))
    return mask


def _quantile_step(values: np.ndarray, shares: np.ndarray, q: float) -> float:
    """The smallest value whose cumulative share reaches ``q`` (inverted CDF)."""
    cumulative = np.cumsum(shares)
    i = int(np.searchsorted(cumulative, q - 1e-12, side="left"))
    return float(values[min(i, values.size - 1)])


def _bootstrap(group: _Group, n_resamples: int, confidence: float, seed: int) -> _Boot:
    rng = _rng(seed, group.key)
    cells = len(group.samples)
    means = np.array([_mean(s) for s in group.samples])
    sds = np.array([float(np.std(s, ddof=1)) if s.size > 1 else math.nan for s in group.samples])
    boot = np.empty((n_resamples, cells))
    for j, sample in enumerate(group.samples):  # cells in ascending parameter order
        idx = rng.integers(0, sample.size, size=(n_resamples, sample.size))
        boot[:, j] = np.sort(sample[idx], axis=1).sum(axis=1) / sample.size
    tail = (1.0 - confidence) / 2.0
    low = np.quantile(boot, tail, axis=0)
    high = np.quantile(boot, 1.0 - tail, axis=0)
    best = int(np.flatnonzero(_tied(means))[0])  # ties on the data: the lowest value
    tied = _tied(boot)
    votes = (tied / tied.sum(axis=1, keepdims=True)).sum(axis=0)
    share = votes / n_resamples
    gap = boot - boot[:, [best]]
    scale = TIE_TOLERANCE * np.maximum(1.0, np.abs(boot[:, [best]]))
    as_good = (gap <= scale).mean(axis=0)
    as_good[best] = 1.0
    return _Boot(
        means=means,
        sds=sds,
        low=low,
        high=high,
        share=share,
        as_good=as_good,
        best=best,
        loc_low=_quantile_step(group.values, share, tail),
        loc_high=_quantile_step(group.values, share, 1.0 - tail),
    )


def _run(
    runs: pd.DataFrame,
    parameter: str,
    metric: str,
    by: Sequence[str] | str,
    n_resamples: int,
    confidence: float,
    seed: int,
) -> tuple[tuple[str, ...], list[tuple[_Group, _Boot]]]:
    _check_args(n_resamples, confidence, seed)
    names = _by_columns(by)
    groups = _groups(runs, parameter, metric, names)
    return names, [
        (g, _bootstrap(g, int(n_resamples), float(confidence), int(seed))) for g in groups
    ]


def _format_values(values: np.ndarray) -> str:
    return ";".join(f"{v:.12g}" for v in values)


def cell_means(
    runs: pd.DataFrame,
    parameter: str,
    metric: str = "F",
    by: Sequence[str] | str = (),
    *,
    n_resamples: int = N_RESAMPLES,
    confidence: float = 0.95,
    seed: int = 0,
) -> pd.DataFrame:
    """One row per group of ``by`` and cell (value of ``parameter``, ascending): the ``by``
    values, then :data:`CELL_COLUMNS`: the parameter's name, its ``value``, the ``metric``'s
    name, the cell's runs ``n``, ``mean``, ``sd`` (ddof 1, NaN for one run), the percentile
    interval ``low`` / ``high`` of the mean, its ``share`` of the bootstrap's argmin votes,
    ``at_least_as_good`` (share of resamples where it is as good as the best or better),
    ``best`` (the data's argmin) and ``indistinguishable`` from the best. The same
    resamples as :func:`optimum` with the same arguments."""
    names, results = _run(runs, parameter, metric, by, n_resamples, confidence, seed)
    tail = (1.0 - float(confidence)) / 2.0
    records: list[dict[str, Any]] = []
    for group, boot in results:
        for j, value in enumerate(group.values):
            record: dict[str, Any] = dict(zip(names, group.key, strict=True))
            record.update(
                parameter=parameter,
                value=float(value),
                metric=metric,
                n=int(group.samples[j].size),
                mean=float(boot.means[j]),
                sd=float(boot.sds[j]),
                low=float(boot.low[j]),
                high=float(boot.high[j]),
                share=float(boot.share[j]),
                at_least_as_good=float(boot.as_good[j]),
                best=j == boot.best,
                indistinguishable=bool(boot.as_good[j] >= tail - 1e-12),
            )
            records.append(record)
    return pd.DataFrame.from_records(records, columns=[*names, *CELL_COLUMNS])


def optimum(
    runs: pd.DataFrame,
    *,
    parameter: str,
    metric: str = "F",
    by: Sequence[str] | str = (),
    n_resamples: int = N_RESAMPLES,
    confidence: float = 0.95,
    seed: int = 0,
) -> pd.DataFrame:
    """One row per group of ``by``: the ``by`` values, then :data:`OPTIMUM_COLUMNS`: the
    parameter and metric names, the number of ``cells`` and ``runs``, the ``best`` cell's
    parameter value (lowest mean ``metric``; ties: the lowest value), its ``best_mean`` with
    the mean's interval, ``best_share`` (its share of the bootstrap's argmin votes), the
    optimum location's percentile interval ``low`` / ``high``, the cells not distinguishable
    from the best (``indistinguishable``: their values joined by ``;``, with the smallest and
    largest), and the bootstrap's ``confidence``, ``n_resamples`` and ``seed``. Definitions
    in the module's docstring and ``docs/optimum.md``."""
    names, results = _run(runs, parameter, metric, by, n_resamples, confidence, seed)
    tail = (1.0 - float(confidence)) / 2.0
    records: list[dict[str, Any]] = []
    for group, boot in results:
        b = boot.best
        close = group.values[boot.as_good >= tail - 1e-12]
        record: dict[str, Any] = dict(zip(names, group.key, strict=True))
        record.update(
            parameter=parameter,
            metric=metric,
            cells=int(group.values.size),
            runs=int(sum(s.size for s in group.samples)),
            best=float(group.values[b]),
            best_mean=float(boot.means[b]),
            best_mean_low=float(boot.low[b]),
            best_mean_high=float(boot.high[b]),
            best_share=float(boot.share[b]),
            low=boot.loc_low,
            high=boot.loc_high,
            indistinguishable=_format_values(close),
            indistinguishable_low=float(close.min()),
            indistinguishable_high=float(close.max()),
            confidence=float(confidence),
            n_resamples=int(n_resamples),
            seed=int(seed),
        )
        records.append(record)
    return pd.DataFrame.from_records(records, columns=[*names, *OPTIMUM_COLUMNS])
