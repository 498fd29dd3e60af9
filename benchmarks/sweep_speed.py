"""Sweep speed and client memory: the issue's 6 x 9 grid x 12 runs (648 runs) of I_D on M1.

Measures, each in a fresh process:

1. the local engine: wall seconds, simulated seconds per wall second per core;
2. the Dask engine on the same machine (a LocalCluster, one single-thread worker process per
   core), wall seconds with and without the cluster's start-up, and the slowdown against
   local (target: at most 15 %);
3. the peak resident memory of the client for N runs and for 10 N runs (target: at most
   1.2 x), with short runs (``--memory-t-max``) so that 10 N stays affordable: the client's
   memory is about the runner and the store, not the length of a run.

Usage::

    python benchmarks/sweep_speed.py                      # everything (several minutes)
    python benchmarks/sweep_speed.py --runs 4 --t-max 300 # a reduced version
    python benchmarks/sweep_speed.py --skip-dask --skip-memory

Targets (this project's issue): local < 60 s wall on a 2-core machine and at least 5,000
simulated seconds per wall second per core; dask at most 15 % slower; memory at most 1.2 x.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

B_VALUES = "10,20,40,80,160,320"
K1_VALUES = "0.5:0.7:0.025"


def child(args: argparse.Namespace) -> dict[str, Any]:
    """One measurement in this process (``--child``): prints a JSON line."""
    from idiorust.engines import DaskEngine, LocalEngine
    from idiorust.engines.backend import NativeBackend
    from idiorust.experiments import Params
    from idiorust.runs.store import ResultStore
    from idiorust.sweep import SweepSpec, run_sweep

    spec = SweepSpec(
        "ID",
        {"b": B_VALUES, "k1": K1_VALUES},
        maze=args.maze,
        runs=args.runs,
        params=Params(t_max=args.t_max),
    )
    backend = NativeBackend()
    cores = os.cpu_count() or 1
    start = time.perf_counter()
    engine: Any = (
        DaskEngine(n_workers=args.workers or cores) if args.engine == "dask" else LocalEngine()
    )
    with tempfile.TemporaryDirectory() as tmp, engine:
        if args.engine == "dask":
            engine.client  # noqa: B018  (start the cluster)
        ready = time.perf_counter()
        with ResultStore(Path(tmp) / "results.sqlite") as store:
            frame, executed, _ = run_sweep(
                spec, backend, store, engine=engine, threads=args.threads, progress=False
            )
        end = time.perf_counter()
    sim = float(frame["T"].sum())
    wall = end - start
    return {
        "engine": args.engine,
        "runs": int(executed),
        "cells": spec.cell_count(),
        "t_max": args.t_max,
        "wall_s": round(wall, 2),
        "wall_without_startup_s": round(end - ready, 2),
        "simulated_s": round(sim, 1),
        "sim_s_per_wall_s_per_core": round(sim / wall / cores, 1),
        "completed": int(frame["completed"].sum()),
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "cores": cores,
    }


def measure(extra: list[str]) -> dict[str, Any]:
    cmd = [sys.executable, __file__, "--child", *extra]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    result: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    print(json.dumps(result), flush=True)
    return result


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--runs", type=int, default=12, help="runs per cell (12: 648 runs)")
    p.add_argument("--t-max", type=float, default=1200.0, help="simulated seconds per run")
    p.add_argument("--maze", default="m1")
    p.add_argument("--threads", type=int, default=None, help="local engine threads")
    p.add_argument("--workers", type=int, default=None, help="dask worker processes")
    p.add_argument("--engine", choices=("local", "dask"), default="local")
    p.add_argument("--memory-t-max", type=float, default=20.0)
    p.add_argument("--memory-engine", choices=("local", "dask"), default="dask")
    p.add_argument("--skip-dask", action="store_true")
    p.add_argument("--skip-memory", action="store_true")
    p.add_argument(
        "--repeat", type=int, default=3, help="alternating local/dask pairs (medians reported)"
    )
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.child:
        print(json.dumps(child(args)))
        return 0
    common = ["--maze", args.maze, "--t-max", str(args.t_max), "--runs", str(args.runs)]
    if args.threads:
        common += ["--threads", str(args.threads)]
    if args.workers:
        common += ["--workers", str(args.workers)]
    # Alternate the engines and report medians: a shared 2-core machine is noisy.
    locals_, dasks = [], []
    for _ in range(max(1, args.repeat)):
        locals_.append(measure([*common, "--engine", "local"]))
        if not args.skip_dask:
            dasks.append(measure([*common, "--engine", "dask"]))
    local = sorted(locals_, key=lambda r: float(r["wall_s"]))[len(locals_) // 2]
    if dasks:
        med = statistics.median
        local_wall = med(float(r["wall_s"]) for r in locals_)
        slow = med(float(r["wall_s"]) for r in dasks) / local_wall - 1
        slow_run = med(float(r["wall_without_startup_s"]) for r in dasks) / local_wall - 1
        print(
            f"dask vs local, medians of {len(dasks)}: {100 * slow:+.1f}% wall "
            f"({100 * slow_run:+.1f}% without the cluster start-up; target <= +15%)"
        )
    if not args.skip_memory:
        mem = ["--maze", args.maze, "--t-max", str(args.memory_t_max)]
        mem += ["--engine", args.memory_engine]
        small = measure([*mem, "--runs", str(args.runs)])
        large = measure([*mem, "--runs", str(10 * args.runs)])
        ratio = large["peak_rss_mb"] / small["peak_rss_mb"]
        print(
            f"client peak RSS: {small['runs']} runs {small['peak_rss_mb']} MB, "
            f"{large['runs']} runs {large['peak_rss_mb']} MB: x{ratio:.2f} (target <= 1.2)"
        )
    print(
        f"local: {local['runs']} runs in {local['wall_s']} s (target < 60 s), "
        f"{local['sim_s_per_wall_s_per_core']} simulated s per wall s per core (target >= 5000)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
