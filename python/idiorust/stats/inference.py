"""Statistics for stochastic controllers, beside the paper's Student t-tests.

The paper compares systems with one-tailed Student t-tests over 12 runs (``idiorust.stats.tables``
keeps them for Tables 5 and 6). The course time T of a stochastic controller is skewed and
heavy-tailed and is censored at ``t_max`` when a run does not complete, so this module adds
tests and intervals that do not lean on normality or equal variances, a correction for a
family of tests, and the power of a design. Definitions, libraries and when to use each are in
``docs/statistics.md``.

* :func:`welch_test`: ``scipy.stats.ttest_ind(equal_var=False)``.
* :func:`mann_whitney`: ``scipy.stats.mannwhitneyu`` with the Vargha-Delaney A12 =
  U1 / (m n) (ties count one half) and a bootstrap interval for A12.
* :func:`bootstrap_ci`: ``scipy.stats.bootstrap`` intervals of the mean, the median, the
  interquartile mean (:func:`iqm`) or the difference of means of two samples.
* :func:`fisher_completion`: ``scipy.stats.fisher_exact`` on completed / incomplete x system.
* :func:`holm` (``statsmodels.stats.multitest.multipletests(method="holm")``) and
  :func:`benjamini_hochberg` (``scipy.stats.false_discovery_control``).
* :func:`power`, :func:`minimum_detectable_effect`, :func:`n_per_group`:
  ``statsmodels.stats.power.TTestIndPower``.
* :func:`compare_systems`: the whole family for a frame of runs against a reference system.

Every bootstrap is seeded by an explicit ``seed`` (``numpy.random.default_rng``), so the
intervals are reproducible. Bad input (an empty sample, NaN, a level outside (0, 1), an
unknown method) raises a :class:`~idiorust.errors.ConfigError` naming the argument.
"""

from __future__ import annotations

import math
import numbers
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Final, Literal

import numpy as np
import pandas as pd
from scipy import stats as sps  # type: ignore[import-untyped]
from statsmodels.stats.multitest import multipletests  # type: ignore[import-untyped]
from statsmodels.stats.power import TTestIndPower  # type: ignore[import-untyped]

from idiorust.errors import ConfigError
from idiorust.stats.common import MAX_RESAMPLES, METRICS, baseline_mask, is_integer

__all__ = [
    "ALTERNATIVES",
    "BOOTSTRAP_METHODS",
    "COMPARISON_COLUMNS",
    "FAMILIES",
    "STATISTICS",
    "A12Result",
    "Interval",
    "TestResult",
    "a12",
    "benjamini_hochberg",
    "bootstrap_ci",
    "compare_systems",
    "fisher_completion",
    "holm",
    "iqm",
    "mann_whitney",
    "minimum_detectable_effect",
    "n_per_group",
    "power",
    "stratified_a12",
    "stratified_mean_difference",
    "student_test",
    "welch_test",
]

Alternative = Literal["two-sided", "greater", "less"]
#: The alternatives of the tests: the first sample's location ``greater`` or ``less`` than
#: the second's, or ``two-sided``.
ALTERNATIVES: Final = ("two-sided", "greater", "less")
#: ``scipy.stats.bootstrap``'s interval methods.
BOOTSTRAP_METHODS: Final = ("BCa", "percentile", "basic")
#: The one-sample statistics :func:`bootstrap_ci` knows by name.
STATISTICS: Final = ("mean", "median", "iqm")
#: Default number of bootstrap resamples.
N_RESAMPLES: Final = 9999


# -- input checks ---------------------------------------------------------------------------


def _sample(name: str, values: Sequence[float] | np.ndarray, minimum: int = 1) -> np.ndarray:
    """``values`` as a 1-D float array of at least ``minimum`` finite numbers."""
    try:
        x = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{name}: not a sequence of numbers ({exc})") from None
    if x.ndim != 1:
        raise ConfigError(f"{name}: must be one-dimensional, got shape {x.shape}")
    if x.size < minimum:
        need = "non-empty" if minimum == 1 else f"at least {minimum} values"
        raise ConfigError(f"{name}: must have {need}, got {x.size}")
    if np.isnan(x).any():
        raise ConfigError(f"{name}: contains NaN (at index {int(np.flatnonzero(np.isnan(x))[0])})")
    if np.isinf(x).any():
        raise ConfigError(f"{name}: contains an infinite value")
    return x


