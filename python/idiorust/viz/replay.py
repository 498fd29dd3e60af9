"""Replays of logged runs, made from their logs alone: an animated GIF or MP4 and one
self-contained HTML page (docs/replay.md).

Nothing here runs a simulation, and nothing here re-implements the simulator. The log gives
the pose, the antigens, alpha, the executed antibody, the concentrations and (a full log)
the doors passed. What it does not hold is asked of the native module at the logged poses,
which answers with idio-sim's own code (``_core.query_*``, one batch each): the doors closed
(a basic log: the simulator's door rule on the logged poses), the laser's noise-free ranges
and its fan, the marker the camera sees and the robot's footprint. The maze is drawn from its
outlines (:mod:`idiorust.viz.maze`, the one reader of ``Maze.geometry()``).

* :func:`load_replay`: a replay's inputs from a log file (``.csv``, ``.npz``, ``.parquet``
  as ``idiorust run --log`` writes them) or a run of a log dataset, and a maze.
* :func:`write_animation`: a GIF (Pillow) or MP4 (imageio-ffmpeg, the ``video`` extra).
* :func:`write_page`: the HTML page (the log embedded as data, the page's script and style
  from package files, no network).
* :func:`write_replay`, :func:`cli_replay`, :func:`run_replay`: by the output's suffix.

Every input is bounded before anything is allocated for it: at most :data:`MAX_ROWS` rows
(and :data:`MAX_LOG_BYTES` of log file), speeds in :data:`SPEED_RANGE`, frame rates in
:data:`FPS_RANGE`, at most :data:`MAX_FRAMES` frames; a bad log file is a ``ConfigError``
naming it.
"""

from __future__ import annotations

import base64
import hashlib
import json
import math
import os
import string
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from idiorust import _core
from idiorust.errors import ConfigError, InternalError, StoreError
from idiorust.runs.logfile import MAX_LOG_BYTES, MAX_ROWS, ROW_COLUMNS, read_log_identity
from idiorust.runs.logstore import LogDataset
from idiorust.viz.maze import MazeOutlines, read_geometry

if TYPE_CHECKING:
    from PIL import Image as PILImage

__all__ = [
    "DEFAULT_FPS",
    "DEFAULT_SPEED",
    "FPS_RANGE",
    "MAX_FRAMES",
    "MAX_LOG_BYTES",
    "MAX_ROWS",
    "REPLAY_FORMATS",
    "SPEED_RANGE",
    "WIDTH_RANGE",
    "MazeCanvas",
    "Replay",
    "canvas_transform",
    "check_rates",
    "cli_replay",
    "frame_indices",
    "load_log",
    "load_native_maze",
    "load_replay",
    "page_data",
    "page_html",
    "render_frame",
    "run_replay",
    "write_animation",
    "write_page",
    "write_replay",
]

#: Simulated seconds per second of animation, and frames per second of animation.
DEFAULT_SPEED = 20.0
DEFAULT_FPS = 10.0
#: The speeds and frame rates a replay takes (both ends included).
SPEED_RANGE = (0.01, 100_000.0)
FPS_RANGE = (0.1, 100.0)
#: The most frames an animation may have (at the default 10 fps: 33 minutes).
MAX_FRAMES = 20_000
#: The widths, in pixels, a replay's maze may be drawn at.
WIDTH_RANGE = (64, 4096)
REPLAY_FORMATS = (".gif", ".mp4", ".html", ".mcap")
#: Every PAGE_RAY_STEP-th laser ray goes into the page (the fan's outline).
PAGE_RAY_STEP = 4

#: Integer columns and the values they hold (the panel draws from them).
_INTEGER_COLUMNS = {
    "presenting": 256,
    "dominant": 8,
    "alpha": 16,
    "executed": 16,
}


# -- the inputs --------------------------------------------------------------------------------


def load_log(
    source: str | os.PathLike[str], *, key: str | None = None
) -> tuple[dict[str, np.ndarray | None], dict[str, Any]]:
    """A logged run's columns and what is known of its identity.

    ``source`` is a log file written by ``idiorust run --log`` (``.npz``; ``.csv`` or
    ``.parquet`` with the ``(n, 16)`` columns as ``name_0`` ... ``name_15``, stacked back;
    ``.mcap``, whose metadata names the run's maze, system, paratope and seed) or
    a log dataset's directory (``idiorust.runs.logstore.LogDataset``), with ``key`` naming the
    run (optional when it holds one run). The identity is the dataset's ``LOG_IDENTITY``
    fields, an MCAP file's metadata, or ``{}`` for the other files. A file that is not a
    readable run log (empty, truncated, corrupt, too large, a column that is no column) is a
    ``ConfigError`` naming it."""
    path = Path(source)
    if path.is_dir() and path.suffix.lower() == ".mcap":
        raise ConfigError(f"replay: {path} is a directory, not an .mcap log file")
    if path.is_dir():
        return _dataset_run(path, key)
    if key is not None:
        raise ConfigError(f"replay: key= selects a run of a log dataset, but {path} is a file")
    columns, identity = read_log_identity(path)
    return _check_columns(columns, str(path)), identity


