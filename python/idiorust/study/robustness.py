"""Robustness of the paper's findings: the protocol in disjoint seed blocks, pooled.

One draw of 12 runs per system decides each finding of :mod:`idiorust.report.reproduction` once.
This module runs the paper's protocol ``B`` times on disjoint seeds (:func:`block_plans`), decides
every finding on every block and on the pooled runs, and labels each finding
(:func:`robustness`). The definitions (the share, "most", the main comparison of each
finding, "the opposite" and the labels) are in ``docs/robustness.md``.

* Block ``b`` is :func:`~idiorust.plan.plans.paper_protocol` with ``size`` runs per system and
  ``seed_salt = b``: block 0 has the protocol's own seeds (its runs are the stored
  ``reproduce`` runs when ``size`` is the protocol's), the other blocks have seeds from other
  (salt, world, paratope) cells of :func:`~idiorust.plan.plans.crn_seed`. Each block resolves M2's
  ``best_of`` system from its own M1 runs, as the protocol does.
* The pooled frame is the blocks' frames concatenated (``F``, good and bad are recomputed over
  the pooled runs of each world).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Final

import numpy as np
import pandas as pd
from scipy import stats as sps  # type: ignore[import-untyped]

from idiorust._utils.progress import Progress
from idiorust.engines.backend import Backend
from idiorust.engines.local import Engine
from idiorust.errors import ConfigError
from idiorust.paper import (
    ABOUT_TOLERANCE,
    ID_STALL_DIFFERENCE_RATE_APPROX,
    TARGET_MU,
    WORLD_MAZES,
    significant_pairs,
)
from idiorust.plan.plans import PAPER_RUNS, Params, Plan, paper_protocol
from idiorust.report.reproduction import Analysis, Verdict, classify_findings
from idiorust.runs.runner import run_plan
from idiorust.runs.store import ResultStore
from idiorust.stats import inference
from idiorust.stats.common import ALPHA, check_count
from idiorust.stats.labels import label
from idiorust.stats.tables import best_probabilistic_system
from idiorust.study.options import MAX_BLOCKS, MAX_RUNS, STUDY_RESAMPLES
from idiorust.systems import EXTENSION_SYSTEMS, PROBABILISTIC_SYSTEMS, STALL_SYSTEMS

__all__ = [
    "DEFAULT_BLOCKS",
    "ROBUSTNESS_COLUMNS",
    "SYSTEM_SETS",
    "Comparison",
    "block_plans",
    "block_verdicts",
    "main_comparison",
    "protocol_frame",
    "robustness",
    "run_robustness",
]

#: Blocks of the default study.
DEFAULT_BLOCKS: Final = 20
#: What a block runs: the paper's protocol, or every system in every world.
SYSTEM_SETS: Final = ("paper", "all")
#: The columns of :func:`robustness`, in order.
ROBUSTNESS_COLUMNS: Final = (
    "finding",
    "world",
    "blocks",
    "holds_blocks",
    "decided_blocks",
    "share",
    "protocol_verdict",
    "pooled_verdict",
    "comparison",
    "metric",
    "n",
    "n_other",
    "estimate",
    "estimate_other",
    "a12",
    "a12_low",
    "a12_high",
    "difference",
    "difference_low",
    "difference_high",
    "opposite_p",
    "opposite",
    "label",
)


def block_plans(
    blocks: int = DEFAULT_BLOCKS,
    size: int = PAPER_RUNS,
    params: Params | None = None,
    *,
    systems: str = "paper",
) -> list[Plan]:
    """``blocks`` disjoint seed blocks of the paper's protocol, ``size`` runs per system per
    world each: block ``b`` is the protocol with ``seed_salt = b`` (block 0: the protocol's own
    seeds), named ``robustness-<size>-b<b>``.

    ``systems="all"`` runs every system in every world (M2 gets R1-R9 and the RL baseline
    beside I_D, its ``best_of`` is then moot), and the extensions (RM) beside the baseline in
    both; the protocol's runs are a subset of it, with the same seeds, and
    :func:`protocol_frame` selects them. Those plans are named ``robustness-all-<size>-b<b>``."""
    check_count("blocks", blocks, MAX_BLOCKS)
    check_count("size", size, MAX_RUNS)
    check_count("blocks x size (runs per system and world)", blocks * size, MAX_RUNS)
    if systems not in SYSTEM_SETS:
        raise ConfigError(f"systems: must be one of {', '.join(SYSTEM_SETS)}, got {systems!r}")
    base = paper_protocol(size, params)
    prefix = "robustness"
    if systems == "all":
        first = base.worlds[0]
        worlds = tuple(
            replace(
                w,
                systems=first.systems,
                baselines=(*first.baselines, *EXTENSION_SYSTEMS),
                best_of=None,
            )
            for w in base.worlds
        )
        base, prefix = replace(base, worlds=worlds), "robustness-all"
    return [replace(base, name=f"{prefix}-{size}-b{b}", seed_salt=b) for b in range(blocks)]


def protocol_frame(frame: pd.DataFrame) -> pd.DataFrame:
    """The runs of the paper's protocol in one block's frame of a ``systems="all"`` plan: M1
    without the extensions (RM), M2 only I_D, R8 and the best probabilistic system of the
    block's M1 (by mean F, as the protocol chooses it). A frame of the protocol itself comes
    back unchanged."""
    m1, m2 = WORLD_MAZES
    best = best_probabilistic_system(frame, m1)
    keep = {"ID", "R8"} | ({best} if best is not None else set())
    in_m2 = frame["world"] == m2
    protocol = ~frame["system"].isin(EXTENSION_SYSTEMS) & (~in_m2 | frame["system"].isin(keep))
    return frame[protocol].reset_index(drop=True)


@dataclass(frozen=True)
class Comparison:
    """A finding's main comparison on the pooled runs: ``system`` against ``other`` on
    ``metric`` (the claim: ``system`` is better, i.e. lower, or higher when
    ``higher_is_better``), or, with ``other`` ``None``, ``system``'s mean of ``metric``
    (percent) against the interval ``[low, high]`` the claim names."""

    system: str
    other: str | None
    metric: str
    higher_is_better: bool = False
    low: float = math.nan
    high: float = math.nan

    def text(self) -> str:
        if self.other is None:
            return f"{self.system} mean {self.metric} in [{self.low:g}, {self.high:g}]"
        better = "higher" if self.higher_is_better else "lower"
        return f"{self.system} vs {self.other} on {self.metric} ({better} is better)"


def _table_systems(a: Analysis, world: str) -> list[str]:
    return a.table_systems(world)


def _lowest(a: Analysis, world: str, systems: Sequence[str], column: str = "F") -> str | None:
    present = [s for s in systems if s in _table_systems(a, world)]
    return min(present, key=lambda s: a.mean(world, s, column)) if present else None


def _mu_target(a: Analysis, world: str, system: str, column: str, target: float) -> float:
    """How far ``system``'s mean of ``column`` (percent) is from ``target``."""
    rows = a.runs[(a.runs["world"] == world) & (a.runs["system"] == system)]
    values = rows[column].dropna().to_numpy(dtype=float) * 100.0
    return abs(float(values.mean()) - target) if values.size else -math.inf


