"""The statistics for stochastic controllers against scipy / statsmodels where they compute
the same thing, and against values computed by hand elsewhere."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps
from statsmodels.stats.multitest import multipletests

from idiorust.errors import ConfigError
from idiorust.stats import inference
from idiorust.stats import tables as stats
from synthetic import runs, spread

RNG_A = np.random.default_rng(11).lognormal(3.0, 0.8, 15)
RNG_B = np.random.default_rng(12).lognormal(3.4, 0.6, 13)


# -- Welch ----------------------------------------------------------------------------------


@pytest.mark.parametrize("alternative", ["greater", "less", "two-sided"])
def test_welch_is_scipys_unequal_variance_test(alternative: str) -> None:
    got = inference.welch_test(RNG_A, RNG_B, alternative=alternative)
    want = sps.ttest_ind(RNG_A, RNG_B, equal_var=False, alternative=alternative)
    assert got.statistic == pytest.approx(float(want.statistic), rel=1e-12)
    assert got.pvalue == pytest.approx(float(want.pvalue), rel=1e-12)
    # and not Student's (the variances differ, so the two must disagree)
    student = sps.ttest_ind(RNG_A, RNG_B, equal_var=True, alternative=alternative)
    assert got.pvalue != pytest.approx(float(student.pvalue), rel=1e-6)


def test_welch_by_hand() -> None:
    a, b = [1.0, 2.0, 3.0, 4.0], [2.0, 4.0, 6.0]
    # means 2.5 and 4; variances 5/3 and 4; se^2 = 5/12 + 4/3 = 1.75
    t = (2.5 - 4.0) / math.sqrt(1.75)
    # Welch-Satterthwaite: 1.75^2 / ((5/12)^2 / 3 + (4/3)^2 / 2)
    df = 1.75**2 / ((5 / 12) ** 2 / 3 + (4 / 3) ** 2 / 2)
    got = inference.welch_test(a, b, alternative="two-sided")
    assert got.statistic == pytest.approx(t, rel=1e-12)
    assert got.pvalue == pytest.approx(2 * sps.t.sf(abs(t), df), rel=1e-10)
    one = inference.welch_test(a, b)  # greater: a's mean is smaller, so p > 1/2
    assert one.pvalue == pytest.approx(1 - got.pvalue / 2, rel=1e-10)


def test_welch_zero_variance_on_both_sides_is_nan() -> None:
    got = inference.welch_test([3.0, 3.0], [5.0, 5.0, 5.0])
    assert math.isnan(got.pvalue) and math.isnan(got.statistic)


# -- Mann-Whitney and A12 -------------------------------------------------------------------


def test_a12_by_hand() -> None:
    # pairs of [1,2,3] x [2,3,4]: a > b once (3 > 2), ties twice (2 = 2, 3 = 3): (1 + 1) / 9
    assert inference.a12([1, 2, 3], [2, 3, 4]) == pytest.approx(2 / 9, rel=1e-15)
    assert inference.a12([2, 3, 4], [1, 2, 3]) == pytest.approx(7 / 9, rel=1e-15)
    assert inference.a12([5, 6], [1, 2, 3]) == 1.0
    assert inference.a12([1, 1], [1, 1, 1]) == 0.5


def test_a12_is_u1_over_mn_and_the_pairwise_share() -> None:
    a, b = np.round(RNG_A), np.round(RNG_B)  # rounding makes ties
    u1 = float(sps.mannwhitneyu(a, b).statistic)
    pairs = (a[:, None] > b[None, :]).mean() + 0.5 * (a[:, None] == b[None, :]).mean()
    got = inference.a12(a, b)
    assert got == pytest.approx(u1 / (a.size * b.size), rel=1e-12)
    assert got == pytest.approx(pairs, rel=1e-12)


@pytest.mark.parametrize("alternative", ["greater", "less", "two-sided"])
def test_mann_whitney_is_scipys(alternative: str) -> None:
    got = inference.mann_whitney(RNG_A, RNG_B, alternative=alternative, n_resamples=999)
    want = sps.mannwhitneyu(RNG_A, RNG_B, alternative=alternative)
    assert got.u1 == float(want.statistic)
    assert got.pvalue == pytest.approx(float(want.pvalue), rel=1e-12)
    assert got.a12 == pytest.approx(got.u1 / (RNG_A.size * RNG_B.size), rel=1e-12)


def test_a12_interval_is_scipys_bootstrap_of_the_pairwise_share() -> None:
    def pairwise(x: np.ndarray, y: np.ndarray) -> float:
        gt = (x[:, None] > y[None, :]).mean()
        return float(gt + 0.5 * (x[:, None] == y[None, :]).mean())

    a, b = RNG_A[:8], RNG_B[:7]
    got = inference.mann_whitney(a, b, n_resamples=499, seed=5).interval
    want = sps.bootstrap(
        (a, b),
        pairwise,
        n_resamples=499,
        vectorized=False,
        paired=False,
        method="BCa",
        rng=np.random.default_rng(5),
    ).confidence_interval
    assert (got.low, got.high) == (pytest.approx(want.low), pytest.approx(want.high))
    assert got.low < got.estimate < got.high
    assert got.method == "BCa" and got.confidence == 0.95


def test_a12_interval_depends_on_the_seed_only_through_the_seed() -> None:
    first = inference.mann_whitney(RNG_A, RNG_B, n_resamples=499, seed=1).interval
    again = inference.mann_whitney(RNG_A, RNG_B, n_resamples=499, seed=1).interval
    other = inference.mann_whitney(RNG_A, RNG_B, n_resamples=499, seed=2).interval
    assert first == again
    assert (first.low, first.high) != (other.low, other.high)


def test_separated_samples_have_a12_one_and_no_interval() -> None:
    got = inference.mann_whitney([10.0, 11.0, 12.0], [1.0, 2.0, 3.0], n_resamples=99)
    assert got.a12 == 1.0
    # every resample has A12 = 1: the bootstrap distribution is degenerate
    assert math.isnan(got.interval.low) and math.isnan(got.interval.high)


# -- bootstrap intervals and the IQM --------------------------------------------------------


def test_iqm_by_hand() -> None:
    # 8 values: drop 2 at each end, mean of 3, 4, 5, 9
    assert inference.iqm([30, 1, 12, 2, 9, 3, 5, 4]) == 5.25
    # 10 values: floor(10 / 4) = 2 dropped at each end: mean of 3..8
    assert inference.iqm(list(range(1, 11))[::-1]) == 5.5
    assert inference.iqm([1, 2, 3, 100]) == 2.5


@pytest.mark.parametrize(
    ("statistic", "function"),
    [
        ("mean", np.mean),
        ("median", np.median),
        ("iqm", lambda x, axis: sps.trim_mean(x, 0.25, axis=axis)),
    ],
)
def test_one_sample_intervals_are_scipys_bootstrap(statistic: str, function: object) -> None:
    got = inference.bootstrap_ci(RNG_A, statistic=statistic, n_resamples=999, seed=3)
    want = sps.bootstrap(
        (RNG_A,), function, n_resamples=999, method="BCa", rng=np.random.default_rng(3)
    )
    ci = want.confidence_interval
    assert (got.low, got.high) == (pytest.approx(ci.low), pytest.approx(ci.high))
    assert got.estimate == pytest.approx(float(function(RNG_A, axis=-1)))  # type: ignore[operator]
    assert got.low < got.estimate < got.high


def test_the_statistics_give_different_intervals_on_skewed_data() -> None:
    skewed = np.concatenate([RNG_A, [800.0, 900.0]])
    mean = inference.bootstrap_ci(skewed, statistic="mean", n_resamples=999)
    iqm = inference.bootstrap_ci(skewed, statistic="iqm", n_resamples=999)
    assert iqm.estimate < mean.estimate  # the outliers pull the mean, not the IQM
    assert iqm.high - iqm.low < mean.high - mean.low


def test_difference_of_means_interval() -> None:
    got = inference.bootstrap_ci(RNG_A, RNG_B, n_resamples=999, method="percentile", seed=4)
    want = sps.bootstrap(
        (RNG_A, RNG_B),
        lambda x, y, axis: np.mean(x, axis=axis) - np.mean(y, axis=axis),
        n_resamples=999,
        method="percentile",
        rng=np.random.default_rng(4),
    ).confidence_interval
    assert got.estimate == pytest.approx(RNG_A.mean() - RNG_B.mean())
    assert (got.low, got.high) == (pytest.approx(want.low), pytest.approx(want.high))
    assert got.method == "percentile"


def test_constant_sample_gives_the_value_and_no_interval() -> None:
    got = inference.bootstrap_ci([4.0, 4.0, 4.0], statistic="median")
    assert got.estimate == 4.0 and math.isnan(got.low) and math.isnan(got.high)


def test_confidence_widens_the_interval() -> None:
    narrow = inference.bootstrap_ci(RNG_A, confidence=0.8, n_resamples=999)
    wide = inference.bootstrap_ci(RNG_A, confidence=0.99, n_resamples=999)
    assert wide.low < narrow.low and narrow.high < wide.high


# -- Fisher ---------------------------------------------------------------------------------


def test_fisher_completion_is_scipys_on_the_table() -> None:
    a = [True] * 7 + [False] * 5
    b = [True] * 12
    got = inference.fisher_completion(a, b, alternative="less")
    want = sps.fisher_exact([[7, 5], [12, 0]], alternative="less")
    assert got.pvalue == pytest.approx(float(want.pvalue), rel=1e-12)
    assert got.statistic == 0.0  # the odds ratio 7 * 0 / (5 * 12)


def test_fisher_by_hand() -> None:
    # table [[1, 2], [3, 0]]: with margins (3, 3) x (4, 2), P(X = 1) = C(3,1) C(3,3) / C(6,4)
    # = 3 / 15; "less" sums X <= 1 (X = 1 is the smallest possible): 0.2
    got = inference.fisher_completion([1, 0, 0], [1, 1, 1], alternative="less")
    assert got.pvalue == pytest.approx(0.2, rel=1e-12)
    two = inference.fisher_completion([1, 0, 0], [1, 1, 1])
    # two-sided: tables as unlikely as the observed: X = 1 (3/15) and X = 3 (3/15)
    assert two.pvalue == pytest.approx(0.4, rel=1e-12)


def test_fisher_refuses_non_boolean_completion() -> None:
    with pytest.raises(ConfigError, match=r"^completed_b: must hold booleans"):
        inference.fisher_completion([1, 0], [1, 2])


# -- multiple testing -----------------------------------------------------------------------


def test_holm_by_hand() -> None:
    # sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1: 0.02, 0.03, 0.06, 0.04 -> running max
    got = inference.holm([0.01, 0.04, 0.03, 0.005])
    assert got.tolist() == pytest.approx([0.03, 0.06, 0.06, 0.02], rel=1e-12)
    assert inference.holm([0.5, 0.9]).tolist() == [1.0, 1.0]  # capped at 1


def test_holm_is_statsmodels_and_skips_nan() -> None:
    p = np.random.default_rng(7).uniform(0, 0.2, 30)
    assert inference.holm(p) == pytest.approx(multipletests(p, method="holm")[1], rel=1e-12)
    with_nan = inference.holm([0.01, math.nan, 0.04])
    assert math.isnan(with_nan[1])
    assert [with_nan[0], with_nan[2]] == pytest.approx([0.02, 0.04])  # a family of two


def test_benjamini_hochberg_by_hand_and_scipy() -> None:
    # sorted 0.005, 0.01, 0.03, 0.04 times 4/1, 4/2, 4/3, 4/4: 0.02, 0.02, 0.04, 0.04
    got = inference.benjamini_hochberg([0.01, 0.04, 0.03, 0.005])
    assert got.tolist() == pytest.approx([0.02, 0.04, 0.04, 0.02], rel=1e-12)
    p = np.random.default_rng(8).uniform(0, 0.2, 30)
    assert inference.benjamini_hochberg(p) == pytest.approx(
        sps.false_discovery_control(p, method="bh"), rel=1e-12
    )
    assert (inference.benjamini_hochberg(p) <= inference.holm(p)).all()
    assert (inference.benjamini_hochberg(p) < inference.holm(p)).any()


# -- power ----------------------------------------------------------------------------------


def test_the_issues_power_figures() -> None:
    # n = 12 per group, one-tailed 1%: d = 0.8 is found about 31% of the time
    assert round(inference.power(0.8, 12, alpha=0.01), 2) == 0.31
    # about 32 runs per group for 80%: the solution is 32.75, so 32 runs fall just short and
    # 33 are the design to run
    n = inference.n_per_group(0.8, power=0.8, alpha=0.01)
    assert 32.0 < n < 33.0
    assert inference.power(0.8, 32) < 0.8 <= inference.power(0.8, 33)


def test_power_by_the_noncentral_t() -> None:
    d, n, alpha = 0.8, 12, 0.01
    df = 2 * n - 2
    nc = d * math.sqrt(n / 2)
    want = sps.nct.sf(sps.t.isf(alpha, df), df, nc)
    assert inference.power(d, n, alpha=alpha) == pytest.approx(want, rel=1e-9)
    two = sps.nct.sf(sps.t.isf(alpha / 2, df), df, nc) + sps.nct.cdf(
        -sps.t.isf(alpha / 2, df), df, nc
    )
    assert inference.power(d, n, alpha=alpha, alternative="two-sided") == pytest.approx(
        two, rel=1e-9
    )


def test_minimum_detectable_effect_inverts_power() -> None:
    d = inference.minimum_detectable_effect(12, power=0.8, alpha=0.01)
    assert 1.3 < d < 1.45  # the 12-run design sees only large effects
    assert inference.power(d, 12, alpha=0.01) == pytest.approx(0.8, rel=1e-6)
    n = inference.n_per_group(d, power=0.8, alpha=0.01)
    assert n == pytest.approx(12.0, rel=1e-4)


# -- bad input ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: inference.welch_test([], [1, 2]), r"^a: must have at least 2 values, got 0$"),
        (lambda: inference.welch_test([1, 2], [1, math.nan]), r"^b: contains NaN \(at index 1\)"),
        (lambda: inference.welch_test([1, 2], [1, 2], alternative="up"), r"^alternative: "),
        (lambda: inference.a12([], [1]), r"^a: must have non-empty"),
        (lambda: inference.a12([1], [[1, 2]]), r"^b: must be one-dimensional"),
        (lambda: inference.mann_whitney([1, 2], [1, math.inf]), r"^b: contains an infinite"),
        (lambda: inference.mann_whitney([1, 2], [3, 4], confidence=1.5), r"^confidence: "),
        (lambda: inference.mann_whitney([1, 2], [3, 4], seed=-1), r"^seed: "),
        (lambda: inference.iqm([]), r"^values: must have non-empty"),
        (lambda: inference.iqm(["x"]), r"^values: not a sequence of numbers"),
        (lambda: inference.bootstrap_ci([1, 2], statistic="mode"), r"^statistic: "),
        (lambda: inference.bootstrap_ci([1, 2], [3, 4], statistic="iqm"), r"^statistic: two"),
        (lambda: inference.bootstrap_ci([1, 2], method="bca"), r"^method: "),
        (lambda: inference.bootstrap_ci([1, 2], n_resamples=1), r"^n_resamples: "),
        (lambda: inference.bootstrap_ci([1], [2, 3]), r"^a: must have at least 2"),
        (lambda: inference.fisher_completion([], [True]), r"^completed_a: must have non-empty"),
        (lambda: inference.holm([0.1, 1.2]), r"^pvalues: must be in \[0, 1\] or NaN, got 1\.2"),
        (lambda: inference.benjamini_hochberg([-0.1]), r"^pvalues: "),
        (lambda: inference.power(0.8, 12, alpha=0.0), r"^alpha: must be in \(0, 1\), got 0\.0"),
        (lambda: inference.power(0.8, 12, alpha=1), r"^alpha: must be in \(0, 1\)"),
        (lambda: inference.power(0.8, 12, alpha=math.nan), r"^alpha: "),
        (lambda: inference.power(-0.8, 12), r"^effect_size: "),
        (lambda: inference.power(0.8, 1), r"^n: "),
        (lambda: inference.n_per_group(0.8, power=1.0), r"^power: "),
        (lambda: inference.n_per_group(0.8, power=0.005), r"^power: must exceed alpha"),
        (lambda: inference.minimum_detectable_effect(12, alpha="0.01"), r"^alpha: "),  # type: ignore[arg-type]
    ],
)
def test_bad_input_names_the_argument(call: object, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        call()  # type: ignore[operator]


# -- the family for a frame of runs ---------------------------------------------------------


def family_frame() -> pd.DataFrame:
    frames = []
    for world, shift in (("M1", 0.0), ("M2", 30.0)):
        frames.append(runs(world, "ID", spread(200 + shift), spread(20, width=3)))
        frames.append(runs(world, "R1", spread(260 + shift, phase=2), spread(30, width=3)))
        frames.append(runs(world, "R2", spread(205 + shift, phase=1), spread(19, width=3)))
    frames.append(runs("M1", "RL", spread(900), spread(80), baseline=True))
    out = stats.add_fitness(pd.concat(frames, ignore_index=True))
    # R1 in M1 misses the course 5 times in 12
    miss = (out["world"] == "M1") & (out["system"] == "R1") & (out["replicate"] < 5)
    out.loc[miss, "completed"] = False
    return out


def test_compare_systems_rows_and_columns() -> None:
    out = inference.compare_systems(family_frame(), n_resamples=199)
    assert tuple(out.columns) == inference.COMPARISON_COLUMNS
    # 2 worlds x 2 systems x (3 metrics + completed); the RL baseline is left out
    assert len(out) == 16
    assert set(out["system"]) == {"R1", "R2"}
    assert out.groupby("world").size().to_dict() == {"M1": 8, "M2": 8}


def test_compare_systems_agrees_with_each_function() -> None:
    frame = family_frame()
    out = inference.compare_systems(frame, n_resamples=199, seed=9).set_index(
        ["world", "system", "metric"]
    )
    r1 = frame[(frame["world"] == "M2") & (frame["system"] == "R1")]["F"].to_numpy()
    ref = frame[(frame["world"] == "M2") & (frame["system"] == "ID")]["F"].to_numpy()
    row = out.loc[("M2", "R1", "F")]
    assert row["student_p"] == pytest.approx(stats.one_tailed_test(r1, ref).pvalue, rel=1e-12)
    assert row["welch_p"] == pytest.approx(inference.welch_test(r1, ref).pvalue, rel=1e-12)
    assert row["mann_whitney_p"] == pytest.approx(
        inference.mann_whitney(r1, ref, n_resamples=99).pvalue, rel=1e-12
    )
    assert row["a12"] == pytest.approx(inference.a12(r1, ref))
    assert row["a12"] > 0.9  # R1 is clearly worse
    assert row["mean_difference"] == pytest.approx(r1.mean() - ref.mean())
    assert row["difference_low"] < row["mean_difference"] < row["difference_high"]
    assert row["difference_low"] > 0  # the interval excludes no difference
    assert math.isnan(row["fisher_p"])


def test_compare_systems_completion() -> None:
    out = inference.compare_systems(family_frame(), n_resamples=199)
    done = out[(out["metric"] == "completed") & (out["world"] == "M1")].set_index("system")
    assert done.loc["R1", "mean"] == pytest.approx(7 / 12)
    assert done.loc["R1", "fisher_p"] == pytest.approx(
        float(sps.fisher_exact([[7, 5], [12, 0]], alternative="less").pvalue)
    )
    assert done.loc["R2", "fisher_p"] == 1.0
    assert math.isnan(done.loc["R1", "student_p"])


def test_compare_systems_holm_over_the_whole_frame() -> None:
    out = inference.compare_systems(family_frame(), n_resamples=199)
    for test in ("student_p", "welch_p", "mann_whitney_p", "fisher_p"):
        p = out[test].to_numpy()
        assert out[f"{test}_holm"].to_numpy() == pytest.approx(inference.holm(p), nan_ok=True)
    # the family is the 12 metric rows of both worlds for the t-tests
    p = out["welch_p"].dropna().to_numpy()
    assert p.size == 12
    assert out["welch_p_holm"].dropna().to_numpy() == pytest.approx(
        multipletests(p, method="holm")[1]
    )


def test_compare_systems_holm_per_world() -> None:
    everything = inference.compare_systems(family_frame(), n_resamples=199)
    out = inference.compare_systems(family_frame(), n_resamples=199, family="world")
    for world in ("M1", "M2"):
        rows = out[out["world"] == world]
        p = rows["welch_p"].dropna().to_numpy()
        assert p.size == 6
        assert rows["welch_p_holm"].dropna().to_numpy() == pytest.approx(
            multipletests(p, method="holm")[1]
        )
    # a smaller family, a smaller correction: no adjusted p grows, some shrink
    ok = everything["welch_p"].notna()
    assert (out["welch_p_holm"][ok] <= everything["welch_p_holm"][ok]).all()
    assert (out["welch_p_holm"][ok] < everything["welch_p_holm"][ok]).any()


def test_compare_systems_is_reproducible_from_its_seed() -> None:
    frame = family_frame()
    first = inference.compare_systems(frame, n_resamples=199, seed=1)
    again = inference.compare_systems(frame, n_resamples=199, seed=1)
    other = inference.compare_systems(frame, n_resamples=199, seed=2)
    pd.testing.assert_frame_equal(first, again)
    assert not first["a12_low"].equals(other["a12_low"])


def test_compare_systems_without_reference_runs_gives_nan() -> None:
    frame = family_frame()
    frame = frame[~((frame["world"] == "M2") & (frame["system"] == "ID"))]
    out = inference.compare_systems(frame, n_resamples=199)
    m2 = out[(out["world"] == "M2") & (out["metric"] == "T")]
    assert (m2["n_reference"] == 0).all()
    assert m2["welch_p"].isna().all() and m2["a12"].isna().all()


def test_compare_systems_bad_input() -> None:
    frame = family_frame()
    with pytest.raises(ConfigError, match=r"^frame: has no 'F' column$"):
        inference.compare_systems(frame.drop(columns="F"))
    frame.loc[frame.index[3], "T"] = math.nan
    with pytest.raises(ConfigError, match=r"^world M1, system ID: T: contains NaN"):
        inference.compare_systems(frame, n_resamples=99)
    with pytest.raises(ConfigError, match=r"^confidence: "):
        inference.compare_systems(family_frame(), confidence=0.0)
    with pytest.raises(ConfigError, match=r"^family: must be one of all, world, got 'table'$"):
        inference.compare_systems(family_frame(), family="table")


def test_numpy_numbers_are_numbers() -> None:
    assert inference.power(np.float64(0.8), np.int64(12), alpha=np.float32(0.01)) == (
        pytest.approx(inference.power(0.8, 12, alpha=0.01), rel=1e-6)
    )
    got = inference.bootstrap_ci(RNG_A, n_resamples=np.int64(99), seed=np.uint8(3))
    assert got == inference.bootstrap_ci(RNG_A, n_resamples=99, seed=3)
    with pytest.raises(ConfigError, match=r"^alpha: must be in \(0, 1\), got 2\.0$"):
        inference.power(0.8, 12, alpha=np.float64(2.0))
    with pytest.raises(ConfigError, match=r"^seed: must be a non-negative integer, got True$"):
        inference.bootstrap_ci(RNG_A, seed=True)


def test_stratified_a12_is_the_mean_of_each_strata_a12() -> None:
    strata = [([1.0, 2.0, 3.0], [2.0, 3.0, 4.0]), ([10.0, 20.0], [1.0, 2.0])]
    got = inference.stratified_a12(strata, n_resamples=500, seed=3)
    # by hand: 2/9 (1 win, 2 ties over 9 pairs) and 1 (every pair a win)
    assert got.estimate == pytest.approx((2 / 9 + 1.0) / 2)
    assert got.method == "percentile" and got.confidence == 0.95
    assert got.low <= got.estimate <= got.high


def test_stratified_a12_resamples_within_strata() -> None:
    # a wins every pair in the first stratum and loses every pair in the second: within each
    # stratum every resample gives the same A12 (1 and 0), so the mean is 0.5 in every
    # resample; resampling across strata would mix the values and spread it.
    won = ([10.0, 11.0, 12.0], [1.0, 2.0, 3.0])
    lost = ([0.0, 0.5], [200.0, 201.0, 202.0])
    got = inference.stratified_a12([won, lost], n_resamples=500, seed=1)
    assert got.estimate == 0.5
    assert math.isnan(got.low) and math.isnan(got.high)
    pooled = inference.a12([*won[0], *lost[0]], [*won[1], *lost[1]])
    assert pooled != 0.5  # pooling the strata would say otherwise


def test_stratified_a12_is_reproducible_and_seeded() -> None:
    strata = [(np.arange(6.0), np.arange(6.0) + 1.5), (np.arange(5.0), np.arange(5.0) - 1)]
    a = inference.stratified_a12(strata, n_resamples=300, seed=7)
    b = inference.stratified_a12(strata, n_resamples=300, seed=7)
    c = inference.stratified_a12(strata, n_resamples=300, seed=8)
    assert a == b
    assert (a.low, a.high) != (c.low, c.high)


def test_stratified_a12_separated_strata_have_no_interval() -> None:
    got = inference.stratified_a12([([5.0, 6.0], [1.0, 2.0])], n_resamples=100)
    assert got.estimate == 1.0 and math.isnan(got.low) and math.isnan(got.high)


def test_stratified_a12_bad_input() -> None:
    with pytest.raises(ConfigError, match="strata: no stratum"):
        inference.stratified_a12([])
    with pytest.raises(ConfigError, match=r"strata\[1\] b"):
        inference.stratified_a12([([1.0], [2.0]), ([1.0], [])])
