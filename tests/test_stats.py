"""Statistics against values computed by hand and against scipy directly."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from idiorust import paper
from idiorust.stats import tables as stats
from idiorust.stats.common import METRICS
from synthetic import paper_like, runs


def two_systems() -> pd.DataFrame:
    # mean T = 250, mean sigma = 25 -> phi = 10; F = (T + 10 sigma) / 2
    return pd.concat(
        [
            runs("M1", "ID", [100, 200], [10, 30]),
            runs("M1", "R1", [300, 400], [20, 40]),
        ],
        ignore_index=True,
    )


def test_fitness_by_hand() -> None:
    out = stats.add_fitness(two_systems())
    assert list(out["phi"]) == [10.0] * 4
    assert list(out["F"]) == [100.0, 250.0, 250.0, 400.0]
    # mean F = 250 -> only F = 100 is good; 90th percentile of (100, 250, 250, 400):
    # position 0.9 * 3 = 2.7 -> 250 + 0.7 * 150 = 355 -> only 400 is bad
    assert list(out["good"]) == [True, False, False, False]
    assert list(out["bad"]) == [False, False, False, True]
    wf = stats.world_fitness(two_systems())["M1"]
    assert (wf.phi, wf.mean_f, wf.p90_f, wf.sigma_zero) == (10.0, 250.0, pytest.approx(355.0),
                                                             False)  # fmt: skip


def test_phi_is_per_world_and_excludes_baselines() -> None:
    frame = pd.concat(
        [
            two_systems(),
            runs("M1", "RL", [5000, 7000], [1, 1], baseline=True),
            runs("M2", "ID", [10, 30], [1, 3]),
        ],
        ignore_index=True,
    )
    out = stats.add_fitness(frame)
    m1 = out[out["world"] == "M1"]
    assert set(m1["phi"]) == {10.0}
    rl = out[out["system"] == "RL"]
    assert list(rl["F"]) == [(5000 + 10) / 2, (7000 + 10) / 2]
    assert bool(rl["bad"].all()) and not bool(rl["good"].any())
    m2 = out[out["world"] == "M2"]
    assert set(m2["phi"]) == {10.0}  # 20 / 2
    assert stats.world_fitness(frame)["M1"].runs == 4


def test_ties_at_the_90th_percentile_are_bad() -> None:
    # equal sigma: F is monotone in T. Position 0.9 * 9 = 8.1 falls between two equal values.
    frame = runs("M1", "ID", [10] * 8 + [20] * 2, [1] * 10)
    out = stats.add_fitness(frame)
    assert int(out["bad"].sum()) == 2
    frame = runs("M1", "ID", [1, 2, 3, 4, 5, 6, 7, 8, 9, 9], [1] * 10)
    assert list(stats.add_fitness(frame)["bad"]) == [False] * 8 + [True, True]
    # strictly interpolated threshold (between 9 and 10): only the largest is bad
    frame = runs("M1", "ID", list(range(1, 11)), [1] * 10)
    assert list(stats.add_fitness(frame)["bad"]) == [False] * 9 + [True]
    assert list(stats.add_fitness(frame)["good"]) == [True] * 5 + [False] * 5


def test_all_equal_f_none_good_all_bad() -> None:
    for t in (100.0, 0.1):
        out = stats.add_fitness(runs("M1", "ID", [t] * 10, [3] * 10))
        assert not bool(out["good"].any())
        assert bool(out["bad"].all())


def test_mean_sigma_zero_gives_f_half_t_and_a_flag() -> None:
    out = stats.add_fitness(runs("M1", "ID", [100, 300], [0, 0]))
    assert list(out["F"]) == [50.0, 150.0]
    assert bool(out["sigma_zero"].all()) and math.isnan(out["phi"].iloc[0])
    worlds = stats.world_table(out)
    assert bool(worlds["sigma_zero"].iloc[0])


def test_level_and_significance() -> None:
    assert stats.significance_level(0.023) == 97.7
    assert stats.significance_level(0.0004) == 100.0
    assert stats.significance_level(0.9) == 10.0
    assert math.isnan(stats.significance_level(math.nan))
    assert stats.TTest(1.0, 0.01, 99.0, "").significant is True
    assert stats.TTest(1.0, 0.011, 98.9, "").significant is False
    assert stats.TTest(math.nan, math.nan, math.nan, "x").significant is None


def test_t_test_by_hand() -> None:
    # means 4 and 2, both variances 1, n = 3: pooled variance 1, t = 2 / sqrt(2/3), df = 4
    res = stats.one_tailed_test([3, 4, 5], [1, 2, 3])
    assert res.statistic == pytest.approx(2 / math.sqrt(2 / 3))
    assert res.pvalue == pytest.approx(sps.t.sf(2 / math.sqrt(2 / 3), 4))
    assert res.level == round((1 - res.pvalue) * 100, 1) == 96.5
    welch = stats.one_tailed_test([3, 4, 5], [1, 2, 3], equal_var=False)
    assert welch.pvalue == pytest.approx(res.pvalue)  # equal n and variances: same df
    # a system better than I_D: level below 50
    assert stats.one_tailed_test([1, 2, 3], [3, 4, 5]).level == round(100 - 96.5, 1)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_t_test_against_scipy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b = rng.normal(10, 2, 12), rng.normal(9, 4, 12)
    for equal_var in (True, False):
        ours = stats.one_tailed_test(a, b, equal_var=equal_var)
        ref = sps.ttest_ind(a, b, alternative="greater", equal_var=equal_var)
        assert ours.statistic == pytest.approx(ref.statistic)
        assert ours.pvalue == pytest.approx(ref.pvalue)
        assert ours.level == round((1 - ref.pvalue) * 100, 1)


def test_t_test_not_available() -> None:
    both = stats.one_tailed_test([5, 5, 5], [3, 3, 3])
    assert not both.available and "zero variance" in both.reason
    assert stats.one_tailed_test([5, 5, 5], [1, 2, 3]).available  # one side only: fine
    assert not stats.one_tailed_test([5], [1, 2, 3]).available
    # NaNs are dropped before testing
    assert stats.one_tailed_test([1, 2, math.nan], [0, 1]).available


def test_table6_against_scipy_and_paper() -> None:
    frame = stats.add_fitness(paper_like())
    t6 = stats.table6(frame)
    assert list(t6["system"][t6["world"] == "M1"]) == [f"R{i}" for i in range(1, 10)] + ["RL"]
    ident = frame[(frame["world"] == "M1") & (frame["system"] == "ID")]
    r7 = frame[(frame["world"] == "M1") & (frame["system"] == "R7")]
    row = t6[(t6["world"] == "M1") & (t6["system"] == "R7")].iloc[0]
    for metric in METRICS:
        p = sps.ttest_ind(r7[metric], ident[metric], alternative="greater").pvalue
        pw = sps.ttest_ind(r7[metric], ident[metric], alternative="greater", equal_var=False)
        assert row[metric] == round((1 - p) * 100, 1)
        assert row[f"{metric}_welch"] == round((1 - pw.pvalue) * 100, 1)
        assert row[f"{metric}_paper"] == paper.TABLE6[("M1", "R7")].get(metric)
    rl = t6[t6["system"] == "RL"].iloc[0]
    assert math.isnan(rl["T_paper"])


def test_table5_columns_ours_beside_paper() -> None:
    frame = paper_like()
    t5 = stats.table5(frame)
    row = t5[(t5["world"] == "M1") & (t5["system"] == "ID")].iloc[0]
    p = paper.TABLE5[("M1", "ID")]
    assert (row["T_paper"], row["sigma_paper"], row["F_paper"]) == (p.T, p.sigma, p.F)
    assert (row["mu_paper"], row["good_pct_paper"], row["bad_pct_paper"]) == (p.mu, p.good,
                                                                               p.bad)  # fmt: skip
    assert row["F_paper_recomputed"] == pytest.approx(paper.paper_recomputed_f("M1", "ID"))
    assert row["T"] == pytest.approx(200.0)
    assert row["mu"] == pytest.approx(20.0)
    assert row["completed_pct"] == 100.0
    assert row["runs"] == 12
    # the baseline is last in its world and has no paper values
    m1 = t5[t5["world"] == "M1"]
    assert m1["system"].iloc[-1] == "RL" and bool(m1["baseline"].iloc[-1])
    assert math.isnan(m1["T_paper"].iloc[-1])


def test_completion_and_mechanism_tables() -> None:
    frame = pd.concat(
        [
            runs("M1", "ID", [100, 1200], [1, 2], completed=[True, False],
                 rl_success_alt_stall=[0.5, math.nan]),
            runs("M1", "R8", [200, 300], [3, 4], mu_stall=0.5),
        ],
        ignore_index=True,
    )  # fmt: skip
    t5 = stats.table5(frame)
    assert list(t5["completed_pct"]) == [50.0, 100.0]
    mech = stats.mechanism_table(frame)
    ident = mech[mech["system"] == "ID"].iloc[0]
    assert ident["rl_success_alt_stall"] == pytest.approx(50.0)  # NaN run skipped
    assert mech[mech["system"] == "R8"].iloc[0]["mu_stall_pct"] == pytest.approx(50.0)


def test_best_probabilistic_system_from_data() -> None:
    frame = paper_like()
    assert stats.best_probabilistic_system(frame, "M1") == "R8"
    better_r3 = paper_like({("M1", "R3"): (210.0, 21.0)})
    assert stats.best_probabilistic_system(better_r3, "M1") == "R3"
    # I_D and the baseline are never chosen, even when best
    rl_best = pd.concat([frame, runs("M1", "RL", [1, 2], [0, 1], baseline=True)])
    assert stats.best_probabilistic_system(rl_best, "M1") == "R8"
    # ties go to the earlier system
    tie = pd.concat(
        [runs("W", "R5", [10, 20], [1, 2]), runs("W", "R2", [10, 20], [1, 2])],
        ignore_index=True,
    )
    assert stats.best_probabilistic_system(tie, "W") == "R2"
    assert stats.best_probabilistic_system(runs("W", "ID", [1, 2], [1, 1]), "W") is None
    assert stats.best_probabilistic_system(frame, "nowhere") is None


def test_the_papers_figures_only_beside_the_papers_world_in_its_maze() -> None:
    frame = paper_like()
    in_m1 = stats.table5(frame.assign(maze="m1"))
    elsewhere = stats.table5(frame.assign(maze=np.where(frame["world"] == "M1", "m7", "m2")))
    row = lambda t5: t5[(t5["world"] == "M1") & (t5["system"] == "ID")].iloc[0]  # noqa: E731
    assert row(in_m1)["T_paper"] == paper.TABLE5[("M1", "ID")].T
    assert math.isnan(row(elsewhere)["T_paper"]) and math.isnan(row(elsewhere)["F_paper"])
    t6 = stats.table6(stats.add_fitness(frame.assign(maze="m7")))
    assert t6[t6["world"] == "M1"]["T_paper"].isna().all()
    assert stats.table6(stats.add_fitness(frame.assign(maze="m1")))["T_paper"].notna().any()


def test_no_table_column_is_named_like_a_run_parameter() -> None:
    """An observed rate never shares a name with the run parameter that sets it (the
    mechanism table's ``mu_stall_pct`` against ``Params.mu_stall``)."""
    from dataclasses import fields

    from idiorust.plan.plans import Params

    frame = stats.add_fitness(paper_like())
    parameters = {f.name for f in fields(Params)}
    for table in (stats.table5(frame), stats.table6(frame), stats.mechanism_table(frame)):
        assert not set(table.columns) & parameters
