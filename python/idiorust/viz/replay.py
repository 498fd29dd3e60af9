"""Replays of logged runs, made from their logs alone: an animated GIF or MP4 and one
self-contained HTML page (docs/replay.md).

Nothing here runs the simulator. The log gives the pose, the antigens, alpha, the executed
antibody, the concentrations and (a full log) the doors passed; the maze gives the
geometry. What the log does not hold is computed geometrically from the two: the laser fan
(361 rays from the laser's mount, cast in numpy against the walls, obstacles and the closed
doors' walls), the marker the camera sees (a column ray of the 60 deg camera meeting an open
door's marker square before any solid) and, for a basic log, the doors closed (the door rule
applied to the logged poses). These are the sensors' geometry without their noise.

* :func:`load_replay`: a replay's inputs from a log file (``.csv``, ``.npz``, ``.parquet``
  as ``idiorust run --log`` writes them) or a run of a log dataset, and a maze.
* :func:`write_animation`: a GIF (Pillow) or MP4 (imageio-ffmpeg, the ``video`` extra).
* :func:`write_page`: the HTML page (the log embedded, vanilla JavaScript, no network).
* :func:`write_replay`, :func:`cli_replay`, :func:`run_replay`: by the output's suffix.
"""

from __future__ import annotations

import base64
import json
import math
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from idiorust import _core
from idiorust.errors import ConfigError, StoreError
from idiorust.runs.logstore import LogDataset
from idiorust.viz.plots import wall_outlines

if TYPE_CHECKING:
    from PIL import Image as PILImage

__all__ = [
    "CAMERA_COLUMNS",
    "CAMERA_FOV",
    "DEFAULT_FPS",
    "DEFAULT_SPEED",
    "LASER_SAMPLES",
    "REPLAY_FORMATS",
    "Replay",
    "camera_sees",
    "canvas_transform",
    "cli_replay",
    "doors_closed_from_poses",
    "footprint_corners",
    "frame_indices",
    "laser_ranges",
    "load_log",
    "load_replay",
    "page_data",
    "render_frame",
    "run_replay",
    "write_animation",
    "write_page",
    "write_replay",
]

# The robot's geometry, as docs/sim.md states it (the simulator's constants).
FOOTPRINT_LENGTH = 0.44
FOOTPRINT_WIDTH = 0.33
#: The footprint's centre lies this far ahead of the centre of rotation (behind: negative).
FOOTPRINT_OFFSET = -0.04
LASER_MOUNT = 0.13
LASER_SAMPLES = 361
LASER_RANGE = 8.0
CAMERA_FOV = math.radians(60.0)
CAMERA_RANGE = 8.0
CAMERA_COLUMNS = 80
#: An entered door closes once every footprint corner is this far beyond its closing wall.
DOOR_CLEARANCE = 0.01

#: Simulated seconds per second of animation, and frames per second of animation.
DEFAULT_SPEED = 20.0
DEFAULT_FPS = 10.0
REPLAY_FORMATS = (".gif", ".mp4", ".html")
#: Every PAGE_RAY_STEP-th laser ray goes into the page (2 deg apart: the fan's outline).
PAGE_RAY_STEP = 4

_ROW_COLUMNS = ("t", "x", "y", "theta", "presenting", "dominant", "alpha", "executed")


# -- the inputs --------------------------------------------------------------------------------


def load_log(
    source: str | os.PathLike[str], *, key: str | None = None
) -> tuple[dict[str, np.ndarray | None], dict[str, Any]]:
    """A logged run's columns and what is known of its identity.

    ``source`` is a log file written by ``idiorust run --log`` (``.npz``; ``.csv`` or
    ``.parquet`` with the ``(n, 16)`` columns as ``name_0`` ... ``name_15``, stacked back) or
    a log dataset's directory (``idiorust.runs.logstore.LogDataset``), with ``key`` naming the
    run (optional when it holds one run). The identity is the dataset's ``LOG_IDENTITY``
    fields, or ``{}`` for a file."""
    path = Path(source)
    if path.is_dir():
        return _dataset_run(path, key)
    if key is not None:
        raise ConfigError(f"replay: key= selects a run of a log dataset, but {path} is a file")
    if not path.is_file():
        raise ConfigError(f"replay: no log file or log dataset at {path}")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        try:
            with np.load(path, allow_pickle=False) as data:
                columns: dict[str, np.ndarray | None] = {k: data[k] for k in data.files}
        except (OSError, ValueError) as exc:
            raise ConfigError(f"replay: {path} is not a readable .npz log ({exc})") from exc
    elif suffix in (".csv", ".parquet"):
        columns = _read_table(path, suffix)
    else:
        raise ConfigError(
            f"replay: unsupported log format {path.suffix!r} of {path} (.csv, .npz, .parquet, "
            "or a log dataset's directory)"
        )
    _check_columns(columns, str(path))
    return columns, {}


def _read_table(path: Path, suffix: str) -> dict[str, np.ndarray | None]:
    import pandas as pd

    try:
        frame = pd.read_csv(path) if suffix == ".csv" else pd.read_parquet(path, engine="pyarrow")
    except (OSError, ValueError) as exc:
        raise ConfigError(f"replay: {path} is not a readable {suffix} log ({exc})") from exc
    columns: dict[str, np.ndarray | None] = {}
    wide: dict[str, dict[int, np.ndarray]] = {}
    for name in frame.columns:
        base, _, index = str(name).rpartition("_")
        values = frame[name].to_numpy()
        if base and index.isdigit() and str(name) not in _ROW_COLUMNS:
            wide.setdefault(base, {})[int(index)] = values
        else:
            columns[str(name)] = values
    for base, parts in wide.items():
        if sorted(parts) != list(range(len(parts))):
            raise ConfigError(
                f"replay: {path}: the columns {base}_j are not numbered 0 to {len(parts) - 1}"
            )
        columns[base] = np.stack([parts[j] for j in range(len(parts))], axis=1)
    return columns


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
        _check_columns(log, f"{path} (key {key})")
        return dict(log), dict(identity)
    raise StoreError(f"replay: the log dataset {path} lost the run with key {key!r}")


