"""Synthetic run frames for the statistics and report tests (no simulator involved)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

SUMMARY_DEFAULTS = {
    "completed": True,
    "stalled_iterations": 50,
    "longest_stall": 5,
    "iterations": 500,
    "stall_share": 0.1,
    "mu_rate_free": 0.2,
    "rl_success_alt_stall": 0.4,
    "rl_success_alt_free": 0.5,
    "rl_success_alpha_stall": 0.3,
    "rl_success_alpha_free": 0.6,
}


def runs(
    world: str,
    system: str,
    t: list[float] | np.ndarray,
    sigma: list[float] | np.ndarray,
    *,
    baseline: bool = False,
    mu: float = 0.2,
    mu_stall: float = 0.3,
    **extra: object,
) -> pd.DataFrame:
    """One system's runs in one world with the given T and sigma per run."""
    n = len(t)
    data: dict[str, object] = {
        "world": world,
        "system": system,
        "baseline": baseline,
        "paratope": ["D1" if i < (n + 1) // 2 else "D2" for i in range(n)],
        "replicate": list(range(n)),
        "T": np.asarray(t, dtype=float),
        "sigma": np.asarray(sigma, dtype=float),
        "mu_rate": mu,
        "mu_rate_stall": mu_stall,
        "mu_rate_stall_recent": mu_stall,
        **SUMMARY_DEFAULTS,
        **extra,
    }
    return pd.DataFrame(data)


def spread(mean: float, n: int = 12, width: float = 10.0, phase: int = 0) -> np.ndarray:
    """n deterministic values around mean (a fixed zig-zag, so variance is never zero)."""
    pattern = np.array([-1.0, 0.5, 1.0, -0.5, 0.25, -0.25])
    return mean + width * np.roll(np.resize(pattern, n), phase)


def paper_like(
    means: Mapping[tuple[str, str], tuple[float, float]] | None = None,
    n: int = 12,
    mu: Mapping[str, float] | None = None,
    mu_stall: Mapping[str, float] | None = None,
    worlds: tuple[str, ...] = ("M1", "M2"),
) -> pd.DataFrame:
    """A frame shaped like the paper's protocol where I_D wins clearly, R8 is the best R system
    and F orders R8 < R7 < R9: every one of the eight findings holds."""
    default: dict[tuple[str, str], tuple[float, float]] = {("M1", "ID"): (200.0, 20.0)}
    for i, s in enumerate(("R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8", "R9")):
        default[("M1", s)] = (320.0 + 5 * i, 45.0 + i)
    default[("M1", "R8")] = (280.0, 38.0)
    default[("M1", "R7")] = (300.0, 40.0)
    default[("M1", "R9")] = (330.0, 50.0)
    default[("M2", "ID")] = (300.0, 18.0)
    default[("M2", "R8")] = (400.0, 45.0)
    table = dict(default)
    if means:
        table.update(means)
    mu = {**{s: 0.2 for _, s in table}, **(mu or {})}
    stall = {"ID": 0.3, "R7": 0.33, "R8": 0.5, "R9": 0.75, **(mu_stall or {})}
    frames = []
    for (world, system), (t, s) in table.items():
        if world not in worlds:
            continue
        frames.append(
            runs(
                world,
                system,
                spread(t, n, 10.0),
                spread(s, n, 2.0, phase=1),
                mu=mu[system],
                mu_stall=stall.get(system, 0.2),
            )
        )
    if "M1" in worlds:
        frames.append(
            runs("M1", "RL", spread(450.0, n), spread(70.0, n, 2.0), baseline=True, mu=0.0)
        )
    return pd.concat(frames, ignore_index=True)
