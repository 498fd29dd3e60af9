"""The names of the systems and of the builtin paratopes, from the native module.

Their one home is Rust (``idio_core``); Python derives every list it needs from
``_core.SYSTEMS``, ``_core.PROBABILISTIC_SYSTEMS``, ``_core.BASELINE_SYSTEMS``,
``_core.EXTENSION_SYSTEMS`` and ``_core.PARATOPES``.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any, Final

from idiorust import _core

__all__ = [
    "BASELINE_SYSTEMS",
    "EXTENSION_SYSTEMS",
    "PAPER_SYSTEMS",
    "PARATOPES",
    "PROBABILISTIC_SYSTEMS",
    "STALL_MU_THEORETICAL",
    "STALL_SYSTEMS",
    "SYSTEMS",
    "TABLE4",
]

#: The idiotypic system, the nine probabilistic systems and the RL-only baseline, in the
#: paper's order, then the extensions (RM): every name a run, plan or sweep accepts.
SYSTEMS: Final[tuple[str, ...]] = tuple(_core.SYSTEMS)
#: The paper's eleven systems (I_D, R1-R9, the RL-only baseline): ``SYSTEMS`` without the
#: extensions, as ``idio_core::PAPER_SYSTEMS`` is ``idio_core::SYSTEMS`` without them.
PAPER_SYSTEMS: Final[tuple[str, ...]] = tuple(_core.PAPER_SYSTEMS)
#: The RL-only baseline (reported beside the paper's tables, outside their statistics).
BASELINE_SYSTEMS: Final[tuple[str, ...]] = tuple(_core.BASELINE_SYSTEMS)
#: The probabilistic systems, R1-R9 (those with a row in Table 4).
PROBABILISTIC_SYSTEMS: Final[tuple[str, ...]] = tuple(_core.PROBABILISTIC_SYSTEMS)
#: The systems beyond the paper (RM, the memory controller its discussion asks for): they
#: run in any plan or sweep but join none of the paper's tables or its protocol.
EXTENSION_SYSTEMS: Final[tuple[str, ...]] = tuple(_core.EXTENSION_SYSTEMS)
#: The paper's three initial paratope matrices.
PARATOPES: Final[tuple[str, ...]] = tuple(_core.PARATOPES)
#: Table 4 (the native ``idio_core::TABLE4``, the one home of its numbers): per system R1-R9,
#: its ``condition`` ("always", "previous_success" or "stall") and its ``regimes`` (by
#: condition value), each with ``alpha`` (percent), ``alternative`` ("uniform",
#: "rl_weighted" or "ranked") and ``ranked`` (the 2nd, 3rd and 4th best's percent, or None).
TABLE4: Final[MappingProxyType[str, Any]] = MappingProxyType(_core.table4())
#: The systems whose Table 4 row switches regime on a stall (R7-R9): the ones with a stall mu
#: rate, and the trio of finding 8.
STALL_SYSTEMS: Final[tuple[str, ...]] = tuple(
    name for name, row in TABLE4.items() if row["condition"] == "stall"
)
#: Table 4's theoretical mu rate (%) of each of them when the robot is (or was) stalled: the
#: share of the stalled regime's choices that are not alpha.
STALL_MU_THEORETICAL: Final[MappingProxyType[str, float]] = MappingProxyType(
    {name: 100.0 - TABLE4[name]["regimes"]["stalled"]["alpha"] for name in STALL_SYSTEMS}
)
