"""Mechanism analyses on one run's full per-iteration log (``RunSpec(..., log="full")``).

Every function takes the log as a mapping of column name to numpy array (``RunResult.log``,
or a dict of arrays built by hand) and is pure: it reads the columns it names and returns
numbers, never changing the log. A missing column, a column of the wrong length (every column
has one row per iteration) or a value out of its range raises :class:`ConfigError` naming the
column. The columns are those of ``docs/experiments.md`` (the per-iteration log); the
definitions here are in ``docs/analysis.md``.

Conventions used throughout:

* an action is the antibody executed at a row; the RL verdict on it is ``rl_verdict`` of the
  NEXT row (row ``i``'s verdict scores row ``i - 1``'s action), so the last row's action is
  unscored;
* a stall onset is a row with ``stalled & ~stalled_previous`` (sigma is their count);
* the conditions are R7-R9's: ``stall`` (stalled now), ``stall_or_previous`` (stalled now or
  at the previous iteration) and ``free`` (neither). ``stall`` rows are also
  ``stall_or_previous`` rows; ``stall_or_previous`` and ``free`` partition the run.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Final, Literal

import numpy as np
import numpy.typing as npt
import pandas as pd

from idiorust import _core
from idiorust.errors import ConfigError

#: Antibodies (and S1 ranks 1..N), from the native table.
N_ANTIBODIES: Final = len(_core.antibodies())
#: The conditions of :func:`alternative_ranks`, in table order.
CONDITIONS: Final = ("stall", "stall_or_previous", "free")
#: Eq. (11)'s b and k2 at the paper's values (the native defaults, ``NetworkParams::PAPER``).
PAPER_B: Final = float(_core.defaults()["b"])
PAPER_K2: Final = float(_core.defaults()["k2"])


def _rows(log: Mapping[str, Any]) -> int:
    """The number of iterations (the length of ``t``, or of ``executed`` without ``t``)."""
    for name in ("t", "executed"):
        if name in log and log[name] is not None:
            return int(np.shape(log[name])[0]) if np.ndim(log[name]) else 0
    raise ConfigError("log: missing column 't' (and 'executed'): cannot tell its length")


def _column(log: Mapping[str, Any], name: str, n: int, *, wide: bool = False) -> npt.NDArray[Any]:
    """Column ``name`` as an array of ``n`` rows (``(n, 16)`` when ``wide``), or ConfigError."""
    if name not in log:
        raise ConfigError(f"log: missing column {name!r} (a log='full' run has it)")
    value = log[name]
    if value is None:
        raise ConfigError(f"log: column {name!r} is None (an I_D run has it)")
    array = np.asarray(value)
    shape = (n, N_ANTIBODIES) if wide else (n,)
    if array.shape != shape:
        raise ConfigError(f"log: column {name!r} has shape {array.shape}, expected {shape}")
    return array


def _antibodies(log: Mapping[str, Any], name: str, n: int) -> npt.NDArray[np.int64]:
    array = _column(log, name, n).astype(np.int64)
    if array.size and (array.min() < 0 or array.max() >= N_ANTIBODIES):
        raise ConfigError(f"log: column {name!r} has an antibody outside 0..{N_ANTIBODIES - 1}")
    return array


def _flags(log: Mapping[str, Any], name: str, n: int) -> npt.NDArray[np.bool_]:
    array = _column(log, name, n)
    if array.dtype != np.bool_:
        raise ConfigError(f"log: column {name!r} has dtype {array.dtype}, expected bool")
    return array


def stall_onsets(log: Mapping[str, Any]) -> npt.NDArray[np.bool_]:
    """Per row, whether a stall starts there (``stalled & ~stalled_previous``)."""
    n = _rows(log)
    return _flags(log, "stalled", n) & ~_flags(log, "stalled_previous", n)


def alternative_ranks(log: Mapping[str, Any]) -> pd.DataFrame:
    """The S1 rank of the alternative executed instead of alpha, by condition, with the RL
    success rate per rank: the paper's future-work table for one run.

    Rows: every condition of :data:`CONDITIONS` times every rank 2..16 (45 rows, zeros
    included, so tables of several runs add up row by row). Columns: ``condition``, ``rank``,
    ``count`` (rows of that condition where ``executed != alpha`` and the executed antibody
    has that S1 rank), ``scored`` (those whose action has an RL verdict: all but the last
    row), ``successes`` (verdict 1, read from the next row's ``rl_verdict``) and
    ``success_rate`` (``successes / scored``; NaN when none is scored).

    Needs ``executed``, ``alpha``, ``rank_executed``, ``rl_verdict``, ``stalled`` and
    ``stalled_previous``; ``rank_executed`` must be 1 exactly where ``executed == alpha``.
    """
    n = _rows(log)
    executed = _antibodies(log, "executed", n)
    alpha = _antibodies(log, "alpha", n)
    rank = _column(log, "rank_executed", n).astype(np.int64)
    verdict = _column(log, "rl_verdict", n).astype(np.int64)
    stalled = _flags(log, "stalled", n)
    previous = _flags(log, "stalled_previous", n)
    if rank.size and (rank.min() < 1 or rank.max() > N_ANTIBODIES):
        raise ConfigError(f"log: column 'rank_executed' has a rank outside 1..{N_ANTIBODIES}")
    if np.any((rank == 1) != (executed == alpha)):
        raise ConfigError("log: column 'rank_executed' is not 1 exactly where executed == alpha")
    if np.any(~np.isin(verdict, (-1, 0, 1))):
        raise ConfigError("log: column 'rl_verdict' has a value outside -1, 0, 1")
    # The verdict on row i's action is row i + 1's; the last action is unscored.
    outcome = np.append(verdict[1:], -1)
    alternative = executed != alpha
    masks = {
        "stall": stalled,
        "stall_or_previous": stalled | previous,
        "free": ~(stalled | previous),
    }
    rows = []
    for condition in CONDITIONS:
        chosen = alternative & masks[condition]
        for r in range(2, N_ANTIBODIES + 1):
            at = chosen & (rank == r)
            scored = int(np.count_nonzero(at & (outcome >= 0)))
            successes = int(np.count_nonzero(at & (outcome == 1)))
            rows.append(
                {
                    "condition": condition,
                    "rank": r,
                    "count": int(np.count_nonzero(at)),
                    "scored": scored,
                    "successes": successes,
                    "success_rate": successes / scored if scored else float("nan"),
                }
            )
    return pd.DataFrame(rows)


def limit_cycles(
    log: Mapping[str, Any], k: int = 5, *, key: Literal["cause", "onset"] = "cause"
) -> dict[str, Any]:
    """Repeated stall onsets: the same antibody, from the same presenting set, stalling again
    within ``k`` iterations (a bump-reverse limit cycle).

    Each stall onset (row ``i`` with ``stalled & ~stalled_previous``) has a key: with
    ``key="cause"`` (the default) the antibody executed and the ``presenting`` mask at row
    ``i - 1``, the action that ran into the stall (an onset at row 0 has no cause and no key);
    with ``key="onset"`` those at row ``i`` itself. An onset is *repeated* when an earlier
    onset ``j`` with ``i - k <= j < i`` has the same key; the cycle it closes spans rows
    ``j .. i - 1`` for the latest such ``j``.

    Returns ``k``, ``sigma`` (onsets), ``repeated`` (repeated onsets),
    ``sigma_without_cycles`` (``sigma - repeated``), ``cycle_iterations`` (rows inside at
    least one cycle, at most the run's), ``cycle_share`` (that over the rows; NaN for an empty
    log), ``iterations`` and ``repeated_rows`` (the rows of the repeated onsets, for
    timelines). Needs ``executed``, ``presenting``, ``stalled`` and ``stalled_previous``.
    """
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise ConfigError(f"limit_cycles: k must be an integer >= 1, got {k!r}")
    if key not in ("cause", "onset"):
        raise ConfigError(f"limit_cycles: key must be 'cause' or 'onset', got {key!r}")
    n = _rows(log)
    executed = _antibodies(log, "executed", n)
    presenting = _column(log, "presenting", n).astype(np.int64)
    onsets = np.flatnonzero(stall_onsets(log))
    shift = 1 if key == "cause" else 0
    in_cycle = np.zeros(n, dtype=np.bool_)
    repeated_rows: list[int] = []
    last_seen: dict[tuple[int, int], int] = {}
    for i in (int(v) for v in onsets):
        if i - shift < 0:
            continue
        onset_key = (int(executed[i - shift]), int(presenting[i - shift]))
        j = last_seen.get(onset_key)
        if j is not None and i - j <= k:
            repeated_rows.append(i)
            in_cycle[j:i] = True
        last_seen[onset_key] = i
    sigma = len(onsets)
    cycle_iterations = int(np.count_nonzero(in_cycle))
    return {
        "k": k,
        "sigma": sigma,
        "repeated": len(repeated_rows),
        "sigma_without_cycles": sigma - len(repeated_rows),
        "cycle_iterations": cycle_iterations,
        "cycle_share": cycle_iterations / n if n else float("nan"),
        "iterations": n,
        "repeated_rows": np.asarray(repeated_rows, dtype=np.int64),
    }


def lock_ins(log: Mapping[str, Any], k: int = 20) -> dict[str, Any]:
    """Lock-ins: the same non-alpha antibody executed at more than ``k`` consecutive rows.

    A lock-in is a maximal run of consecutive rows with ``executed != alpha`` and the same
    ``executed`` antibody, longer than ``k`` rows. Returns ``k``, ``count``, ``starts`` (first
    rows), ``lengths`` (rows each), ``antibodies`` (the antibody of each), ``lock_in_iterations``
    (their total), ``share`` (that over the run's rows, the share of T spent locked in; NaN for
    an empty log) and ``iterations``. Needs ``executed`` and ``alpha``.
    """
    if isinstance(k, bool) or not isinstance(k, int) or k < 0:
        raise ConfigError(f"lock_ins: k must be an integer >= 0, got {k!r}")
    n = _rows(log)
    executed = _antibodies(log, "executed", n)
    alpha = _antibodies(log, "alpha", n)
    # -1 marks rows that cannot belong to a lock-in (alpha executed).
    label = np.where(executed != alpha, executed, -1)
    starts: list[int] = []
    lengths: list[int] = []
    antibodies: list[int] = []
    if n:
        breaks = np.flatnonzero(np.diff(label)) + 1
        bounds = np.concatenate(([0], breaks, [n]))
        for a, b in itertools.pairwise(bounds):
            if label[a] >= 0 and b - a > k:
                starts.append(int(a))
                lengths.append(int(b - a))
                antibodies.append(int(label[a]))
    total = sum(lengths)
    return {
        "k": k,
        "count": len(lengths),
        "starts": np.asarray(starts, dtype=np.int64),
        "lengths": np.asarray(lengths, dtype=np.int64),
        "antibodies": np.asarray(antibodies, dtype=np.int64),
        "lock_in_iterations": total,
        "share": total / n if n else float("nan"),
        "iterations": n,
    }


def concentration_memory(
    log: Mapping[str, Any], *, b: float = PAPER_B, k2: float = PAPER_K2
) -> dict[str, Any]:
    """How much I_D's concentration memory changes its choice (an I_D log only).

    ``memory_share``: the share of rows where beta (``executed``, which I_D executes) differs
    from ``argmax(sg)`` (ties to the lowest index, as the controller), i.e. where the carried
    concentrations, not this iteration's Sg, decide; ``memory_rows`` counts them.

    The weight of the concentration term against ``b Sg`` in Eq. (11),
    ``C'_t = (1 - k2) C_{t-1} + b Sg_t``: per row, ``sum_i |(1 - k2) C_{t-1,i}|`` over
    ``sum_i |b Sg_{t,i}|``, with ``C_{t-1}`` the previous row's ``concentrations`` (all 1
    before the first row). ``b`` and ``k2`` are not in the log: pass the run's (the paper's
    80 and 0.05 by default). Returns ``weight`` (per row; inf where every Sg is 0),
    ``weight_median`` and ``weight_mean`` (over the finite rows; NaN if none), and
    ``iterations``. Needs ``executed``, ``sg`` and ``concentrations``; ``sg`` must be finite
    (NaN: a system without a network).
    """
    for name, value in (("b", b), ("k2", k2)):
        if not np.isfinite(value) or value < 0:
            raise ConfigError(
                f"concentration_memory: {name} must be finite and >= 0, got {value!r}"
            )
    n = _rows(log)
    executed = _antibodies(log, "executed", n)
    sg = _column(log, "sg", n, wide=True).astype(np.float64)
    conc = _column(log, "concentrations", n, wide=True).astype(np.float64)
    if not np.all(np.isfinite(sg)):
        raise ConfigError("log: column 'sg' is not finite (NaN: not an I_D log)")
    memory = executed != np.argmax(sg, axis=1) if n else np.zeros(0, dtype=np.bool_)
    previous = np.vstack((np.ones((1, N_ANTIBODIES)), conc[:-1])) if n else conc
    carried = np.abs((1.0 - k2) * previous).sum(axis=1)
    driven = np.abs(b * sg).sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        weight = np.where(driven > 0, carried / np.where(driven > 0, driven, 1.0), np.inf)
    finite = weight[np.isfinite(weight)]
    rows = int(np.count_nonzero(memory))
    return {
        "memory_rows": rows,
        "memory_share": rows / n if n else float("nan"),
        "weight": weight,
        "weight_median": float(np.median(finite)) if finite.size else float("nan"),
        "weight_mean": float(np.mean(finite)) if finite.size else float("nan"),
        "iterations": n,
    }


def usage_trace(log: Mapping[str, Any], decay: float = 0.9) -> npt.NDArray[np.float64]:
    """Each antibody's decayed past use, ``(n, 16)``: ``u_t = decay * u_{t-1} + e_t`` with
    ``e_t`` the one-hot of row ``t``'s ``executed`` and ``u`` 0 before the first row (row ``t``
    includes its own action). ``decay`` in [0, 1]: 0 is this row's use only, 1 the running
    count. Needs ``executed``."""
    if not 0.0 <= decay <= 1.0:
        raise ConfigError(f"usage_trace: decay must be in [0, 1], got {decay!r}")
    n = _rows(log)
    executed = _antibodies(log, "executed", n)
    trace = np.zeros((n, N_ANTIBODIES))
    current = np.zeros(N_ANTIBODIES)
    for t in range(n):
        current *= decay
        current[executed[t]] += 1.0
        trace[t] = current
    return trace


def concentration_vs_use(log: Mapping[str, Any], decay: float = 0.9) -> pd.DataFrame:
    """I_D's concentrations against past use, per antibody (an I_D log only).

    One row per antibody: ``antibody``, ``uses`` (rows executing it), ``mean_concentration``
    and ``correlation``, Pearson's r between the antibody's ``concentrations`` column and its
    :func:`usage_trace` with ``decay`` (NaN when either is constant). Needs ``executed`` and
    ``concentrations``.
    """
    n = _rows(log)
    conc = _column(log, "concentrations", n, wide=True).astype(np.float64)
    trace = usage_trace(log, decay)
    executed = _antibodies(log, "executed", n)
    rows = []
    for i in range(N_ANTIBODIES):
        c, u = conc[:, i], trace[:, i]
        constant = n < 2 or np.ptp(c) == 0 or np.ptp(u) == 0
        r = float("nan") if constant else float(np.corrcoef(c, u)[0, 1])
        rows.append(
            {
                "antibody": i,
                "uses": int(np.count_nonzero(executed == i)),
                "mean_concentration": float(c.mean()) if n else float("nan"),
                "correlation": r,
            }
        )
    return pd.DataFrame(rows)


def _no_network(log: Mapping[str, Any], n: int) -> bool:
    """Whether the log is of a system without a network: ``concentrations`` None or every
    ``sg`` NaN (a partly NaN ``sg`` is left to :func:`concentration_memory` to refuse)."""
    if log.get("concentrations", ()) is None:
        return True
    sg = _column(log, "sg", n, wide=True).astype(np.float64)
    return bool(np.all(np.isnan(sg)))


def run_mechanisms(
    log: Mapping[str, Any],
    *,
    cycle_k: int = 5,
    lock_k: int = 20,
    b: float = PAPER_B,
    k2: float = PAPER_K2,
) -> dict[str, float | int]:
    """One flat row of a run's mechanism figures, from :func:`limit_cycles` (``cycle_k``),
    :func:`lock_ins` (``lock_k``), :func:`alternative_ranks` and :func:`concentration_memory`
    (``b``, ``k2``).

    Keys: ``iterations``, ``sigma``, ``repeated_onsets``, ``sigma_without_cycles``,
    ``cycle_iterations``, ``cycle_share``, ``lock_ins`` (their count), ``lock_in_iterations``,
    ``lock_in_share``, ``alternatives`` (rows with ``executed != alpha``),
    ``alternative_share`` (that over the rows), ``alternative_rank_mean`` (the mean
    ``rank_executed`` over those rows; NaN if none), ``memory_share`` and ``weight_median``
    (NaN for a system without a network: ``concentrations`` None or ``sg`` all NaN). Shares
    are NaN for an empty log.
    """
    n = _rows(log)
    cycles = limit_cycles(log, cycle_k)
    locks = lock_ins(log, lock_k)
    ranks = alternative_ranks(log)
    # stall_or_previous and free partition the run: each alternative is counted once there.
    partition = ranks[ranks["condition"] != "stall"]
    alternatives = int(partition["count"].sum())
    rank_total = int((partition["count"] * partition["rank"]).sum())
    if _no_network(log, n):
        memory_share, weight_median = float("nan"), float("nan")
    else:
        memory = concentration_memory(log, b=b, k2=k2)
        memory_share, weight_median = memory["memory_share"], memory["weight_median"]
    return {
        "iterations": n,
        "sigma": cycles["sigma"],
        "repeated_onsets": cycles["repeated"],
        "sigma_without_cycles": cycles["sigma_without_cycles"],
        "cycle_iterations": cycles["cycle_iterations"],
        "cycle_share": cycles["cycle_share"],
        "lock_ins": locks["count"],
        "lock_in_iterations": locks["lock_in_iterations"],
        "lock_in_share": locks["share"],
        "alternatives": alternatives,
        "alternative_share": alternatives / n if n else float("nan"),
        "alternative_rank_mean": rank_total / alternatives if alternatives else float("nan"),
        "memory_share": float(memory_share),
        "weight_median": float(weight_median),
    }


#: The count columns of an :func:`alternative_ranks` table, summed by
#: :func:`pool_alternative_ranks`.
_RANK_COUNTS: Final = ("count", "scored", "successes")


def pool_alternative_ranks(tables: Iterable[pd.DataFrame], by: Sequence[str] = ()) -> pd.DataFrame:
    """Several runs' :func:`alternative_ranks` tables added up per (``*by``, ``condition``,
    ``rank``).

    ``by`` names extra columns the tables carry (``"system"``, ``"world"``...): one pooled
    block per combination of their values, in order of first appearance, each with the 45
    rows of :func:`alternative_ranks` in its order (conditions of :data:`CONDITIONS`, ranks
    2..16; rows absent from every table count 0). ``count``, ``scored`` and ``successes`` are
    summed, ``success_rate`` recomputed (``successes / scored``, NaN when nothing is scored)
    and ``share`` added: ``count`` over the block's and condition's total ``count`` (NaN when
    that is 0), so a condition's shares add up to 1. A table missing a column, or with a
    condition, rank or count outside the table's ranges, raises ConfigError naming it.
    """
    by = list(by)
    needed = [*by, "condition", "rank", *_RANK_COUNTS]
    frames = []
    for i, table in enumerate(tables):
        missing = [c for c in needed if c not in table.columns]
        if missing:
            raise ConfigError(f"pool_alternative_ranks: table {i} has no column(s) {missing}")
        frame = table[needed]
        bad_condition = ~frame["condition"].isin(CONDITIONS)
        if bad_condition.any():
            value = frame["condition"][bad_condition].iloc[0]
            raise ConfigError(
                f"pool_alternative_ranks: table {i} has condition {value!r}, not one of "
                f"{list(CONDITIONS)}"
            )
        rank = pd.to_numeric(frame["rank"], errors="coerce")
        if not rank.isin(range(2, N_ANTIBODIES + 1)).all():
            raise ConfigError(
                f"pool_alternative_ranks: table {i} column 'rank' has a value outside "
                f"2..{N_ANTIBODIES}"
            )
        for name in _RANK_COUNTS:
            values = pd.to_numeric(frame[name], errors="coerce")
            if values.isna().any() or (values < 0).any() or (values % 1 != 0).any():
                raise ConfigError(
                    f"pool_alternative_ranks: table {i} column {name!r} is not a count "
                    "(an integer >= 0)"
                )
        frames.append(frame)
    if not frames:
        raise ConfigError("pool_alternative_ranks: no tables to pool")
    stacked = pd.concat(frames, ignore_index=True)
    keys = [*by, "condition", "rank"]
    sums = stacked.groupby(keys, sort=False, dropna=False)[list(_RANK_COUNTS)].sum()
    groups = list(stacked[by].drop_duplicates().itertuples(index=False, name=None)) if by else [()]
    index = pd.MultiIndex.from_tuples(
        [
            (*g, condition, r)
            for g in groups
            for condition in CONDITIONS
            for r in range(2, N_ANTIBODIES + 1)
        ],
        names=keys,
    )
    pooled = sums.reindex(index, fill_value=0).astype(np.int64).reset_index()
    scored = pooled["scored"].to_numpy(dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        pooled["success_rate"] = np.where(
            scored > 0, pooled["successes"] / np.where(scored > 0, scored, 1.0), np.nan
        )
    totals = pooled.groupby([*by, "condition"], sort=False, dropna=False)["count"].transform("sum")
    total = totals.to_numpy(dtype=np.float64)
    pooled["share"] = np.where(total > 0, pooled["count"] / np.where(total > 0, total, 1.0), np.nan)
    return pooled


def time_step(log: Mapping[str, Any]) -> float:
    """The control interval: the step of the ``t`` column (0, 0.5, 1.0, ... gives 0.5).

    ``t`` must be evenly spaced (to a relative 1e-9) and increasing; a log of fewer than two
    rows has no step and gives NaN."""
    n = _rows(log)
    t = _column(log, "t", n).astype(np.float64)
    if n < 2:
        return float("nan")
    steps = np.diff(t)
    step = float(steps[0])
    if not step > 0 or not np.allclose(steps, step, rtol=1e-9, atol=0.0):
        raise ConfigError("log: column 't' is not evenly spaced and increasing")
    return step


def room_times(log: Mapping[str, Any]) -> pd.DataFrame:
    """Where a run spends its time: one row per course segment ("room") ``0 ..
    max(doors_passed)``, room ``k`` being the rows after the ``k``-th door (0: the start
    room).

    Columns: ``room``, ``iterations`` (rows whose ``doors_passed`` is ``room``; 0 for a room
    crossed between two readings), ``seconds`` (``iterations`` times :func:`time_step`, the
    control interval; NaN for a log of one row), ``stall_onsets`` and ``alternatives`` (rows
    with ``executed != alpha``). The rows add up to the run's iterations, sigma and
    alternatives. Needs ``doors_passed`` (a full log's; non-decreasing), ``t``, ``stalled``,
    ``stalled_previous``, ``executed`` and ``alpha``. An empty log gives an empty table.
    """
    n = _rows(log)
    if "doors_passed" not in log:
        raise ConfigError(
            "log: missing column 'doors_passed' (a log='full' run of a native module that "
            "logs it has it)"
        )
    rooms = _column(log, "doors_passed", n).astype(np.int64)
    if rooms.size and rooms.min() < 0:
        raise ConfigError("log: column 'doors_passed' has a negative value")
    if np.any(np.diff(rooms) < 0):
        raise ConfigError("log: column 'doors_passed' decreases (doors are never un-passed)")
    onsets = stall_onsets(log)
    alternative = _antibodies(log, "executed", n) != _antibodies(log, "alpha", n)
    step = time_step(log)
    count = int(rooms.max()) + 1 if n else 0
    iterations = np.bincount(rooms, minlength=count)
    return pd.DataFrame(
        {
            "room": np.arange(count, dtype=np.int64),
            "iterations": iterations.astype(np.int64),
            "seconds": iterations * step,
            "stall_onsets": np.bincount(rooms[onsets], minlength=count).astype(np.int64),
            "alternatives": np.bincount(rooms[alternative], minlength=count).astype(np.int64),
        }
    )
