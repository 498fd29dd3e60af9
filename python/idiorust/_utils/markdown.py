"""Markdown for every report: the pipe table and the one way each kind of number is written.

Every report writes its numbers through these, so a NaN reads the same everywhere: ``n/a``
for a value of ours that could not be computed, ``-`` for a value the paper does not give.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def md_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A pipe table: a header row, the separator row, one row per entry."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _finite(value: object) -> float | None:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def fixed(value: object, digits: int = 1) -> str:
    """Ours: ``digits`` decimals; ``n/a`` when it is not a finite number."""
    x = _finite(value)
    return "n/a" if x is None else f"{x:.{digits}f}"


def published(value: object) -> str:
    """The paper's value as it prints it (``%g``); ``-`` where the paper gives none."""
    x = _finite(value)
    return "-" if x is None else f"{x:g}"


def published_level(value: object) -> str:
    """The paper's significance level, one decimal; ``-`` where the paper gives none."""
    x = _finite(value)
    return "-" if x is None else f"{x:.1f}"


def p_value(value: object) -> str:
    """A p-value: three decimals, ``<0.001`` below that; ``n/a`` when not finite."""
    x = _finite(value)
    if x is None:
        return "n/a"
    return "<0.001" if x < 0.001 else f"{x:.3f}"


def cell(value: object, digits: int = 2) -> str:
    """A table cell of any type: ``-`` for None, yes / no for a bool, an integer as it is, a
    number with ``digits`` decimals (``n/a`` when not finite), anything else as text."""
    if value is None:
        return "-"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    try:
        float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return str(value)
    return fixed(value, digits)


def interval(estimate: object, low: object, high: object, digits: int = 2) -> str:
    """``estimate [low, high]``; the estimate alone when a bound is not finite."""
    if _finite(low) is None or _finite(high) is None:
        return cell(estimate, digits)
    return f"{cell(estimate, digits)} [{cell(low, digits)}, {cell(high, digits)}]"
