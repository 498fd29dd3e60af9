"""idiorust.stats.optimum on crafted frames whose answer is known by hand."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from idiorust.errors import ConfigError
from idiorust.stats.optimum import CELL_COLUMNS, OPTIMUM_COLUMNS, cell_means, optimum


def _frame(curve: dict[float, list[float]], system: str = "R8") -> pd.DataFrame:
    rows = [
        {"system": system, "mu_stall": x, "F": f, "replicate": k}
        for x, values in curve.items()
        for k, f in enumerate(values)
    ]
    return pd.DataFrame(rows)


def _v_shape(noise: float = 1.0, n: int = 12, seed: int = 1) -> dict[float, list[float]]:
    """Mean F = 100 + |x - 50|: a clear minimum at 50, far outside the noise."""
    rng = np.random.default_rng(seed)
    return {
        float(x): list(100.0 + abs(x - 50.0) + rng.normal(0.0, noise, n)) for x in range(0, 101, 10)
    }


def test_a_clear_v_shaped_minimum_is_found_with_a_narrow_interval() -> None:
    result = optimum(_frame(_v_shape()), parameter="mu_stall", by=["system"])
    assert list(result.columns) == ["system", *OPTIMUM_COLUMNS]
    (row,) = result.to_dict("records")
    assert row["system"] == "R8" and row["best"] == 50.0
    assert row["low"] == 50.0 and row["high"] == 50.0  # neighbours are 10 F away, noise 1
    assert row["best_share"] == 1.0
    assert row["indistinguishable"] == "50"
    assert row["cells"] == 11 and row["runs"] == 132
    assert row["best_mean_low"] < row["best_mean"] < row["best_mean_high"]
    assert abs(row["best_mean"] - 100.0) < 1.0


def test_a_flat_curve_gives_a_wide_interval() -> None:
    rng = np.random.default_rng(7)
    curve = {float(x): list(100.0 + rng.normal(0.0, 10.0, 12)) for x in range(0, 101, 10)}
    (row,) = optimum(_frame(curve), parameter="mu_stall", seed=3).to_dict("records")
    assert row["high"] - row["low"] >= 50.0  # most of the 0..100 grid
    assert row["best_share"] < 0.5
    assert row["indistinguishable_low"] <= 10.0 and row["indistinguishable_high"] >= 90.0
    cells = cell_means(_frame(curve), "mu_stall", seed=3)
    assert cells["indistinguishable"].sum() >= 4  # the best of 11 equal cells is lucky
    assert abs(cells["share"].sum() - 1.0) < 1e-9


def test_ties_go_to_the_lowest_value_and_split_the_votes() -> None:
    # Two constant cells with the same F tie in every resample; 30 is worse.
    curve = {10.0: [5.0, 5.0, 5.0], 20.0: [5.0, 5.0, 5.0], 30.0: [9.0, 9.0, 9.0]}
    (row,) = optimum(_frame(curve), parameter="mu_stall").to_dict("records")
    assert row["best"] == 10.0
    assert row["best_share"] == 0.5
    assert row["low"] == 10.0 and row["high"] == 20.0
    assert row["indistinguishable"] == "10;20"
    cells = cell_means(_frame(curve), "mu_stall")
    assert cells["share"].tolist() == [0.5, 0.5, 0.0]
    assert cells["best"].tolist() == [True, False, False]
    assert cells["at_least_as_good"].tolist() == [1.0, 1.0, 0.0]
    # the same values in another order still tie (means are exact sums)
    curve = {10.0: [0.1, 0.2, 0.7], 20.0: [0.7, 0.1, 0.2], 30.0: [1.0, 1.0, 1.0]}
    assert optimum(_frame(curve), parameter="mu_stall").loc[0, "best"] == 10.0
    means = cell_means(_frame(curve), "mu_stall")["mean"].tolist()
    assert means[0] == means[1]


def test_the_interval_follows_the_votes_by_hand() -> None:
    # Cell 1 is constant at 1.0; cell 2 is {0, 3}: its resampled mean is 0 (below 1.0) only
    # when both draws are 0, i.e. in about a quarter of the resamples.
    curve = {1.0: [1.0, 1.0], 2.0: [0.0, 3.0]}
    cells = cell_means(_frame(curve), "mu_stall", n_resamples=4000, seed=5)
    share2 = float(cells.loc[cells["value"] == 2.0, "share"].iloc[0])
    assert 0.22 < share2 < 0.28
    (row,) = optimum(_frame(curve), parameter="mu_stall", n_resamples=4000, seed=5).to_dict(
        "records"
    )
    assert row["best"] == 1.0 and row["low"] == 1.0 and row["high"] == 2.0
    assert row["indistinguishable"] == "1;2"
    # at 50% confidence the tails are 25%: cell 2's share straddles it, so ask 40%
    (narrow,) = optimum(
        _frame(curve), parameter="mu_stall", n_resamples=4000, seed=5, confidence=0.4
    ).to_dict("records")
    assert narrow["low"] == 1.0 and narrow["high"] == 1.0


def test_groups_are_separate_and_do_not_depend_on_each_other() -> None:
    a = _frame(_v_shape(seed=1), "R7")
    rng = np.random.default_rng(2)
    b = _frame({float(x): list(50.0 + x + rng.normal(0, 1, 12)) for x in range(0, 101, 10)}, "R9")
    both = optimum(pd.concat([a, b]), parameter="mu_stall", by=["system"])
    assert both["system"].tolist() == ["R7", "R9"]
    assert both["best"].tolist() == [50.0, 0.0]
    alone = optimum(a, parameter="mu_stall", by=["system"])
    pd.testing.assert_frame_equal(both.iloc[[0]].reset_index(drop=True), alone)
    cells = cell_means(pd.concat([a, b]), "mu_stall", by="system")
    assert list(cells.columns) == ["system", *CELL_COLUMNS]
    assert len(cells) == 22 and cells["best"].sum() == 2


def test_the_same_seed_gives_the_same_answer_and_another_seed_other_draws() -> None:
    frame = _frame({float(x): list(np.random.default_rng(x).normal(0, 1, 8)) for x in range(5)})
    one = cell_means(frame, "mu_stall", seed=11)
    pd.testing.assert_frame_equal(one, cell_means(frame, "mu_stall", seed=11))
    pd.testing.assert_frame_equal(
        optimum(frame, parameter="mu_stall", seed=11), optimum(frame, parameter="mu_stall", seed=11)
    )
    other = cell_means(frame, "mu_stall", seed=12)
    assert not np.array_equal(one["low"].to_numpy(), other["low"].to_numpy())
    assert one["mean"].tolist() == other["mean"].tolist()  # the data's means do not move


def test_the_cell_interval_is_the_percentile_interval_of_the_resampled_means() -> None:
    frame = _frame({0.0: [1.0, 2.0, 3.0, 4.0], 1.0: [10.0, 10.0, 10.0, 10.0]})
    cells = cell_means(frame, "mu_stall", n_resamples=5000)
    first = cells.iloc[0]
    assert first["mean"] == 2.5 and first["n"] == 4
    assert 1.5 <= first["low"] < 2.5 < first["high"] <= 3.5
    assert abs(first["sd"] - np.std([1, 2, 3, 4], ddof=1)) < 1e-12
    assert cells.iloc[1]["low"] == cells.iloc[1]["high"] == 10.0


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda f: f.drop(columns="F"), "missing column(s) 'F'"),
        (lambda f: f.drop(columns="mu_stall"), "missing column(s) 'mu_stall'"),
        (lambda f: f.drop(columns="system"), "missing column(s) 'system'"),
        (lambda f: f.assign(mu_stall=40.0), "one value (40)"),
        (lambda f: f.assign(F=np.where(f.index == 3, np.nan, f["F"])), "nan at row 3"),
        (lambda f: f.assign(F=np.where(f.index == 3, np.inf, f["F"])), "inf at row 3"),
        (lambda f: f.assign(mu_stall=np.where(f.index == 0, np.nan, f["mu_stall"])), "row 0"),
        (lambda f: f.assign(F="x"), "not numeric"),
        (lambda f: f.iloc[:0], "no rows"),
    ],
)
def test_bad_frames_are_refused_with_a_clear_error(change: object, message: str) -> None:
    frame = _frame(_v_shape(n=3))
    bad = change(frame)  # type: ignore[operator]
    with pytest.raises(ConfigError, match=None) as info:
        optimum(bad, parameter="mu_stall", by=["system"])
    assert message in str(info.value)
    with pytest.raises(ConfigError) as info:
        cell_means(bad, "mu_stall", by=["system"])
    assert message in str(info.value)


def test_the_error_names_the_group_with_the_bad_value() -> None:
    frame = pd.concat([_frame(_v_shape(n=3), "R7"), _frame({1.0: [1.0], 2.0: [np.nan]}, "R9")])
    with pytest.raises(ConfigError, match=r"metric column 'F' \(system = R9\)"):
        optimum(frame.reset_index(drop=True), parameter="mu_stall", by=["system"])
    one = pd.concat([_frame(_v_shape(n=3), "R7"), _frame({1.0: [1.0, 2.0]}, "R9")])
    with pytest.raises(ConfigError, match=r"parameter 'mu_stall' \(system = R9\): one value"):
        optimum(one, parameter="mu_stall", by="system")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_resamples": 0}, "n_resamples"),
        ({"n_resamples": 2.5}, "n_resamples"),
        ({"confidence": 1.0}, "confidence"),
        ({"confidence": 0.0}, "confidence"),
        ({"seed": -1}, "seed"),
        ({"by": ["mu_stall"]}, "different columns"),
        ({"metric": "mu_stall"}, "different columns"),
        ({"by": ["system", "system"]}, "named twice"),
    ],
)
def test_bad_arguments_are_refused(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        optimum(_frame(_v_shape(n=3)), parameter="mu_stall", **kwargs)  # type: ignore[arg-type]


def test_a_frame_that_is_not_a_frame_is_refused() -> None:
    with pytest.raises(ConfigError, match="DataFrame"):
        optimum([1, 2, 3], parameter="mu_stall")  # type: ignore[arg-type]