def _check_columns(columns: Mapping[str, np.ndarray | None], where: str) -> None:
    missing = [c for c in _ROW_COLUMNS if columns.get(c) is None]
    if missing:
        raise ConfigError(f"replay: {where} is not a run log: no column {', '.join(missing)}")
    n = len(np.asarray(columns["t"]))
    if n == 0:
        raise ConfigError(f"replay: {where} has no iterations")
    for name, values in columns.items():
        if values is not None and len(values) != n:
            raise ConfigError(f"replay: {where}: column {name} has {len(values)} rows, t has {n}")


def _maze_geometry(maze: str | os.PathLike[str] | Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
    if isinstance(maze, Mapping):
        return str(maze.get("name", "geometry")), dict(maze)
    loaded = _core.Maze.load(str(maze))
    return loaded.name, dict(loaded.geometry())


@dataclass
class Replay:
    """What a replay draws, for every iteration of one logged run: the log's columns, the
    maze's geometry, the doors closed, the laser ranges and the markers seen."""

    columns: dict[str, np.ndarray | None]
    geometry: dict[str, Any]
    title: str
    #: Doors closed when the iteration read its sensors (``doors_passed`` when logged).
    doors_closed: np.ndarray
    #: "log" (the full log's doors_passed) or "poses" (the door rule on the logged poses).
    doors_source: str
    laser: np.ndarray = field(repr=False)
    #: (n, doors) bool: the camera sees door k's marker at the iteration.
    seen: np.ndarray = field(repr=False)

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


def load_replay(
    source: str | os.PathLike[str] | Mapping[str, np.ndarray | None],
    *,
    maze: str | os.PathLike[str] | Mapping[str, Any] | None = None,
    key: str | None = None,
    title: str | None = None,
) -> Replay:
    """A :class:`Replay` of a logged run: ``source`` a log file, a log dataset's directory
    (with ``key``) or a log mapping (``RunResult.log``, ``Backend.run_logged``'s columns).
    ``maze`` is a builtin name, a maze file or a geometry dict; a dataset's run defaults to
    its identity's ``maze``. No simulation runs."""
    identity: dict[str, Any] = {}
    if isinstance(source, Mapping):
        columns = dict(source)
        _check_columns(columns, "the log")
        where = "the log"
    else:
        columns, identity = load_log(source, key=key)
        where = str(source)
    if maze is None:
        maze = identity.get("maze")
        if maze is None:
            raise ConfigError(f"replay: {where} does not name its maze: pass the maze")
    maze_name, geometry = _maze_geometry(maze)
    if title is None:
        parts = [str(identity[k]) for k in ("system", "paratope") if identity.get(k)]
        if "seed" in identity:
            parts.append(f"seed {identity['seed']}")
        title = " ".join([maze_name, *parts]) if parts else f"{maze_name}: {Path(where).name}"
    x, y, theta = (np.asarray(columns[c], dtype=float) for c in ("x", "y", "theta"))
    doors = list(geometry.get("doors", []))
    passed = columns.get("doors_passed")
    if passed is not None:
        closed = np.asarray(passed, dtype=np.int64)
        source_kind = "log"
    else:
        closed = doors_closed_from_poses(geometry, x, y, theta)
        source_kind = "poses"
    if closed.size and (closed.min() < 0 or closed.max() > len(doors)):
        raise ConfigError(
            f"replay: {where} passes {int(closed.max())} doors but the maze {maze_name} has "
            f"{len(doors)}: is it the run's maze?"
        )
    solids = _Solids(geometry)
    return Replay(
        columns=columns,
        geometry=geometry,
        title=title,
        doors_closed=closed,
        doors_source=source_kind,
        laser=laser_ranges(geometry, x, y, theta, closed, solids=solids),
        seen=camera_sees(geometry, x, y, theta, closed, solids=solids),
    )


# -- geometry: footprint, doors, rays ----------------------------------------------------------


def footprint_corners(x: np.ndarray, y: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """(n, 4, 2) corners of the footprint at each pose (the simulator's rectangle)."""
    hx, hy = FOOTPRINT_LENGTH / 2, FOOTPRINT_WIDTH / 2
    local = np.array(
        [
            [FOOTPRINT_OFFSET + hx, hy],
            [FOOTPRINT_OFFSET - hx, hy],
            [FOOTPRINT_OFFSET - hx, -hy],
            [FOOTPRINT_OFFSET + hx, -hy],
        ]
    )
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    px = x[:, None] + c * local[:, 0] - s * local[:, 1]
    py = y[:, None] + s * local[:, 0] + c * local[:, 1]
    return np.stack([px, py], axis=-1)


def _far_signs(geometry: Mapping[str, Any]) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Per door: the opening's ends and the sign that makes the far side positive (away from
    the start for the first door, from the previous doorway's midpoint for the others)."""
    out = []
    start = geometry.get("start", [0.0, 0.0, 0.0])
    reference = np.array([float(start[0]), float(start[1])])
    for door in geometry.get("doors", []):
        a = np.array(door["opening"][:2], dtype=float)
        b = np.array(door["opening"][2:4], dtype=float)
        sign = -1.0 if _side(a, b, reference[None, :])[0] > 0 else 1.0
        out.append((a, b, sign))
        reference = (a + b) / 2
    return out


def _side(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Signed distance of points ``p`` (m, 2) from the line a-b."""
    d = b - a
    return np.asarray((d[0] * (p[:, 1] - a[1]) - d[1] * (p[:, 0] - a[0])) / float(np.hypot(*d)))


def doors_closed_from_poses(
    geometry: Mapping[str, Any], x: np.ndarray, y: np.ndarray, theta: np.ndarray
) -> np.ndarray:
    """The doors closed at each logged pose of a basic log (no ``doors_passed``): the
    simulator's door rule (the centre of rotation crosses the next opening toward the far
    side, then every footprint corner gets beyond the closing wall) applied to the poses 0.5
    s apart. A door closes at the first logged pose that satisfies it (the simulator may
    close it within the interval before, seen from the next row here)."""
    doors = list(geometry.get("doors", []))
    sides = _far_signs(geometry)
    corners = footprint_corners(x, y, theta)
    n = len(x)
    closed = np.zeros(n, dtype=np.int64)
    k, entered = 0, False
    for i in range(1, n):
        if k < len(doors):
            a, b, sign = sides[k]
            pts = np.array([[x[i - 1], y[i - 1]], [x[i], y[i]]])
            da, db = sign * _side(a, b, pts)
            if (da <= 0) != (db <= 0):
                u = da / (da - db)
                p = pts[0] + u * (pts[1] - pts[0])
                d = b - a
                s = float(np.dot(p - a, d) / np.dot(d, d))
                if -0.01 <= s <= 1.01:
                    entered = db > 0
            if entered:
                thickness = float(doors[k].get("closing", [0, 0, 0, 0, 0.1])[4])
                beyond = thickness / 2 + DOOR_CLEARANCE
                if (sign * _side(a, b, corners[i]) > beyond).all():
                    k, entered = k + 1, False
        closed[i] = k
    return closed


class _Solids:
    """Every solid's outline as segments (walls, boxes, polygons; each door's closing wall,
    owned by its door) and the discs: what the laser and the camera's columns meet."""

    def __init__(self, geometry: Mapping[str, Any]) -> None:
        polys: list[tuple[np.ndarray, int]] = [(o, -1) for o in wall_outlines(geometry)]
        discs = []
        for obstacle in geometry.get("obstacles", []):
            kind = obstacle.get("kind")
            if kind == "disc":
                discs.append([*map(float, obstacle["centre"]), float(obstacle["radius"])])
            elif kind == "box" and "corners" in obstacle:
                polys.append((np.asarray(obstacle["corners"], dtype=float), -1))
            elif kind == "polygon":
                polys.append((np.asarray(obstacle["points"], dtype=float), -1))
            else:
                raise ConfigError(
                    f"replay: maze geometry: an obstacle of unknown shape {obstacle!r}"
                )
        for k, door in enumerate(geometry.get("doors", [])):
            polys.append((np.asarray(door["closing_corners"], dtype=float), k))
        starts, ends, owners = [], [], []
        for poly, owner in polys:
            starts.append(poly)
            ends.append(np.roll(poly, -1, axis=0))
            owners.append(np.full(len(poly), owner))
        self.p = np.concatenate(starts)
        self.e = np.concatenate(ends) - self.p
        self.owner = np.concatenate(owners)
        self.discs = np.asarray(discs, dtype=float).reshape(-1, 3)

    def cast(self, o: np.ndarray, d: np.ndarray, closed: np.ndarray, limit: float) -> np.ndarray:
        """Distances along rays ``d`` (b, r, 2, unit) from ``o`` (b, 2) to the first solid
        (``limit`` when none is nearer); door k's wall is solid where ``closed`` (b,) > k."""
        rel = self.p[None, :, :] - o[:, None, :]  # (b, s, 2)
        ex, ey = self.e[:, 0], self.e[:, 1]
        dx, dy = d[..., 0:1], d[..., 1:2]  # (b, r, 1)
        denom = dx * ey - dy * ex  # (b, r, s)
        rx, ry = rel[:, None, :, 0], rel[:, None, :, 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (rx * ey - ry * ex) / denom
            u = (rx * dy - ry * dx) / denom
        active = self.owner[None, :] < closed[:, None]  # (b, s); owner -1 always solid
        hit = (t >= 0) & (u >= 0) & (u <= 1) & active[:, None, :]
        best = np.where(hit, t, limit).min(axis=2, initial=limit)
        if len(self.discs):
            c = self.discs[:, :2][None, :, :] - o[:, None, :]  # (b, q, 2)
            proj = dx * c[:, None, :, 0] + dy * c[:, None, :, 1]  # (b, r, q)
            dist2 = (c[:, None, :, 0] ** 2 + c[:, None, :, 1] ** 2) - proj**2
            half = np.sqrt(np.maximum(self.discs[:, 2] ** 2 - dist2, 0.0))
            near = proj - half
            ok = (dist2 <= self.discs[:, 2] ** 2) & (near >= 0)
            best = np.minimum(best, np.where(ok, near, limit).min(axis=2, initial=limit))
        return np.asarray(best)


def _chunks(n: int, size: int) -> Iterator[slice]:
    for start in range(0, n, size):
        yield slice(start, min(n, start + size))


def laser_ranges(
    geometry: Mapping[str, Any],
    x: np.ndarray,
    y: np.ndarray,
    theta: np.ndarray,
    doors_closed: np.ndarray,
    *,
    solids: _Solids | None = None,
) -> np.ndarray:
    """(n, 361) float32 laser ranges at each pose, cast geometrically (noise-free): from
    0.13 m ahead of the centre of rotation, sample 0 at -90 deg, 8 m when nothing is hit."""
    solids = solids or _Solids(geometry)
    bearings = np.linspace(-math.pi / 2, math.pi / 2, LASER_SAMPLES)
    out = np.empty((len(x), LASER_SAMPLES), dtype=np.float32)
    for sl in _chunks(len(x), 16):
        th = theta[sl]
        o = np.stack([x[sl] + LASER_MOUNT * np.cos(th), y[sl] + LASER_MOUNT * np.sin(th)], 1)
        a = th[:, None] + bearings[None, :]
        d = np.stack([np.cos(a), np.sin(a)], axis=-1)
        out[sl] = solids.cast(o, d, np.asarray(doors_closed[sl]), LASER_RANGE)
    return out


def camera_sees(
    geometry: Mapping[str, Any],
    x: np.ndarray,
    y: np.ndarray,
    theta: np.ndarray,
    doors_closed: np.ndarray,
    *,
    solids: _Solids | None = None,
) -> np.ndarray:
    """(n, doors) bool: the camera (at the centre of rotation, 60 deg, 8 m, 80 columns) sees
    door k's marker, which shows while the door is open: a column's ray meets the marker's
    square before any solid, or the camera is inside the square."""
    doors = list(geometry.get("doors", []))
    n = len(x)
    seen = np.zeros((n, len(doors)), dtype=bool)
    if not doors:
        return seen
    solids = solids or _Solids(geometry)
    width = CAMERA_FOV / CAMERA_COLUMNS
    columns = CAMERA_FOV / 2 - (np.arange(CAMERA_COLUMNS) + 0.5) * width
    squares = []
    for door in doors:
        (a0, a1, b0, b1) = (float(v) for v in door["opening"][:4])
        heading = math.atan2(b1 - a1, b0 - a0)
        mx, my, size = (float(v) for v in door["marker"][:3])
        half = size / 2
        c, s = math.cos(heading), math.sin(heading)
        square = [
            (mx + half * (sx * c - sy * s), my + half * (sx * s + sy * c))
            for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))
        ]
        squares.append((np.array(square), mx, my, half, heading))
    for sl in _chunks(n, 32):
        o = np.stack([x[sl], y[sl]], axis=1)
        a = theta[sl][:, None] + columns[None, :]
        d = np.stack([np.cos(a), np.sin(a)], axis=-1)
        closed = np.asarray(doors_closed[sl])
        solid = solids.cast(o, d, closed, CAMERA_RANGE)
        for k, (corners, mx, my, half, heading) in enumerate(squares):
            shown = closed <= k
            e = np.roll(corners, -1, axis=0) - corners
            rel = corners[None, :, :] - o[:, None, :]
            dx, dy = d[..., 0:1], d[..., 1:2]
            denom = dx * e[:, 1] - dy * e[:, 0]
            rx, ry = rel[:, None, :, 0], rel[:, None, :, 1]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (rx * e[:, 1] - ry * e[:, 0]) / denom
                u = (rx * dy - ry * dx) / denom
            hit = (t >= 0) & (u >= 0) & (u <= 1)
            near = np.where(hit, t, np.inf).min(axis=2)
            visible = ((near <= CAMERA_RANGE) & (near < solid)).any(axis=1)
            lx = math.cos(heading) * (x[sl] - mx) + math.sin(heading) * (y[sl] - my)
            ly = -math.sin(heading) * (x[sl] - mx) + math.cos(heading) * (y[sl] - my)
            inside = (np.abs(lx) <= half) & (np.abs(ly) <= half)
            seen[sl, k] = shown & (visible | inside)
    return seen


