"""The one rule that labels a claim over units (seed blocks, mazes): robust, refuted, fragile
or inconclusive (``docs/robustness.md``). The robustness study, every study section and the
reports use it, so a case reads the same wherever it is labelled."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Final

from idiorust.stats.common import ALPHA

__all__ = ["LABELS", "MOST", "label"]

#: "Most units": a share of units where the claim holds strictly above this.
MOST: Final = 0.5
#: The labels and what each means, in the order they are tried.
LABELS: Final[Mapping[str, str]] = {
    "robust": "holds on the pooled runs and in more than half of the blocks",
    "refuted": (
        f"the opposite holds on the pooled runs at the one-tailed {ALPHA:.0%} level "
        f"(Mann-Whitney for a comparison; for a rate, the mean's {1 - 2 * ALPHA:.0%} bootstrap "
        "interval lies outside the claimed value's tolerance)"
    ),
    "fragile": (
        "does not hold on the pooled runs, but holds at the protocol's seeds (block 0) or in "
        "at least one block"
    ),
    "inconclusive": (
        "everything else: it never holds and is not reversed, or it holds pooled but in at "
        "most half of the blocks"
    ),
}


def label(
    *, holds_pooled: bool, share: float, opposite_pooled: bool, holds_at_protocol: bool = False
) -> str:
    """The label of a claim that holds in ``share`` of the units (``holds_at_protocol``: at
    the protocol's own seeds, where the units are seed blocks).

    A claim that holds pooled but in at most half of the units is *inconclusive*, not
    fragile: pooling shows it, and single units of that size mostly do not."""
    if holds_pooled and share > MOST:
        return "robust"
    if opposite_pooled:
        return "refuted"
    if not holds_pooled and (holds_at_protocol or share > 0.0):
        return "fragile"
    return "inconclusive"
