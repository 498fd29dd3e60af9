"""Speed of ``idiorust study screen`` and ``idiorust study fit`` at their defaults.

Measures, on this machine, the wall time of each command run into a fresh output directory
(nothing reused), pictures included, and from their ``meta.json`` the points, trials and runs:
the cost per point (screen) and per trial (fit) and the throughput in settings per minute.
Budgets on 2 cores (docs/fit.md): the screen within 20 minutes, the fit (three fits and the
confirmation) within 30.

    python benchmarks/fit_speed.py [--threads 2] [--out DIR] [--only screen|fit]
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


def timed(out: Path, section: str, threads: int) -> float:
    cmd = [sys.executable, "-m", "idiorust", "study", section, "--out", str(out)]
    cmd += ["--threads", str(threads), "--quiet"]
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", type=Path, default=None, help="keep the outputs here")
    parser.add_argument("--only", choices=("screen", "fit"), default=None)
    args = parser.parse_args()
    figures: dict[str, float | int] = {"threads": args.threads}
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out if args.out is not None else Path(tmp)
        if args.only in (None, "screen"):
            wall = timed(out, "screen", args.threads)
            meta = json.loads((out / "study" / "screen" / "meta.json").read_text())
            figures.update(
                screen_seconds=round(wall, 1),
                screen_points=meta["points"],
                screen_runs=meta["runs_executed"],
                screen_seconds_per_point=round(wall / meta["points"], 2),
                screen_points_per_minute=round(60 * meta["points"] / wall, 1),
            )
        if args.only in (None, "fit"):
            wall = timed(out, "fit", args.threads)
            meta = json.loads((out / "study" / "fit" / "meta.json").read_text())
            trials = sum(int(s.get("trials", 0)) for s in meta["summary"])
            figures.update(
                fit_seconds=round(wall, 1),
                fit_trials=trials,
                fit_runs=meta["runs_executed"],
                fit_seconds_per_trial=round(wall / max(trials, 1), 2),
                fit_trials_per_minute=round(60 * trials / wall, 1),
            )
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
