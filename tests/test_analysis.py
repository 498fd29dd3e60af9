"""idiorust.analysis: each analysis on crafted logs whose answer is known by hand, on real
full logs for its invariants, and its errors on bad input."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import idiorust
from idiorust import analysis
from idiorust.errors import ConfigError


def crafted(
    executed: list[int],
    alpha: list[int],
    stalled: list[bool],
    *,
    rank: list[int] | None = None,
    verdict: list[int] | None = None,
    presenting: list[int] | None = None,
) -> dict[str, Any]:
    """A log of len(executed) rows; stalled_previous follows from stalled."""
    n = len(executed)
    stall = np.asarray(stalled, dtype=np.bool_)
    ranks = (
        rank
        if rank is not None
        else [1 if e == a else 2 for e, a in zip(executed, alpha, strict=True)]
    )
    return {
        "t": np.arange(n) * 0.5,
        "executed": np.asarray(executed, dtype=np.uint8),
        "alpha": np.asarray(alpha, dtype=np.uint8),
        "rank_executed": np.asarray(ranks, dtype=np.uint8),
        "rl_verdict": np.asarray(verdict if verdict is not None else [-1] + [1] * (n - 1), np.int8),
        "stalled": stall,
        "stalled_previous": np.concatenate(([False], stall[:-1])),
        "presenting": np.asarray(presenting if presenting is not None else [0] * n, np.uint8),
    }


def row(table: Any, condition: str, rank: int) -> Any:
    return table[(table["condition"] == condition) & (table["rank"] == rank)].iloc[0]


def test_alternative_ranks_crafted() -> None:
    # rows: 0 free alt rank 3 (scored by row 1: success); 1 stalled alt rank 2 (row 2: failure);
    # 2 previous-stalled alt rank 2 (row 3: success); 3 free alpha; 4 free alt rank 3 (last:
    # unscored).
    log = crafted(
        executed=[4, 5, 5, 0, 4],
        alpha=[0, 0, 0, 0, 0],
        stalled=[False, True, False, False, False],
        rank=[3, 2, 2, 1, 3],
        verdict=[-1, 1, 0, 1, 0],
    )
    table = analysis.alternative_ranks(log)
    assert len(table) == 3 * 15
    assert set(table["rank"]) == set(range(2, 17))
    stall2 = row(table, "stall", 2)
    assert (stall2["count"], stall2["scored"], stall2["successes"]) == (1, 1, 0)
    assert stall2["success_rate"] == 0.0
    either2 = row(table, "stall_or_previous", 2)
    assert (either2["count"], either2["scored"], either2["successes"]) == (2, 2, 1)
    assert either2["success_rate"] == 0.5
    free3 = row(table, "free", 3)
    assert (free3["count"], free3["scored"], free3["successes"]) == (2, 1, 1)
    assert free3["success_rate"] == 1.0
    assert np.isnan(row(table, "free", 4)["success_rate"])
    # every alternative is counted once in stall_or_previous + free
    by = table.groupby("condition")["count"].sum()
    assert by["stall_or_previous"] + by["free"] == 4
    assert by["stall"] == 1


def test_alternative_ranks_rejects_inconsistent_rank() -> None:
    log = crafted([3, 0], [0, 0], [False, False], rank=[1, 1])
    with pytest.raises(ConfigError, match="rank_executed"):
        analysis.alternative_ranks(log)


def test_limit_cycles_crafted() -> None:
    # Onsets at rows 2, 5 and 12; each caused by antibody 7 from presenting 0b11 at the row
    # before. 5 - 2 = 3 <= k = 5: repeated, cycle rows 2..4; 12 - 5 = 7 > 5: not repeated.
    n = 14
    stalled = [False] * n
    for i in (2, 5, 12):
        stalled[i] = True
    executed = [1] * n
    presenting = [0] * n
    for i in (1, 4, 11):
        executed[i] = 7
        presenting[i] = 0b11
    log = crafted(executed, [1] * n, stalled, presenting=presenting)
    out = analysis.limit_cycles(log, k=5)
    assert (out["sigma"], out["repeated"], out["sigma_without_cycles"]) == (3, 1, 2)
    assert out["cycle_iterations"] == 3
    assert out["cycle_share"] == 3 / n
    assert out["repeated_rows"].tolist() == [5]
    # a larger window also catches 12 (rows 5..11 join the cycle time)
    wide = analysis.limit_cycles(log, k=7)
    assert wide["repeated"] == 2 and wide["cycle_iterations"] == 3 + 7
    # a different presenting set at the cause breaks the cycle
    presenting[4] = 0b01
    assert (
        analysis.limit_cycles(crafted(executed, [1] * n, stalled, presenting=presenting))[
            "repeated"
        ]
        == 0
    )
    # keyed on the onset rows (executed 1, presenting 0 at every onset): 2 -> 5 repeats
    assert analysis.limit_cycles(log, k=5, key="onset")["repeated"] == 1


def test_lock_ins_crafted() -> None:
    # alpha 0 throughout; antibody 3 for rows 1..4 (4 rows), 5 for rows 5..6, alpha at 7,
    # 3 again for rows 8..10 (3 rows).
    executed = [0, 3, 3, 3, 3, 5, 5, 0, 3, 3, 3]
    log = crafted(executed, [0] * len(executed), [False] * len(executed))
    out = analysis.lock_ins(log, k=2)
    assert out["count"] == 2
    assert out["starts"].tolist() == [1, 8]
    assert out["lengths"].tolist() == [4, 3]
    assert out["antibodies"].tolist() == [3, 3]
    assert out["lock_in_iterations"] == 7 and out["share"] == 7 / 11
    assert analysis.lock_ins(log, k=3)["lengths"].tolist() == [4]
    assert analysis.lock_ins(log, k=4)["count"] == 0
    # the executed antibody equal to alpha never locks in, however long
    assert analysis.lock_ins(crafted([2] * 30, [2] * 30, [False] * 30), k=5)["count"] == 0


def test_concentration_memory_crafted() -> None:
    n = 3
    sg = np.zeros((n, 16))
    sg[:, 4] = 0.01  # argmax(sg) = 4 at every row
    sg[1, 5] = 0.02  # row 1: argmax 5
    conc = np.ones((n, 16))
    conc[0, :] = 2.0
    log = {"t": np.arange(n) * 0.5, "executed": np.array([4, 4, 6], np.uint8), "sg": sg}
    log["concentrations"] = conc
    out = analysis.concentration_memory(log, b=100.0, k2=0.5)
    # row 1: 4 != 5; row 2: 6 != 4
    assert out["memory_rows"] == 2 and out["memory_share"] == 2 / 3
    # row 0: C_prev = 1: 16 * 0.5 / (100 * 0.01) = 8; row 1: C_prev = 2: 16 / 3 = 5.33...;
    # row 2: C_prev = 1: 8 / 1 = 8
    np.testing.assert_allclose(out["weight"], [8.0, 16.0 / 3.0, 8.0])
    assert out["weight_median"] == pytest.approx(8.0)
    log["sg"] = np.full((n, 16), np.nan)
    with pytest.raises(ConfigError, match="'sg'"):
        analysis.concentration_memory(log)


@pytest.mark.parametrize(
    ("call", "drop"),
    [
        (analysis.alternative_ranks, "rl_verdict"),
        (analysis.limit_cycles, "presenting"),
        (analysis.lock_ins, "alpha"),
    ],
)
def test_missing_column_is_named(call: Any, drop: str) -> None:
    log = crafted([0, 1], [0, 0], [False, True])
    del log[drop]
    with pytest.raises(ConfigError, match=f"missing column '{drop}'"):
        call(log)


def test_wrong_length_is_named() -> None:
    log = crafted([0, 1, 1], [0, 0, 0], [False, True, True])
    log["stalled"] = log["stalled"][:2]
    with pytest.raises(ConfigError, match="'stalled' has shape"):
        analysis.limit_cycles(log)
    with pytest.raises(ConfigError, match="k must be"):
        analysis.limit_cycles(crafted([0], [0], [False]), k=0)


def test_concentrations_none_is_named() -> None:
    log = {"t": np.zeros(2), "executed": np.zeros(2, np.uint8), "sg": np.zeros((2, 16))}
    log["concentrations"] = None
    with pytest.raises(ConfigError, match="'concentrations' is None"):
        analysis.concentration_memory(log)


@pytest.fixture(scope="module")
def real_logs() -> dict[str, dict[str, Any]]:
    m1 = idiorust.Maze.load("m1")
    out = {}
    for system in ("ID", "R8"):
        result = idiorust.run(idiorust.RunSpec(m1, system, "D1", 2, t_max=200.0, log="full"))
        assert result.log is not None
        out[system] = dict(result.log)
    return out


@pytest.mark.parametrize("system", ["ID", "R8"])
def test_invariants_on_real_runs(real_logs: dict[str, dict[str, Any]], system: str) -> None:
    log = real_logs[system]
    n = len(log["t"])
    alternatives = int(np.count_nonzero(log["executed"] != log["alpha"]))
    table = analysis.alternative_ranks(log)
    assert table["rank"].between(2, 16).all()
    by = table.groupby("condition")["count"].sum()
    assert by["stall_or_previous"] + by["free"] == alternatives
    assert by["stall"] <= by["stall_or_previous"]
    assert (table["successes"] <= table["scored"]).all()
    assert (table["scored"] <= table["count"]).all()
    assert (
        int(table["count"].sum() - table["scored"].sum()) <= 2
    )  # only the last row (in at most 2 conditions)
    cycles = analysis.limit_cycles(log, k=5)
    sigma = int(np.count_nonzero(log["stalled"] & ~log["stalled_previous"]))
    assert cycles["sigma"] == sigma
    assert cycles["sigma_without_cycles"] + cycles["repeated"] == sigma
    assert 0 <= cycles["cycle_iterations"] <= n
    locks = analysis.lock_ins(log, k=20)
    assert locks["lock_in_iterations"] == int(locks["lengths"].sum()) <= alternatives
    assert (locks["lengths"] > 20).all()
    if system == "ID":
        memory = analysis.concentration_memory(log)
        assert 0 <= memory["memory_rows"] <= n
        assert memory["weight"].shape == (n,)
        use = analysis.concentration_vs_use(log)
        assert int(use["uses"].sum()) == n
        assert use["correlation"].dropna().between(-1.0, 1.0).all()
    else:
        with pytest.raises(ConfigError, match="'concentrations' is None"):
            analysis.concentration_memory(log)


def test_usage_trace_and_concentration_vs_use_crafted() -> None:
    log: dict[str, Any] = {"t": np.arange(4) * 0.5, "executed": np.array([2, 2, 3, 2], np.uint8)}
    trace = analysis.usage_trace(log, decay=0.5)
    np.testing.assert_allclose(trace[:, 2], [1.0, 1.5, 0.75, 1.375])
    np.testing.assert_allclose(trace[:, 3], [0.0, 0.0, 1.0, 0.5])
    assert trace[:, [0, 1, *range(4, 16)]].sum() == 0.0
    np.testing.assert_allclose(analysis.usage_trace(log, decay=1.0)[-1, 2], 3.0)
    conc = np.ones((4, 16))
    conc[:, 2] = 2.0 * trace[:, 2] + 1.0  # exactly linear in use: r = 1
    conc[:, 3] = -trace[:, 3]  # r = -1
    log["concentrations"] = conc
    table = analysis.concentration_vs_use(log, decay=0.5)
    assert table["correlation"][2] == pytest.approx(1.0)
    assert table["correlation"][3] == pytest.approx(-1.0)
    assert np.isnan(table["correlation"][0])  # never used, constant concentration
    assert table["uses"].tolist()[:4] == [0, 0, 3, 1]
    with pytest.raises(ConfigError, match="decay"):
        analysis.usage_trace(log, decay=1.5)
