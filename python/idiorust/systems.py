"""The names of the systems and of the builtin paratopes, from the native module.

Their one home is Rust (``idio_core``); Python derives every list it needs from
``_core.SYSTEMS`` and ``_core.PARATOPES``.
"""

from __future__ import annotations

from typing import Final

from idiorust import _core

__all__ = ["BASELINE_SYSTEMS", "PARATOPES", "PROBABILISTIC_SYSTEMS", "SYSTEMS"]

#: The idiotypic system, the nine probabilistic systems and the RL-only baseline, in the
#: paper's order.
SYSTEMS: Final[tuple[str, ...]] = tuple(_core.SYSTEMS)
#: The systems that are neither the idiotypic network nor the RL-only baseline (R1-R9).
BASELINE_SYSTEMS: Final[tuple[str, ...]] = ("RL",)
PROBABILISTIC_SYSTEMS: Final[tuple[str, ...]] = tuple(
    s for s in SYSTEMS if s != "ID" and s not in BASELINE_SYSTEMS
)
#: The paper's three initial paratope matrices.
PARATOPES: Final[tuple[str, ...]] = tuple(_core.PARATOPES)