# -- frames ------------------------------------------------------------------------------------


def frame_indices(t: np.ndarray, speed: float, fps: float) -> np.ndarray:
    """The log row shown by each frame: frames ``speed / fps`` simulated seconds apart from
    the first row's time, each showing the last row at or before its time, the last frame
    the last row."""
    if not (math.isfinite(speed) and speed > 0):
        raise ConfigError(f"replay: speed must be a positive number, got {speed!r}")
    if not (math.isfinite(fps) and 0 < fps <= 100):
        raise ConfigError(f"replay: fps must be in (0, 100], got {fps!r}")
    t = np.asarray(t, dtype=float)
    step = speed / fps
    times = t[0] + step * np.arange(math.floor((t[-1] - t[0]) / step) + 1)
    rows = np.searchsorted(t, times + 1e-9, side="right") - 1
    if rows[-1] != len(t) - 1:
        rows = np.append(rows, len(t) - 1)
    return np.asarray(rows, dtype=np.int64)


def canvas_transform(geometry: Mapping[str, Any], width: int) -> tuple[float, float, float, int]:
    """(scale px/m, xmin, ymax, height px) of a maze drawn ``width`` pixels wide, y up: a
    point (x, y) is at pixel ((x - xmin) * scale, (ymax - y) * scale)."""
    xmin, ymin, xmax, ymax = (float(v) for v in geometry.get("bounds", [0, 0, 10, 10]))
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
    """A maze drawn once with Pillow (floor, walls, obstacles) on a palette image of `width`
    pixels for the maze (plus ``panel_width`` to its right, filled with the panel's colour;
    at least ``min_height`` high, made even with ``even``, as a video wants), and the parts
    that move drawn on copies of it: the laser fan, the doors and markers, the robot. The
    replay's frames and the gym environment's ``rgb_array`` frames are drawn with it."""

    def __init__(
        self,
        geometry: Mapping[str, Any],
        width: int,
        *,
        panel_width: int = 0,
        min_height: int = 0,
        even: bool = False,
    ) -> None:
        from PIL import Image, ImageDraw

        self.geometry = geometry
        self.scale, self.xmin, self.ymax, self.map_height = canvas_transform(geometry, width)
        self.width = width
        self.height = max(self.map_height, min_height)
        if even:
            self.height += self.height % 2
        base = Image.new("P", (width + panel_width, self.height), _INDEX["floor"])
        base.putpalette(_palette())
        draw = ImageDraw.Draw(base)
        if panel_width:
            draw.rectangle([width, 0, width + panel_width, self.height], fill=_INDEX["panel"])
        for outline in wall_outlines(geometry):
            draw.polygon(self._pts(outline), fill=_INDEX["wall"])
        for obstacle in geometry.get("obstacles", []):
            if obstacle.get("kind") == "disc":
                cx, cy = self._pt(*obstacle["centre"])
                rad = float(obstacle["radius"]) * self.scale
                draw.ellipse([cx - rad, cy - rad, cx + rad, cy + rad], fill=_INDEX["obstacle"])
            else:
                pts = obstacle.get("corners", obstacle.get("points"))
                draw.polygon(self._pts(np.asarray(pts, float)), fill=_INDEX["obstacle"])
        self.base = base

    def _pt(self, x: float, y: float) -> tuple[float, float]:
        return ((float(x) - self.xmin) * self.scale, (self.ymax - float(y)) * self.scale)

    def _pts(self, poly: np.ndarray) -> list[tuple[float, float]]:
        return [self._pt(px, py) for px, py in poly]

    def draw_fan(
        self, draw: Any, x: float, y: float, th: float, ranges: np.ndarray, bearings: np.ndarray
    ) -> None:
        """The laser fan from its mount: ``ranges`` read at ``bearings`` (robot frame)."""
        ox, oy = x + LASER_MOUNT * math.cos(th), y + LASER_MOUNT * math.sin(th)
        a = th + bearings
        r = ranges.astype(float)
        ends = zip(
            ((ox + r * np.cos(a) - self.xmin) * self.scale).tolist(),
            ((self.ymax - oy - r * np.sin(a)) * self.scale).tolist(),
            strict=True,
        )
        draw.polygon([self._pt(ox, oy), *ends], fill=_INDEX["fan"])

    def draw_doors(self, draw: Any, closed: int, seen: Sequence[bool] | None = None) -> None:
        """The first ``closed`` doors' closing walls; the others' openings and markers, those
        ``seen`` marks outlined."""
        for k, door in enumerate(self.geometry.get("doors", [])):
            if k < closed:
                draw.polygon(self._pts(np.asarray(door["closing_corners"])), fill=_INDEX["closed"])
                continue
            x0, y0, x1, y1 = (float(v) for v in door["opening"][:4])
            draw.line([self._pt(x0, y0), self._pt(x1, y1)], fill=_INDEX["opening"], width=1)
            mx, my, size = (float(v) for v in door["marker"][:3])
            cx, cy = self._pt(mx, my)
            half = size / 2 * self.scale
            lit = seen is not None and bool(seen[k])
            draw.rectangle(
                [cx - half, cy - half, cx + half, cy + half],
                fill=_INDEX["seen" if lit else "marker"],
                outline=_INDEX["text"] if lit else None,
                width=2 if lit else 0,
            )

    def draw_robot(self, draw: Any, corners: np.ndarray, x: float, y: float, th: float) -> None:
        """The footprint and the heading tick (it starts ahead of the centre of rotation,
        which stays robot-coloured)."""
        draw.polygon(self._pts(corners), fill=_INDEX["robot"])
        tick = [self._pt(x + d * math.cos(th), y + d * math.sin(th)) for d in (0.1, 0.3)]
        draw.line(tick, fill=_INDEX["text"], width=2)


