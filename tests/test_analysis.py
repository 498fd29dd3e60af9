"""idiorust.stats.analysis: each analysis on crafted logs whose answer is known by hand, on real
full logs for its invariants, and its errors on bad input."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import idiorust
from idiorust.errors import ConfigError
from idiorust.stats import analysis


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
def real_runs() -> dict[str, tuple[dict[str, Any], dict[str, Any]]]:
    """(full log, summary) of an I_D and an R8 run on M1."""
    m1 = idiorust.Maze.load("m1")
    out = {}
    for system in ("ID", "R8"):
        result = idiorust.run(idiorust.RunSpec(m1, system, "D1", 2, t_max=200.0, log="full"))
        assert result.log is not None
        out[system] = (dict(result.log), dict(result.summary))
    return out


@pytest.fixture(scope="module")
def real_logs(
    real_runs: dict[str, tuple[dict[str, Any], dict[str, Any]]],
) -> dict[str, dict[str, Any]]:
    return {system: log for system, (log, _) in real_runs.items()}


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


def cycle_log() -> dict[str, Any]:
    """test_limit_cycles_crafted's log (onsets at rows 2, 5 and 12, caused by antibody 7 at
    rows 1, 4 and 11, alpha 1 throughout) with those alternatives at S1 ranks 2, 4 and 9."""
    n = 14
    stalled = [False] * n
    for i in (2, 5, 12):
        stalled[i] = True
    executed = [1] * n
    presenting = [0] * n
    rank = [1] * n
    for i, r in zip((1, 4, 11), (2, 4, 9), strict=True):
        executed[i] = 7
        presenting[i] = 0b11
        rank[i] = r
    log = crafted(executed, [1] * n, stalled, rank=rank, presenting=presenting)
    log["sg"] = np.full((n, 16), np.nan)
    log["concentrations"] = None
    return log


def test_run_mechanisms_crafted() -> None:
    log = cycle_log()
    out = analysis.run_mechanisms(log)
    expected: dict[str, float | int] = {
        "iterations": 14,
        "sigma": 3,
        "repeated_onsets": 1,
        "sigma_without_cycles": 2,
        "cycle_iterations": 3,
        "cycle_share": 3 / 14,
        "lock_ins": 0,
        "lock_in_iterations": 0,
        "lock_in_share": 0.0,
        "alternatives": 3,
        "alternative_share": 3 / 14,
        "alternative_rank_mean": 5.0,  # (2 + 4 + 9) / 3
    }
    assert {k: out[k] for k in expected} == expected
    assert set(out) == {*expected, "memory_share", "weight_median"}
    assert np.isnan(out["memory_share"]) and np.isnan(out["weight_median"])
    # every alternative is a one-row run of antibody 7: three lock-ins longer than 0 rows
    short = analysis.run_mechanisms(log, lock_k=0, cycle_k=2)
    assert (short["lock_ins"], short["lock_in_iterations"]) == (3, 3)
    assert short["repeated_onsets"] == 0 and short["cycle_iterations"] == 0
    # I_D: argmax(sg) is the executed antibody except at row 0 (antibody 3); with b = 100,
    # k2 = 0.5 and C = 1: weight 16 * 0.5 / (100 * 0.03) = 8 / 3 at row 0, 8 / 1 elsewhere.
    sg = np.zeros((14, 16))
    sg[np.arange(14), log["executed"]] = 0.01
    sg[0, 3] = 0.02
    network = {**log, "sg": sg, "concentrations": np.ones((14, 16))}
    out = analysis.run_mechanisms(network, b=100.0, k2=0.5)
    assert out["memory_share"] == 1 / 14
    assert out["weight_median"] == pytest.approx(8.0)
    # a log without alternatives has no mean rank
    plain = analysis.run_mechanisms(
        crafted([2] * 4, [2] * 4, [False] * 4) | {"sg": sg[:4], "concentrations": None}
    )
    assert plain["alternatives"] == 0 and np.isnan(plain["alternative_rank_mean"])


def test_run_mechanisms_passes_errors_through() -> None:
    with pytest.raises(ConfigError, match="k must be"):
        analysis.run_mechanisms(cycle_log(), cycle_k=0)
    log = cycle_log()
    del log["rank_executed"]
    with pytest.raises(ConfigError, match="missing column 'rank_executed'"):
        analysis.run_mechanisms(log)


def ranks_a() -> Any:
    # test_alternative_ranks_crafted's log: stall 2: (1, 1, 0); stall_or_previous 2:
    # (2, 2, 1); free 3: (2, 1, 1) as (count, scored, successes).
    return analysis.alternative_ranks(
        crafted(
            executed=[4, 5, 5, 0, 4],
            alpha=[0, 0, 0, 0, 0],
            stalled=[False, True, False, False, False],
            rank=[3, 2, 2, 1, 3],
            verdict=[-1, 1, 0, 1, 0],
        )
    )


def ranks_b() -> Any:
    # free 2: (1, 1, 1); free 5: (1, 0, 0) (the last row, unscored); nothing stalled.
    return analysis.alternative_ranks(
        crafted([3, 3], [0, 0], [False, False], rank=[2, 5], verdict=[-1, 1])
    )


def counts(table: Any, condition: str, rank: int) -> tuple[int, int, int]:
    r = row(table, condition, rank)
    return (int(r["count"]), int(r["scored"]), int(r["successes"]))


def test_pool_alternative_ranks_crafted() -> None:
    pooled = analysis.pool_alternative_ranks([ranks_a(), ranks_b()])
    assert len(pooled) == 45
    assert pooled[["condition", "rank"]].equals(ranks_a()[["condition", "rank"]])
    assert counts(pooled, "free", 2) == (1, 1, 1)
    assert counts(pooled, "free", 3) == (2, 1, 1)
    assert counts(pooled, "free", 5) == (1, 0, 0)
    assert counts(pooled, "stall_or_previous", 2) == (2, 2, 1)
    assert row(pooled, "free", 3)["success_rate"] == 1.0
    assert np.isnan(row(pooled, "free", 5)["success_rate"])
    assert row(pooled, "stall_or_previous", 2)["success_rate"] == 0.5
    # free: 4 alternatives, at ranks 2, 3, 3 and 5
    assert [row(pooled, "free", r)["share"] for r in (2, 3, 4, 5)] == [0.25, 0.5, 0.0, 0.25]
    assert row(pooled, "stall", 2)["share"] == 1.0
    # B alone has no stall alternative: its stall shares are NaN
    alone = analysis.pool_alternative_ranks([ranks_b()])
    assert alone[alone["condition"] == "stall"]["share"].isna().all()
    assert alone[alone["condition"] == "free"]["share"].sum() == pytest.approx(1.0)


def test_pool_alternative_ranks_by_system() -> None:
    tables = [
        ranks_a().assign(system="ID"),
        ranks_b().assign(system="ID"),
        ranks_a().assign(system="R8"),
    ]
    pooled = analysis.pool_alternative_ranks(tables, by=["system"])
    assert len(pooled) == 90
    assert pooled["system"].tolist() == ["ID"] * 45 + ["R8"] * 45
    for system in ("ID", "R8"):
        block = pooled[pooled["system"] == system].reset_index(drop=True)
        assert block[["condition", "rank"]].equals(ranks_a()[["condition", "rank"]])
    r8 = pooled[pooled["system"] == "R8"]
    assert counts(r8, "free", 3) == (2, 1, 1) and row(r8, "free", 3)["share"] == 1.0
    assert counts(r8, "free", 2) == (0, 0, 0)
    ident = pooled[pooled["system"] == "ID"]
    assert counts(ident, "free", 2) == (1, 1, 1) and row(ident, "free", 2)["share"] == 0.25


def test_pool_alternative_ranks_errors() -> None:
    with pytest.raises(ConfigError, match=r"table 1 has no column\(s\) \['successes'\]"):
        analysis.pool_alternative_ranks([ranks_a(), ranks_b().drop(columns="successes")])
    with pytest.raises(ConfigError, match="'system'"):
        analysis.pool_alternative_ranks([ranks_a()], by=["system"])
    with pytest.raises(ConfigError, match="no tables"):
        analysis.pool_alternative_ranks([])
    bad = ranks_a()
    bad.loc[0, "condition"] = "stalled"
    with pytest.raises(ConfigError, match="condition 'stalled'"):
        analysis.pool_alternative_ranks([bad])
    bad = ranks_a()
    bad.loc[0, "rank"] = 1
    with pytest.raises(ConfigError, match="'rank'"):
        analysis.pool_alternative_ranks([bad])
    bad = ranks_a().astype({"count": float})
    bad.loc[0, "count"] = np.nan
    with pytest.raises(ConfigError, match="'count' is not a count"):
        analysis.pool_alternative_ranks([bad])


def room_log() -> dict[str, Any]:
    # doors_passed per row; room 2 is crossed between two readings (rows 6 -> 7). Onsets at
    # rows 1, 4 and 8 (rooms 0, 1, 3); alternatives at rows 2, 5, 6, 9 (rooms 0, 1, 1, 3).
    stalled = [False, True, True, False, True, False, False, False, True, False]
    executed = [0, 0, 4, 0, 0, 4, 4, 0, 0, 4]
    log = crafted(executed, [0] * 10, stalled)
    log["doors_passed"] = np.array([0, 0, 0, 1, 1, 1, 1, 3, 3, 3], dtype=np.uint16)
    return log


def test_room_times_crafted() -> None:
    table = analysis.room_times(room_log())
    assert table["room"].tolist() == [0, 1, 2, 3]
    assert table["iterations"].tolist() == [3, 4, 0, 3]
    assert table["seconds"].tolist() == [1.5, 2.0, 0.0, 1.5]  # t steps by 0.5
    assert table["stall_onsets"].tolist() == [1, 1, 0, 1]
    assert table["alternatives"].tolist() == [1, 2, 0, 1]
    assert analysis.time_step(room_log()) == 0.5
    one = {k: v[:1] for k, v in room_log().items()}
    single = analysis.room_times(one)
    assert single["iterations"].tolist() == [1] and np.isnan(single["seconds"][0])
    assert len(analysis.room_times({k: v[:0] for k, v in room_log().items()})) == 0


def test_room_times_errors() -> None:
    log = room_log()
    del log["doors_passed"]
    with pytest.raises(ConfigError, match="missing column 'doors_passed'"):
        analysis.room_times(log)
    log = room_log()
    log["doors_passed"][5] = 0
    with pytest.raises(ConfigError, match="'doors_passed' decreases"):
        analysis.room_times(log)
    log = room_log()
    log["t"][3] = 1.6
    with pytest.raises(ConfigError, match="'t' is not evenly spaced"):
        analysis.room_times(log)


@pytest.mark.parametrize("system", ["ID", "R8"])
def test_run_mechanisms_on_real_runs(
    real_runs: dict[str, tuple[dict[str, Any], dict[str, Any]]], system: str
) -> None:
    log, summary = real_runs[system]
    out = analysis.run_mechanisms(log)
    n = len(log["t"])
    assert out["iterations"] == n == summary["iterations"]
    assert out["sigma"] == summary["sigma"]
    assert out["repeated_onsets"] + out["sigma_without_cycles"] == out["sigma"]
    assert out["repeated_onsets"] <= out["sigma"]
    assert out["cycle_iterations"] <= out["iterations"]
    assert out["cycle_share"] == out["cycle_iterations"] / n
    assert out["alternatives"] == int(np.count_nonzero(log["executed"] != log["alpha"]))
    assert out["alternative_share"] == pytest.approx(summary["mu_rate"])
    assert out["lock_in_iterations"] <= out["alternatives"]
    assert 2.0 <= out["alternative_rank_mean"] <= 16.0
    mask = log["executed"] != log["alpha"]
    assert out["alternative_rank_mean"] == pytest.approx(log["rank_executed"][mask].mean())
    if system == "ID":
        memory = analysis.concentration_memory(log)
        assert out["memory_share"] == memory["memory_share"]
        assert out["weight_median"] == memory["weight_median"]
    else:
        assert np.isnan(out["memory_share"]) and np.isnan(out["weight_median"])


def test_pool_alternative_ranks_on_real_runs(real_logs: dict[str, dict[str, Any]]) -> None:
    tables = [analysis.alternative_ranks(log).assign(system=s) for s, log in real_logs.items()]
    pooled = analysis.pool_alternative_ranks(tables, by=["system"])
    assert pooled["system"].tolist() == ["ID"] * 45 + ["R8"] * 45
    for table in tables:
        block = pooled[pooled["system"] == table["system"].iloc[0]].reset_index(drop=True)
        assert block["count"].tolist() == table["count"].tolist()
        shares = block.groupby("condition")["share"].sum()
        totals = block.groupby("condition")["count"].sum()
        for condition in analysis.CONDITIONS:
            if totals[condition]:
                assert shares[condition] == pytest.approx(1.0)


@pytest.mark.parametrize("system", ["ID", "R8"])
def test_room_times_on_real_runs(
    real_runs: dict[str, tuple[dict[str, Any], dict[str, Any]]], system: str
) -> None:
    log, summary = real_runs[system]
    if "doors_passed" not in log:
        pytest.skip("the native module's full log has no 'doors_passed' column yet")
    table = analysis.room_times(log)
    n = len(log["t"])
    assert int(table["iterations"].sum()) == n
    assert int(table["stall_onsets"].sum()) == summary["sigma"]
    assert int(table["alternatives"].sum()) == int(
        np.count_nonzero(log["executed"] != log["alpha"])
    )
    assert table["seconds"].sum() == pytest.approx(n * 0.5)
    assert log["doors_passed"][0] == 0
    # a door passed by the last step is in the summary but was not yet read by any row
    assert summary["doors_passed"] - len(table) + 1 in (0, 1)
