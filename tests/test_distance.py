"""The distance to a published table (``idiorust.stats.distance``), against a hand
computation, and the target files it reads."""

from __future__ import annotations

import math
import os
from pathlib import Path

import pandas as pd
import pytest

from idiorust.errors import ConfigError
from idiorust.paper import TABLE5
from idiorust.stats.distance import (
    PAPER_TARGET_RUNS,
    TARGET_COLUMNS,
    distance,
    paper_target,
    read_target,
    reference_scale,
    target_from_frame,
)


def _runs() -> pd.DataFrame:
    rows = []
    for system, ts, sigmas, mus in (
        ("ID", (100, 200, 300), (1, 2, 3), (0.1, 0.2, 0.3)),
        ("R1", (400, 500, 600), (4, 6, 8), (0.2, 0.2, 0.2)),
    ):
        for t, s, m in zip(ts, sigmas, mus, strict=True):
            rows.append(
                {
                    "world": "M1",
                    "system": system,
                    "baseline": False,
                    "T": float(t),
                    "sigma": s,
                    "mu_rate": m,
                }
            )
    return pd.DataFrame(rows)


def _target(f_id: float, f_r1: float, good_id: float = math.nan) -> pd.DataFrame:
    nan = math.nan
    return pd.DataFrame(
        [
            {
                "world": "M1",
                "system": "ID",
                "runs": 12,
                "T": 250.0,
                "sigma": 2.0,
                "mu": 20.0,
                "good_pct": good_id,
                "bad_pct": nan,
                "F": f_id,
            },
            {
                "world": "M1",
                "system": "R1",
                "runs": 12,
                "T": 500.0,
                "sigma": 5.0,
                "mu": 25.0,
                "good_pct": nan,
                "bad_pct": nan,
                "F": f_r1,
            },
        ],
        columns=list(TARGET_COLUMNS),
    )


def test_the_distance_is_the_hand_computation() -> None:
    # s pooled over the world's systems: T sqrt((2 100^2 + 2 100^2) / 4) = 100, sigma
    # sqrt((2 + 8) / 4) = 1.5811, mu sqrt((200 + 0) / 4) = 7.0711. z = (ours - target) /
    # (s sqrt(1/3 + 1/12)): ID T -50 / 100 -> -0.7746; ID sigma, ID mu, R1 T 0; R1 sigma
    # 1 / 1.5811 -> 0.9798; R1 mu -5 / 7.0711 -> -1.0954. rms = sqrt((0.6 + 0.96 + 1.2) / 6).
    c = math.sqrt(1 / 3 + 1 / 12)
    got = distance(_runs(), _target(100.0, 200.0))
    keys = zip(got.cells["system"], got.cells["metric"], strict=True)
    z = dict(zip(keys, got.cells["z"], strict=True))
    assert z[("ID", "T")] == pytest.approx(-50 / (100 * c))
    assert z[("ID", "sigma")] == pytest.approx(0.0)
    assert z[("R1", "sigma")] == pytest.approx(1 / (math.sqrt(2.5) * c))
    assert z[("R1", "mu")] == pytest.approx(-5 / (math.sqrt(50) * c))
    assert got.rms_z == pytest.approx(math.sqrt(0.46))
    # our F: phi = 350 / 4, ID's mean F 187.5 < R1's 512.5, the target's order: tau = 1
    assert got.tau == {"M1": pytest.approx(1.0)}
    assert got.value == pytest.approx(math.sqrt(0.46))
    reversed_order = distance(_runs(), _target(300.0, 200.0))
    assert reversed_order.tau == {"M1": pytest.approx(-1.0)}
    assert reversed_order.value == pytest.approx(math.sqrt(0.46) + 2.0)


def test_a_cell_without_spread_takes_the_world_s_pooled_spread() -> None:
    runs = _runs()
    runs.loc[runs["system"] == "R1", "T"] = 1200.0  # every R1 run at t_max
    got = distance(runs, _target(100.0, 200.0))
    row = got.cells[(got.cells["system"] == "R1") & (got.cells["metric"] == "T")].iloc[0]
    pooled = math.sqrt((2 * 100**2 + 0) / 4)
    assert row["se"] == pytest.approx(pooled * math.sqrt(1 / 3 + 1 / 12))