class _Painter:
    """Draws the frames of one replay: the maze once (a :class:`MazeCanvas` with the panel),
    the rest per frame."""

    def __init__(self, replay: Replay, width: int) -> None:
        from PIL import ImageFont

        self.r = replay
        self.canvas = MazeCanvas(
            replay.geometry, width, panel_width=PANEL_WIDTH, min_height=420, even=True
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
        self.corners = footprint_corners(x, y, theta)
        self.bearings = np.linspace(-math.pi / 2, math.pi / 2, LASER_SAMPLES)
        self.x, self.y, self.theta = x, y, theta
        conc = replay.columns.get("concentrations")
        self.conc = None if conc is None else np.asarray(conc, dtype=float)
        self.conc_max = (
            max(1.0, float(np.nanmax(self.conc)))
            if self.conc is not None and self.conc.size
            else 1.0
        )

    def frame(self, i: int) -> PILImage.Image:
        from PIL import ImageDraw

        r, c = self.r, self.canvas
        im = c.base.copy()
        draw = ImageDraw.Draw(im)
        # The laser fan, under everything else that moves.
        x, y, th = float(self.x[i]), float(self.y[i]), float(self.theta[i])
        c.draw_fan(draw, x, y, th, r.laser[i], self.bearings)
        if i > 0:
            draw.line(self.points[: i + 1], fill=_INDEX["trail"], width=2)
        c.draw_doors(draw, int(r.doors_closed[i]), r.seen[i])
        c.draw_robot(draw, self.corners[i], x, y, th)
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
    if not 0 <= index < replay.n:
        raise ConfigError(f"replay: row {index} is outside the log's 0-{replay.n - 1}")
    return _Painter(replay, width).frame(index)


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
    rows = frame_indices(replay.t, speed, fps)
    width += width % 2
    painter = _Painter(replay, width)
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


def page_data(replay: Replay, width: int = 640) -> dict[str, Any]:
    """The page's embedded data: the geometry, the transform, and every column as
    little-endian base64 (``{"dtype", "shape", "data"}``)."""
    scale, xmin, ymax, height = canvas_transform(replay.geometry, width)
    columns: dict[str, Any] = {}
    for name, values in replay.columns.items():
        if values is None:
            continue
        arr = np.asarray(values)
        if arr.ndim == 2 and name != "concentrations":
            continue  # the page shows the 1-D columns and the concentrations only
        if arr.dtype.kind == "b":
            arr = arr.astype(np.uint8)
        dtype = {"f": "<f8", "u": "<u4", "i": "<i4"}.get(arr.dtype.kind, "<f8")
        columns[name] = {"dtype": dtype[1:], "shape": list(arr.shape), "data": _b64(arr, dtype)}
    laser_mm = np.minimum(np.round(replay.laser[:, ::PAGE_RAY_STEP] * 1000), 65535)
    doors = list(replay.geometry.get("doors", []))
    seen_bits = np.zeros(replay.n, dtype=np.uint32)
    for k in range(min(len(doors), 32)):
        seen_bits |= replay.seen[:, k].astype(np.uint32) << k
    return {
        "title": replay.title,
        "doors_source": replay.doors_source,
        "transform": {"scale": scale, "xmin": xmin, "ymax": ymax, "width": width, "height": height},
        "walls": [o.tolist() for o in wall_outlines(replay.geometry)],
        "obstacles": replay.geometry.get("obstacles", []),
        "doors": doors,
        "robot": {
            "length": FOOTPRINT_LENGTH,
            "width": FOOTPRINT_WIDTH,
            "offset": FOOTPRINT_OFFSET,
            "laser_mount": LASER_MOUNT,
            "ray_step_rad": math.pi / (LASER_SAMPLES - 1) * PAGE_RAY_STEP,
        },
        "columns": columns,
        "derived": {
            "doors_closed": {
                "dtype": "u4",
                "shape": [replay.n],
                "data": _b64(replay.doors_closed, "<u4"),
            },
            "laser_mm": {
                "dtype": "u2",
                "shape": list(laser_mm.shape),
                "data": _b64(laser_mm, "<u2"),
            },
            "seen": {"dtype": "u4", "shape": [replay.n], "data": _b64(seen_bits, "<u4")},
        },
    }


def write_page(replay: Replay, out: str | os.PathLike[str], *, width: int = 640) -> Path:
    """The interactive page: one HTML file, the replay's data embedded, no network."""
    path = Path(out)
    if path.suffix.lower() != ".html":
        raise ConfigError(f"replay: the page is an .html file, not {path.suffix!r} ({path})")
    data = json.dumps(page_data(replay, width), separators=(",", ":"), allow_nan=False)
    html = _PAGE.replace("__TITLE__", _html_escape(replay.title)).replace(
        "__DATA__", data.replace("</", "<\\/")
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(html, encoding="utf-8")
    os.replace(tmp, path)
    return path


def _html_escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


# -- by suffix, and the command line's entry points --------------------------------------------


def write_replay(
    replay: Replay,
    out: str | os.PathLike[str],
    *,
    speed: float = DEFAULT_SPEED,
    fps: float = DEFAULT_FPS,
) -> Path:
    """``out``'s suffix decides: ``.gif`` / ``.mp4`` (:func:`write_animation`) or ``.html``
    (:func:`write_page`)."""
    suffix = Path(out).suffix.lower()
    if suffix == ".html":
        return write_page(replay, out)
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
) -> Path:
    """``idiorust replay LOG --out FILE [--maze NAME] [--key KEY] [--speed S] [--fps F]``:
    a replay of a log file or a log dataset's run, from the log alone."""
    return write_replay(load_replay(log, maze=maze, key=key), out, speed=speed, fps=fps)


def run_replay(
    log: Mapping[str, np.ndarray | None],
    maze: str | os.PathLike[str] | Mapping[str, Any],
    out: str | os.PathLike[str],
    *,
    title: str | None = None,
    speed: float = DEFAULT_SPEED,
    fps: float = DEFAULT_FPS,
) -> Path:
    """``idiorust run ... --replay FILE``: the replay of the log the run just made."""
    return write_replay(load_replay(log, maze=maze, title=title), out, speed=speed, fps=fps)


_PAGE = r"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>__TITLE__</title>
<style>
body { font-family: sans-serif; margin: 12px; color: #111; }
#layout { display: flex; gap: 16px; align-items: flex-start; }
#controls { margin: 8px 0; display: flex; gap: 8px; align-items: center; }
#timeline { width: 480px; }
canvas { border: 1px solid #ccc; }
table { border-collapse: collapse; font-size: 13px; }
td { padding: 1px 6px; border-bottom: 1px solid #eee; }
td:first-child { color: #555; }
#probe { display: none; }
</style>
</head>
<body>
<h3 id="title">__TITLE__</h3>
<div id="controls">
  <button id="play" type="button">play</button>
  <button id="back" type="button">&lt; step</button>
  <button id="step" type="button">step &gt;</button>
  <input id="timeline" type="range" min="0" value="0" step="1">
  <label>speed <select id="speed"><option>5</option><option selected>20</option>
    <option>50</option><option>100</option></select>x</label>
</div>
<div id="layout">
  <canvas id="maze"></canvas>
  <div>
    <div>t = <span id="t"></span> s, row <span id="index"></span></div>
    <div>antibody <b id="antibody"></b> (<span id="verdict"></span>), alpha <b id="alpha"></b></div>
    <canvas id="panel" width="300" height="260"></canvas>
    <table id="values"></table>
  </div>
</div>
<pre id="probe"></pre>
<script type="application/json" id="replay-data">__DATA__</script>
<script>
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("replay-data").textContent);
  const TYPES = { f8: Float64Array, u4: Uint32Array, i4: Int32Array, u2: Uint16Array };
  function decode(col) {
    const raw = atob(col.data);
    const bytes = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    return new TYPES[col.dtype](bytes.buffer);
  }
  const C = {}, shapes = {};
  for (const name in D.columns) {
    C[name] = decode(D.columns[name]); shapes[name] = D.columns[name].shape;
  }
  const doorsClosed = decode(D.derived.doors_closed), seen = decode(D.derived.seen);
  const laser = decode(D.derived.laser_mm), rays = D.derived.laser_mm.shape[1];
  const n = C.t.length, T = D.transform, R = D.robot;
  const canvas = document.getElementById("maze"), ctx = canvas.getContext("2d");
  canvas.width = T.width; canvas.height = T.height;
  const panel = document.getElementById("panel"), pctx = panel.getContext("2d");
  const timeline = document.getElementById("timeline");
  timeline.max = String(n - 1);
  function px(x) { return (x - T.xmin) * T.scale; }
  function py(y) { return (T.ymax - y) * T.scale; }
  function poly(c, pts, fill) {
    c.beginPath(); c.moveTo(px(pts[0][0]), py(pts[0][1]));
    for (let k = 1; k < pts.length; k++) c.lineTo(px(pts[k][0]), py(pts[k][1]));
    c.closePath(); c.fillStyle = fill; c.fill();
  }
  const COLOURS = { robot: "rgb(200,0,120)", alpha: "rgb(40,160,40)", bar: "rgb(110,110,200)",
    fan: "rgb(255,236,170)", trail: "rgb(120,160,220)", marker: "rgb(0,200,220)",
    seen: "rgb(0,110,255)", closed: "rgb(200,30,30)", opening: "rgb(255,140,0)",
    antigen: "rgb(255,190,40)" };
  let index = 0, timer = null;
  function footprint(i) {
    const x = C.x[i], y = C.y[i], th = C.theta[i], c = Math.cos(th), s = Math.sin(th);
    const hx = R.length / 2, hy = R.width / 2, o = R.offset;
    return [[o + hx, hy], [o - hx, hy], [o - hx, -hy], [o + hx, -hy]].map(
      (p) => [x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]]);
  }
  function drawMaze(i) {
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, canvas.width, canvas.height);
    const th = C.theta[i];
    const ox = C.x[i] + R.laser_mount * Math.cos(th), oy = C.y[i] + R.laser_mount * Math.sin(th);
    ctx.beginPath(); ctx.moveTo(px(ox), py(oy));
    for (let k = 0; k < rays; k++) {
      const a = th - Math.PI / 2 + k * R.ray_step_rad, r = laser[i * rays + k] / 1000;
      ctx.lineTo(px(ox + r * Math.cos(a)), py(oy + r * Math.sin(a)));
    }
    ctx.closePath(); ctx.fillStyle = COLOURS.fan; ctx.fill();
    ctx.beginPath(); ctx.moveTo(px(C.x[0]), py(C.y[0]));
    for (let k = 1; k <= i; k++) ctx.lineTo(px(C.x[k]), py(C.y[k]));
    ctx.strokeStyle = COLOURS.trail; ctx.lineWidth = 2; ctx.stroke();
    for (const w of D.walls) poly(ctx, w, "#141414");
    for (const ob of D.obstacles) {
      if (ob.kind === "disc") {
        ctx.beginPath();
        ctx.arc(px(ob.centre[0]), py(ob.centre[1]), ob.radius * T.scale, 0, 2 * Math.PI);
        ctx.fillStyle = "#5a5a5a"; ctx.fill();
      } else { poly(ctx, ob.corners || ob.points, "#5a5a5a"); }
    }
    D.doors.forEach(function (door, k) {
      if (k < doorsClosed[i]) { poly(ctx, door.closing_corners, COLOURS.closed); return; }
      const o = door.opening;
      ctx.beginPath(); ctx.moveTo(px(o[0]), py(o[1])); ctx.lineTo(px(o[2]), py(o[3]));
      ctx.strokeStyle = COLOURS.opening; ctx.lineWidth = 1; ctx.stroke();
      const m = door.marker, h = m[2] / 2 * T.scale, isSeen = (seen[i] >>> k) & 1;
      ctx.fillStyle = isSeen ? COLOURS.seen : COLOURS.marker;
      ctx.fillRect(px(m[0]) - h, py(m[1]) - h, 2 * h, 2 * h);
      if (isSeen) {
        ctx.strokeStyle = "#000"; ctx.lineWidth = 2;
        ctx.strokeRect(px(m[0]) - h, py(m[1]) - h, 2 * h, 2 * h);
      }
    });
    poly(ctx, footprint(i), COLOURS.robot);
    ctx.beginPath(); ctx.moveTo(px(C.x[i] + 0.1 * Math.cos(th)), py(C.y[i] + 0.1 * Math.sin(th)));
    ctx.lineTo(px(C.x[i] + 0.3 * Math.cos(th)), py(C.y[i] + 0.3 * Math.sin(th)));
    ctx.strokeStyle = "#000"; ctx.lineWidth = 2; ctx.stroke();
  }
  let concMax = 1;
  if (C.concentrations) for (let k = 0; k < C.concentrations.length; k++) {
    if (isFinite(C.concentrations[k])) concMax = Math.max(concMax, C.concentrations[k]);
  }
  function drawPanel(i) {
    const alpha = C.alpha[i], ex = C.executed[i], pres = C.presenting[i], dom = C.dominant[i];
    pctx.fillStyle = "#f5f5f5"; pctx.fillRect(0, 0, panel.width, panel.height);
    pctx.fillStyle = "#000"; pctx.font = "11px sans-serif";
    pctx.fillText("antibody", 0, 14); pctx.fillText("antigens", 0, 40);
    for (let j = 0; j < 16; j++) {
      pctx.fillStyle = j === ex ? COLOURS.robot : (j === alpha ? COLOURS.alpha : "#fff");
      pctx.fillRect(52 + j * 15, 3, 13, 13);
    }
    for (let k = 0; k < 8; k++) {
      pctx.fillStyle = (pres >> k) & 1 ? COLOURS.antigen : "#fff";
      pctx.fillRect(52 + k * 30, 29, 26, 14);
      pctx.lineWidth = k === dom ? 2 : 1; pctx.strokeStyle = k === dom ? "#000" : "#ccc";
      pctx.strokeRect(52 + k * 30, 29, 26, 14);
      pctx.fillStyle = "#000"; pctx.fillText(String(k), 62 + k * 30, 40);
    }
    if (!C.concentrations) { pctx.fillText("no concentrations (no network)", 0, 70); return; }
    pctx.fillText("concentrations", 0, 70);
    for (let j = 0; j < 16; j++) {
      const v = C.concentrations[i * 16 + j], h = isFinite(v) ? Math.max(0, v) / concMax * 160 : 0;
      pctx.fillStyle = j === ex ? COLOURS.robot : (j === alpha ? COLOURS.alpha : COLOURS.bar);
      pctx.fillRect(j * 18, 240 - h, 15, h);
      pctx.fillStyle = "#000"; pctx.fillText(j.toString(16), j * 18 + 4, 254);
    }
  }
  const table = document.getElementById("values");
  const names = Object.keys(C).filter((k) => shapes[k].length === 1);
  const cells = {};
  for (const name of names.concat(["doors_closed", "markers_seen", "concentration_executed"])) {
    const tr = table.insertRow(), a = tr.insertCell(), b = tr.insertCell();
    a.textContent = name; b.id = "value-" + name; cells[name] = b;
  }
  function fmt(v) {
    return Number.isInteger(v) ? String(v) : (isFinite(v) ? v.toFixed(4) : String(v));
  }
  function robotCanvasPosition(i) { return [px(C.x[i]), py(C.y[i])]; }
  function render() {
    const i = index;
    drawMaze(i); drawPanel(i);
    timeline.value = String(i);
    document.getElementById("t").textContent = C.t[i].toFixed(1);
    document.getElementById("index").textContent = String(i);
    document.getElementById("antibody").textContent = String(C.executed[i]);
    document.getElementById("alpha").textContent = String(C.alpha[i]);
    document.getElementById("verdict").textContent =
      C.executed[i] === C.alpha[i] ? "alpha" : "not alpha";
    for (const name of names) cells[name].textContent = fmt(C[name][i]);
    cells.doors_closed.textContent = String(doorsClosed[i]);
    const s = []; for (let k = 0; k < D.doors.length; k++) if ((seen[i] >>> k) & 1) s.push(k);
    cells.markers_seen.textContent = s.length ? s.join(", ") : "none";
    cells.concentration_executed.textContent =
      C.concentrations ? fmt(C.concentrations[i * 16 + C.executed[i]]) : "-";
    const pos = robotCanvasPosition(i), rect = canvas.getBoundingClientRect();
    const pixel = Array.from(ctx.getImageData(Math.floor(pos[0]), Math.floor(pos[1]), 1, 1).data);
    document.getElementById("probe").textContent = JSON.stringify({
      index: i, robot: pos, pixel: pixel, antibody: document.getElementById("antibody").textContent,
      canvas: [rect.left, rect.top], playing: timer !== null });
  }
  function setIndex(i) { index = Math.max(0, Math.min(n - 1, Math.round(i))); render(); }
  function step(d) { setIndex(index + (d === undefined ? 1 : d)); }
  function pause() {
    if (timer !== null) { clearInterval(timer); timer = null; }
    document.getElementById("play").textContent = "play";
    render();
  }
  function play() {
    if (timer !== null) return;
    // Rows are one control interval apart: a tick of 100 ms advances speed / 10 s of the run.
    const interval = n > 1 ? (C.t[n - 1] - C.t[0]) / (n - 1) : 0.5;
    timer = setInterval(function () {
      const speed = Number(document.getElementById("speed").value);
      const rows = Math.max(1, Math.round(speed / 10 / interval));
      if (index >= n - 1) { pause(); return; }
      setIndex(index + rows);
    }, 100);
    document.getElementById("play").textContent = "pause";
  }
  document.getElementById("play").onclick = function () { timer === null ? play() : pause(); };
  document.getElementById("step").onclick = function () { step(1); };
  document.getElementById("back").onclick = function () { step(-1); };
  timeline.oninput = function () { setIndex(Number(timeline.value)); };
  window.replay = { n: n, setIndex: setIndex, step: step, play: play, pause: pause,
    robotCanvasPosition: robotCanvasPosition, get index() { return index; } };
  // "#index=K&step=S&play=1" opens the page at row K, steps S times, and plays.
  const q = new URLSearchParams(location.hash.slice(1));
  setIndex(Number(q.get("index") || 0));
  for (let k = 0; k < Number(q.get("step") || 0); k++) step(1);
  if (q.get("play") === "1") play();
})();
</script>
</body>
</html>
"""
