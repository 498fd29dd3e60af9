"""The drawn walls are the simulator's: every wall polygon is the native outline (square ends
reaching half a thickness past the centre line), so doorways are drawn at their true width."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from matplotlib.patches import Polygon

from idiorust import _core
from idiorust.viz import plots


def geometry(name: str) -> dict[str, Any]:
    return _core.Maze.load(name).geometry()


def wall_patches(fig: Any) -> list[np.ndarray]:
    (ax,) = fig.axes
    return [
        np.asarray(p.get_xy())[:-1]  # matplotlib closes the path: the first point repeated
        for p in ax.patches
        if isinstance(p, Polygon) and p.get_gid() == "wall"
    ]


@pytest.mark.parametrize("name", _core.builtin_mazes())
def test_drawn_walls_are_the_native_outlines(name: str) -> None:
    g = geometry(name)
    drawn = wall_patches(plots.maze_figure(g))
    assert len(drawn) == len(g["walls"]) == len(g["wall_corners"]) > 0
    for polygon, corners in zip(drawn, g["wall_corners"], strict=True):
        np.testing.assert_allclose(polygon, np.asarray(corners, dtype=float), atol=1e-12)


@pytest.mark.parametrize("name", _core.builtin_mazes())
def test_native_outlines_have_square_ends(name: str) -> None:
    """The outline spans the centre line plus half a thickness at each end: what the old
    Python rule (the centre line's end points, no extension) got wrong."""
    g = geometry(name)
    for (x0, y0, x1, y1, thickness), corners in zip(g["walls"], g["wall_corners"], strict=True):
        c = np.asarray(corners, dtype=float)
        d = np.array([x1 - x0, y1 - y0])
        length = float(np.hypot(*d))
        u = d / length if length > 0 else np.array([1.0, 0.0])
        along = (c - [x0, y0]) @ u
        across = (c - [x0, y0]) @ np.array([-u[1], u[0]])
        assert along.min() == pytest.approx(-thickness / 2, abs=1e-9)
        assert along.max() == pytest.approx(length + thickness / 2, abs=1e-9)
        assert np.abs(across).max() == pytest.approx(thickness / 2, abs=1e-9)


def test_m1_doorways_are_drawn_one_metre_wide() -> None:
    g = geometry("m1")
    drawn = wall_patches(plots.maze_figure(g))
    for door in g["doors"]:
        x0, y0, x1, y1 = door["opening"]
        width = math.hypot(x1 - x0, y1 - y0)
        assert width == pytest.approx(1.0)
        # the jambs: the walls' drawn outlines touch both end points of the opening
        for end in ((x0, y0), (x1, y1)):
            gaps = [_distance_to_polygon(np.array(end), p) for p in drawn]
            assert min(gaps) == pytest.approx(0.0, abs=1e-9), (door, end)


def _distance_to_polygon(point: np.ndarray, polygon: np.ndarray) -> float:
    """Distance from ``point`` to the boundary of a convex ``polygon`` (0 on it)."""
    best = math.inf
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        ab = b - a
        t = float(np.clip((point - a) @ ab / (ab @ ab), 0.0, 1.0))
        best = min(best, float(np.hypot(*(a + t * ab - point))))
    return best


def test_boxes_are_drawn_from_their_native_corners() -> None:
    g = geometry("m1")
    boxes = [o for o in g["obstacles"] if o["kind"] == "box"]
    assert boxes
    (ax,) = plots.maze_figure(g).axes
    outlines = [np.asarray(p.get_xy())[:-1] for p in ax.patches if isinstance(p, Polygon)]
    for box in boxes:
        corners = np.asarray(box["corners"], dtype=float)
        assert any(o.shape == corners.shape and np.allclose(o, corners) for o in outlines)


def test_a_geometry_without_outlines_is_refused() -> None:
    g = geometry("m1")
    del g["wall_corners"]
    with pytest.raises(ValueError, match=r"\d+ walls but 0 wall_corners"):
        plots.maze_figure(g)


def test_the_drawing_takes_the_corners_it_is_given() -> None:
    """The figure draws the native corners and computes no outline of its own: corners moved
    in the geometry move the drawn walls with them, the centre lines unchanged."""
    g = geometry("m1")
    g["wall_corners"] = [[[x + 1.0, y] for x, y in wall] for wall in g["wall_corners"]]
    for polygon, corners in zip(wall_patches(plots.maze_figure(g)), g["wall_corners"], strict=True):
        np.testing.assert_allclose(polygon, np.asarray(corners, dtype=float), atol=1e-12)
