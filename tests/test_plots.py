"""Every plot is written as a non-empty PNG and SVG."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fakes import FakeBackend, fake_geometry
from idiorust.experiments import RunRequest
from idiorust.stats import tables as stats
from idiorust.viz import plots
from synthetic import paper_like

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def check(files: list[Path], stem: Path) -> None:
    assert files == [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    png, svg = files
    assert png.read_bytes()[:8] == PNG_MAGIC and png.stat().st_size > 1000
    text = svg.read_text()
    assert text.lstrip().startswith("<?xml") and "<svg" in text and len(text) > 1000


def test_maze_with_trajectories_and_every_shape(tmp_path: Path) -> None:
    geometry = fake_geometry("m2")
    geometry["obstacles"] += [
        {"kind": "box", "min": [1.0, 1.0], "max": [1.5, 2.0]},
        {"kind": "box", "center": [2.0, 5.0], "half_extents": [0.3, 0.2], "angle": 1.0},
        {"kind": "polygon", "points": [[1, 1]]},  # degenerate: skipped, not an error
        {"kind": "cylinder"},
    ]
    t = np.linspace(0, 1, 50)
    trajectories = [("ID", 1 + 10 * t, 3 + np.sin(6 * t)), ("R8", 1 + 12 * t, 3 - t)]
    stem = tmp_path / "maze"
    check(plots.plot_maze(geometry, stem, trajectories, title="M2"), stem)
    fig = plots.maze_figure(geometry, trajectories)
    ax = fig.axes[0]
    assert len(ax.lines) >= 2 + len(geometry["doors"])  # trajectories and door segments
    assert len(ax.patches) >= len(geometry["walls"]) + 3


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