def _dataset_run(
    path: Path, key: str | None
) -> tuple[dict[str, np.ndarray | None], dict[str, Any]]:
    dataset = LogDataset(path)
    keys = dataset.keys()
    if key is None:
        if len(keys) != 1:
            raise ConfigError(
                f"replay: the log dataset {path} holds {len(keys)} runs: name one with key="
            )
        (key,) = keys
    elif key not in keys:
        raise StoreError(f"replay: the log dataset {path} has no run with key {key!r}")
    for identity, log in dataset.runs(keys={key}):
        return _check_columns(log, f"{path} (key {key!r})"), dict(identity)
    raise StoreError(f"replay: the log dataset {path} lost the run with key {key!r}")


def _check_columns(
    columns: Mapping[str, Any], where: str, doors: int | None = None
) -> dict[str, np.ndarray | None]:
    """The log's columns as arrays, checked: the row columns present, every column numeric
    with one row per iteration (at most :data:`MAX_ROWS`), the pose and time finite, time
    not decreasing, the panel's integers in range."""
    missing = [c for c in ROW_COLUMNS if columns.get(c) is None]
    if missing:
        raise ConfigError(f"replay: {where} is not a run log: no column {', '.join(missing)}")
    out: dict[str, np.ndarray | None] = {}
    n: int | None = None
    for name, values in columns.items():
        if values is None:
            out[str(name)] = None
            continue
        arr = np.asarray(values)
        shown = f"{str(name)!r:.60}"
        if arr.ndim == 0:
            raise ConfigError(
                f"replay: {where}: column {shown} is a single value, not one per iteration"
            )
        if arr.ndim > 2 or arr.dtype.kind not in "biuf":
            raise ConfigError(
                f"replay: {where}: column {shown} is not a numeric column (dtype {arr.dtype}, "
                f"{arr.ndim} dimensions)"
            )
        if n is None:
            n = len(np.asarray(columns["t"]))
        if len(arr) != n:
            raise ConfigError(f"replay: {where}: column {shown} has {len(arr)} rows, t has {n}")
        out[str(name)] = arr
    assert n is not None  # the row columns are present
    if n == 0:
        raise ConfigError(f"replay: {where} has no iterations")
    if n > MAX_ROWS:
        raise ConfigError(f"replay: {where} has {n} rows, more than the {MAX_ROWS} a replay takes")
    for name in ("t", "x", "y", "theta"):
        col = out[name]
        assert col is not None
        if col.ndim != 1 or not np.isfinite(col.astype(float)).all():
            raise ConfigError(f"replay: {where}: column {name} must be one finite number per row")
    t = np.asarray(out["t"], dtype=float)
    if n > 1 and (np.diff(t) < 0).any():
        row = int(np.flatnonzero(np.diff(t) < 0)[0]) + 1
        raise ConfigError(f"replay: {where}: t goes back in time at row {row}")
    for name, bound in _INTEGER_COLUMNS.items():
        _check_integers(out, name, bound, where)
    conc = out.get("concentrations")
    if conc is not None and conc.shape != (n, 16):
        raise ConfigError(
            f"replay: {where}: concentrations has shape {conc.shape}, expected ({n}, 16)"
        )
    if out.get("doors_passed") is not None:
        _check_integers(out, "doors_passed", None if doors is None else doors + 1, where)
    return out


def _check_integers(
    columns: Mapping[str, np.ndarray | None], name: str, bound: int | None, where: str
) -> None:
    arr = columns[name]
    assert arr is not None
    values = arr.astype(float)
    good = (arr.ndim == 1) and bool(
        (np.isfinite(values) & (values == np.round(values)) & (values >= 0)).all()
    )
    if not good:
        raise ConfigError(f"replay: {where}: column {name} must be one whole number >= 0 per row")
    if bound is not None and values.size and values.max() >= bound:
        raise ConfigError(
            f"replay: {where}: column {name} holds {int(values.max())}, beyond its {bound - 1}"
        )


