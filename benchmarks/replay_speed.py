"""Speed of replays made from a stored log (target: a 1,200 s run animates in under 30 s at
the default speed-up).

Runs one full-logged M1 run that lasts the whole 1,200 s (it does not complete: the first
seed from ``--seed`` on whose run is incomplete), writes its log with ``idiorust run --log``'s
writer, then times, from the log file alone: the replay's inputs (reading the log, the native
queries of the laser, the camera, the doors and the footprints at every logged pose), the GIF
at the default speed-up, the HTML page and, with imageio-ffmpeg installed, the MP4. Prints one
JSON object.

    python benchmarks/replay_speed.py [--seed 3] [--speed 20] [--fps 10] [--repeats 1]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Any

from idiorust import _core
from idiorust.runs.logfile import write_log
from idiorust.viz import replay

T_MAX = 1200.0
TARGET_S = 30.0


def long_log(first_seed: int) -> tuple[int, dict[str, Any]]:
    maze = _core.Maze.load("m1")
    for seed in range(first_seed, first_seed + 50):
        result = _core.run(_core.RunSpec(maze, "ID", "D1", seed, log="full", t_max=T_MAX))
        if not result.summary["completed"] and result.log is not None:
            return seed, {k: v for k, v in dict(result.log).items() if v is not None}
    raise SystemExit(f"no incomplete 1,200 s run among seeds {first_seed}-{first_seed + 49}")


def timed(repeats: int, call: Any) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--speed", type=float, default=replay.DEFAULT_SPEED)
    parser.add_argument("--fps", type=float, default=replay.DEFAULT_FPS)
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--threads", type=int, default=None, help="unused (make bench passes it)")
    args = parser.parse_args()
    seed, log = long_log(args.seed)
    out: dict[str, Any] = {"seed": seed, "rows": len(log["t"]), "t_end": float(log["t"][-1])}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.npz"
        write_log(log, path)
        gif, page, mp4 = Path(tmp) / "r.gif", Path(tmp) / "r.html", Path(tmp) / "r.mp4"
        inputs = timed(args.repeats, lambda: replay.load_replay(path, maze="m1"))
        r = replay.load_replay(path, maze="m1")
        frames = replay.frame_indices(r.t, args.speed, args.fps).size

        def whole_gif() -> None:  # what `idiorust replay LOG --out r.gif` does
            replay.cli_replay(path, gif, maze="m1", speed=args.speed, fps=args.fps)

        out |= {
            "speed": args.speed,
            "fps": args.fps,
            "frames": frames,
            "inputs_s": round(inputs, 3),
            "gif_from_log_file_s": round(timed(args.repeats, whole_gif), 3),
            "gif_bytes": gif.stat().st_size,
            "page_s": round(timed(args.repeats, lambda: replay.write_page(r, page)), 3),
            "page_bytes": page.stat().st_size,
        }
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            out["mp4_s"] = None
        else:
            write = lambda: replay.write_animation(r, mp4, speed=args.speed, fps=args.fps)  # noqa: E731
            out["mp4_s"] = round(timed(args.repeats, write), 3)
            out["mp4_bytes"] = mp4.stat().st_size
    out["target_s"] = TARGET_S
    out["gif_within_target"] = out["gif_from_log_file_s"] < TARGET_S
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
