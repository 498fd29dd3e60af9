"""The one reader of a maze's geometry for drawing: the native ``Maze.geometry()`` dict
turned into outlines, the shapes the simulator builds, ready to draw.

Figures (:mod:`.plots`), replays and the replay page (:mod:`.replay`) and the gym renderer
draw from :func:`read_geometry`'s :class:`MazeOutlines` alone. The reader takes what the native
module gives and nothing else: walls as ``wall_corners``, obstacles of kind ``box``
(``corners``), ``polygon`` (``points``) or ``disc`` (``centre``, ``radius``), doors with
their ``opening``, ``marker_corners`` and ``closing_corners``. A shape it does not know, or
one missing what it needs, is a :class:`~idiorust.errors.ConfigError` naming it, never a
silent skip.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from idiorust.errors import ConfigError

__all__ = [
    "DISC_POINTS",
    "Disc",
    "DoorOutline",
    "MazeOutlines",
    "read_geometry",
]

#: A disc drawn as a point list (the page's outlines) is a polygon of this many corners.
DISC_POINTS = 48

_KINDS = ("box", "polygon", "disc")


def _error(what: str, problem: str) -> ConfigError:
    return ConfigError(f"maze geometry: {what}: {problem}")


def _numbers(value: Any, what: str, count: int) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise _error(what, f"expected {count} numbers, got {value!r:.80}") from None
    if len(out) != count or not all(math.isfinite(v) for v in out):
        raise _error(what, f"expected {count} finite numbers, got {value!r:.80}")
    return out


def _points(value: Any, what: str, least: int) -> np.ndarray:
    try:
        poly = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        poly = np.empty((0,))
    if poly.ndim != 2 or poly.shape[0] < least or poly.shape[1] != 2:
        raise _error(what, f"expected a list of at least {least} [x, y] points")
    if not np.isfinite(poly).all():
        raise _error(what, "a point is not finite")
    return poly


def _field(item: Mapping[str, Any], key: str, what: str) -> Any:
    if key not in item:
        raise _error(what, f"no {key!r} (the native Maze.geometry() gives it)")
    return item[key]


@dataclass(frozen=True)
class Disc:
    """A disc obstacle."""

    centre: tuple[float, float]
    radius: float

    def outline(self, points: int = DISC_POINTS) -> np.ndarray:
        """The disc as a polygon of ``points`` corners on its circle."""
        a = np.linspace(0.0, 2 * math.pi, points, endpoint=False)
        return np.stack(
            [self.centre[0] + self.radius * np.cos(a), self.centre[1] + self.radius * np.sin(a)],
            axis=1,
        )


@dataclass(frozen=True)
class DoorOutline:
    """A door: its opening (the segment between the jambs), its marker's square (as the
    camera sees it) and the outline of the wall that closes it."""

    opening: np.ndarray  # (2, 2)
    marker: np.ndarray  # (4, 2)
    closing: np.ndarray  # (4, 2)

    @property
    def marker_centre(self) -> tuple[float, float]:
        cx, cy = self.marker.mean(axis=0)
        return float(cx), float(cy)


@dataclass(frozen=True)
class MazeOutlines:
    """A maze's drawable shapes, in the simulator's frame (metres, y up)."""

    #: (xmin, ymin, xmax, ymax).
    bounds: tuple[float, float, float, float]
    #: (x, y, heading) of the start.
    start: tuple[float, float, float]
    #: Each wall's rectangle, square ends included: (4, 2) each.
    walls: tuple[np.ndarray, ...]
    #: Boxes and polygons, (k, 2) each, in the geometry's order.
    polygons: tuple[np.ndarray, ...]
    discs: tuple[Disc, ...]
    doors: tuple[DoorOutline, ...]

    def obstacle_outlines(self) -> list[np.ndarray]:
        """Every obstacle as a point list: the polygons, then the discs as polygons."""
        return [*self.polygons, *(d.outline() for d in self.discs)]

    def page(self) -> dict[str, Any]:
        """The outlines as JSON-ready point lists (what the replay page draws)."""

        def lists(poly: np.ndarray) -> list[list[float]]:
            return [[float(x), float(y)] for x, y in poly]

        return {
            "bounds": list(self.bounds),
            "walls": [lists(w) for w in self.walls],
            "obstacles": [lists(o) for o in self.obstacle_outlines()],
            "doors": [
                {
                    "opening": lists(d.opening),
                    "marker": lists(d.marker),
                    "closing": lists(d.closing),
                }
                for d in self.doors
            ],
        }


def read_geometry(geometry: Mapping[str, Any]) -> MazeOutlines:
    """The drawable outlines of a native ``Maze.geometry()`` dict; a shape that is unknown or
    incomplete is a ``ConfigError`` naming it."""
    if not isinstance(geometry, Mapping):
        raise ConfigError(
            f"maze geometry: expected the dict of Maze.geometry(), got {type(geometry).__name__}"
        )
    xmin, ymin, xmax, ymax = _numbers(_field(geometry, "bounds", "the maze"), "bounds", 4)
    if not (xmax > xmin and ymax > ymin):
        raise _error("bounds", f"[{xmin}, {ymin}, {xmax}, {ymax}] is empty")
    start = _numbers(_field(geometry, "start", "the maze"), "start", 3)
    walls = list(geometry.get("walls", []))
    corners = list(geometry.get("wall_corners", []))
    if len(corners) != len(walls):
        raise _error(
            "walls",
            f"{len(walls)} walls but {len(corners)} wall_corners (the native Maze.geometry() "
            "gives each wall's outline)",
        )
    wall_outlines = tuple(_points(c, f"wall_corners[{i}]", 3) for i, c in enumerate(corners))
    polygons: list[np.ndarray] = []
    discs: list[Disc] = []
    obstacles: Sequence[Any] = geometry.get("obstacles", [])
    for i, obstacle in enumerate(obstacles):
        what = f"obstacle {i}"
        if not isinstance(obstacle, Mapping):
            raise _error(what, f"expected a dict, got {obstacle!r:.80}")
        kind = obstacle.get("kind")
        if kind == "box":
            polygons.append(_points(_field(obstacle, "corners", what), f"{what} (box)", 3))
        elif kind == "polygon":
            polygons.append(_points(_field(obstacle, "points", what), f"{what} (polygon)", 3))
        elif kind == "disc":
            cx, cy = _numbers(_field(obstacle, "centre", what), f"{what} (disc) centre", 2)
            (radius,) = _numbers([_field(obstacle, "radius", what)], f"{what} (disc) radius", 1)
            if radius <= 0:
                raise _error(f"{what} (disc)", f"radius {radius} is not positive")
            discs.append(Disc((cx, cy), radius))
        else:
            raise _error(what, f"unknown kind {kind!r:.40} (expected one of {', '.join(_KINDS)})")
    doors: list[DoorOutline] = []
    for k, door in enumerate(geometry.get("doors", [])):
        what = f"door {k}"
        if not isinstance(door, Mapping):
            raise _error(what, f"expected a dict, got {door!r:.80}")
        opening = _numbers(_field(door, "opening", what), f"{what} opening", 4)
        doors.append(
            DoorOutline(
                opening=np.array(opening, dtype=float).reshape(2, 2),
                marker=_points(_field(door, "marker_corners", what), f"{what} marker_corners", 4),
                closing=_points(
                    _field(door, "closing_corners", what), f"{what} closing_corners", 3
                ),
            )
        )
    return MazeOutlines(
        bounds=(xmin, ymin, xmax, ymax),
        start=(start[0], start[1], start[2]),
        walls=wall_outlines,
        polygons=tuple(polygons),
        discs=tuple(discs),
        doors=tuple(doors),
    )
