"""Cost of the per-iteration log and of streaming logs into a Parquet log dataset.

Measures, on this machine:
- (a) the logging cost: the same M1 specs (every system, D1 and D2, a spread of seeds) run
  summary-only and with ``log="full"`` through the native ``run_batch``, the wall time of
  each (the best of ``--repeats``) and their ratio (target: the full log costs at most 2x
  summary-only);
- (b) ``--runs`` full-logged M1 runs (every system, a spread of seeds) streamed through
  ``stream_logged_runs`` into a ``LogDataset`` in a temporary directory, in a child process:
  its peak RSS (``ru_maxrss``; target under 500 MB) and wall time, the RSS after its imports,
  and the dataset's size on disk; then, in another child, one pass of ``LogDataset.runs()``
  over the whole dataset (peak RSS and wall time).

    python benchmarks/log_speed.py [--threads 2] [--runs 1000] [--chunk 32]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from idiorust import _core

PARATOPES = ("D1", "D2")


def peak_rss_kib() -> int:
    # Linux reports KiB (macOS bytes: this script's targets are for Linux).
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def cost_specs(n: int, log: bool | str) -> list[_core.RunSpec]:
    maze = _core.Maze.load("m1")
    systems = _core.systems()
    return [
        _core.RunSpec(
            maze,
            systems[i % len(systems)],
            PARATOPES[(i // len(systems)) % len(PARATOPES)],
            100 + i,
            log=log,
        )
        for i in range(n)
    ]


def logging_cost(n: int, threads: int, repeats: int) -> dict[str, Any]:
    levels: dict[str, bool | str] = {"summary": False, "full": "full"}
    walls: dict[str, list[float]] = {name: [] for name in levels}
    iterations: dict[str, int] = {}
    _core.run_batch(cost_specs(threads, "full"), threads=threads)  # warm the pool up
    for _ in range(repeats):
        for name, level in levels.items():  # interleaved: drift hits both levels alike
            specs = cost_specs(n, level)
            start = time.perf_counter()
            results = _core.run_batch(specs, threads=threads)
            walls[name].append(time.perf_counter() - start)
            iterations[name] = sum(int(r.summary["iterations"]) for r in results)
            del results
    if iterations["summary"] != iterations["full"]:
        raise SystemExit(f"the log changed the runs: {iterations}")
    summary, full = min(walls["summary"]), min(walls["full"])
    return {
        "cost_runs": n,
        "cost_iterations": iterations["full"],
        "cost_summary_wall_s": round(summary, 3),
        "cost_full_log_wall_s": round(full, 3),
        "cost_full_over_summary": round(full / summary, 3),
        "cost_target_max_ratio": 2.0,
    }


def stream_requests(n: int) -> list[Any]:
    from idiorust.plan.plans import RunRequest

    systems = _core.systems()
    return [
        RunRequest(
            "M1",
            "m1",
            systems[i % len(systems)],
            PARATOPES[(i // len(systems)) % len(PARATOPES)],
            i // len(systems),
            1000 + 7 * i,
        )
        for i in range(n)
    ]


def child_stream(directory: Path, runs: int, threads: int, chunk: int) -> dict[str, Any]:
    from idiorust.engines.backend import NativeBackend
    from idiorust.runs.logstore import LogDataset, stream_logged_runs

    backend = NativeBackend()
    requests = stream_requests(runs)
    dataset = LogDataset(directory)
    rss_imported = peak_rss_kib()
    iterations = 0

    def count(request: Any, key: str, summary: Any) -> None:
        nonlocal iterations
        iterations += int(summary["iterations"])

    start = time.perf_counter()
    executed = stream_logged_runs(
        backend, requests, dataset, threads=threads, chunk=chunk, full=True, on_run=count
    )
    wall = time.perf_counter() - start
    return {
        "executed": executed,
        "iterations": iterations,
        "wall_s": wall,
        "rss_after_imports_kib": rss_imported,
        "peak_rss_kib": peak_rss_kib(),
    }


def child_read(directory: Path) -> dict[str, Any]:
    from idiorust.runs.logstore import LogDataset

    dataset = LogDataset(directory)
    rss_imported = peak_rss_kib()
    start = time.perf_counter()
    runs = rows = 0
    for _, log in dataset.runs():
        runs += 1
        t = log["t"]
        rows += 0 if t is None else len(t)
    wall = time.perf_counter() - start
    return {
        "runs": runs,
        "rows": rows,
        "wall_s": wall,
        "rss_after_imports_kib": rss_imported,
        "peak_rss_kib": peak_rss_kib(),
    }


def in_child(*args: str) -> dict[str, Any]:
    done = subprocess.run(
        [sys.executable, __file__, *args], check=True, capture_output=True, text=True
    )
    result: dict[str, Any] = json.loads(done.stdout)
    return result


def size_on_disk(directory: Path) -> int:
    return sum(p.stat().st_size for p in directory.iterdir() if p.is_file())


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--runs", type=int, default=1000, help="runs streamed in (b)")
    parser.add_argument("--chunk", type=int, default=32, help="runs per part in (b)")
    parser.add_argument("--cost-runs", type=int, default=48, help="runs per level in (a)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats of (a), best kept")
    parser.add_argument("--child", choices=("stream", "read"), help=argparse.SUPPRESS)
    parser.add_argument("--dir", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child == "stream":
        print(json.dumps(child_stream(args.dir, args.runs, args.threads, args.chunk)))
        return
    if args.child == "read":
        print(json.dumps(child_read(args.dir)))
        return

    figures: dict[str, Any] = {"threads": args.threads}
    figures.update(logging_cost(args.cost_runs, args.threads, args.repeats))
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp) / "logs"
        common = ["--threads", str(args.threads), "--dir", str(directory)]
        stream = in_child("--child", "stream", "--runs", str(args.runs), "--chunk",
                          str(args.chunk), *common)  # fmt: skip
        size = size_on_disk(directory)
        read = in_child("--child", "read", *common)
    figures.update(
        {
            "stream_runs": stream["executed"],
            "stream_chunk": args.chunk,
            "stream_iterations": stream["iterations"],
            "stream_wall_s": round(stream["wall_s"], 2),
            "stream_runs_per_s": round(stream["executed"] / stream["wall_s"], 1),
            "stream_rss_after_imports_mib": round(stream["rss_after_imports_kib"] / 1024, 1),
            "stream_peak_rss_mib": round(stream["peak_rss_kib"] / 1024, 1),
            "stream_target_max_peak_rss_mib": 500,
            "dataset_size_mib": round(size / 2**20, 2),
            "dataset_bytes_per_row": round(size / max(stream["iterations"], 1), 1),
            "read_runs": read["runs"],
            "read_rows": read["rows"],
            "read_wall_s": round(read["wall_s"], 2),
            "read_peak_rss_mib": round(read["peak_rss_kib"] / 1024, 1),
        }
    )
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