def test_a_share_uses_the_target_s_smoothed_proportion() -> None:
    # every ID run is good (F below the world's mean F 350); the target's 50% of 12 runs:
    # p = (6 + 1/2) / 13 = 1/2, s = 50
    got = distance(_runs(), _target(100.0, 200.0, good_id=50.0))
    row = got.cells[(got.cells["system"] == "ID") & (got.cells["metric"] == "good_pct")].iloc[0]
    assert row["ours"] == 100.0
    assert row["z"] == pytest.approx(50 / (50 * math.sqrt(1 / 3 + 1 / 12)))


def test_a_fixed_scale_cannot_be_gamed_by_spreading_the_runs() -> None:
    runs = _runs()
    scale = reference_scale(runs)
    assert scale[("M1", "T")] == pytest.approx(100.0)
    wide = runs.copy()
    ids = wide["system"] == "ID"
    wide.loc[ids, "T"] = [-400.0, 200.0, 800.0]  # the same mean, six times the spread
    same = distance(wide, _target(100.0, 200.0), scale=scale).cells
    before = distance(runs, _target(100.0, 200.0), scale=scale).cells
    pick = (same["system"] == "ID") & (same["metric"] == "T")
    assert same.loc[pick, "z"].iloc[0] == pytest.approx(before.loc[pick, "z"].iloc[0])
    # without the fixed scale, the spread would have pulled the z toward 0
    own = distance(wide, _target(100.0, 200.0)).cells
    assert abs(own.loc[pick, "z"].iloc[0]) < abs(before.loc[pick, "z"].iloc[0])
    with pytest.raises(ConfigError, match="no T scale for world M1"):
        distance(runs, _target(1.0, 2.0), scale={})


def test_systems_select_the_rows_and_a_missing_row_is_refused() -> None:
    only = distance(_runs(), _target(100.0, 200.0), systems=["R1"])
    assert set(only.cells["system"]) == {"R1"} and only.tau == {}
    with pytest.raises(ConfigError, match="M1 R2 has no runs of ours"):
        distance(_runs(), pd.concat([_target(1.0, 2.0), _target(1.0, 2.0).assign(system="R2")]))


def test_the_paper_target_is_table5() -> None:
    target = paper_target()
    assert len(target) == len(TABLE5)
    row = target[(target["world"] == "M1") & (target["system"] == "ID")].iloc[0]
    assert (row["T"], row["sigma"], row["F"]) == (
        TABLE5[("M1", "ID")].T,
        TABLE5[("M1", "ID")].sigma,
        TABLE5[("M1", "ID")].F,
    )
    assert set(target["runs"]) == {PAPER_TARGET_RUNS}


def test_our_runs_as_a_target_are_at_distance_zero(tmp_path: Path) -> None:
    runs = _runs()
    target = target_from_frame(runs)
    assert distance(runs, target).value == pytest.approx(0.0)
    path = tmp_path / "table5.csv"
    target.assign(baseline=False).to_csv(path, index=False)
    assert distance(runs, read_target(path)).value == pytest.approx(0.0)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda f: f.drop(columns="sigma"), "missing column"),
        (lambda f: f.assign(runs="lots"), "line 2, runs: not a number"),
        (lambda f: f.assign(runs="nan"), "runs: must be an integer >= 2"),
        (lambda f: f.assign(runs=1), "runs: must be an integer >= 2"),
        (lambda f: f.assign(T="inf"), "T: must be finite and >= 0"),
        (lambda f: f.assign(good_pct=101), "good_pct: must be in \\[0, 100\\]"),
        (lambda f: f.assign(system="<script>"), "unknown system"),
        (lambda f: f.assign(system="ID"), "a second row for M1 ID"),
        (lambda f: f.iloc[0:0], "no rows"),
    ],
)
def test_a_bad_target_is_one_line_naming_where(tmp_path: Path, edit, message: str) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "t.csv"
    edit(_target(1.0, 2.0)).to_csv(path, index=False)
    with pytest.raises(ConfigError, match=message) as info:
        read_target(path)
    assert "\n" not in str(info.value)


def test_a_target_that_is_not_a_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="is a directory"):
        read_target(tmp_path)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(ConfigError, match="not a regular file"):
        read_target(fifo)
    secret = tmp_path / "secret.csv"
    secret.write_text("password=hunter2\n\x00\x01", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        read_target(secret)
    assert "hunter2" not in str(info.value)
