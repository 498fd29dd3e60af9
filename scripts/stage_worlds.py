"""Import every Stage world under a folder and print a Markdown table of the results.

Each ``.world`` file found below STAGE_WORLDS_DIR (its subfolders too) is imported as
``idiorust mazes import`` imports it (``Maze.import_world``: parsed, mapped and validated);
the table gives the world (relative to the folder), the result and the seconds it took:
``ok`` (with the number of models not imported, when any), ``warning: ...`` for a world that
imports without a start pose (its robot overlaps the geometry: it needs ``--start``), or
``error: ...`` with the one-line error. A summary line follows the table:

    .venv/bin/python scripts/stage_worlds.py path/to/Stage/worlds [--allow-outside]
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from idiorust import _core


@dataclass(frozen=True)
class Result:
    """One world's import: its name, ``ok`` / ``warning`` / ``error``, the text shown."""

    world: str
    kind: str
    text: str
    seconds: float


def import_one(path: Path, root: Path, allow_outside: bool) -> Result:
    """Import ``path`` and say how it went; paths in messages are shown relative to ``root``."""
    name = path.relative_to(root).as_posix()
    began = time.perf_counter()
    try:
        maze, _, warnings = _core.Maze.import_world(path, allow_outside=allow_outside)
    except ValueError as exc:  # MazeError, and any other refusal of the input
        seconds = time.perf_counter() - began
        return Result(name, "error", f"error: {_shown(str(exc), root)}", seconds)
    seconds = time.perf_counter() - began
    if maze is None:
        no_start = next((w for w in warnings if "no start pose" in w), "no start pose")
        return Result(name, "warning", f"warning: {_shown(no_start, root)}", seconds)
    skipped = len(warnings)
    text = "ok" if not skipped else f"ok ({skipped} model{'s' if skipped > 1 else ''} not imported)"
    return Result(name, "ok", text, seconds)


def _shown(message: str, root: Path) -> str:
    """One table cell: paths relative to ``root``, no line breaks or bars."""
    text = message.replace(f"{root}/", "").replace("\n", " ")
    return text.replace("|", "\\|")


def table(results: list[Result]) -> str:
    """The Markdown table of ``results`` and a summary line."""
    lines = ["| world | result | seconds |", "|---|---|---:|"]
    lines += [f"| {r.world} | {r.text} | {r.seconds:.2f} |" for r in results]
    counts = {kind: sum(r.kind == kind for r in results) for kind in ("ok", "warning", "error")}
    lines += [
        "",
        f"{len(results)} worlds: {counts['ok']} ok, {counts['warning']} imported without a start "
        f"pose, {counts['error']} refused",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, metavar="STAGE_WORLDS_DIR", help="where to look")
    parser.add_argument(
        "--allow-outside",
        action="store_true",
        help="let worlds read includes and bitmaps outside their own folder",
    )
    args = parser.parse_args(argv)
    root: Path = args.folder.resolve()
    if not root.is_dir():
        print(f"stage_worlds: {args.folder} is not a folder", file=sys.stderr)
        return 2
    worlds = sorted(p for p in root.rglob("*.world") if p.is_file())
    print(table([import_one(p, root, args.allow_outside) for p in worlds]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
