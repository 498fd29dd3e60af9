"""What every statistics module shares: the metrics the paper tests, the one-tailed level of
its significance threshold, and the checks on the numbers given to them."""

from __future__ import annotations

import numbers
from typing import Final

import numpy as np
import pandas as pd

from idiorust.paper import SIGNIFICANCE_LEVEL

__all__ = ["ALPHA", "METRICS", "baseline_mask", "is_integer"]

#: The metrics Table 6 tests.
METRICS: Final = ("T", "sigma", "F")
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
