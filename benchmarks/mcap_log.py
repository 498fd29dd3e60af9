"""Size and speed of an MCAP log beside the other log formats (docs/mcap.md).

Runs one full-logged M1 run that lasts the whole 1,200 s (it does not complete: the first
seed from ``--seed`` on whose run is incomplete) and writes its log in every format of
``idiorust run --log`` (the writer ``logfile.write_log``); for each, the file's size and the
best time of ``--repeats`` writes and reads. Prints one JSON object.

    python benchmarks/mcap_log.py [--seed 3] [--repeats 2]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any

from replay_speed import long_log, timed  # the same long run and timer (a sibling script)

from idiorust import _core
from idiorust.runs.logfile import LOG_FORMATS, read_log, write_log


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--threads", type=int, default=None, help="unused (make bench passes it)")
    args = parser.parse_args()
    maze = _core.Maze.load("m1")
    seed, log = long_log(args.seed)
    out: dict[str, Any] = {"seed": seed, "rows": len(log["t"])}
    with tempfile.TemporaryDirectory() as tmp:
        for suffix in LOG_FORMATS:
            path = Path(tmp) / f"run{suffix}"
            write = timed(args.repeats, lambda p=path: write_log(log, p, maze=maze))
            read = timed(args.repeats, lambda p=path: read_log(p))
            out[suffix] = {
                "bytes": path.stat().st_size,
                "write_s": round(write, 3),
                "read_s": round(read, 3),
            }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
