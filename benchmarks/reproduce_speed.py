"""Speed of the paper's reproduction (the targets of the Python package).

Measures, on this machine:
- the wall time of the whole ``idiorust reproduce`` (every run, RL baseline included),
  into a fresh output folder, with and without plots;
- simulated seconds per wall second per core over its runs;
- the Python overhead: the runner's wall time against one native ``run_batch`` of the same
  specs on the same threads.

    python benchmarks/reproduce_speed.py [--threads 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import idiorust
from idiorust.engines.backend import NativeBackend
from idiorust.experiments import paper_protocol, run_plan
from idiorust.runs.store import ResultStore


def timed_cli(out: Path, threads: int, plots: bool) -> float:
    cmd = [
        sys.executable,
        "-m",
        "idiorust",
        "reproduce",
        "--out",
        str(out),
        "--threads",
        str(threads),
        "--quiet",
    ]
    if not plots:
        cmd.append("--no-plots")
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    figures: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        figures["reproduce_wall_s"] = timed_cli(root / "full", args.threads, plots=True)
        figures["reproduce_no_plots_wall_s"] = timed_cli(root / "bare", args.threads, plots=False)

        # The runner against the bare native batch on the same specs (M1 with RL: 132 runs).
        plan = paper_protocol()
        plan = dataclasses.replace(plan, worlds=(plan.worlds[0],))
        backend = NativeBackend()
        requests = plan.requests(plan.worlds[0])
        specs = [backend.spec(r) for r in requests]
        start = time.perf_counter()
        results = idiorust.run_batch(specs, threads=args.threads)
        native = time.perf_counter() - start
        # Warm up the runner's imports (pandas, pyarrow) on a tiny plan: the overhead that
        # matters is per batch, not the one-time import.
        with ResultStore(root / "warm.sqlite") as store:
            run_plan(plan.with_runs(2), backend, store, threads=args.threads, progress=False)
        start = time.perf_counter()
        with ResultStore(root / "runner.sqlite") as store:
            run_plan(plan, backend, store, threads=args.threads, progress=False)
        runner = time.perf_counter() - start
        simulated = sum(r.summary["T"] for r in results)
        figures["runs_stage1"] = len(specs)
        figures["native_batch_wall_s"] = native
        figures["sim_s_per_wall_s_per_core"] = simulated / native / args.threads
        figures["runner_wall_s"] = runner
        figures["python_overhead_share"] = max(0.0, runner - native) / runner
    print(json.dumps({k: round(v, 3) for k, v in figures.items()}, indent=2))


if __name__ == "__main__":
    main()