def main_comparison(number: int, a: Analysis, world: str) -> Comparison | None:
    """The main comparison of finding ``number`` on ``world`` of the pooled analysis ``a``
    (``docs/robustness.md`` defines each), or ``None`` when its systems are missing."""
    others = list(PROBABILISTIC_SYSTEMS)
    pick: str | None
    if number == 1:
        pick = _lowest(a, world, others)
        return None if pick is None else Comparison("ID", pick, "F")
    if number == 2:
        claimed = [s for (s, m), sig in significant_pairs(world).items() if sig and m == "F"]
        pick = _lowest(a, world, claimed)
        return None if pick is None else Comparison("ID", pick, "F")
    if number == 3:
        rest = [s for s in _table_systems(a, world) if s != "ID"]
        if not rest:
            return None
        pick = max(rest, key=lambda s: a.mean(world, s, "good_pct"))
        return Comparison("ID", pick, "good", higher_is_better=True)
    if number == 4:
        pick = _lowest(a, world, [s for s in others if s != "R8"])
        return None if pick is None else Comparison("R8", pick, "F")
    if number == 5:
        return Comparison("ID", "R8", "F")
    tol = ABOUT_TOLERANCE
    if number == 6:
        systems = [s for s in _table_systems(a, world) if s in PROBABILISTIC_SYSTEMS]
        if not systems:
            return None
        far = max(systems, key=lambda s: _mu_target(a, world, s, "mu_rate", TARGET_MU))
        return Comparison(far, None, "mu_rate", low=TARGET_MU - tol, high=TARGET_MU + tol)
    if number == 7:
        overall = _mu_target(a, world, "ID", "mu_rate", TARGET_MU)
        stall = _mu_target(a, world, "ID", "mu_rate_stall", ID_STALL_DIFFERENCE_RATE_APPROX)
        if stall > overall:
            target, column = ID_STALL_DIFFERENCE_RATE_APPROX, "mu_rate_stall"
        else:
            target, column = TARGET_MU, "mu_rate"
        return Comparison("ID", None, column, low=target - tol, high=target + tol)
    if number == 8:
        pairs = [("R8", "R7"), ("R7", "R9")]
        if not set(STALL_SYSTEMS) <= set(_table_systems(a, world)):
            return None

        def support(pair: tuple[str, str]) -> float:  # the claimed order's one-tailed p
            x, y = (_values(a, world, s, "F") for s in pair)
            if x.size < 2 or y.size < 2:
                return math.inf
            return float(sps.mannwhitneyu(x, y, alternative="less").pvalue)

        system, other = max(pairs, key=support)
        return Comparison(system, other, "F")
    raise ConfigError(f"finding: no finding {number}")


