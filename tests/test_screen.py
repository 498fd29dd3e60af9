"""Morris screening (``idiorust.study.screen``) on SALib's Sobol G function: the influential
factors are found, the inert ones are not, and pure noise is below the noise floor."""

from __future__ import annotations

import numpy as np
import pytest

from optional import require


def _g_factors():  # type: ignore[no-untyped-def]
    from idiorust.study.factors import Factor

    return [Factor(f"x{i}", "shared", "test", low=0.0, high=1.0, default=0.5) for i in range(8)]


def test_morris_finds_sobol_g_influential_factors_and_misses_the_inert() -> None:
    require("SALib")
    from SALib.test_functions import Sobol_G  # type: ignore[import-untyped]

    from idiorust.study.screen import morris_points, morris_table

    factors = _g_factors()
    a = np.array([0, 1, 4.5, 9, 99, 99, 99, 99], dtype=float)
    x = morris_points(factors, 20, 4, seed=1)
    rng = np.random.default_rng(0)
    y = Sobol_G.evaluate(x, a)[:, None] + rng.normal(0.0, 0.1, (x.shape[0], 2))
    table = morris_table([f.name for f in factors], x, y, levels=4, n_resamples=500, seed=0)
    influential = set(table.loc[table["influential"], "factor"])
    assert {"x0", "x1"} <= influential
    assert not influential & {"x4", "x5", "x6", "x7"}
    ranked = list(table.sort_values("mu_star", ascending=False)["factor"])
    assert ranked[:2] == ["x0", "x1"]


def test_pure_noise_stays_below_the_noise_floor() -> None:
    require("SALib")
    from idiorust.study.screen import morris_points, morris_table

    factors = _g_factors()
    x = morris_points(factors, 20, 4, seed=2)
    y = np.random.default_rng(1).normal(10.0, 1.0, (x.shape[0], 2))
    table = morris_table([f.name for f in factors], x, y, levels=4, n_resamples=500, seed=0)
    assert not table["influential"].any()
    # the floor is the mean |difference| of two means over 2 blocks, over the step 2/3
    assert table["noise_floor"].iloc[0] == pytest.approx(
        np.sqrt(2 / np.pi) * 1.0 / (2 / 3), rel=0.15
    )


def test_one_block_gives_no_noise_floor() -> None:
    require("SALib")
    from idiorust.errors import ConfigError
    from idiorust.study.screen import morris_table

    with pytest.raises(ConfigError, match=">= 2 blocks"):
        morris_table(["x0"], np.zeros((2, 1)), np.zeros((2, 1)), levels=4, n_resamples=10, seed=0)
