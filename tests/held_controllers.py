"""A Python controller whose runs stay in flight until a test lets them go, so a test knows a
run is under way without guessing how long one takes: ``held_controllers:Held(gate="NAME")``.

Each run's first ``select`` checks in at gate NAME (``gate_named(NAME).wait_for``) and waits
there until the gate opens (``gate_named(NAME).open()``); from then on it executes alpha, as
RL does. The wait ends on its own after ``HANG_GUARD`` seconds, so a test whose code fails to
open a gate fails rather than hangs."""

from __future__ import annotations

import threading
from typing import Any, Final

#: Seconds a held run waits at most: only a broken test reaches it.
HANG_GUARD: Final = 120.0


class Gate:
    """Where runs wait: ``entered`` is released once per run that arrived."""

    def __init__(self) -> None:
        self.entered = threading.Semaphore(0)
        self._opened = threading.Event()

    def wait_for(self, runs: int) -> None:
        """Returns once ``runs`` runs have arrived (and are held)."""
        for _ in range(runs):
            self.entered.acquire()

    def open(self) -> None:
        self._opened.set()

    def hold(self) -> None:
        self._opened.wait(HANG_GUARD)


_GATES: dict[str, Gate] = {}
_LOCK = threading.Lock()


def gate_named(name: str) -> Gate:
    """The gate ``name`` of this process (made at first use)."""
    with _LOCK:
        return _GATES.setdefault(name, Gate())


class Held:
    """Executes alpha once gate ``gate`` is open; each run is held at its first ``select``."""

    def __init__(self, gate: str) -> None:
        self._gate = gate_named(gate)

    def reset(self, seed: int) -> None:
        self._arrived = False

    def select(self, observation: Any, info: Any) -> int:
        if not self._arrived:
            self._arrived = True
            self._gate.entered.release()
            self._gate.hold()
        return int(observation["alpha"])
