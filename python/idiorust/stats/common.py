"""What every statistics module shares: the metrics the paper tests, the one-tailed level of
its significance threshold, and the checks on the numbers given to them."""

from __future__ import annotations

import numbers
from typing import Final

import numpy as np
import pandas as pd

from idiorust.errors import ConfigError
from idiorust.paper import SIGNIFICANCE_LEVEL

__all__ = ["ALPHA", "MAX_RESAMPLES", "METRICS", "baseline_mask", "check_count", "is_integer"]

#: The metrics Table 6 tests.
METRICS: Final = ("T", "sigma", "F")
#: The most bootstrap resamples any interval takes: a million is far past where an interval
#: stops moving, and keeps a resample vector of a few MB (a larger count is refused before
#: anything is drawn).
MAX_RESAMPLES: Final = 1_000_000
#: The one-tailed level of the paper's 99% threshold ("the opposite holds", the design's power).
ALPHA: Final = 1.0 - SIGNIFICANCE_LEVEL / 100.0


def baseline_mask(frame: pd.DataFrame) -> pd.Series:
    """The rows of the RL-only baseline (reported beside the tables, outside their statistics)."""
    if "baseline" in frame.columns:
        return frame["baseline"].fillna(False).astype(bool)
    return pd.Series(False, index=frame.index)


def is_integer(value: object) -> bool:
    """A Python or numpy integer, not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_)


def check_count(name: str, value: object, maximum: int) -> int:
    """``value`` as a count in [1, ``maximum``] (a documented bound, so that no count can ask
    for more work or memory than a study could ever finish); else a
    :class:`~idiorust.errors.ConfigError` naming it and the bound."""
    if not isinstance(value, numbers.Integral) or isinstance(value, bool | np.bool_):
        raise ConfigError(f"{name}: must be an int >= 1 and at most {maximum:,}, got {value!r}")
    if not 1 <= int(value) <= maximum:
        raise ConfigError(f"{name}: must be an int >= 1 and at most {maximum:,}, got {value!r}")
    return int(value)
