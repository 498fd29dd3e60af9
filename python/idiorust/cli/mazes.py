"""``idiorust mazes``: the builtin mazes and maze files: list, show, validate, import
(Stage worlds, PNG floorplans), render and generate.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import IO, Any

from idiorust import _core
from idiorust._utils.files import safe_name
from idiorust.cli.common import UsageError, one_line, seed_type, start_option
from idiorust.engines.backend import Backend
from idiorust.viz.plots import plot_maze

__all__ = ["add_parser", "command"]


def add_parser(sub: Any) -> None:
    """``idiorust mazes``: list, show, validate, import, render, generate."""
    p = sub.add_parser(
        "mazes",
        help="list, show, validate and render mazes",
        description="Builtin mazes and maze files.",
    )
    msub = p.add_subparsers(dest="maze_command", required=True, metavar="ACTION")
    msub.add_parser("list", help="builtin maze names", description="List the builtins.")
    q = msub.add_parser(
        "show",
        help="print a maze's geometry as JSON",
        description="Print a maze's geometry as JSON.",
    )
    q.add_argument("maze", help="builtin maze name or maze file")
    q = msub.add_parser(
        "validate",
        help="check maze files",
        description=(
            "Load each maze and report it valid or not (exit code 1 if one is not): the file, "
            "its geometry, and that the course can be completed (a path for the robot through "
            "every door in order). A maze without doors is an open world: valid, a run lasts "
            "until t_max."
        ),
    )
    q.add_argument("mazes", nargs="+", help="maze files or builtin names")
    q.add_argument(
        "--no-course-check",
        action="store_true",
        help="skip the search for a path through the doors (the file and geometry are checked)",
    )
    _allow_outside_option(q)
    start_option(q)
    q = msub.add_parser(
        "import",
        help="import a Stage world (.world) or a PNG floorplan as a maze file",
        description=(
            "Import a Stage world (Stage 2.x or 3-4: includes, macros, floorplan / map bitmaps, "
            "blocks and polygons; the first robot's pose is the start) or a PNG floorplan (with "
            "--scale and --origin) and write the equivalent maze file, which reloads to the same "
            "maze. Models that cannot be mapped are listed as warnings on stderr. Add doors to the "
            "written file to make a course (docs/stage.md); without doors a run lasts until t_max."
        ),
    )
    q.add_argument("source", type=Path, help="FILE.world or FILE.png")
    q.add_argument(
        "--scale", type=float, default=None, help="metres per pixel (PNG only; required there)"
    )
    q.add_argument(
        "--origin",
        type=float,
        nargs=2,
        metavar=("X", "Y"),
        default=None,
        help="world position of the image's bottom-left corner (PNG only; default 0 0)",
    )
    q.add_argument("--out", type=Path, default=None, help="write the maze here (default: stdout)")
    _allow_outside_option(q)
    start_option(q)
    q = msub.add_parser(
        "render",
        help="draw a maze (PNG / SVG)",
        description="Draw a maze. A path without a suffix gets both .png and .svg.",
    )
    q.add_argument("maze", help="builtin maze name or maze file")
    q.add_argument("--out", type=Path, default=None, help="output file (maze-NAME.png/.svg)")
    _generate_parser(msub)


def _rooms(text: str) -> tuple[int, int | None]:
    """``--rooms``: a count (``6``) or, for a grid, rows x cols (``2x3``)."""
    parts = text.lower().split("x")
    try:
        numbers = [int(part) for part in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a room count (6) or rows x cols (2x3), got {text!r}"
        ) from None
    if len(numbers) == 1:
        return numbers[0], None
    if len(numbers) == 2:
        return numbers[0] * numbers[1], numbers[0]
    raise argparse.ArgumentTypeError(
        f"expected a room count (6) or rows x cols (2x3), got {text!r}"
    )


def _allow_outside_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--allow-outside",
        action="store_true",
        help="let a Stage world include or read bitmaps outside its folder (absolute paths, "
        "`..` out of it, symbolic links out of it); refused by default",
    )


def _generate_parser(msub: Any) -> None:
    q = msub.add_parser(
        "generate",
        help="generate a seeded maze whose course passes the completability check",
        description=(
            "Generate a maze: rectangular rooms sharing walls in a chain (one row), a ring (round "
            "the rim of a rectangle) or a grid (rows x cols, the course a serpentine), a doorway "
            "with a cyan marker in each wall the course crosses, the start in the first room and "
            "obstacles (boxes, discs, convex polygons) placed at random. Every maze printed "
            "passes the course check; the same options give the same bytes. Prints the TOML (or "
            "writes --out) and one summary line on stderr."
        ),
    )
    q.add_argument("--layout", choices=("chain", "ring", "grid"), required=True)
    q.add_argument(
        "--rooms", type=_rooms, required=True, help="room count, or ROWSxCOLS for a grid"
    )
    q.add_argument("--seed", type=seed_type, default=0, help="generator seed (0)")
    amount = q.add_mutually_exclusive_group()
    amount.add_argument("--obstacles", type=int, help="obstacle count (two per room)")
    amount.add_argument(
        "--free-fraction",
        type=float,
        help="target free-area fraction, as the course check measures it",
    )
    q.add_argument(
        "--room-size",
        type=float,
        nargs=2,
        metavar=("MIN", "MAX"),
        help="room side range in metres (4 6)",
    )
    q.add_argument("--door-width", type=float, help="doorway width in metres (1.0)")
    q.add_argument(
        "--kinds",
        help="obstacle kinds, comma-separated, each entry weighs 1 (boxes,discs,polygons)",
    )
    q.add_argument("--name", help="maze name (the --out file's stem, else gen-LAYOUT-ROOMS-sSEED)")
    q.add_argument("--out", type=Path, default=None, help="write the maze here (default: stdout)")


def _mazes_generate(args: argparse.Namespace, err: IO[str]) -> int:
    rooms, rows = args.rooms
    name = args.name if args.name is not None else (args.out.stem if args.out else None)
    kinds = None if args.kinds is None else [k for k in args.kinds.split(",") if k.strip()]
    text, maze = _core.Maze.generate(
        args.layout,
        rooms,
        args.seed,
        rows=rows,
        room_size=args.room_size,
        door_width=args.door_width,
        obstacles=args.obstacles,
        free_fraction=args.free_fraction,
        kinds=kinds,
        name=name,
    )
    course = maze.check_course()
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text, encoding="utf-8")
    print(
        f"{maze.name}: {rooms} rooms, {maze.doors} doors, {maze.obstacles} obstacles, "
        f"free-area fraction {course['free_area_fraction']:.3f}",
        file=err,
    )
    return 0


def command(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    action = args.maze_command
    if action == "list":
        for name in backend.maze_names():
            print(name)
        return 0
    if action == "show":
        info = backend.load_maze(args.maze)
        print(json.dumps({"name": info.name, **info.geometry}, indent=2))
        return 0
    if action == "validate":
        failed = 0
        for maze in args.mazes:
            try:
                loaded = _core.Maze.load(maze, allow_outside=args.allow_outside, start=args.start)
                course = (
                    "course not checked"
                    if args.no_course_check
                    else loaded.check_course()["summary"]
                )
            except ValueError as exc:
                failed += 1
                print(f"{maze}: invalid: {one_line(exc)}")
            else:
                print(f"{maze}: ok ({loaded.name}): {course}")
        return 1 if failed else 0
    if action == "generate":
        return _mazes_generate(args, err)
    if action == "import":
        return _mazes_import(args, err)
    if action == "render":
        info = backend.load_maze(args.maze)
        out = args.out if args.out is not None else Path(f"maze-{safe_name(info.name)}")
        for path in plot_maze(info.geometry, out, title=info.name):
            print(path)
        return 0
    raise UsageError(f"unknown mazes action {action!r}")


def _mazes_import(args: argparse.Namespace, err: IO[str]) -> int:
    source: Path = args.source
    if source.suffix.lower() == ".png":
        if args.scale is None:
            raise UsageError("a PNG floorplan needs --scale M_PER_PX (and --origin X Y)")
        if args.start is not None:
            raise UsageError("--start is for Stage worlds (a PNG's start is placed for it)")
        png, text, warnings = _core.Maze.import_png(source, args.scale, args.origin)
        maze: _core.Maze | None = png
    else:
        if args.scale is not None or args.origin is not None:
            raise UsageError("--scale and --origin are for PNG floorplans only")
        maze, text, warnings = _core.Maze.import_world(
            source, allow_outside=args.allow_outside, start=args.start
        )
    for warning in warnings:
        print(f"warning: {warning}", file=err)
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text, encoding="utf-8")
    where = f"; wrote {args.out}" if args.out is not None else ""
    if maze is None:
        print(
            f"{source.stem}: imported without a start pose{where}; "
            "pass --start X Y HEADING to use it",
            file=err,
        )
        return 0
    print(f"{maze.name}: imported {maze.obstacles} obstacles, {maze.doors} doors{where}", file=err)
    return 0