def _values(a: Analysis, world: str, system: str, metric: str) -> np.ndarray:
    rows = a.runs[(a.runs["world"] == world) & (a.runs["system"] == system)]
    if "baseline" in rows.columns:
        rows = rows[~rows["baseline"].fillna(False).astype(bool)]
    return rows[metric].dropna().to_numpy(dtype=float)


def _effect(
    a: Analysis, world: str, comparison: Comparison, n_resamples: int, seed: int
) -> dict[str, object]:
    """The comparison's effect sizes, intervals and whether the opposite holds."""
    nan = math.nan
    out: dict[str, object] = {
        "comparison": comparison.text(),
        "metric": comparison.metric,
        "n": 0,
        "n_other": 0,
        "estimate": nan,
        "estimate_other": nan,
        "a12": nan,
        "a12_low": nan,
        "a12_high": nan,
        "difference": nan,
        "difference_low": nan,
        "difference_high": nan,
        "opposite_p": nan,
        "opposite": False,
    }
    x = _values(a, world, comparison.system, comparison.metric)
    if comparison.other is None:
        x = x * 100.0
        out["n"] = x.size
        target = (comparison.low + comparison.high) / 2.0
        if x.size:
            out["estimate"] = float(x.mean())
            out["difference"] = float(x.mean()) - target
        if x.size >= 2 and not np.all(x == x[0]):
            # a two-sided (1 - 2 ALPHA) interval: each bound is a one-tailed test at ALPHA
            ci = inference.bootstrap_ci(
                x, confidence=1.0 - 2 * ALPHA, n_resamples=n_resamples, seed=seed
            )
            out["difference_low"], out["difference_high"] = ci.low - target, ci.high - target
            out["opposite"] = bool(ci.low > comparison.high or ci.high < comparison.low)
        elif x.size >= 2:  # no spread: the mean is its own interval
            out["difference_low"] = out["difference_high"] = out["difference"]
            out["opposite"] = bool(x[0] > comparison.high or x[0] < comparison.low)
        return out
    y = _values(a, world, comparison.other, comparison.metric)
    out["n"], out["n_other"] = x.size, y.size
    if x.size:
        out["estimate"] = float(x.mean())
    if y.size:
        out["estimate_other"] = float(y.mean())
    if x.size < 2 or y.size < 2:
        return out
    worse = "less" if comparison.higher_is_better else "greater"
    mw = inference.mann_whitney(x, y, alternative=worse, n_resamples=n_resamples, seed=seed)
    diff = inference.bootstrap_ci(x, y, n_resamples=n_resamples, seed=seed + 1)
    out.update(
        a12=mw.a12,
        a12_low=mw.interval.low,
        a12_high=mw.interval.high,
        difference=diff.estimate,
        difference_low=diff.low,
        difference_high=diff.high,
        opposite_p=mw.pvalue,
        opposite=bool(mw.pvalue < ALPHA),
    )
    return out


def block_verdicts(frames_by_block: Sequence[pd.DataFrame]) -> pd.DataFrame:
    """Every block's verdicts: one row per block, finding and world decided on it
    (``block``, ``finding``, ``world``, ``verdict``), by ``classify_findings``."""
    rows = [
        {"block": b, "finding": f.number, "world": f.world, "verdict": str(f.verdict)}
        for b, frame in enumerate(frames_by_block)
        for f in classify_findings(frame)
    ]
    return pd.DataFrame(rows, columns=["block", "finding", "world", "verdict"])


