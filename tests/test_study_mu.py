"""The stall mu study end to end on short real runs, and its tied free mu rate."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from idiorust.engines.backend import NativeBackend
from idiorust.errors import ConfigError, MazeError
from idiorust.paper import TARGET_MU
from idiorust.plan.plans import Params
from idiorust.runs.store import ResultStore
from idiorust.study.mu import (
    mu_optimum_study,
    mu_section_path,
    stall_regime_share,
    tied_mu_free,
)
from idiorust.study.options import StudyOptions

#: Short runs: the study's plumbing, not its answer, is under test.
SHORT = Params(t_max=40.0)
TINY = {"systems": ("R7", "R8"), "mu_stall": (10.0, 50.0, 90.0), "runs": 2}


def options(**given: object) -> StudyOptions:
    return StudyOptions(**{"params": SHORT, **given})  # type: ignore[arg-type]


FILES = ("cells.csv", "optimum.csv", "runs.csv", "meta.json", "report.md", "mu-optimum.png")


def test_the_fixed_study_writes_its_files_and_resumes(tmp_path: Path) -> None:
    result = mu_optimum_study(NativeBackend(), tmp_path, options=options(n_resamples=199), **TINY)  # type: ignore[arg-type]
    directory = mu_section_path(tmp_path)
    assert result.section == "mu" and result.directory == directory
    for name in FILES:
        assert (directory / name).is_file(), name
        assert result.files[name] == directory / name
    assert result.executed == 12 and result.reused == 0  # 2 systems x 3 cells x 2 runs
    best = pd.read_csv(directory / "optimum.csv")
    assert best["system"].tolist() == ["R7", "R8"]
    assert (best["low"] <= best["best"]).all() and (best["best"] <= best["high"]).all()
    assert (
        best["low"].isin([10.0, 50.0, 90.0]).all() and best["high"].isin([10.0, 50.0, 90.0]).all()
    )
    cells = pd.read_csv(directory / "cells.csv")
    assert len(cells) == 6 and (cells["n"] == 2).all()
    # the best cell is the one of lowest mean F (ties: the lowest stall mu), per system
    lowest = cells.sort_values(["system", "mean", "value"]).groupby("system").head(1)
    assert best["best"].tolist() == lowest["value"].tolist()
    assert cells.groupby("system")["share"].sum().round(9).eq(1.0).all()
    assert (cells["mu_free_set"].isna()).all()  # fixed: Table 4's free rate
    runs = pd.read_csv(directory / "runs.csv")
    assert len(runs) == 12 and runs["phi"].nunique() == 1  # one phi over the whole study
    assert (runs["world"] == "M1").all()
    # each cell's mean F is the mean of its runs' F
    means = runs.groupby(["system", "mu_stall"])["F"].mean().to_numpy()
    assert np.allclose(means, cells.sort_values(["system", "value"])["mean"].to_numpy())
    meta = json.loads((directory / "meta.json").read_text())
    assert meta["free"] == "fixed" and meta["mu_stall"] == [10.0, 50.0, 90.0]
    assert meta["runs_per_cell"] == 2 and meta["params"]["t_max"] == 40.0
    report = (directory / "report.md").read_text()
    assert "2 runs per cell (1 on D1, 1 on D2)" in report
    assert "t_max = 40.0" in report and "199 bootstrap resamples (seed 0" in report
    for _, row in best.iterrows():
        assert (
            f"| {row['system']} | {row['best']:g} | [{row['low']:g}, {row['high']:g}] |" in report
        )
    again = mu_optimum_study(NativeBackend(), tmp_path, options=options(n_resamples=199), **TINY)  # type: ignore[arg-type]
    assert again.executed == 0 and again.reused == 12
    pd.testing.assert_frame_equal(again.tables["optimum"], result.tables["optimum"])


def test_the_tied_study_keeps_the_overall_rate_at_the_target(tmp_path: Path) -> None:
    result = mu_optimum_study(
        NativeBackend(),
        tmp_path,
        free="tied",
        options=options(make_plots=False, n_resamples=99),
        **TINY,  # type: ignore[arg-type]
    )
    assert result.executed == 16  # 12 swept + 2 x 2 at the default rates
    assert "mu-optimum.png" not in result.files
    meta = result.meta
    cells = result.tables["cells"]
    with ResultStore(tmp_path / "results.sqlite") as store:
        assert len(store) == 16
    for system in ("R7", "R8"):
        share = meta["stall_share"][system]
        assert 0.0 <= share < 1.0
        rows = cells[cells["system"] == system]
        for _, c in rows.iterrows():
            mu_free, met = tied_mu_free(float(c["value"]), share)
            assert c["mu_free_set"] == mu_free and c["target_met"] == met
            if met:  # the planned overall rate is the target, up to the rounding
                planned = share * c["value"] + (1 - share) * c["mu_free_set"]
                assert abs(planned - TARGET_MU) < 0.01
    # the free rate falls as the stall rate rises
    r8 = cells[cells["system"] == "R8"].sort_values("value")["mu_free_set"].to_numpy()
    assert (np.diff(r8) <= 0).all() and r8[0] > r8[-1]
    again = mu_optimum_study(
        NativeBackend(),
        tmp_path,
        free="tied",
        options=options(make_plots=False, n_resamples=99),
        **TINY,  # type: ignore[arg-type]
    )
    assert again.executed == 0 and again.reused == 16


def test_the_stall_share_counts_the_iteration_after_each_episode() -> None:
    runs = pd.DataFrame(
        {"stalled_iterations": [10, 0, 5], "sigma": [2, 0, 1], "iterations": [100, 50, 6]}
    )
    assert stall_regime_share(runs) == pytest.approx((0.12 + 0.0 + 1.0) / 3)
    with pytest.raises(ConfigError, match="sigma"):
        stall_regime_share(runs.drop(columns="sigma"))
    with pytest.raises(ConfigError, match="no runs"):
        stall_regime_share(runs.iloc[:0])


def test_the_tied_free_rate_by_hand() -> None:
    assert tied_mu_free(50.0, 0.2) == (12.5, True)  # 0.2 * 50 + 0.8 * 12.5 = 20
    assert tied_mu_free(0.0, 0.0) == (20.0, True)
    assert tied_mu_free(100.0, 0.5) == (0.0, False)  # 50% from the stall alone: clipped
    assert tied_mu_free(0.0, 0.9) == (100.0, False)  # 2% cannot reach 20%: clipped
    with pytest.raises(ConfigError, match="stall share"):
        tied_mu_free(10.0, 1.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"systems": ("R7", "ID")}, "'ID' have no stall mu rate"),
        ({"systems": ()}, "at least one"),
        ({"systems": ("R8", "R8")}, "named twice"),
        ({"free": "loose"}, "free: must be one of fixed, tied"),
        ({"runs": 0}, "runs"),
        ({"mu_stall": (50.0,)}, "at least two values"),
        ({"mu_stall": "0:100:0"}, "step"),
        ({"mu_stall": (10.0, 10.0)}, "duplicate"),
        ({"mu_stall": (10.0, 120.0)}, "mu_stall"),
        ({"params": Params(mu_stall=30.0)}, "params.mu_stall"),
        ({"params": Params(mu_free=10.0)}, "params.mu_free"),
        ({"maze": "no-such-maze"}, "no-such-maze"),
    ],
)
def test_bad_arguments_fail_before_anything_runs(
    tmp_path: Path, kwargs: dict[str, object], message: str
) -> None:
    args = {**TINY, **kwargs}
    given = options(params=args.pop("params", SHORT))
    with pytest.raises((ConfigError, MazeError), match=message):
        mu_optimum_study(NativeBackend(), tmp_path, options=given, **args)  # type: ignore[arg-type]
    store = tmp_path / "results.sqlite"
    if store.exists():
        with ResultStore(store) as s:
            assert len(s) == 0