def _is_real(value: object) -> bool:
    """A Python or numpy real number, not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _show(value: object) -> str:
    """A value for an error message: numpy numbers shown as Python's."""
    if is_integer(value):
        return repr(int(value))  # type: ignore[call-overload]
    if _is_real(value):
        return repr(float(value))  # type: ignore[arg-type]
    return repr(value)


def _level(name: str, value: float) -> float:
    """A probability strictly between 0 and 1 (a significance level, confidence or power)."""
    if not _is_real(value):
        raise ConfigError(f"{name}: must be a number in (0, 1), got {_show(value)}")
    if not 0.0 < float(value) < 1.0:
        raise ConfigError(f"{name}: must be in (0, 1), got {_show(value)}")
    return float(value)


def _alternative(value: str) -> Alternative:
    if value not in ALTERNATIVES:
        raise ConfigError(f"alternative: must be one of {', '.join(ALTERNATIVES)}, got {value!r}")
    return value  # type: ignore[return-value]


def _positive_int(name: str, value: int, minimum: int = 1, maximum: int | None = None) -> int:
    if not is_integer(value) or value < minimum:
        raise ConfigError(f"{name}: must be an integer >= {minimum}, got {_show(value)}")
    if maximum is not None and value > maximum:
        raise ConfigError(f"{name}: must be at most {maximum:,}, got {_show(value)}")
    return int(value)


def _seed(value: int) -> int:
    if not is_integer(value) or value < 0:
        raise ConfigError(f"seed: must be a non-negative integer, got {_show(value)}")
    return int(value)


def _pvalues(values: Sequence[float] | np.ndarray) -> np.ndarray:
    try:
        p = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"pvalues: not a sequence of numbers ({exc})") from None
    if p.ndim != 1:
        raise ConfigError(f"pvalues: must be one-dimensional, got shape {p.shape}")
    bad = ~np.isnan(p) & ((p < 0.0) | (p > 1.0))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ConfigError(f"pvalues: must be in [0, 1] or NaN, got {float(p[i])!r} at index {i}")
    return p


# -- results --------------------------------------------------------------------------------


@dataclass(frozen=True)
class TestResult:
    """A test's statistic and p-value (NaN when the test is undefined on the data)."""

    __test__ = False  # not a pytest test class

    statistic: float
    pvalue: float


@dataclass(frozen=True)
class Interval:
    """A bootstrap confidence interval of a statistic: the estimate on the data, the bounds
    (NaN when the bootstrap distribution is degenerate, e.g. all values equal), the
    confidence level and the method (``scipy.stats.bootstrap``'s)."""

    estimate: float
    low: float
    high: float
    confidence: float
    method: str


@dataclass(frozen=True)
class A12Result:
    """Mann-Whitney U of the first sample (``U1``), its p-value, the Vargha-Delaney
    ``A12 = U1 / (m n)`` and a bootstrap interval for A12."""

    u1: float
    pvalue: float
    a12: float
    interval: Interval


# -- tests ----------------------------------------------------------------------------------


def welch_test(
    a: Sequence[float] | np.ndarray,
    b: Sequence[float] | np.ndarray,
    *,
    alternative: str = "greater",
) -> TestResult:
    """Welch's unequal-variance t-test of ``a`` against ``b``:
    ``scipy.stats.ttest_ind(a, b, equal_var=False, alternative=...)``. ``greater`` (the
    default) is one-tailed with the alternative mean(a) > mean(b); ``two-sided`` is the
    two-tailed test. Both samples need two values; zero variance on both sides gives NaN."""
    alt = _alternative(alternative)
    x, y = _sample("a", a, 2), _sample("b", b, 2)
    if np.all(x == x[0]) and np.all(y == y[0]):
        return TestResult(math.nan, math.nan)
    with warnings.catch_warnings():
        # scipy warns about precision loss when the data are nearly identical.
        warnings.simplefilter("ignore", RuntimeWarning)
        res = sps.ttest_ind(x, y, equal_var=False, alternative=alt)
    return TestResult(float(res.statistic), float(res.pvalue))


def student_test(
    a: Sequence[float] | np.ndarray,
    b: Sequence[float] | np.ndarray,
    *,
    alternative: str = "greater",
) -> TestResult:
    """Student's equal-variance t-test of ``a`` against ``b`` (the paper's test), with
    :func:`welch_test`'s conventions."""
    return _student(_sample("a", a, 2), _sample("b", b, 2), _alternative(alternative))