def robustness(
    frames_by_block: Sequence[pd.DataFrame],
    *,
    n_resamples: int = STUDY_RESAMPLES,
    seed: int = 0,
    verdicts: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """For each finding on each world (one row each, :data:`ROBUSTNESS_COLUMNS`): the blocks
    where it holds and their share of all blocks, the verdict at block 0 (the protocol's
    seeds) and on the pooled runs, the pooled main comparison (:func:`main_comparison`) with
    its A12 and mean difference (95% bootstrap intervals) or its mean and (1 - 2 ALPHA)
    interval (``difference*``: the mean minus the claimed value), whether the opposite holds
    at :data:`ALPHA`, and the label
    (``docs/robustness.md``). ``verdicts``: :func:`block_verdicts` of the same frames, when
    the caller has them already."""
    if not frames_by_block:
        raise ConfigError("frames_by_block: no blocks")
    for i, frame in enumerate(frames_by_block):
        if not isinstance(frame, pd.DataFrame) or frame.empty:
            raise ConfigError(f"frames_by_block[{i}]: must be a non-empty DataFrame of runs")
    if verdicts is None:
        verdicts = block_verdicts(frames_by_block)
    per_block: list[dict[tuple[int, str], Verdict]] = [{} for _ in frames_by_block]
    for b, number, world, verdict in verdicts[["block", "finding", "world", "verdict"]].itertuples(
        index=False
    ):
        per_block[int(b)][(int(number), str(world))] = Verdict(verdict)
    pooled_frame = pd.concat(list(frames_by_block), ignore_index=True)
    pooled_a = Analysis(pooled_frame)
    pooled = {(f.number, f.world): f.verdict for f in pooled_a.findings}
    cells = sorted({cell for verdicts in per_block for cell in verdicts} | set(pooled))
    blocks = len(frames_by_block)
    records: list[dict[str, object]] = []
    for number, world in cells:
        got = [v.get((number, world)) for v in per_block]
        holds = sum(v is Verdict.HOLDS for v in got)
        decided = sum(v in (Verdict.HOLDS, Verdict.DOES_NOT_HOLD) for v in got)
        share = holds / blocks
        verdict = pooled.get((number, world))
        comparison = main_comparison(number, pooled_a, world) if verdict is not None else None
        effect: dict[str, object]
        if comparison is None:
            effect = {c: math.nan for c in ROBUSTNESS_COLUMNS[8:-1]}
            effect.update(comparison="", metric="", n=0, n_other=0, opposite=False)
        else:
            effect = _effect(pooled_a, world, comparison, n_resamples, seed + 2 * len(records))
        protocol = got[0]
        records.append(
            {
                "finding": number,
                "world": world,
                "blocks": blocks,
                "holds_blocks": holds,
                "decided_blocks": decided,
                "share": share,
                "protocol_verdict": "" if protocol is None else str(protocol),
                "pooled_verdict": "" if verdict is None else str(verdict),
                **effect,
                "label": label(
                    holds_pooled=verdict is Verdict.HOLDS,
                    share=share,
                    opposite_pooled=bool(effect["opposite"]),
                    holds_at_protocol=protocol is Verdict.HOLDS,
                ),
            }
        )
    return pd.DataFrame.from_records(records, columns=list(ROBUSTNESS_COLUMNS))


def run_robustness(
    backend: Backend,
    store: ResultStore,
    blocks: int = DEFAULT_BLOCKS,
    size: int = PAPER_RUNS,
    threads: int | None = None,
    engine: Engine | None = None,
    *,
    params: Params | None = None,
    systems: str = "paper",
    progress: bool | Progress = False,
    on_block: Callable[[int, pd.DataFrame], None] | None = None,
) -> tuple[pd.DataFrame, list[pd.DataFrame]]:
    """Run :func:`block_plans` through :func:`~idiorust.runs.runner.run_plan` into ``store``
    (stored runs are reused, so an interrupted study resumes) and return
    ``(robustness(protocol frames), frames)``: ``frames`` hold every run of each block (with
    ``systems="all"``, more than the protocol's), the findings are decided on
    :func:`protocol_frame` of each. ``on_block(b, frame)`` is called after each block."""
    frames: list[pd.DataFrame] = []
    for b, plan in enumerate(block_plans(blocks, size, params, systems=systems)):
        result = run_plan(plan, backend, store, threads=threads, progress=progress, engine=engine)
        frame = result.frame.assign(block=b)
        frames.append(frame)
        if on_block is not None:
            on_block(b, frame)
    return robustness([protocol_frame(f) for f in frames]), frames
