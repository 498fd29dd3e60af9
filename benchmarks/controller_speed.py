"""Speed of controllers written in Python (target: >= 5,000 control iterations per second on
one core with a trivial controller, so the paper's protocol with a Python system stays under a
minute).

Measures, on one thread, the control iterations per second of RL (native) and of a trivial
Python controller that executes alpha (it runs exactly as RL does: same loop, same summary),
and of the Python R1 of docs/controllers.md; then the wall time of the paper's protocol (156
runs) with R1 replaced by the Python R1, and of 156 runs of the Python R1 alone, on
``--threads`` threads. Prints one JSON object.

    python benchmarks/controller_speed.py [--runs 12] [--threads 2]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from idiorust import _core
from idiorust.engines.backend import NativeBackend
from idiorust.experiments import Params, Plan, World, paper_protocol, run_plan
from idiorust.runs.store import ResultStore

# The docs' examples, as the tests import them.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

TARGET = 5000.0
PYTHON_R1 = "example_controllers:PythonR1"


class Trivial:
    """Executes alpha: the least a controller can do."""

    def reset(self, seed: int) -> None:
        pass

    def select(self, observation: Any, info: Any) -> int:
        return observation["alpha"]


def per_core(system: Any, runs: int) -> float:
    maze = _core.Maze.load("m1")
    specs = [_core.RunSpec(maze, system, "D1", seed) for seed in range(1, runs + 1)]
    start = time.perf_counter()
    results = _core.run_batch(specs, threads=1)
    seconds = time.perf_counter() - start
    return sum(r.summary["iterations"] for r in results) / seconds


def protocol_seconds(plan: Plan, threads: int) -> float:
    with tempfile.TemporaryDirectory() as tmp, ResultStore(Path(tmp) / "r.sqlite") as store:
        start = time.perf_counter()
        run_plan(plan, NativeBackend(), store, progress=False, threads=threads)
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=12, help="runs per per-core measurement")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    out: dict[str, Any] = {
        "rl_iterations_per_s": per_core("RL", args.runs),
        "trivial_python_iterations_per_s": per_core(Trivial, args.runs),
        "python_r1_iterations_per_s": per_core(PYTHON_R1, args.runs),
    }
    out["target_iterations_per_s"] = TARGET
    protocol = paper_protocol()
    m1 = protocol.worlds[0]
    swapped = tuple(PYTHON_R1 if s == "R1" else s for s in m1.systems)
    with_r1 = replace(protocol, worlds=(replace(m1, systems=swapped), *protocol.worlds[1:]))
    out["protocol_with_python_r1_s"] = protocol_seconds(with_r1, args.threads)
    only = Plan(
        "python-r1-only",
        (World("M1", "m1", (PYTHON_R1,), ("D1", "D2"), runs=156),),
        params=Params(),
    )
    out["python_r1_156_runs_s"] = protocol_seconds(only, args.threads)
    out["threads"] = args.threads
    print(json.dumps({k: round(v, 2) if isinstance(v, float) else v for k, v in out.items()}))


if __name__ == "__main__":
    main()
