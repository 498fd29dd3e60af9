"""Speed of ``idiorust study`` (the targets of the studies).

Measures, on this machine, the wall time of each section run from the command line into a
fresh output directory (nothing reused), pictures included:
- ``study robustness`` at 20 blocks x 12 runs x 11 systems x 2 worlds (5,280 runs; target
  under 2 minutes on 2 cores);
- ``study mechanisms`` at 48 full-logged runs per system on M1 (528 runs; target under 1
  minute);
- ``study mazes`` at its defaults (9 generated mazes x 11 systems x 12 runs; no target);
and the runs per second of each.

    python benchmarks/study_speed.py [--threads 2] [--sections robustness,mechanisms,mazes]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed_section(out: Path, section: str, threads: int) -> tuple[float, dict[str, int]]:
    cmd = [
        sys.executable,
        "-m",
        "idiorust",
        "study",
        section,
        "--out",
        str(out),
        "--threads",
        str(threads),
        "--quiet",
    ]
    start = time.perf_counter()
    done = subprocess.run(cmd, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - start
    counts = {}
    for line in done.stdout.splitlines():
        if line.startswith("runs: "):  # "runs: N executed, M reused"
            parts = line.removeprefix("runs: ").split(", ")
            counts = {p.split()[1]: int(p.split()[0]) for p in parts}
    return wall, counts


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--sections", default="robustness,mechanisms,mazes")
    args = parser.parse_args()
    figures: dict[str, float | int] = {"threads": args.threads}
    with tempfile.TemporaryDirectory() as tmp:
        for section in args.sections.split(","):
            wall, counts = timed_section(Path(tmp) / section, section, args.threads)
            executed = counts.get("executed", 0)
            figures[f"{section}_wall_s"] = round(wall, 2)
            figures[f"{section}_runs"] = executed
            figures[f"{section}_runs_per_s"] = round(executed / wall, 1) if wall else 0.0
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
