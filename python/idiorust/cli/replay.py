"""``idiorust replay``: a logged run replayed from its log (GIF, MP4, HTML; MCAP export)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import IO, Any

from idiorust.cli.common import replay_suffix, start_option
from idiorust.engines.backend import Backend
from idiorust.viz import replay

__all__ = ["add_parser", "command"]


def add_parser(sub: Any) -> None:
    """``idiorust replay``."""
    p = sub.add_parser(
        "replay",
        help="replay a logged run as a GIF, an MP4 or an interactive HTML page (or export it "
        "as MCAP)",
        description="Replay a logged run from its log alone (nothing is simulated again): a "
        "log file written by `idiorust run --log` (.npz, .parquet, .csv: give --maze; .mcap "
        "names its maze) or a run of a log dataset directory (--key; its maze is in the "
        "dataset). --out run.mcap writes the run as ROS 2 messages (a full log). See "
        "docs/replay.md and docs/mcap.md.",
    )
    p.add_argument("log", type=Path, help="a log file or a log dataset directory")
    p.add_argument(
        "--out", type=Path, required=True, help=f"output file ({', '.join(replay.REPLAY_FORMATS)})"
    )
    p.add_argument("--maze", default=None, help="the run's maze (builtin name or maze file)")
    p.add_argument("--key", default=None, help="the run's key in a log dataset")
    start_option(p)
    p.add_argument(
        "--speed",
        type=float,
        default=replay.DEFAULT_SPEED,
        help=f"simulated seconds per replay second ({replay.DEFAULT_SPEED:g})",
    )
    p.add_argument(
        "--fps",
        type=float,
        default=replay.DEFAULT_FPS,
        help=f"frames per second ({replay.DEFAULT_FPS:g})",
    )


def command(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    replay_suffix(args.out, "--out")
    path = replay.cli_replay(
        args.log,
        args.out,
        maze=args.maze,
        key=args.key,
        speed=args.speed,
        fps=args.fps,
        start=args.start,
    )
    print(path)
    return 0
