"""The run summary: its one schema and its one normalisation.

The fields are defined once, by the Rust ``RunSummary`` (``crates/idio-sim/src/episode.rs``);
the native module publishes them as ``_core.SUMMARY_FIELDS`` (name and kind, in declaration
order) and as the ``TypedDict`` ``_core.RunSummary``. Everything in Python that needs the
field list (the store's column types, the sweeps' arrays, the result tables) reads it from
here, and every summary that comes back from a store or a worker goes through
:func:`normalise_summary`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Final

import numpy as np

from idiorust import _core
from idiorust._core import RunSummary

__all__ = ["SUMMARY_FIELDS", "RunSummary", "Summary", "normalise_summary"]

#: One run's summary as plain Python scalars (the fields of :data:`SUMMARY_FIELDS`; a rate
#: without a sample is NaN).
Summary = dict[str, float | int | bool]

_KINDS: Final[dict[str, type]] = {"bool": bool, "int": int, "float": float}

#: The summary's field names and their Python types, in the Rust struct's order.
SUMMARY_FIELDS: Final[dict[str, type]] = {name: _KINDS[kind] for name, kind in _core.SUMMARY_FIELDS}


def normalise_summary(raw: Mapping[str, Any]) -> Summary:
    """A summary as plain Python scalars of its field's type (numpy scalars converted, null
    or None as NaN); keys that are no summary field are kept, typed by their value."""
    out: Summary = {}
    for k, v in raw.items():
        kind = SUMMARY_FIELDS.get(k)
        if v is None:
            out[k] = math.nan
        elif kind is bool or (kind is None and isinstance(v, bool | np.bool_)):
            out[k] = bool(v)
        elif kind is int or (kind is None and isinstance(v, int | np.integer)):
            out[k] = int(v)
        else:
            out[k] = float(v)
    return out