def load_native_maze(maze: object, start: Sequence[float] | None = None) -> _core.Maze:
    """A builtin name, a maze file or a ``Maze`` as the native ``Maze`` (a geometry dict is
    no maze: the sensors are the simulator's, in the maze's own world); ``start`` (x, y,
    heading) replaces a named maze's start pose, as ``Maze.load`` validates it."""
    if isinstance(maze, _core.Maze):
        if start is not None:
            raise ConfigError("replay: a start pose goes with a maze name or file, not a Maze")
        return maze
    if isinstance(maze, Mapping):
        raise ConfigError(
            "replay: the maze is a builtin name, a maze file or a Maze (the sensors are the "
            "simulator's, at the maze's own world), not a geometry dict"
        )
    if not isinstance(maze, str | os.PathLike):
        raise ConfigError(
            f"replay: the maze is a builtin name, a maze file or a Maze, not {maze!r:.80}"
        )
    return _core.Maze.load(os.fspath(maze), start=None if start is None else tuple(start))


@dataclass
class Replay:
    """What a replay draws, for every iteration of one logged run: the log's columns, the
    maze (native, its geometry and its outlines), the doors closed, the laser ranges, the
    markers seen and the footprints."""

    columns: dict[str, np.ndarray | None]
    maze: _core.Maze = field(repr=False)
    geometry: dict[str, Any] = field(repr=False)
    outlines: MazeOutlines = field(repr=False)
    title: str
    #: Doors closed when the iteration read its sensors (``doors_passed`` when logged).
    doors_closed: np.ndarray
    #: "log" (the full log's doors_passed) or "poses" (the door rule on the logged poses).
    doors_source: str
    #: (n, 361) float32: the laser's noise-free ranges.
    laser: np.ndarray = field(repr=False)
    #: (n, doors) bool: the camera sees door k's marker at the iteration.
    seen: np.ndarray = field(repr=False)
    #: (n, 4, 2): the footprint's corners.
    footprints: np.ndarray = field(repr=False)
    #: What the source says of its run (a dataset's identity, an MCAP file's metadata).
    identity: dict[str, Any] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.t)

    @property
    def t(self) -> np.ndarray:
        return np.asarray(self.columns["t"], dtype=float)

    def pose(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c = self.columns
        return (
            np.asarray(c["x"], dtype=float),
            np.asarray(c["y"], dtype=float),
            np.asarray(c["theta"], dtype=float),
        )

    def fan(self, rows: np.ndarray, every: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """The laser fan at ``rows``: the laser's origins (k, 2) and the end points of every
        ``every``-th ray (k, rays, 2), from the simulator's laser geometry."""
        x, y, theta = (v[rows] for v in self.pose())
        origins, ends = _core.query_laser_fan(x, y, theta, self.laser[rows], every)
        return origins, ends


def start_text(start: Sequence[float]) -> str:
    """A start pose as a log's identity keeps it: ``"x y heading"``, each exactly (repr)."""
    return " ".join(repr(float(v)) for v in start)


def start_of(text: object, where: str) -> tuple[float, float, float]:
    """The start pose a log's identity names (:func:`start_text`'s form)."""
    parts = str(text).split()
    try:
        x, y, heading = (float(v) for v in parts)
    except ValueError:
        raise ConfigError(
            f"replay: {where} names a start pose that is not three numbers x y heading"
        ) from None
    return x, y, heading


def load_replay(
    source: str | os.PathLike[str] | Mapping[str, np.ndarray | None],
    *,
    maze: str | os.PathLike[str] | _core.Maze | None = None,
    key: str | None = None,
    title: str | None = None,
    start: Sequence[float] | None = None,
) -> Replay:
    """A :class:`Replay` of a logged run: ``source`` a log file, a log dataset's directory
    (with ``key``) or a log mapping (``RunResult.log``, ``Backend.run_logged``'s columns).
    ``maze`` is a builtin name, a maze file or a ``Maze``; a dataset's run defaults to its
    identity's ``maze``. No simulation runs: the sensors are the native queries at the
    logged poses."""
    identity: dict[str, Any] = {}
    if isinstance(source, Mapping):
        columns = _check_columns(source, "the log")
        where = "the log"
    else:
        columns, identity = load_log(source, key=key)
        where = str(source)
    if maze is None:
        maze = identity.get("maze")
        if maze is None:
            raise ConfigError(f"replay: {where} does not name its maze: pass the maze")
        if start is None and identity.get("start") is not None:
            start = start_of(identity["start"], where)
    native = load_native_maze(maze, start)
    if isinstance(maze, str | os.PathLike):
        # An export (``--out run.mcap``) names the maze it was drawn in, and its start.
        identity = {**identity, "maze": os.fspath(maze)}
        if start is not None:
            identity["start"] = start_text(start)
    geometry = dict(native.geometry())
    outlines = read_geometry(geometry)
    doors = len(outlines.doors)
    if title is None:
        parts = [str(identity[k]) for k in ("system", "paratope") if identity.get(k)]
        if "seed" in identity:
            parts.append(f"seed {identity['seed']}")
        title = " ".join([native.name, *parts]) if parts else f"{native.name}: {Path(where).name}"
    x, y, theta = (np.asarray(columns[c], dtype=float) for c in ("x", "y", "theta"))
    passed = columns.get("doors_passed")
    if passed is not None:
        closed = np.asarray(passed, dtype=np.int64)
        if closed.max() > doors:
            raise ConfigError(
                f"replay: {where} passes {int(closed.max())} doors but the maze {native.name} "
                f"has {doors}: is it the run's maze?"
            )
        source_kind = "log"
    else:
        closed = _core.query_doors_closed(native, x, y, theta)
        source_kind = "poses"
    return Replay(
        columns=columns,
        maze=native,
        geometry=geometry,
        outlines=outlines,
        title=title,
        doors_closed=closed,
        doors_source=source_kind,
        laser=_core.query_laser(native, x, y, theta, closed),
        seen=_core.query_camera(native, x, y, theta, closed),
        footprints=_core.query_footprints(x, y, theta),
        identity=identity,
    )


# -- frames ------------------------------------------------------------------------------------


def check_rates(speed: float, fps: float) -> None:
    """``speed`` (simulated seconds per second) in :data:`SPEED_RANGE` and ``fps`` in
    :data:`FPS_RANGE`, or a ``ConfigError`` naming the one that is not."""
    lo, hi = SPEED_RANGE
    if not (isinstance(speed, int | float) and math.isfinite(speed) and lo <= speed <= hi):
        raise ConfigError(
            f"replay: speed must be a number in [{lo:g}, {hi:g}] simulated seconds per "
            f"second, got {speed!r}"
        )
    lo, hi = FPS_RANGE
    if not (isinstance(fps, int | float) and math.isfinite(fps) and lo <= fps <= hi):
        raise ConfigError(f"replay: fps must be a number in [{lo:g}, {hi:g}], got {fps!r}")


def _check_width(width: int) -> None:
    lo, hi = WIDTH_RANGE
    if isinstance(width, bool) or not isinstance(width, int) or not lo <= width <= hi:
        raise ConfigError(f"replay: width must be an integer in [{lo}, {hi}] pixels, got {width!r}")


def frame_indices(t: np.ndarray, speed: float, fps: float) -> np.ndarray:
    """The log row shown by each frame: frames ``speed / fps`` simulated seconds apart from
    the first row's time, each showing the last row at or before its time, the last frame
    the last row. More than :data:`MAX_FRAMES` frames is a ``ConfigError`` (checked before
    any is counted out)."""
    check_rates(speed, fps)
    t = np.asarray(t, dtype=float)
    step = speed / fps
    span = float(t[-1] - t[0])
    steps = span / step
    if not (math.isfinite(steps) and steps < MAX_FRAMES - 1):
        least = span * fps / (MAX_FRAMES - 2) if math.isfinite(span) else math.inf
        raise ConfigError(
            f"replay: {span:g} simulated seconds at speed {speed:g} and {fps:g} fps make "
            f"{steps + 1:.4g} frames, more than the {MAX_FRAMES} an animation may have (a "
            f"speed of at least {least:.3g} fits)"
        )
    times = t[0] + step * np.arange(math.floor(steps) + 1)
    rows = np.searchsorted(t, times + 1e-9, side="right") - 1
    if rows[-1] != len(t) - 1:
        rows = np.append(rows, len(t) - 1)
    return np.asarray(rows, dtype=np.int64)


def canvas_transform(
    geometry: Mapping[str, Any] | MazeOutlines, width: int
) -> tuple[float, float, float, int]:
    """(scale px/m, xmin, ymax, height px) of a maze drawn ``width`` pixels wide, y up: a
    point (x, y) is at pixel ((x - xmin) * scale, (ymax - y) * scale)."""
    outlines = geometry if isinstance(geometry, MazeOutlines) else read_geometry(geometry)
    xmin, ymin, xmax, ymax = outlines.bounds
    pad = 0.02 * max(xmax - xmin, ymax - ymin)
    xmin, ymin, xmax, ymax = xmin - pad, ymin - pad, xmax + pad, ymax + pad
    scale = width / (xmax - xmin)
    height = round((ymax - ymin) * scale)
    return scale, xmin, ymax, height + height % 2


# Palette indices of the frames (drawn straight in "P" mode: no quantisation per frame).
_COLOURS = {
    "floor": (255, 255, 255),
    "wall": (20, 20, 20),
    "obstacle": (90, 90, 90),
    "opening": (255, 140, 0),
    "closed": (200, 30, 30),
    "marker": (0, 200, 220),
    "seen": (0, 110, 255),
    "fan": (255, 236, 170),
    "trail": (120, 160, 220),
    "robot": (200, 0, 120),
    "text": (0, 0, 0),
    "grid": (215, 215, 215),
    "alpha": (40, 160, 40),
    "executed": (200, 0, 120),
    "antigen": (255, 190, 40),
    "bar": (110, 110, 200),
    "panel": (245, 245, 245),
}
_INDEX = {name: i for i, name in enumerate(_COLOURS)}
PANEL_WIDTH = 340


def _palette() -> list[int]:
    flat = [v for rgb in _COLOURS.values() for v in rgb]
    return flat + [0] * (768 - len(flat))


class MazeCanvas:
    """A maze drawn once with Pillow (floor, walls, obstacles, from its outlines) on a palette
    image of `width` pixels for the maze (plus ``panel_width`` to its right, filled with the
    panel's colour; at least ``min_height`` high, made even with ``even``, as a video wants),
    and the parts that move drawn on copies of it: the laser fan, the doors and markers, the
    robot. The replay's frames and the gym environment's ``rgb_array`` frames are drawn with
    it, from the native queries' fans and footprints."""

    def __init__(
        self,
        geometry: Mapping[str, Any] | MazeOutlines,
        width: int,
        *,
        panel_width: int = 0,
        min_height: int = 0,
        even: bool = False,
    ) -> None:
        from PIL import Image, ImageDraw

        maze = geometry if isinstance(geometry, MazeOutlines) else read_geometry(geometry)
        self.outlines = maze
        self.scale, self.xmin, self.ymax, self.map_height = canvas_transform(maze, width)
        self.width = width
        self.height = max(self.map_height, min_height)
        if even:
            self.height += self.height % 2
        base = Image.new("P", (width + panel_width, self.height), _INDEX["floor"])
        base.putpalette(_palette())
        draw = ImageDraw.Draw(base)
        if panel_width:
            draw.rectangle([width, 0, width + panel_width, self.height], fill=_INDEX["panel"])
        for outline in maze.walls:
            draw.polygon(self._pts(outline), fill=_INDEX["wall"])
        for poly in maze.polygons:
            draw.polygon(self._pts(poly), fill=_INDEX["obstacle"])
        for disc in maze.discs:
            cx, cy = self._pt(*disc.centre)
            rad = disc.radius * self.scale
            draw.ellipse([cx - rad, cy - rad, cx + rad, cy + rad], fill=_INDEX["obstacle"])
        self.base = base

    def _pt(self, x: float, y: float) -> tuple[float, float]:
        return ((float(x) - self.xmin) * self.scale, (self.ymax - float(y)) * self.scale)

    def _pts(self, poly: np.ndarray) -> list[tuple[float, float]]:
        return [self._pt(px, py) for px, py in poly]

    def draw_fan(self, draw: Any, origin: np.ndarray, ends: np.ndarray) -> None:
        """The laser fan: the polygon from the laser's ``origin`` (2,) through the rays'
        end points ``ends`` (rays, 2), as ``_core.query_laser_fan`` gives them."""
        xs = ((ends[:, 0] - self.xmin) * self.scale).tolist()
        ys = ((self.ymax - ends[:, 1]) * self.scale).tolist()
        draw.polygon([self._pt(*origin), *zip(xs, ys, strict=True)], fill=_INDEX["fan"])

    def draw_doors(self, draw: Any, closed: int, seen: np.ndarray | None = None) -> None:
        """The first ``closed`` doors' closing walls; the others' openings and marker squares,
        those ``seen`` marks outlined."""
        for k, door in enumerate(self.outlines.doors):
            if k < closed:
                draw.polygon(self._pts(door.closing), fill=_INDEX["closed"])
                continue
            draw.line(self._pts(door.opening), fill=_INDEX["opening"], width=1)
            lit = seen is not None and bool(seen[k])
            draw.polygon(
                self._pts(door.marker),
                fill=_INDEX["seen" if lit else "marker"],
                outline=_INDEX["text"] if lit else None,
                width=2 if lit else 1,
            )

    def draw_robot(self, draw: Any, corners: np.ndarray, x: float, y: float, th: float) -> None:
        """The footprint (its corners, ``_core.query_footprints``) and the heading tick (it
        starts ahead of the centre of rotation, which stays robot-coloured)."""
        draw.polygon(self._pts(corners), fill=_INDEX["robot"])
        tick = [self._pt(x + d * math.cos(th), y + d * math.sin(th)) for d in (0.1, 0.3)]
        draw.line(tick, fill=_INDEX["text"], width=2)


class _Painter:
    """Draws the frames of one replay: the maze once (a :class:`MazeCanvas` with the panel),
    the rest per frame; the laser fans of ``rows`` asked of the native module in one batch."""

    def __init__(self, replay: Replay, width: int, rows: np.ndarray) -> None:
        from PIL import ImageFont

        self.r = replay
        self.canvas = MazeCanvas(
            replay.outlines, width, panel_width=PANEL_WIDTH, min_height=420, even=True
        )
        self.w = width
        self.height = self.canvas.height
        self.font = ImageFont.load_default(size=13)
        self.small = ImageFont.load_default(size=10)
        x, y, theta = replay.pose()
        c = self.canvas
        self.points = list(
            zip(((x - c.xmin) * c.scale).tolist(), ((c.ymax - y) * c.scale).tolist(), strict=True)
        )
        self.x, self.y, self.theta = x, y, theta
        self.rows = np.unique(np.asarray(rows, dtype=np.int64))
        self.origins, self.ends = replay.fan(self.rows)
        conc = replay.columns.get("concentrations")
        self.conc = None if conc is None else np.asarray(conc, dtype=float)
        finite = self.conc[np.isfinite(self.conc)] if self.conc is not None else np.empty(0)
        self.conc_max = max(1.0, float(finite.max())) if finite.size else 1.0

    def frame(self, i: int) -> PILImage.Image:
        from PIL import ImageDraw

        r, c = self.r, self.canvas
        im = c.base.copy()
        draw = ImageDraw.Draw(im)
        # The laser fan, under everything else that moves.
        x, y, th = float(self.x[i]), float(self.y[i]), float(self.theta[i])
        k = int(np.searchsorted(self.rows, i))
        if k < len(self.rows) and self.rows[k] == i:
            c.draw_fan(draw, self.origins[k], self.ends[k])
        else:
            origins, ends = r.fan(np.array([i]))
            c.draw_fan(draw, origins[0], ends[0])
        if i > 0:
            draw.line(self.points[: i + 1], fill=_INDEX["trail"], width=2)
        c.draw_doors(draw, int(r.doors_closed[i]), r.seen[i])
        c.draw_robot(draw, r.footprints[i], x, y, th)
        self._panel(draw, i)
        return im

    def _panel(self, draw: Any, i: int) -> None:
        c: dict[str, Any] = self.r.columns
        left, top = self.w + 12, 8
        alpha, executed = int(c["alpha"][i]), int(c["executed"][i])
        presenting, dominant = int(c["presenting"][i]), int(c["dominant"][i])
        ink = _INDEX["text"]
        draw.text((left, top), self.r.title, fill=ink, font=self.font)
        draw.text(
            (left, top + 18), f"t = {float(c['t'][i]):7.1f} s   row {i}", fill=ink, font=self.font
        )
        verdict = "alpha" if executed == alpha else "not alpha"
        draw.text(
            (left, top + 36),
            f"antibody {executed} ({verdict}), alpha {alpha}",
            fill=_INDEX["executed"] if executed != alpha else ink,
            font=self.font,
        )
        draw.text(
            (left, top + 54),
            f"doors closed {int(self.r.doors_closed[i])}",
            fill=ink,
            font=self.font,
        )
        # Antibodies 0-15: alpha and the executed one.
        y0, cell = top + 80, 16
        draw.text((left, y0 - 2), "antibody", fill=ink, font=self.small)
        for j in range(16):
            x0 = left + 52 + j * cell
            colour = "executed" if j == executed else ("alpha" if j == alpha else "floor")
            draw.rectangle(
                [x0, y0, x0 + cell - 2, y0 + cell - 2], fill=_INDEX[colour], outline=_INDEX["grid"]
            )
            if j == alpha == executed:
                draw.rectangle(
                    [x0 - 1, y0 - 1, x0 + cell - 1, y0 + cell - 1], outline=_INDEX["alpha"], width=2
                )
        # Antigens 0-7: presenting ones lit, the dominant one outlined.
        y1 = y0 + 26
        draw.text((left, y1 - 2), "antigens", fill=ink, font=self.small)
        for k in range(8):
            x0 = left + 52 + k * 2 * cell
            lit = presenting >> k & 1
            draw.rectangle(
                [x0, y1, x0 + 2 * cell - 4, y1 + cell - 2],
                fill=_INDEX["antigen" if lit else "floor"],
                outline=_INDEX["text" if k == dominant else "grid"],
                width=2 if k == dominant else 1,
            )
            draw.text((x0 + 9, y1 + 1), str(k), fill=ink, font=self.small)
        # Concentrations as bars.
        y2, bar_h = y1 + 40, 150
        if self.conc is None:
            draw.text((left, y2), "no concentrations (no network)", fill=ink, font=self.small)
            return
        draw.text((left, y2), "concentrations", fill=ink, font=self.small)
        base = y2 + 16 + bar_h
        for j in range(16):
            value = float(self.conc[i, j])
            height = 0.0 if not math.isfinite(value) else max(0.0, value) / self.conc_max * bar_h
            x0 = left + j * cell
            colour = "executed" if j == executed else ("alpha" if j == alpha else "bar")
            draw.rectangle([x0, base - height, x0 + cell - 3, base], fill=_INDEX[colour])
            draw.text((x0 + 2, base + 2), f"{j:x}", fill=ink, font=self.small)
        draw.line([left, base, left + 16 * cell, base], fill=_INDEX["grid"])


def render_frame(replay: Replay, index: int, *, width: int = 640) -> PILImage.Image:
    """One frame (a Pillow "P" image) showing log row ``index``."""
    _check_width(width)
    if not 0 <= index < replay.n:
        raise ConfigError(f"replay: row {index} is outside the log's 0-{replay.n - 1}")
    return _Painter(replay, width, np.array([index])).frame(index)


def write_animation(
    replay: Replay,
    out: str | os.PathLike[str],
    *,
    speed: float = DEFAULT_SPEED,
    fps: float = DEFAULT_FPS,
    width: int = 640,
) -> Path:
    """An animated GIF (``.gif``) or MP4 (``.mp4``, needs imageio-ffmpeg: ``pip install
    idiorust[video]``) of the replay, a frame every ``speed / fps`` simulated seconds."""
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ConfigError(f"replay: an animation is .gif or .mp4, not {path.suffix!r} ({path})")
    _check_width(width)
    rows = frame_indices(replay.t, speed, fps)
    width += width % 2
    painter = _Painter(replay, width, rows)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{path.suffix}")
    if suffix == ".gif":
        frames = (painter.frame(int(i)) for i in rows)
        first = next(frames)
        first.save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=frames,
            duration=round(1000 / fps),
            loop=0,
            optimize=False,
        )
    else:
        try:
            import imageio_ffmpeg  # type: ignore[import-not-found, import-untyped, unused-ignore]
        except ImportError as exc:
            raise ConfigError(
                "replay: MP4 needs imageio-ffmpeg (pip install idiorust[video]); .gif needs "
                "nothing more"
            ) from exc
        size = (painter.w + PANEL_WIDTH, painter.height)
        writer = imageio_ffmpeg.write_frames(
            str(tmp), size, fps=fps, macro_block_size=1, quality=7, ffmpeg_log_level="error"
        )
        writer.send(None)
        try:
            for i in rows:
                writer.send(painter.frame(int(i)).convert("RGB").tobytes())
        finally:
            writer.close()
    os.replace(tmp, path)
    return path


# -- the page ----------------------------------------------------------------------------------


def _b64(values: np.ndarray, dtype: str) -> str:
    return base64.b64encode(np.ascontiguousarray(values, dtype=dtype).tobytes()).decode("ascii")


def _packed(values: np.ndarray, dtype: str) -> dict[str, Any]:
    return {"dtype": dtype, "shape": list(values.shape), "data": _b64(values, "<" + dtype)}


def page_data(replay: Replay, width: int = 640) -> dict[str, Any]:
    """The page's embedded data: the maze's outlines as point lists, the transform, every
    column and what the native queries gave (the doors closed, the markers seen, the
    footprints, the laser fan every :data:`PAGE_RAY_STEP`-th ray: its origin and each ray's
    end relative to it in mm) as little-endian base64 (``{"dtype", "shape", "data"}``)."""
    _check_width(width)
    scale, xmin, ymax, height = canvas_transform(replay.outlines, width)
    columns: dict[str, Any] = {}
    for name, values in replay.columns.items():
        if values is None:
            continue
        arr = np.asarray(values)
        if arr.ndim == 2 and name != "concentrations":
            continue  # the page shows the 1-D columns and the concentrations only
        if arr.dtype.kind == "b":
            arr = arr.astype(np.uint8)
        dtype = {"f": "f8", "u": "u4", "i": "i4"}.get(arr.dtype.kind, "f8")
        columns[name] = _packed(arr, dtype)
    origins, ends = replay.fan(np.arange(replay.n), PAGE_RAY_STEP)
    rays_mm = np.clip(np.round((ends - origins[:, None, :]) * 1000), -32767, 32767)
    return {
        "title": replay.title,
        "doors_source": replay.doors_source,
        "transform": {"scale": scale, "xmin": xmin, "ymax": ymax, "width": width, "height": height},
        "maze": replay.outlines.page(),
        "columns": columns,
        "derived": {
            "doors_closed": _packed(replay.doors_closed, "u4"),
            "seen": _packed(replay.seen.astype(np.uint8), "u1"),
            "footprint": _packed(replay.footprints, "f4"),
            "fan_origin": _packed(origins, "f4"),
            "fan_mm": _packed(rays_mm, "i2"),
        },
    }


#: What the page's data may not hold raw inside its <script> element: markup characters and
#: the line separators some JavaScript parsers end a line at.
_JSON_ESCAPES = {
    "<": "\\u003c",
    ">": "\\u003e",
    "&": "\\u0026",
    "\u2028": "\\u2028",
    "\u2029": "\\u2029",
}


def _script_json(data: Mapping[str, Any]) -> str:
    """``data`` as JSON that is inert inside an HTML <script> element: no ``<``, ``>`` or
    ``&`` (so no ``</script>`` and no ``<!--``) and no U+2028 / U+2029, each escaped as
    ``\\uXXXX`` (the same string to JSON.parse)."""
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    for raw, escaped in _JSON_ESCAPES.items():
        text = text.replace(raw, escaped)
    return text


def _csp_hash(text: str) -> str:
    digest = hashlib.sha256(text.encode("utf-8")).digest()
    return "'sha256-" + base64.b64encode(digest).decode("ascii") + "'"


def _page_file(name: str) -> str:
    text = resources.files("idiorust.viz").joinpath("page", name).read_text(encoding="utf-8")
    if name != "replay.html" and ("</" in text or "<!--" in text):
        raise InternalError(f"replay: the page's {name} holds markup ('</' or '<!--')")
    return text


def page_html(data: Mapping[str, Any]) -> str:
    """The page: the template (``page/replay.html``) with its script (``replay.js``), its
    style (``replay.css``), the Content-Security-Policy that lets only those run, and the
    data as inert JSON, filled in one pass (a filled-in value is never read again)."""
    script, style = _page_file("replay.js"), _page_file("replay.css")
    csp = "; ".join(
        [
            "default-src 'none'",
            f"script-src {_csp_hash(script)}",
            f"style-src {_csp_hash(style)}",
            "img-src 'none'",
            "base-uri 'none'",
            "form-action 'none'",
        ]
    )
    template = string.Template(_page_file("replay.html"))
    return template.substitute(csp=csp, style=style, script=script, data=_script_json(data))


def write_page(replay: Replay, out: str | os.PathLike[str], *, width: int = 640) -> Path:
    """The interactive page: one HTML file, the replay's data embedded, no network."""
    path = Path(out)
    if path.suffix.lower() != ".html":
        raise ConfigError(f"replay: the page is an .html file, not {path.suffix!r} ({path})")
    html = page_html(page_data(replay, width))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(html, encoding="utf-8")
    os.replace(tmp, path)
    return path


# -- by suffix, and the command line's entry points --------------------------------------------


def write_replay(
    replay: Replay,
    out: str | os.PathLike[str],
    *,
    speed: float = DEFAULT_SPEED,
    fps: float = DEFAULT_FPS,
) -> Path:
    """``out``'s suffix decides: ``.gif`` / ``.mp4`` (:func:`write_animation`), ``.html``
    (:func:`write_page`) or ``.mcap`` (the run as ROS 2 messages, docs/mcap.md; a full log
    with the command)."""
    suffix = Path(out).suffix.lower()
    if suffix == ".html":
        return write_page(replay, out)
    if suffix == ".mcap":
        from idiorust.runs.mcaplog import write_mcap

        columns = {k: v for k, v in replay.columns.items() if v is not None}
        write_mcap(columns, Path(out), replay.maze, replay.identity)
        return Path(out)
    if suffix in (".gif", ".mp4"):
        return write_animation(replay, out, speed=speed, fps=fps)
    raise ConfigError(
        f"replay: unsupported output {Path(out).name!r} (use {', '.join(REPLAY_FORMATS)})"
    )


def cli_replay(
    log: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    maze: str | None = None,
    key: str | None = None,
    speed: float = DEFAULT_SPEED,
    fps: float = DEFAULT_FPS,
    start: Sequence[float] | None = None,
) -> Path:
    """``idiorust replay LOG --out FILE [--maze NAME] [--key KEY] [--start X Y H] [--speed S]
    [--fps F]``: a replay of a log file or a log dataset's run, from the log alone."""
    check_rates(speed, fps)
    replay = load_replay(log, maze=maze, key=key, start=start)
    return write_replay(replay, out, speed=speed, fps=fps)


def run_replay(
    log: Mapping[str, np.ndarray | None],
    maze: str | os.PathLike[str] | _core.Maze,
    out: str | os.PathLike[str],
    *,
    title: str | None = None,
    speed: float = DEFAULT_SPEED,
    fps: float = DEFAULT_FPS,
) -> Path:
    """``idiorust run ... --replay FILE``: the replay of the log the run just made."""
    check_rates(speed, fps)
    return write_replay(load_replay(log, maze=maze, title=title), out, speed=speed, fps=fps)
