"""The paper's statistics (Section 4) on a frame of runs, and Tables 5 and 6.

Input frames have one row per run with at least ``world``, ``system``, ``T`` and ``sigma``
(and, for the mu and mechanism tables, the other summary columns). ``baseline`` marks runs
reported beside the tables (the RL-only baseline): they get an F with their world's phi and
are classified good / bad against the world's thresholds, but are not part of the runs those
are computed over.

Definitions (see ``docs/experiments.md``):

* ``phi = mean T / mean sigma`` over the world's table runs; ``F = (T + phi * sigma) / 2``.
  If mean sigma is 0, phi is undefined, ``F = T / 2`` and ``sigma_zero`` is flagged.
* good: ``F < mean F`` of the world's table runs; bad: ``F >= 90th percentile`` of them
  (:func:`numpy.percentile`, linear interpolation), ties included. When all F are equal no run
  is good and every run is bad (the rule, applied literally).
* one-tailed two-sample t-tests of each system against I_D of its world (the system's mean is
  greater, i.e. worse): ``scipy.stats.ttest_ind(system, ID, alternative="greater")``,
  Student's (the paper's) and Welch's (``equal_var=False``). The significant difference
  level is ``(1 - p) * 100`` rounded to one decimal; significant means a level >= 99.0 as
  displayed. Zero variance on both sides, or fewer than two runs on a side: n/a (NaN).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
import pandas as pd
from scipy import stats as sps  # type: ignore[import-untyped]

from idiorust.paper import (
    SIGNIFICANCE_LEVEL,
    TABLE5,
    TABLE6,
    is_paper_world,
    paper_implied_phi,
    paper_phi,
    paper_recomputed_f,
)
from idiorust.stats.common import METRICS, baseline_mask
from idiorust.systems import PROBABILISTIC_SYSTEMS, SYSTEMS

__all__ = [
    "TTest",
    "WorldFitness",
    "add_fitness",
    "best_probabilistic_system",
    "fitness",
    "mechanism_table",
    "one_tailed_test",
    "significance_level",
    "significance_tests",
    "system_order",
    "system_summary",
    "table5",
    "table6",
    "table6_from_tests",
    "world_fitness",
    "world_table",
]

#: Percentile of the bad-run threshold.
BAD_PERCENTILE: Final = 90.0


def _mean(values: np.ndarray) -> float:
    """Mean without rounding surprises: exactly the value when all are equal, else fsum / n."""
    if values.size == 0:
        return float("nan")
    if np.all(values == values[0]):
        return float(values[0])
    return math.fsum(values.tolist()) / values.size


@dataclass(frozen=True)
class WorldFitness:
    """phi and the good / bad thresholds of one world (over its table runs)."""

    world: str
    runs: int
    mean_t: float
    mean_sigma: float
    phi: float  # NaN when mean sigma is 0
    sigma_zero: bool
    mean_f: float
    p90_f: float


def fitness(t: np.ndarray, sigma: np.ndarray) -> tuple[float, np.ndarray, bool]:
    """``(phi, F, sigma_zero)`` of a set of runs with course times ``t`` and stall counts
    ``sigma``: ``phi = mean T / mean sigma``, ``F = (T + phi sigma) / 2``; when mean sigma is
    0, phi is NaN, ``F = T / 2`` and ``sigma_zero`` is true (no runs: phi NaN, F empty). The
    one definition, used for the paper's worlds and for the sweeps."""
    t = np.asarray(t, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    mean_t, mean_sigma = _mean(t), _mean(sigma)
    sigma_zero = bool(t.size > 0 and mean_sigma == 0.0)
    phi = float("nan") if sigma_zero or t.size == 0 else mean_t / mean_sigma
    f = t / 2.0 if sigma_zero else (t + phi * sigma) / 2.0
    return phi, f, sigma_zero


def world_fitness(frame: pd.DataFrame) -> dict[str, WorldFitness]:
    """phi, mean F and the 90th percentile of F per world, over its table runs."""
    table = frame[~baseline_mask(frame)]
    out: dict[str, WorldFitness] = {}
    for world in pd.unique(frame["world"]):
        rows = table[table["world"] == world]
        t = rows["T"].to_numpy(dtype=float)
        sigma = rows["sigma"].to_numpy(dtype=float)
        mean_t, mean_sigma = _mean(t), _mean(sigma)
        phi, f, sigma_zero = fitness(t, sigma)
        p90 = float(np.percentile(f, BAD_PERCENTILE)) if f.size else float("nan")
        out[str(world)] = WorldFitness(
            world=str(world),
            runs=int(rows.shape[0]),
            mean_t=mean_t,
            mean_sigma=mean_sigma,
            phi=phi,
            sigma_zero=sigma_zero,
            mean_f=_mean(f),
            p90_f=p90,
        )
    return out


def add_fitness(frame: pd.DataFrame) -> pd.DataFrame:
    """A copy of ``frame`` with ``phi``, ``sigma_zero``, ``F``, ``good`` and ``bad`` columns."""
    out = frame.copy()
    worlds = world_fitness(frame)
    phi = out["world"].map(lambda w: worlds[str(w)].phi).astype(float)
    zero = out["world"].map(lambda w: worlds[str(w)].sigma_zero).astype(bool)
    t = out["T"].astype(float)
    sigma = out["sigma"].astype(float)
    out["phi"] = phi
    out["sigma_zero"] = zero
    out["F"] = np.where(zero, t / 2.0, (t + phi * sigma) / 2.0)
    mean_f = out["world"].map(lambda w: worlds[str(w)].mean_f).astype(float)
    p90 = out["world"].map(lambda w: worlds[str(w)].p90_f).astype(float)
    out["good"] = out["F"] < mean_f
    out["bad"] = out["F"] >= p90
    return out


def _ensure_fitness(frame: pd.DataFrame) -> pd.DataFrame:
    needed = {"F", "good", "bad", "phi"}
    return frame if needed <= set(frame.columns) else add_fitness(frame)


def system_order(systems: Sequence[str]) -> list[str]:
    """Systems in the paper's order (I_D, R1-R9, RL), unknown names last in given order."""
    known = [s for s in SYSTEMS if s in systems]
    return known + [s for s in dict.fromkeys(systems) if s not in SYSTEMS]


def _groups(frame: pd.DataFrame) -> list[tuple[str, str, pd.DataFrame]]:
    """(world, system, rows) in world order of appearance, then the paper's system order;
    baselines after the table systems."""
    out: list[tuple[str, str, pd.DataFrame]] = []
    base = baseline_mask(frame)
    for world in pd.unique(frame["world"]):
        in_world = frame["world"] == world
        for is_base in (False, True):
            rows = frame[in_world & (base == is_base)]
            for system in system_order(list(pd.unique(rows["system"]))):
                out.append((str(world), system, rows[rows["system"] == system]))
    return out


def best_probabilistic_system(frame: pd.DataFrame, world: str) -> str | None:
    """The probabilistic system (R1-R9) with the lowest mean F among ``world``'s table runs
    (F with the world's phi); ties go to the earlier system. ``None`` if there is none."""
    rows = frame[(frame["world"] == world) & ~baseline_mask(frame)]
    if rows.empty:
        return None
    rows = add_fitness(rows)
    means = rows.groupby("system")["F"].mean()
    candidates = [s for s in PROBABILISTIC_SYSTEMS if s in means.index]
    if not candidates:
        return None
    return str(min(candidates, key=lambda s: (float(means[s]), PROBABILISTIC_SYSTEMS.index(s))))


def _pct(series: pd.Series) -> float:
    s = series.dropna()
    return float(s.astype(float).mean() * 100.0) if len(s) else float("nan")


def _mean_col(rows: pd.DataFrame, column: str, scale: float = 1.0) -> float:
    if column not in rows.columns:
        return float("nan")
    s = rows[column].astype(float).dropna()
    return float(s.mean() * scale) if len(s) else float("nan")


def _system_row(world: str, system: str, rows: pd.DataFrame) -> dict[str, object]:
    return {
        "world": world,
        "system": system,
        "baseline": bool(baseline_mask(rows).any()),
        "runs": int(rows.shape[0]),
        "completed_pct": _pct(rows["completed"]) if "completed" in rows else math.nan,
        "T": _mean_col(rows, "T"),
        "sigma": _mean_col(rows, "sigma"),
        "F": _mean_col(rows, "F"),
        "mu": _mean_col(rows, "mu_rate", 100.0),
        "good_pct": _pct(rows["good"]),
        "bad_pct": _pct(rows["bad"]),
    }


def system_summary(frame: pd.DataFrame) -> pd.DataFrame:
    """Per world and system: runs, completion %, means of T, sigma, F, mu (%) and the good /
    bad shares (%), over our runs."""
    frame = _ensure_fitness(frame)
    return pd.DataFrame.from_records(
        [_system_row(world, system, rows) for world, system, rows in _groups(frame)]
    )


def world_table(frame: pd.DataFrame) -> pd.DataFrame:
    """Per world: table runs, mean T, mean sigma, phi (ours and the paper's recomputed from its
    own means), whether mean sigma is 0, mean F, the bad threshold and the good / bad counts."""
    frame = _ensure_fitness(frame)
    table = frame[~baseline_mask(frame)]
    records = []
    for name, wf in world_fitness(frame).items():
        rows = table[table["world"] == name]
        try:
            ppaper = paper_phi(name)
        except KeyError:
            ppaper = math.nan
        records.append(
            {
                "world": name,
                "runs": wf.runs,
                "mean_T": wf.mean_t,
                "mean_sigma": wf.mean_sigma,
                "phi": wf.phi,
                "phi_paper_recomputed": ppaper,
                "sigma_zero": wf.sigma_zero,
                "mean_F": wf.mean_f,
                "p90_F": wf.p90_f,
                "good": int(rows["good"].sum()),
                "bad": int(rows["bad"].sum()),
            }
        )
    return pd.DataFrame.from_records(records)


def _paper_world(frame: pd.DataFrame, world: str) -> bool:
    """Whether the paper's figures apply to ``world`` of ``frame``: the paper's world name, run
    in the paper's maze for it (when the frame records mazes)."""
    if "maze" not in frame.columns:
        return is_paper_world(world)
    return is_paper_world(world, set(frame.loc[frame["world"] == world, "maze"].astype(str)))


def table5(frame: pd.DataFrame) -> pd.DataFrame:
    """Table 5, ours beside the paper's: one row per world and system (baselines last).

    Columns: ``world, system, baseline, runs, completed_pct, stalled_iterations,
    longest_stall`` and for each of ``T, sigma, F, mu, good_pct, bad_pct`` ours and
    ``<name>_paper``, plus ``F_paper_recomputed`` (the paper's F recomputed from its own T and
    sigma with phi = mean T / mean sigma of its rows) and ``phi_paper_implied`` (the phi that
    the paper's published F implies for that row). Percentages are in %, mu included.
    """
    frame = _ensure_fitness(frame)
    records = []
    for world, system, rows in _groups(frame):
        ours = _system_row(world, system, rows)
        paper = TABLE5.get((world, system)) if _paper_world(frame, world) else None
        nan = math.nan
        records.append(
            {
                **{k: ours[k] for k in ("world", "system", "baseline", "runs", "completed_pct")},
                "stalled_iterations": _mean_col(rows, "stalled_iterations"),
                "longest_stall": _mean_col(rows, "longest_stall"),
                "T": ours["T"],
                "T_paper": paper.T if paper else nan,
                "sigma": ours["sigma"],
                "sigma_paper": paper.sigma if paper else nan,
                "F": ours["F"],
                "F_paper": paper.F if paper else nan,
                "F_paper_recomputed": paper_recomputed_f(world, system) if paper else nan,
                "phi_paper_implied": paper_implied_phi(world, system) if paper else nan,
                "mu": ours["mu"],
                "mu_paper": paper.mu if paper else nan,
                "good_pct": ours["good_pct"],
                "good_pct_paper": paper.good if paper else nan,
                "bad_pct": ours["bad_pct"],
                "bad_pct_paper": paper.bad if paper else nan,
            }
        )
    return pd.DataFrame.from_records(records)


def mechanism_table(frame: pd.DataFrame) -> pd.DataFrame:
    """Per world and system, in %: the share of stall iterations, the mu rate (overall, in
    stall now, in stall now or at the previous iteration, free) and the RL success rate of the
    executed antibody when it differs from alpha (and of alpha itself), in stall and free.
    Rates are means over runs; runs without a sample (NaN) are skipped. The observed rates in
    a condition carry ``_pct`` (``mu_stall_pct``), so that they never share a name with the
    run parameters ``mu_stall`` and ``mu_free`` that set them."""
    records = []
    for world, system, rows in _groups(frame):
        records.append(
            {
                "world": world,
                "system": system,
                "runs": int(rows.shape[0]),
                "stall_share": _mean_col(rows, "stall_share", 100.0),
                "stalled_iterations": _mean_col(rows, "stalled_iterations"),
                "mu": _mean_col(rows, "mu_rate", 100.0),
                "mu_stall_pct": _mean_col(rows, "mu_rate_stall", 100.0),
                "mu_stall_recent_pct": _mean_col(rows, "mu_rate_stall_recent", 100.0),
                "mu_free_pct": _mean_col(rows, "mu_rate_free", 100.0),
                "rl_success_alt_stall": _mean_col(rows, "rl_success_alt_stall", 100.0),
                "rl_success_alt_free": _mean_col(rows, "rl_success_alt_free", 100.0),
                "rl_success_alpha_stall": _mean_col(rows, "rl_success_alpha_stall", 100.0),
                "rl_success_alpha_free": _mean_col(rows, "rl_success_alpha_free", 100.0),
            }
        )
    return pd.DataFrame.from_records(records)


# -- significance ---------------------------------------------------------------------------


@dataclass(frozen=True)
class TTest:
    """A one-tailed two-sample t-test (the system's mean greater than I_D's)."""

    statistic: float
    pvalue: float
    level: float  # (1 - p) * 100 to one decimal; NaN when n/a
    reason: str  # "" or why the test is n/a

    @property
    def available(self) -> bool:
        return not math.isnan(self.level)

    @property
    def significant(self) -> bool | None:
        """Level >= 99.0 (as displayed); ``None`` when n/a."""
        return None if not self.available else self.level >= SIGNIFICANCE_LEVEL


def significance_level(pvalue: float) -> float:
    """``(1 - p) * 100`` rounded to one decimal (NaN stays NaN)."""
    if math.isnan(pvalue):
        return math.nan
    return round((1.0 - pvalue) * 100.0, 1)


def one_tailed_test(
    system: Sequence[float] | np.ndarray,
    reference: Sequence[float] | np.ndarray,
    *,
    equal_var: bool = True,
) -> TTest:
    """``scipy.stats.ttest_ind(system, reference, alternative="greater", equal_var=...)``
    with the paper's n/a rules."""
    a = np.asarray(system, dtype=float)
    b = np.asarray(reference, dtype=float)
    a, b = a[~np.isnan(a)], b[~np.isnan(b)]
    nan = math.nan
    if a.size < 2 or b.size < 2:
        return TTest(nan, nan, nan, "fewer than two runs on a side")
    if np.all(a == a[0]) and np.all(b == b[0]):
        return TTest(nan, nan, nan, "zero variance on both sides")
    with warnings.catch_warnings():
        # scipy warns about precision loss when the data are nearly identical.
        warnings.simplefilter("ignore", RuntimeWarning)
        res = sps.ttest_ind(a, b, alternative="greater", equal_var=equal_var)
    stat, p = float(res.statistic), float(res.pvalue)
    if math.isnan(p):
        return TTest(stat, p, nan, "undefined")
    return TTest(stat, p, significance_level(p), "")


def significance_tests(frame: pd.DataFrame, reference: str = "ID") -> pd.DataFrame:
    """Long form: one row per world, system (not the reference) and metric, with Student's
    and Welch's statistic, p-value, level and n/a reason."""
    frame = _ensure_fitness(frame)
    records = []
    # The reference's rows and whether the paper's figures apply, once per world.
    table = frame[(frame["system"] == reference) & ~baseline_mask(frame)]
    refs = {str(w): table[table["world"] == w] for w in pd.unique(frame["world"])}
    paper_worlds = {w: _paper_world(frame, w) for w in refs}
    for world, system, rows in _groups(frame):
        if system == reference:
            continue
        ref = refs[world]
        for metric in METRICS:
            record: dict[str, object] = {"world": world, "system": system, "metric": metric}
            for name, equal_var in (("student", True), ("welch", False)):
                if ref.empty:
                    t = TTest(math.nan, math.nan, math.nan, f"no {reference} runs")
                else:
                    t = one_tailed_test(
                        rows[metric].to_numpy(float),
                        ref[metric].to_numpy(float),
                        equal_var=equal_var,
                    )
                record[f"{name}_t"] = t.statistic
                record[f"{name}_p"] = t.pvalue
                record[f"{name}_level"] = t.level
                record[f"{name}_reason"] = t.reason
            paper = TABLE6.get((world, system)) if paper_worlds[world] else None
            record["paper_level"] = paper.get(metric) if paper is not None else math.nan
            records.append(record)
    columns = (
        ["world", "system", "metric"]
        + [
            f"{name}_{what}"
            for name in ("student", "welch")
            for what in ("t", "p", "level", "reason")
        ]
        + ["paper_level"]
    )
    return pd.DataFrame.from_records(records, columns=columns)


def table6(frame: pd.DataFrame, reference: str = "ID") -> pd.DataFrame:
    """Table 6, ours beside the paper's: one row per world and system compared with I_D.

    Columns ``world, system`` and, per metric ``m`` in (T, sigma, F): ``m`` (Student's level,
    the paper's test), ``m_welch`` and ``m_paper``. NaN means n/a (ours) or absent (paper).
    """
    return table6_from_tests(significance_tests(frame, reference))


def table6_from_tests(tests: pd.DataFrame) -> pd.DataFrame:
    """:func:`table6` from :func:`significance_tests` already computed."""
    records: list[dict[str, object]] = []
    for (world, system), rows in tests.groupby(["world", "system"], sort=False):
        record: dict[str, object] = {"world": world, "system": system}
        for metric in METRICS:
            r = rows[rows["metric"] == metric].iloc[0]
            record[metric] = r["student_level"]
            record[f"{metric}_welch"] = r["welch_level"]
            record[f"{metric}_paper"] = r["paper_level"]
        records.append(record)
    columns = ["world", "system"] + [
        f"{m}{suffix}" for m in METRICS for suffix in ("", "_welch", "_paper")
    ]
    return pd.DataFrame.from_records(records, columns=columns)
