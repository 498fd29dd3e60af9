"""Controllers written in Python for the tests: one that executes alpha (so it runs as RL
does), one that misbehaves in a chosen way at a chosen iteration, and classes that do not
satisfy the protocol. Importable by name (``probe_controllers:Alpha``), on Dask workers too."""

from __future__ import annotations

from typing import Any


class Alpha:
    """Executes alpha, as RL does; counts what it was asked and told."""

    def __init__(self) -> None:
        self.selected = 0
        self.verdicts: list[int] = []

    def reset(self, seed: int) -> None:
        self.seed = seed

    def select(self, observation: Any, info: Any) -> int:
        self.selected += 1
        return int(observation["alpha"])

    def learn(self, verdict: int) -> None:
        self.verdicts.append(verdict)


class Broken:
    """Misbehaves at iteration ``at``: ``mode`` says how."""

    def __init__(self, mode: str, at: int = 3) -> None:
        self.mode, self.at = mode, at

    def reset(self, seed: int) -> None:
        if self.mode == "reset":
            raise RuntimeError("no reset today")

    def learn(self, verdict: int) -> None:
        if self.mode == "learn":
            raise ArithmeticError("cannot learn")

    def select(self, observation: Any, info: Any) -> Any:
        if info["iteration"] == self.at:
            answers = {"str": "3", "bool": True, "float": 3.0, "none": None, "range": 16}
            if self.mode == "raise":
                raise ValueError("boom")
            if self.mode in answers:
                return answers[self.mode]
        return observation["alpha"]


class NoSelect:
    def reset(self, seed: int) -> None:
        pass


NOT_A_CLASS = 3
