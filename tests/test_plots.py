"""Every plot is written as a non-empty PNG and SVG."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.patches import Circle, Polygon

from fakes import FakeBackend, fake_geometry
from idiorust.errors import ConfigError
from idiorust.experiments import RunRequest
from idiorust.stats import tables as stats
from idiorust.viz import plots
from idiorust.viz.replay import MazeCanvas
from synthetic import paper_like

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def check(files: list[Path], stem: Path) -> None:
    assert files == [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    png, svg = files
    assert png.read_bytes()[:8] == PNG_MAGIC and png.stat().st_size > 1000
    text = svg.read_text()
    assert text.lstrip().startswith("<?xml") and "<svg" in text and len(text) > 1000


def _drawn_obstacles(fig: Any) -> list[Any]:
    (ax,) = fig.axes
    return [p for p in ax.patches if p.get_gid() == "obstacle"]


def test_maze_with_trajectories_and_every_shape(tmp_path: Path) -> None:
    """Every obstacle of every native shape (box, polygon, disc) is drawn, as its own
    outline; every door's marker square and closing wall too."""
    geometry = fake_geometry("m2")
    geometry["obstacles"] += [
        {
            "kind": "box",
            "centre": [1.25, 1.5],
            "size": [0.5, 1.0],
            "heading": 0.0,
            "corners": [[1.0, 1.0], [1.5, 1.0], [1.5, 2.0], [1.0, 2.0]],
        },
        {"kind": "polygon", "points": [[2.0, 5.0], [2.6, 5.0], [2.3, 5.5]]},
        {"kind": "disc", "centre": [3.0, 2.0], "radius": 0.25},
    ]
    kinds = {o["kind"] for o in geometry["obstacles"]}
    assert kinds == {"box", "polygon", "disc"}
    t = np.linspace(0, 1, 50)
    trajectories = [("ID", 1 + 10 * t, 3 + np.sin(6 * t)), ("R8", 1 + 12 * t, 3 - t)]
    stem = tmp_path / "maze"
    check(plots.plot_maze(geometry, stem, trajectories, title="M2"), stem)
    fig = plots.maze_figure(geometry, trajectories)
    drawn = _drawn_obstacles(fig)
    assert len(drawn) == len(geometry["obstacles"])
    for obstacle in geometry["obstacles"]:
        if obstacle["kind"] == "disc":
            assert any(
                isinstance(p, Circle)
                and np.allclose(p.center, obstacle["centre"])
                and p.radius == pytest.approx(obstacle["radius"])
                for p in drawn
            ), obstacle
        else:
            outline = np.asarray(obstacle.get("corners", obstacle.get("points")), dtype=float)
            assert any(
                isinstance(p, Polygon)
                and np.asarray(p.get_xy())[:-1].shape == outline.shape
                and np.allclose(np.asarray(p.get_xy())[:-1], outline)
                for p in drawn
            ), obstacle
    (ax,) = fig.axes
    for gid, key in (("marker", "marker_corners"), ("closing", "closing_corners")):
        outlines = [np.asarray(p.get_xy())[:-1] for p in ax.patches if p.get_gid() == gid]
        assert len(outlines) == len(geometry["doors"]) > 0
        for door, outline in zip(geometry["doors"], outlines, strict=True):
            np.testing.assert_allclose(outline, np.asarray(door[key], dtype=float))
    assert len(ax.lines) >= 2 + len(geometry["doors"])  # trajectories and door openings


@pytest.mark.parametrize(
    ("obstacle", "match"),
    [
        ({"kind": "cylinder"}, r"obstacle 8: unknown kind 'cylinder'"),
        ({"kind": "box", "min": [1.0, 1.0], "max": [1.5, 2.0]}, r"obstacle 8: no 'corners'"),
        ({"kind": "disc", "center": [2.0, 5.0], "radius": 0.3}, r"obstacle 8: no 'centre'"),
        ({"kind": "polygon", "vertices": [[1, 1], [2, 1], [1, 2]]}, r"no 'points'"),
        ({"kind": "polygon", "points": [[1, 1]]}, r"at least 3 \[x, y\] points"),
        ({"kind": "disc", "centre": [1, 1], "radius": 0}, "radius 0.0 is not positive"),
        ({"kind": "box", "corners": [[1, 1], [2, 1], [2, float("nan")]]}, "not finite"),
        ("box", "expected a dict"),
    ],
)
def test_an_unknown_or_incomplete_shape_is_an_error(obstacle: Any, match: str) -> None:
    """No shape is skipped: one the reader does not know, or one without what it needs, is
    a ConfigError naming it, in every drawing."""
    geometry = fake_geometry("m1")
    assert len(geometry["obstacles"]) == 8
    geometry["obstacles"].append(obstacle)
    with pytest.raises(ConfigError, match=match):
        plots.maze_figure(geometry)
    with pytest.raises(ConfigError, match=match):
        MazeCanvas(geometry, 320)


def test_a_door_without_its_outlines_is_an_error() -> None:
    geometry = fake_geometry("m1")
    del geometry["doors"][1]["marker_corners"]
    with pytest.raises(ConfigError, match=r"door 1: no 'marker_corners'"):
        plots.maze_figure(geometry)


def test_boxplots_and_mu_rates(tmp_path: Path) -> None:
    frame = stats.add_fitness(paper_like())
    stem = tmp_path / "box"
    check(plots.plot_boxplots(frame, "M1", stem), stem)
    assert len(plots.boxplots_figure(frame, "M1").axes) == 3
    stem = tmp_path / "mu"
    check(plots.plot_mu_rates(frame, "M1", stem), stem)


def test_concentrations_heat_map(tmp_path: Path) -> None:
    request = RunRequest("M1", "m1", "ID", "D1", 0, 3)
    _, log = FakeBackend().run_logged(request)
    stem = tmp_path / "conc"
    check(plots.plot_concentrations(log, stem, title="ID"), stem)
    fig = plots.concentrations_figure(log)
    ax = fig.axes[0]
    beta = ax.lines[-1].get_ydata()
    assert np.array_equal(np.asarray(beta), log["concentrations"].argmax(axis=1))
    assert np.array_equal(np.asarray(ax.lines[0].get_ydata()), log["alpha"])
    with pytest.raises(ValueError, match="2-D"):
        plots.concentrations_figure({"concentrations": np.zeros(16)})


def test_explicit_suffix_and_formats(tmp_path: Path) -> None:
    fig = plots.maze_figure(fake_geometry("m1"))
    assert plots.save_figure(fig, tmp_path / "one.svg") == [tmp_path / "one.svg"]
    assert plots.save_figure(fig, tmp_path / "two", formats=["pdf"]) == [tmp_path / "two.pdf"]
    assert (tmp_path / "two.pdf").stat().st_size > 0
