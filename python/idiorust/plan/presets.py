"""Named presets: run parameters a command takes whole with ``--preset NAME``
(``docs/fit.md``, "The paper-fit preset"). A preset is a reading of the paper's open choices
measured by a study, never a default: the defaults stay the documented model's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Final

from idiorust.errors import ConfigError
from idiorust.plan.plans import Params

__all__ = ["PRESETS", "Preset", "preset_overrides"]


@dataclass(frozen=True)
class Preset:
    """A preset: its name, its parameter overrides and where they come from."""

    name: str
    overrides: Mapping[str, float | str]
    source: str


#: Every preset, by name. ``paper-fit``: the joint fit's best point of the default
#: ``idiorust study fit`` (model version 2, the paper's Tables 5-6 as the target, seed 0): its
#: distance 2.20 on its 4 trial blocks and 3.73 on the 20 held-out blocks, against the
#: documented model's 3.42 there (``docs/fit.md``, "The paper-fit preset"). The values are
#: the fit's own (``paper-fit.json``), unrounded.
PRESETS: Final[Mapping[str, Preset]] = MappingProxyType(
    {
        "paper-fit": Preset(
            "paper-fit",
            MappingProxyType(
                {
                    "b": 1.3387387687048335,
                    "competitors": "matching",
                    "concentration_total": "one",
                    "epsilon": 0.08335243352584075,
                    "eta": 0.1213181446530028,
                    "k1": 0.5350163247864927,
                    "k2": 0.011207125994404203,
                    "laser_noise": 0.022412747317453376,
                    "memory": "off",
                    "pose_jitter_theta": 0.03686825649706545,
                    "pose_jitter_xy": 0.03520659158812711,
                    "sonar_noise": 0.022412747317453376,
                    "stall_epsilon": 0.006545202527896116,
                    "steer_gain": 5.799309873684785,
                    "steering": "proportional",
                    "ties": "random",
                }
            ),
            "the joint fit of `idiorust study fit` at its defaults (docs/fit.md)",
        ),
    }
)


def preset_overrides(name: str | None) -> dict[str, float | str]:
    """The overrides of the preset ``name`` (none for ``None``); an unknown name is a
    :class:`~idiorust.errors.ConfigError` listing the known ones."""
    if name is None:
        return {}
    if name not in PRESETS:
        known = ", ".join(PRESETS) or "none"
        raise ConfigError(f"--preset: unknown preset {name[:40]!r} (known: {known})")
    overrides = dict(PRESETS[name].overrides)
    Params().with_overrides(overrides, f"preset {name}")  # valid as a whole
    return overrides
