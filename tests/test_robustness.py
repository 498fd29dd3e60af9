"""Robustness of the findings: seed blocks, labels on crafted blocks, a small real run."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from idiorust.engines.backend import NativeBackend
from idiorust.errors import ConfigError
from idiorust.plan.plans import paper_protocol
from idiorust.runs.store import ResultStore
from idiorust.study.robustness import (
    ROBUSTNESS_COLUMNS,
    block_plans,
    protocol_frame,
    robustness,
    run_robustness,
)
from synthetic import paper_like


def seeds(plan_index: int, blocks: int, size: int) -> set[int]:
    plan = block_plans(blocks, size)[plan_index]
    return {r.seed for w in plan.worlds for r in plan.requests(w)}


def test_block_zero_has_the_protocol_seeds_and_blocks_are_disjoint() -> None:
    for size in (12, 4):
        protocol = paper_protocol(size)
        block0 = block_plans(3, size)[0]
        for world in protocol.worlds:
            assert [r.spec_dict() for r in block0.requests(world)] == [
                r.spec_dict() for r in protocol.requests(world)
            ]
    blocks = [seeds(b, 20, 12) for b in range(20)]
    assert all(len(s) == 2 * 2 * 6 for s in blocks)  # 2 worlds x 2 paratopes x 6 replicates
    assert len(set().union(*blocks)) == sum(len(s) for s in blocks)


def test_block_plans_keep_the_protocol_rules() -> None:
    plans = block_plans(2, 6)
    assert [p.name for p in plans] == ["robustness-6-b0", "robustness-6-b1"]
    for plan in plans:
        assert plan.world("M2").best_of == "M1"
        assert plan.world("M1").runs == plan.world("M2").runs == 6
    with pytest.raises(ConfigError, match="blocks"):
        block_plans(0)
    with pytest.raises(ConfigError, match="size"):
        block_plans(2, True)


def label(table: pd.DataFrame, finding: int, world: str) -> pd.Series:
    rows = table[(table["finding"] == finding) & (table["world"] == world)]
    assert len(rows) == 1
    return rows.iloc[0]


def test_every_finding_robust_when_it_holds_in_every_block() -> None:
    table = robustness([paper_like() for _ in range(3)])
    assert list(table.columns) == list(ROBUSTNESS_COLUMNS)
    assert set(table["label"]) == {"robust"}
    assert set(table["share"]) == {1.0}
    assert set(table["holds_blocks"]) == {3}
    assert label(table, 5, "M2")["comparison"] == "ID vs R8 on F (lower is better)"
    assert label(table, 5, "M2")["a12"] == 0.0  # every pooled I_D F below every R8 F


R8_WINS_M2 = {("M2", "R8"): (200.0, 10.0)}


def test_refuted_when_the_opposite_holds_pooled() -> None:
    # block 0: I_D beats R8 in M2; blocks 1-3: R8 clearly better
    table = robustness([paper_like(), *(paper_like(R8_WINS_M2) for _ in range(3))])
    row = label(table, 5, "M2")
    assert (row["holds_blocks"], row["share"]) == (1, 0.25)
    assert (row["protocol_verdict"], row["pooled_verdict"]) == ("holds", "does not hold")
    assert row["opposite"] and row["opposite_p"] < 0.01
    assert row["a12"] == 0.75  # 36 of R8's 48 values below every I_D value: 36*48 / (48*48)
    assert row["label"] == "refuted"


def test_fragile_when_it_holds_at_the_protocol_seeds_only() -> None:
    # finding 8 (R8 < R7 < R9): R9 at 330 in block 0, at 260 in block 1, so the pooled R9
    # sits half above and half below R7's values: mean below R7's, no significant reversal
    table = robustness([paper_like(), paper_like({("M1", "R9"): (260.0, 30.0)})])
    row = label(table, 8, "M1")
    assert (row["holds_blocks"], row["share"]) == (1, 0.5)
    assert (row["protocol_verdict"], row["pooled_verdict"]) == ("holds", "does not hold")
    assert row["comparison"] == "R7 vs R9 on F (lower is better)"  # the weaker pair
    assert row["a12"] == 0.5 and not row["opposite"]
    assert row["label"] == "fragile"


def test_inconclusive_when_it_never_holds_and_is_not_reversed() -> None:
    # R9 identical to R7 in every block: R8 < R7 < R9 never strictly holds, no reversal
    same = {("M1", "R9"): (300.0, 40.0)}
    table = robustness([paper_like(same) for _ in range(2)])
    row = label(table, 8, "M1")
    assert (row["holds_blocks"], row["pooled_verdict"]) == (0, "does not hold")
    assert not row["opposite"]
    assert row["label"] == "inconclusive"


def test_holding_pooled_in_half_the_blocks_is_not_robust() -> None:
    # R9 far behind in block 0, just ahead of R7 in block 1: pooled R8 < R7 < R9 holds, but
    # in one block of two, and "most" is strictly more than half
    table = robustness(
        [paper_like({("M1", "R9"): (400.0, 60.0)}), paper_like({("M1", "R9"): (295.0, 40.0)})]
    )
    row = label(table, 8, "M1")
    assert (row["holds_blocks"], row["share"], row["pooled_verdict"]) == (1, 0.5, "holds")
    assert not row["opposite"]
    assert row["label"] == "inconclusive"
    assert label(table, 4, "M1")["label"] == "robust"  # R8 best R system in both blocks


def test_level_finding_refuted_when_the_interval_lies_outside() -> None:
    # finding 6: R2's mu rate 40% in every block (target 20 +- 5): the whole interval is out
    table = robustness([paper_like(mu={"R2": 0.4}) for _ in range(2)])
    row = label(table, 6, "M1")
    assert row["comparison"] == "R2 mean mu_rate in [15, 25]"
    assert row["estimate"] == pytest.approx(40.0) and row["difference"] == pytest.approx(20.0)
    assert row["opposite"] and row["label"] == "refuted"


def test_robustness_refuses_no_blocks() -> None:
    with pytest.raises(ConfigError, match="frames_by_block"):
        robustness([])
    with pytest.raises(ConfigError, match=r"frames_by_block\[1\]"):
        robustness([paper_like(), pd.DataFrame()])


def test_small_real_run_end_to_end(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "runs.db") as store:
        table, frames = run_robustness(NativeBackend(), store, blocks=2, size=2, threads=2)
        stored = len(store)
        again, _ = run_robustness(NativeBackend(), store, blocks=2, size=2, threads=2)
        assert len(store) == stored  # resumed: nothing new ran
    assert len(frames) == 2
    assert [sorted(set(f["world"])) for f in frames] == [["M1", "M2"]] * 2
    assert all(len(f[f["world"] == "M1"]) == 11 * 2 for f in frames)  # 10 systems + RL
    assert set(frames[0]["seed"]).isdisjoint(set(frames[1]["seed"]))
    assert list(table.columns) == list(ROBUSTNESS_COLUMNS)
    assert set(zip(table["finding"], table["world"], strict=True)) >= {
        (n, "M1") for n in (1, 2, 3, 4, 6, 7, 8)
    } | {(5, "M2")}
    assert table["share"].between(0.0, 1.0).all()
    assert set(table["label"]) <= {"robust", "fragile", "refuted", "inconclusive"}
    assert (table["blocks"] == 2).all()
    pd.testing.assert_frame_equal(table, again)


def test_all_systems_blocks_hold_the_protocol_runs() -> None:
    paper = block_plans(2, 4)
    every = block_plans(2, 4, systems="all")
    assert [p.name for p in every] == ["robustness-all-4-b0", "robustness-all-4-b1"]
    for p, e in zip(paper, every, strict=True):
        assert e.world("M2").best_of is None
        assert e.world("M2").systems == e.world("M1").systems
        assert e.world("M2").baselines == e.world("M1").baselines == ("RL", "RM")
        # the protocol's M2 requests (I_D, R8) are among the all-systems block's, same seeds
        wanted = {r.spec_dict()["seed"]: r for r in p.requests(p.world("M2"))}
        got = {(r.system, r.seed) for r in e.requests(e.world("M2"))}
        assert {(r.system, s) for s, r in wanted.items()} <= got
    with pytest.raises(ConfigError, match="systems"):
        block_plans(2, 4, systems="most")


def test_protocol_frame_keeps_m1_and_m2s_protocol_systems() -> None:
    frame = paper_like()
    m2_all = frame[frame["world"] == "M1"].assign(world="M2", maze="m2")
    both = pd.concat([frame[frame["world"] == "M1"], m2_all], ignore_index=True)
    kept = protocol_frame(both)
    assert (kept["world"] == "M1").sum() == (both["world"] == "M1").sum()
    m2_systems = set(kept.loc[kept["world"] == "M2", "system"])
    assert {"ID", "R8"} <= m2_systems and len(m2_systems) <= 3
    assert m2_systems - {"ID", "R8"} <= {"R1", "R2", "R3", "R4", "R5", "R6", "R7", "R9"}


def test_protocol_frame_leaves_out_the_extensions() -> None:
    frame = paper_like()
    rm = frame[(frame["world"] == "M1") & (frame["system"] == "R1")].assign(
        system="RM", baseline=True
    )
    kept = protocol_frame(pd.concat([frame, rm], ignore_index=True))
    assert "RM" not in set(kept["system"])
    assert len(kept) == len(protocol_frame(frame))
