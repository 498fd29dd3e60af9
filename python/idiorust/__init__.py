"""idiorust: idiotypic immune-network behaviour arbitration for simulated mobile robots.

A reproduction of Whitbrook, Aickelin and Garibaldi, *Mimicking the Behaviour of Idiotypic
AIS Robot Controllers Using Probabilistic Systems*: the idiotypic network I_D, the
probabilistic systems R1-R9 and an RL-only baseline, on a simulated Pioneer 3 in maze
worlds M1 and M2.

The small public API::

    import idiorust
    maze = idiorust.Maze.load("m1")
    spec = idiorust.RunSpec(maze, "ID", "D1", seed=3)
    result = idiorust.run(spec)                  # or idiorust.run_batch([...], threads=2)
    result.summary["T"], result.summary["sigma"]
    idiorust.network_step(paratope, concentrations, presenting=[0, 4])
    idiorust.check_params("R8", mu_stall=40.0, seed=3)   # every rule, without a maze

Bad input raises an :class:`IdiorustError` subclass naming the argument. ``idiorust.SYSTEMS``
and ``idiorust.PARATOPES`` are the canonical names, from the native module
(``idiorust.systems`` is the module of system groups, not a function).
"""

from __future__ import annotations

from idiorust._core import (
    MAX_SEED,
    PARATOPES,
    SYSTEMS,
    Controller,
    Maze,
    RunResult,
    RunSpec,
    Simulation,
    __version__,
    antibodies,
    antigens,
    builtin_mazes,
    check_params,
    defaults,
    load_paratope,
    network_step,
    run,
    run_batch,
    system_name,
)
from idiorust.build import build_info, build_line
from idiorust.errors import (
    ConfigError,
    ControllerError,
    IdiorustError,
    InternalError,
    MazeError,
    SimulationError,
    StoreError,
)

__all__ = [
    "MAX_SEED",
    "PARATOPES",
    "SYSTEMS",
    "ConfigError",
    "Controller",
    "ControllerError",
    "IdiorustError",
    "InternalError",
    "Maze",
    "MazeError",
    "RunResult",
    "RunSpec",
    "Simulation",
    "SimulationError",
    "StoreError",
    "__version__",
    "antibodies",
    "antigens",
    "build_info",
    "build_line",
    "builtin_mazes",
    "check_params",
    "defaults",
    "load_paratope",
    "network_step",
    "run",
    "run_batch",
    "system_name",
]