def _student(x: np.ndarray, y: np.ndarray, alternative: Alternative) -> TestResult:
    """Student's t-test as ``idiorust.stats.tables.one_tailed_test`` computes it (the paper's)."""
    if np.all(x == x[0]) and np.all(y == y[0]):
        return TestResult(math.nan, math.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = sps.ttest_ind(x, y, equal_var=True, alternative=alternative)
    return TestResult(float(res.statistic), float(res.pvalue))


def a12(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray) -> float:
    """The Vargha-Delaney effect size ``A12 = P(A > B) + P(A = B) / 2`` over all pairs of a
    value of ``a`` and one of ``b``; equal to ``U1 / (m n)`` with Mann-Whitney's U1 of
    ``a``. 0.5: no effect; 1: every value of ``a`` is larger."""
    x, y = _sample("a", a), _sample("b", b)
    return float(_a12_vectorized(x, y, axis=-1))


def _a12_vectorized(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
    """A12 along ``axis`` (batched, as ``scipy.stats.bootstrap`` calls it), through the
    midranks of the pooled sample: ``U1 = R1 - m (m + 1) / 2``, ``A12 = U1 / (m n)``."""
    x = np.moveaxis(np.asarray(x, dtype=float), axis, -1)
    y = np.moveaxis(np.asarray(y, dtype=float), axis, -1)
    m, n = x.shape[-1], y.shape[-1]
    shape = np.broadcast_shapes(x.shape[:-1], y.shape[:-1])
    pooled = np.concatenate(
        [np.broadcast_to(x, (*shape, m)), np.broadcast_to(y, (*shape, n))], axis=-1
    )
    ranks = sps.rankdata(pooled, axis=-1)
    u1 = ranks[..., :m].sum(axis=-1) - m * (m + 1) / 2.0
    return np.asarray(u1 / (m * n))


def mann_whitney(
    a: Sequence[float] | np.ndarray,
    b: Sequence[float] | np.ndarray,
    *,
    alternative: str = "greater",
    confidence: float = 0.95,
    n_resamples: int = N_RESAMPLES,
    method: str = "BCa",
    seed: int = 0,
) -> A12Result:
    """Mann-Whitney U test of ``a`` against ``b`` (``scipy.stats.mannwhitneyu(a, b,
    alternative=...)``, its default method: exact for small samples without ties, else the
    normal approximation with tie and continuity corrections), the Vargha-Delaney A12 of
    ``a`` and a bootstrap interval for A12 (``scipy.stats.bootstrap`` resampling each sample
    independently, ``method`` BCa by default, seeded by ``seed``)."""
    alt = _alternative(alternative)
    x, y = _sample("a", a, 2), _sample("b", b, 2)
    res = sps.mannwhitneyu(x, y, alternative=alt)
    interval = _bootstrap((x, y), _a12_vectorized, confidence, n_resamples, method, seed)
    return A12Result(float(res.statistic), float(res.pvalue), interval.estimate, interval)


def _stratified(
    strata: Sequence[tuple[Sequence[float] | np.ndarray, Sequence[float] | np.ndarray]],
    statistic: Callable[..., Any],
    confidence: float,
    n_resamples: int,
    seed: int,
) -> Interval:
    if not strata:
        raise ConfigError("strata: no stratum")
    conf = _level("confidence", confidence)
    _positive_int("n_resamples", n_resamples, 2, MAX_RESAMPLES)
    rng = np.random.default_rng(_seed(seed))
    samples = [
        (_sample(f"strata[{i}] a", a), _sample(f"strata[{i}] b", b))
        for i, (a, b) in enumerate(strata)
    ]
    estimate = float(np.mean([statistic(x, y) for x, y in samples]))
    total = np.zeros(n_resamples)
    for x, y in samples:
        xs = x[rng.integers(0, x.size, size=(n_resamples, x.size))]
        ys = y[rng.integers(0, y.size, size=(n_resamples, y.size))]
        total += statistic(xs, ys)
    resampled = total / len(samples)
    if np.all(resampled == estimate):
        return Interval(estimate, math.nan, math.nan, conf, "percentile")
    tail = (1.0 - conf) / 2.0 * 100.0
    low, high = np.percentile(resampled, [tail, 100.0 - tail])
    return Interval(estimate, float(low), float(high), conf, "percentile")


def stratified_a12(
    strata: Sequence[tuple[Sequence[float] | np.ndarray, Sequence[float] | np.ndarray]],
    *,
    confidence: float = 0.95,
    n_resamples: int = N_RESAMPLES,
    seed: int = 0,
) -> Interval:
    """The mean over strata (mazes, blocks) of each stratum's Vargha-Delaney A12 of its
    ``a`` against its ``b``, every stratum weighing the same, with a percentile bootstrap
    interval that resamples each sample within its own stratum (so a stratum's scale, e.g. a
    large maze's longer runs, never mixes with another's). Each stratum needs a value on both
    sides; an interval whose resamples all equal the estimate has NaN bounds, as
    :func:`bootstrap_ci`."""
    return _stratified(strata, _a12_vectorized, confidence, n_resamples, seed)


def stratified_mean_difference(
    strata: Sequence[tuple[Sequence[float] | np.ndarray, Sequence[float] | np.ndarray]],
    *,
    confidence: float = 0.95,
    n_resamples: int = N_RESAMPLES,
    seed: int = 0,
) -> Interval:
    """The mean over strata of each stratum's ``mean(a) - mean(b)``, every stratum weighing
    the same, with the percentile bootstrap interval of :func:`stratified_a12` (each sample
    resampled within its stratum)."""
    return _stratified(strata, _mean_difference, confidence, n_resamples, seed)


def fisher_completion(
    completed_a: Sequence[bool] | np.ndarray,
    completed_b: Sequence[bool] | np.ndarray,
    *,
    alternative: str = "two-sided",
) -> TestResult:
    """Fisher's exact test on completion: ``scipy.stats.fisher_exact`` on the 2x2 table with
    rows ``a``, ``b`` and columns completed, incomplete. The statistic is the sample odds
    ratio (``a``'s odds of completing over ``b``'s); ``less``: ``a`` completes less often."""
    alt = _alternative(alternative)
    table = []
    for name, values in (("completed_a", completed_a), ("completed_b", completed_b)):
        x = _sample(name, values)
        if not np.isin(x, (0.0, 1.0)).all():
            raise ConfigError(f"{name}: must hold booleans (completed or not)")
        done = int(x.sum())
        table.append([done, x.size - done])
    res = sps.fisher_exact(table, alternative=alt)
    return TestResult(float(res.statistic), float(res.pvalue))


# -- multiple testing -----------------------------------------------------------------------


def holm(pvalues: Sequence[float] | np.ndarray) -> np.ndarray:
    """Holm's step-down adjusted p-values (``statsmodels.stats.multitest.multipletests(p,
    method="holm")``): with the m p-values sorted ascending, ``p_(i)`` becomes
    ``max_{j <= i} min(1, (m - j + 1) p_(j))``. NaN entries (tests that are n/a) are left NaN
    and are not counted in the family. Reject at level alpha where the adjusted p <= alpha:
    the family-wise error rate is at most alpha."""
    p = _pvalues(pvalues)
    out = np.full(p.shape, math.nan)
    ok = ~np.isnan(p)
    if ok.any():
        out[ok] = multipletests(p[ok], method="holm")[1]
    return out


def benjamini_hochberg(pvalues: Sequence[float] | np.ndarray) -> np.ndarray:
    """Benjamini-Hochberg adjusted p-values (``scipy.stats.false_discovery_control(p,
    method="bh")``), controlling the false discovery rate rather than the family-wise error
    rate (so less strict than :func:`holm`). NaN entries are left NaN, outside the family."""
    p = _pvalues(pvalues)
    out = np.full(p.shape, math.nan)
    ok = ~np.isnan(p)
    if ok.any():
        out[ok] = sps.false_discovery_control(p[ok], method="bh")
    return out


# -- bootstrap intervals --------------------------------------------------------------------


def iqm(values: Sequence[float] | np.ndarray) -> float:
    """The interquartile mean (Agarwal et al. 2021): the mean of the middle 50% of the
    sorted values, ``scipy.stats.trim_mean(x, 0.25)``, which drops ``floor(n / 4)`` values
    at each end (so for n not a multiple of 4 slightly more than half the values remain, as
    in the paper's own implementation, which calls the same function)."""
    return float(sps.trim_mean(_sample("values", values), 0.25))


def _iqm_along(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.asarray(sps.trim_mean(x, 0.25, axis=axis))


def _mean_along(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.asarray(np.mean(x, axis=axis))


def _median_along(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.asarray(np.median(x, axis=axis))


def _mean_difference(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.asarray(np.mean(x, axis=axis) - np.mean(y, axis=axis))


_ONE_SAMPLE: Final[dict[str, Callable[..., np.ndarray]]] = {
    "mean": _mean_along,
    "median": _median_along,
    "iqm": _iqm_along,
}


def _bootstrap(
    samples: tuple[np.ndarray, ...],
    statistic: Callable[..., np.ndarray],
    confidence: float,
    n_resamples: int,
    method: str,
    seed: int,
) -> Interval:
    conf = _level("confidence", confidence)
    _positive_int("n_resamples", n_resamples, 2, MAX_RESAMPLES)
    if method not in BOOTSTRAP_METHODS:
        raise ConfigError(f"method: must be one of {', '.join(BOOTSTRAP_METHODS)}, got {method!r}")
    rng = np.random.default_rng(_seed(seed))
    estimate = float(statistic(*samples, axis=-1))
    if all(np.all(s == s[0]) for s in samples):
        # Every resample equals the data: no interval (scipy would warn and give NaN).
        return Interval(estimate, math.nan, math.nan, conf, method)
    with warnings.catch_warnings():
        # Degenerate bootstrap distributions (e.g. A12 of separated samples is 1 in every
        # resample): scipy warns and returns NaN bounds, which are kept as they are.
        warnings.simplefilter("ignore", sps.DegenerateDataWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        res = sps.bootstrap(
            samples,
            statistic,
            n_resamples=n_resamples,
            vectorized=True,
            paired=False,
            axis=-1,
            confidence_level=conf,
            method=method,
            rng=rng,
        )
    ci = res.confidence_interval
    return Interval(estimate, float(ci.low), float(ci.high), conf, method)


def bootstrap_ci(
    a: Sequence[float] | np.ndarray,
    b: Sequence[float] | np.ndarray | None = None,
    *,
    statistic: str = "mean",
    confidence: float = 0.95,
    n_resamples: int = N_RESAMPLES,
    method: str = "BCa",
    seed: int = 0,
) -> Interval:
    """A two-sided bootstrap confidence interval (``scipy.stats.bootstrap``, ``method`` BCa
    by default, ``n_resamples`` resamples drawn by ``numpy.random.default_rng(seed)``).

    With one sample: of its ``mean``, ``median`` or ``iqm`` (:func:`iqm`). With two samples
    ``a`` and ``b`` (resampled independently): of the difference of means
    ``mean(a) - mean(b)`` (``statistic`` must be ``mean``). Each sample needs two values."""
    if statistic not in STATISTICS:
        raise ConfigError(f"statistic: must be one of {', '.join(STATISTICS)}, got {statistic!r}")
    x = _sample("a", a, 2)
    if b is None:
        return _bootstrap((x,), _ONE_SAMPLE[statistic], confidence, n_resamples, method, seed)
    if statistic != "mean":
        raise ConfigError(
            f"statistic: two samples give the difference of means only, got {statistic!r}"
        )
    y = _sample("b", b, 2)
    return _bootstrap((x, y), _mean_difference, confidence, n_resamples, method, seed)


# -- power ----------------------------------------------------------------------------------

_POWER_ALTERNATIVES: Final = {"greater": "larger", "less": "smaller", "two-sided": "two-sided"}


def _power_args(alpha: float, alternative: str) -> tuple[float, str]:
    return _level("alpha", alpha), _POWER_ALTERNATIVES[_alternative(alternative)]


def _effect(value: float) -> float:
    if not _is_real(value) or not value > 0:
        raise ConfigError(f"effect_size: must be a positive number (Cohen's d), got {_show(value)}")
    if not math.isfinite(value):
        raise ConfigError(f"effect_size: must be finite, got {_show(value)}")
    return float(value)


def _n(value: float) -> float:
    if not _is_real(value) or not value >= 2:
        raise ConfigError(f"n: must be a number of runs per group >= 2, got {_show(value)}")
    if not math.isfinite(value):
        raise ConfigError(f"n: must be finite, got {_show(value)}")
    return float(value)


def power(
    effect_size: float, n: float, *, alpha: float = 0.01, alternative: str = "greater"
) -> float:
    """The power of a two-sample t-test with ``n`` runs per group at level ``alpha``
    (one-tailed by default) against a true standardised effect ``effect_size`` (Cohen's d):
    ``statsmodels.stats.power.TTestIndPower().power`` (the noncentral t distribution)."""
    d, (a, alt) = _effect(effect_size), _power_args(alpha, alternative)
    return float(
        TTestIndPower().power(effect_size=d, nobs1=_n(n), alpha=a, ratio=1.0, alternative=alt)
    )


def minimum_detectable_effect(
    n: float, *, power: float = 0.8, alpha: float = 0.01, alternative: str = "greater"
) -> float:
    """The smallest Cohen's d a design with ``n`` runs per group detects with probability
    ``power`` at level ``alpha`` (``TTestIndPower().solve_power`` for the effect size)."""
    target, (a, alt) = _level("power", power), _power_args(alpha, alternative)
    if target <= a:
        raise ConfigError(f"power: must exceed alpha ({a}), got {target!r}")
    return float(
        TTestIndPower().solve_power(
            effect_size=None, nobs1=_n(n), alpha=a, power=target, ratio=1.0, alternative=alt
        )
    )


def n_per_group(
    effect_size: float,
    *,
    power: float = 0.8,
    alpha: float = 0.01,
    alternative: str = "greater",
) -> float:
    """The (fractional) number of runs per group at which a two-sample t-test at level
    ``alpha`` detects ``effect_size`` with probability ``power`` (``TTestIndPower()
    .solve_power`` for ``nobs1``); ``math.ceil`` of it is the design to run."""
    d = _effect(effect_size)
    target, (a, alt) = _level("power", power), _power_args(alpha, alternative)
    if target <= a:
        raise ConfigError(f"power: must exceed alpha ({a}), got {target!r}")
    return float(
        TTestIndPower().solve_power(
            effect_size=d, nobs1=None, alpha=a, power=target, ratio=1.0, alternative=alt
        )
    )


# -- the family for a frame of runs ---------------------------------------------------------

#: The families :func:`compare_systems` can Holm-correct over: every row, or each world's.
FAMILIES: Final = ("all", "world")
#: The columns of :func:`compare_systems`, in order.
COMPARISON_COLUMNS: Final = (
    "world",
    "system",
    "metric",
    "n",
    "n_reference",
    "mean",
    "mean_reference",
    "student_p",
    "welch_p",
    "mann_whitney_p",
    "a12",
    "a12_low",
    "a12_high",
    "mean_difference",
    "difference_low",
    "difference_high",
    "fisher_p",
    "student_p_holm",
    "welch_p_holm",
    "mann_whitney_p_holm",
    "fisher_p_holm",
)


def _metric_values(rows: pd.DataFrame, metric: str, where: str) -> np.ndarray:
    return _sample(f"{where} {metric}", rows[metric].to_numpy(dtype=float))


def compare_systems(
    frame: pd.DataFrame,
    *,
    reference: str = "ID",
    metrics: Sequence[str] = METRICS,
    confidence: float = 0.95,
    n_resamples: int = N_RESAMPLES,
    method: str = "BCa",
    seed: int = 0,
    family: str = "all",
) -> pd.DataFrame:
    """Every system of every world against ``reference`` of the same world, on each metric.

    ``frame`` has one row per run with ``world``, ``system``, the ``metrics`` (``T``,
    ``sigma``, ``F`` by default, as :func:`idiorust.stats.tables.add_fitness` adds F), optionally
    ``completed`` (booleans) and ``baseline`` (baseline runs are left out, as in the tables).
    The tests are one-tailed with the alternative that the system is worse than the
    reference: its metric greater, its completion rate lower.

    One row per world, system and metric (:data:`COMPARISON_COLUMNS`), plus one row with
    ``metric == "completed"`` when the frame has a ``completed`` column:

    * ``n``, ``n_reference``: the runs on each side; ``mean``, ``mean_reference``: their
      means (the completion rates on the ``completed`` row);
    * ``student_p`` (the paper's test, as :func:`idiorust.stats.tables.one_tailed_test`),
      ``welch_p`` (:func:`welch_test`), ``mann_whitney_p`` (:func:`mann_whitney`);
    * ``a12`` with its bootstrap interval ``a12_low``, ``a12_high`` (> 0.5: the system's
      values tend to be larger);
    * ``mean_difference`` (system minus reference) with the bootstrap interval
      ``difference_low``, ``difference_high``;
    * ``fisher_p`` (:func:`fisher_completion`, ``completed`` rows only);
    * ``*_holm``: each test's p-values Holm-adjusted over the family, NaN tests left out:
      with ``family="all"`` (the default) every row of the frame (Table 6 is such a family:
      10 systems x 3 metrics = 30 tests over M1 and M2), with ``family="world"`` the rows of
      each world apart.

    Sides with fewer than two runs, or a test undefined on the data (zero variance on both
    sides), give NaN. Bootstrap seeds are ``(seed, row number)``, so every row is
    reproducible. A metric with NaN values raises a ConfigError naming world, system and
    metric."""
    conf = _level("confidence", confidence)
    _seed(seed)
    if family not in FAMILIES:
        raise ConfigError(f"family: must be one of {', '.join(FAMILIES)}, got {family!r}")
    if not isinstance(reference, str):
        raise ConfigError(f"reference: must be a system name, got {reference!r}")
    for column in ("world", "system", *metrics):
        if column not in frame.columns:
            raise ConfigError(f"frame: has no {column!r} column")
    table = frame[~baseline_mask(frame)]
    has_completed = "completed" in table.columns
    records: list[dict[str, object]] = []
    nan = math.nan
    for world in pd.unique(table["world"]):
        in_world = table[table["world"] == world]
        ref = in_world[in_world["system"] == reference]
        for system in pd.unique(in_world["system"]):
            if system == reference:
                continue
            rows = in_world[in_world["system"] == system]
            where = f"world {world}, system {system}:"
            for metric in metrics:
                x = _metric_values(rows, metric, where) if len(rows) else np.empty(0)
                y = (
                    _metric_values(ref, metric, f"world {world}, system {reference}:")
                    if len(ref)
                    else np.empty(0)
                )
                record: dict[str, object] = {
                    "world": world,
                    "system": system,
                    "metric": metric,
                    "n": x.size,
                    "n_reference": y.size,
                    "mean": float(np.mean(x)) if x.size else nan,
                    "mean_reference": float(np.mean(y)) if y.size else nan,
                    "fisher_p": nan,
                }
                if x.size >= 2 and y.size >= 2:
                    row_seed = [seed, len(records)]
                    a12_ci = _bootstrap(
                        (x, y),
                        _a12_vectorized,
                        conf,
                        n_resamples,
                        method,
                        _row_seed(row_seed, 0),
                    )
                    diff = _bootstrap(
                        (x, y),
                        _mean_difference,
                        conf,
                        n_resamples,
                        method,
                        _row_seed(row_seed, 1),
                    )
                    record.update(
                        student_p=_student(x, y, "greater").pvalue,
                        welch_p=welch_test(x, y).pvalue,
                        mann_whitney_p=float(sps.mannwhitneyu(x, y, alternative="greater").pvalue),
                        a12=a12_ci.estimate,
                        a12_low=a12_ci.low,
                        a12_high=a12_ci.high,
                        mean_difference=diff.estimate,
                        difference_low=diff.low,
                        difference_high=diff.high,
                    )
                records.append(record)
            if has_completed:
                cx = rows["completed"].to_numpy(dtype=bool)
                cy = ref["completed"].to_numpy(dtype=bool)
                fisher = (
                    fisher_completion(cx, cy, alternative="less").pvalue
                    if cx.size and cy.size
                    else nan
                )
                records.append(
                    {
                        "world": world,
                        "system": system,
                        "metric": "completed",
                        "n": cx.size,
                        "n_reference": cy.size,
                        "mean": float(cx.mean()) if cx.size else nan,
                        "mean_reference": float(cy.mean()) if cy.size else nan,
                        "fisher_p": fisher,
                    }
                )
    out = pd.DataFrame.from_records(records, columns=list(COMPARISON_COLUMNS))
    for test in ("student_p", "welch_p", "mann_whitney_p", "fisher_p"):
        out[test] = out[test].astype(float)
        out[f"{test}_holm"] = nan
        groups = pd.unique(out["world"]) if family == "world" else [None]
        for world in groups:
            mask = (out["world"] == world).to_numpy() if world is not None else slice(None)
            out.loc[mask, f"{test}_holm"] = holm(out.loc[mask, test].to_numpy(dtype=float))
    return out


def _row_seed(base: list[int], k: int) -> int:
    """A seed for the k-th bootstrap of a row, derived from ``(seed, row number, k)``."""
    return int(np.random.SeedSequence([*base, k]).generate_state(1)[0])
