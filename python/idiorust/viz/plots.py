"""Figures (matplotlib, PNG and SVG), drawn on ``matplotlib.figure.Figure`` objects so that no
global pyplot state or interactive backend is involved.

* :func:`maze_figure`: a maze (walls, obstacles, doors with their markers, start pose) with
  robot trajectories, from the native ``Maze.geometry()`` dict (read by
  :mod:`idiorust.viz.maze`) and run logs' ``x`` / ``y``.
* :func:`boxplots_figure`: T, sigma and F per system of one world.
* :func:`concentrations_figure`: one run's antibody concentrations over time as a heat map,
  alpha and beta (the argmax of each row) marked.
* :func:`mu_rates_figure`: mu rates in stall vs free per system, beside the RL success rate
  of the alternatives to alpha (stall vs free).
* :func:`heatmap_figure`: a value over a two-parameter grid (a sweep's cells), with an
  optional rectangle outlined (the earlier study's optimal region).
* :func:`rank_histogram_figure`: the S1 ranks of the alternatives to alpha per condition and
  system (``analysis.pool_alternative_ranks``), with the RL success rate per rank.
* :func:`cycle_timeline_figure`: stall onsets, repeated onsets and lock-ins of several runs
  over time, one lane per run.
* :func:`forest_figure`: effects (A12 by default) with their intervals, one row each.
* :func:`concentration_use_figure`: I_D's concentrations against past use and over time.

Every ``plot_*`` function saves its figure with :func:`save_figure` and returns the files.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from idiorust.errors import ConfigError
from idiorust.stats.analysis import (
    CONDITIONS,
    N_ANTIBODIES,
    PAPER_B,
    PAPER_K2,
    concentration_memory,
    concentration_vs_use,
    limit_cycles,
    lock_ins,
    stall_onsets,
    time_step,
    usage_trace,
)
from idiorust.stats.tables import mechanism_table, system_order
from idiorust.viz.maze import read_geometry

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "Trajectory",
    "boxplots_figure",
    "concentration_use_figure",
    "concentrations_figure",
    "cycle_timeline_figure",
    "forest_figure",
    "grouped_bars_figure",
    "heatmap_figure",
    "history_figure",
    "maze_figure",
    "memory_weight_figure",
    "mu_rates_figure",
    "mu_sigma_figure",
    "new_figure",
    "parallel_figure",
    "plot_boxplots",
    "plot_concentration_use",
    "plot_concentrations",
    "plot_cycle_timeline",
    "plot_forest",
    "plot_heatmap",
    "plot_maze",
    "plot_mu_rates",
    "plot_rank_histogram",
    "rank_histogram_figure",
    "save_figure",
]

#: (label, x, y) of one robot course.
Trajectory = tuple[str, Sequence[float] | np.ndarray, Sequence[float] | np.ndarray]

DEFAULT_FORMATS = ("png", "svg")


def save_figure(
    fig: Figure, path: str | Path, formats: Sequence[str] | None = None, dpi: int = 100
) -> list[Path]:
    """Save ``fig``. With ``formats=None``, a path with a suffix is written as it is and a
    path without one gets ``.png`` and ``.svg``; otherwise one file per format."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    if formats is None:
        targets = [p] if p.suffix else [p.with_suffix(f".{f}") for f in DEFAULT_FORMATS]
    else:
        targets = [p.with_suffix(f".{f.lstrip('.')}") for f in formats]
    import matplotlib

    # SVG text stays text (smaller, searchable, faster to write).
    with matplotlib.rc_context({"svg.fonttype": "none"}):
        for target in targets:
            fig.savefig(target, dpi=dpi)
    return targets


def new_figure(width: float, height: float) -> Figure:
    from matplotlib.figure import Figure

    # No layout engine: constrained / tight layouts cost more than the drawing itself, and
    # ``idiorust reproduce`` must stay fast. Callers place their axes with subplots_adjust.
    return Figure(figsize=(width, height))


# -- maze ------------------------------------------------------------------------------------


def draw_maze(ax: Axes, geometry: Mapping[str, Any]) -> None:
    """Draw a maze geometry on ``ax`` (see :func:`maze_figure`), from its outlines
    (:func:`idiorust.viz.maze.read_geometry`: a shape it does not know is an error)."""
    from matplotlib.patches import Circle, FancyArrow, Polygon, Rectangle

    maze = read_geometry(geometry)
    xmin, ymin, xmax, ymax = maze.bounds
    ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, ec="0.6", lw=0.5))
    pad = 0.02 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    for outline in maze.walls:
        ax.add_patch(Polygon(outline, fc="k", gid="wall"))
    for poly in maze.polygons:
        ax.add_patch(Polygon(poly, fc="0.35", gid="obstacle"))
    for disc in maze.discs:
        ax.add_patch(Circle(disc.centre, disc.radius, fc="0.35", gid="obstacle"))
    for i, door in enumerate(maze.doors):
        (x0, y0), (x1, y1) = door.opening
        ax.plot([x0, x1], [y0, y1], ls="--", color="tab:orange", lw=1.0)
        ax.add_patch(Polygon(door.closing, fill=False, ls=":", ec="tab:red", lw=1.0, gid="closing"))
        ax.add_patch(Polygon(door.marker, fc="cyan", ec="teal", lw=0.5, gid="marker"))
        ax.annotate(
            f"door {i + 1}",
            door.marker_centre,
            xytext=(3, 3),
            textcoords="offset points",
            fontsize=7,
            color="teal",
        )
    sx, sy, theta = maze.start
    ax.add_patch(
        FancyArrow(
            sx,
            sy,
            0.5 * math.cos(theta),
            0.5 * math.sin(theta),
            width=0.08,
            color="tab:green",
            length_includes_head=True,
        )
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def maze_figure(
    geometry: Mapping[str, Any],
    trajectories: Sequence[Trajectory] = (),
    title: str | None = None,
) -> Figure:
    """A maze with robot trajectories, from the native ``Maze.geometry()`` read by
    :func:`idiorust.viz.maze.read_geometry`: walls (each wall's rectangle, square ends
    included), boxes, polygons and discs, doors with their opening (dashed), their cyan
    marker square and their closing wall (dotted outline), the start (an arrow)."""
    xmin, ymin, xmax, ymax = read_geometry(geometry).bounds
    w, h = xmax - xmin, ymax - ymin
    width = 8.0
    fig = new_figure(width, max(2.5, min(10.0, width * h / w + 0.8)))
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.12, top=0.9)
    ax = fig.add_subplot()
    draw_maze(ax, geometry)
    for label, x, y in trajectories:
        xs, ys = np.asarray(x, float), np.asarray(y, float)
        (line,) = ax.plot(xs, ys, lw=0.8, alpha=0.85, label=label)
        if xs.size:  # where the run ended
            ax.plot(xs[-1:], ys[-1:], ls="none", marker="o", ms=4, color=line.get_color())
    if trajectories:
        ax.legend(loc="best", fontsize=7, framealpha=0.85)
    if title:
        ax.set_title(title)
    return fig


def plot_maze(
    geometry: Mapping[str, Any],
    path: str | Path,
    trajectories: Sequence[Trajectory] = (),
    title: str | None = None,
    formats: Sequence[str] | None = None,
) -> list[Path]:
    return save_figure(maze_figure(geometry, trajectories, title), path, formats)


# -- per-system distributions ---------------------------------------------------------------

_METRIC_LABELS = {"T": "T (s)", "sigma": "sigma (stalls)", "F": "F"}


def boxplots_figure(frame: pd.DataFrame, world: str) -> Figure:
    """Box plots of T, sigma and F per system of ``world`` (``frame`` needs an ``F`` column,
    see :func:`idiorust.stats.tables.add_fitness`); baselines are drawn grey."""
    rows = frame[frame["world"] == world]
    systems = system_order(list(dict.fromkeys(rows["system"])))
    base: set[str] = (
        set(rows["system"][rows["baseline"].astype(bool)]) if "baseline" in rows.columns else set()
    )
    fig = new_figure(min(15.0, max(7.0, 0.4 * len(systems) * 3)), 3.2)
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.2, top=0.82, wspace=0.25)
    axes = fig.subplots(1, 3)
    for ax, metric in zip(axes, ("T", "sigma", "F"), strict=True):
        data, labels = [], []
        for s in systems:
            values = rows.loc[rows["system"] == s, metric].astype(float).dropna().to_numpy()
            if values.size:
                data.append(values)
                labels.append(s)
        if data:
            parts = ax.boxplot(data, patch_artist=True, widths=0.6)
            for patch, label in zip(parts["boxes"], labels, strict=True):
                patch.set_facecolor("0.8" if label in base else "tab:blue")
                patch.set_alpha(0.6)
            ax.set_xticks(range(1, len(labels) + 1))
            ax.set_xticklabels(labels, rotation=45, fontsize=8)
        ax.set_title(_METRIC_LABELS[metric])
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"{world}: T, sigma and F per system")
    return fig


def plot_boxplots(
    frame: pd.DataFrame, world: str, path: str | Path, formats: Sequence[str] | None = None
) -> list[Path]:
    return save_figure(boxplots_figure(frame, world), path, formats)


# -- concentrations -------------------------------------------------------------------------


def concentrations_figure(log: Mapping[str, np.ndarray], title: str | None = None) -> Figure:
    """Heat map of ``log["concentrations"]`` (iterations x 16) over ``log["t"]``, with alpha
    (``log["alpha"]``, white dots) and beta (argmax of each row, black crosses) marked."""
    conc = np.asarray(log["concentrations"], dtype=float)
    if conc.ndim != 2 or conc.shape[0] == 0:
        raise ValueError(f"concentrations must be a non-empty 2-D array, got shape {conc.shape}")
    n, m = conc.shape
    t = np.asarray(log.get("t", np.arange(n)), dtype=float)
    t0, t1 = (float(t[0]), float(t[-1])) if t.size == n and n > 1 else (0.0, float(n))
    dt = (t1 - t0) / max(n - 1, 1)
    fig = new_figure(9.0, 3.6)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.14, top=0.9)
    ax = fig.add_subplot()
    image = ax.imshow(
        conc.T,
        aspect="auto",
        origin="lower",
        interpolation="nearest",
        extent=(t0 - dt / 2, t1 + dt / 2, -0.5, m - 0.5),
        cmap="viridis",
    )
    fig.colorbar(image, ax=ax, label="concentration")
    times = t if t.size == n else np.arange(n, dtype=float)
    if "alpha" in log:
        ax.plot(
            times,
            np.asarray(log["alpha"]),
            ls="none",
            marker="o",
            ms=2.0,
            mew=0,
            c="white",
            label="alpha",
            rasterized=True,
        )
    ax.plot(
        times,
        conc.argmax(axis=1),
        ls="none",
        marker="x",
        ms=2.5,
        mew=0.6,
        c="black",
        label="beta (argmax)",
        rasterized=True,
    )
    ax.set_xlabel("t (s)")
    ax.set_ylabel("antibody")
    ax.set_yticks(range(m))
    ax.tick_params(axis="y", labelsize=6)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    if title:
        ax.set_title(title)
    return fig


def plot_concentrations(
    log: Mapping[str, np.ndarray],
    path: str | Path,
    title: str | None = None,
    formats: Sequence[str] | None = None,
) -> list[Path]:
    return save_figure(concentrations_figure(log, title), path, formats)


# -- mu rates -------------------------------------------------------------------------------


def mu_rates_figure(frame: pd.DataFrame, world: str) -> Figure:
    """Per system of ``world``: mean mu rate (%) in stall (now; now or previous iteration)
    and free, and the RL success rate (%) of the executed antibody when it differs from alpha
    in stall and free."""
    mech = mechanism_table(frame[frame["world"] == world])
    systems = list(mech["system"])
    x = np.arange(len(systems), dtype=float)
    fig = new_figure(min(15.0, max(7.0, 0.6 * len(systems) * 2)), 3.4)
    fig.subplots_adjust(left=0.07, right=0.99, bottom=0.2, top=0.85, wspace=0.25)
    left, right = fig.subplots(1, 2)
    panels = (
        (
            left,
            (
                ("mu_stall_pct", "stall"),
                ("mu_stall_recent_pct", "stall now/prev"),
                ("mu_free_pct", "free"),
            ),
            "mu rate (%)",
        ),
        (
            right,
            (("rl_success_alt_stall", "stall"), ("rl_success_alt_free", "free")),
            "RL success of executed != alpha (%)",
        ),
    )
    for ax, series, label in panels:
        width = 0.8 / len(series)
        for i, (column, name) in enumerate(series):
            values = np.nan_to_num(mech[column].to_numpy(dtype=float), nan=0.0)
            ax.bar(x + (i - (len(series) - 1) / 2) * width, values, width, label=name)
        ax.set_xticks(x)
        ax.set_xticklabels(systems, rotation=45, fontsize=8)
        ax.set_ylabel(label)
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"{world}: mu in stall vs free, and what the alternatives earn")
    return fig


def plot_mu_rates(
    frame: pd.DataFrame, world: str, path: str | Path, formats: Sequence[str] | None = None
) -> list[Path]:
    return save_figure(mu_rates_figure(frame, world), path, formats)


# -- sweeps ----------------------------------------------------------------------------------


def _value_label(value: float | str) -> str:
    return value if isinstance(value, str) else f"{value:.6g}"


def heatmap_figure(
    values: np.ndarray,
    x_values: Sequence[float | str],
    y_values: Sequence[float | str],
    *,
    x_label: str,
    y_label: str,
    title: str,
    colour_label: str,
    region: tuple[tuple[float, float], tuple[float, float]] | None = None,
    region_label: str = "earlier study's optimal region",
) -> Figure:
    """``values[i, j]`` at ``(x_values[j], y_values[i])`` as a heat map on categorical axes
    (so log-spaced grids get equal cells), each cell annotated. ``region`` = ``((x0, x1),
    (y0, y1))``, inclusive bounds in parameter units: the cells inside it are outlined."""
    from matplotlib.patches import Rectangle

    grid = np.asarray(values, dtype=float)
    fig = new_figure(1.6 + 0.75 * len(x_values), 1.4 + 0.42 * len(y_values))
    fig.subplots_adjust(left=0.14, right=0.95, bottom=0.16, top=0.88)
    ax = fig.add_subplot(1, 1, 1)
    masked = np.ma.masked_invalid(grid)
    image = ax.imshow(masked, origin="lower", aspect="auto", cmap="viridis")
    fig.colorbar(image, ax=ax, label=colour_label)
    ax.set_xticks(range(len(x_values)))
    ax.set_xticklabels([_value_label(v) for v in x_values], fontsize=8)
    ax.set_yticks(range(len(y_values)))
    ax.set_yticklabels([_value_label(v) for v in y_values], fontsize=8)
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    ax.set_title(title, fontsize=10)
    finite = grid[np.isfinite(grid)]
    middle = float(np.mean([finite.min(), finite.max()])) if finite.size else 0.0
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            if math.isfinite(grid[i, j]):
                ax.text(
                    j,
                    i,
                    f"{grid[i, j]:.3g}",
                    ha="center",
                    va="center",
                    fontsize=6,
                    color="white" if grid[i, j] < middle else "black",
                )
    if region is not None:
        (x0, x1), (y0, y1) = region
        tol = 1e-9
        # A region is drawn on numeric axes only (a categorical axis has no range).
        cols = [
            j
            for j, v in enumerate(x_values)
            if not isinstance(v, str) and x0 - tol <= v <= x1 + tol
        ]
        rows = [
            i
            for i, v in enumerate(y_values)
            if not isinstance(v, str) and y0 - tol <= v <= y1 + tol
        ]
        if cols and rows:
            ax.add_patch(
                Rectangle(
                    (min(cols) - 0.5, min(rows) - 0.5),
                    max(cols) - min(cols) + 1,
                    max(rows) - min(rows) + 1,
                    fill=False,
                    edgecolor="red",
                    linewidth=2.0,
                    label=region_label,
                )
            )
            ax.legend(loc="upper left", bbox_to_anchor=(0.0, 1.13), fontsize=7, frameon=False)
    return fig


def plot_heatmap(
    path: str | Path,
    values: np.ndarray,
    x_values: Sequence[float | str],
    y_values: Sequence[float | str],
    formats: Sequence[str] | None = None,
    **options: Any,
) -> list[Path]:
    """:func:`heatmap_figure` saved with :func:`save_figure`."""
    return save_figure(heatmap_figure(values, x_values, y_values, **options), path, formats)


# -- mechanisms ------------------------------------------------------------------------------


def _require(frame: pd.DataFrame, columns: Sequence[str], what: str) -> None:
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ConfigError(f"{what}: the table has no column(s) {missing}")


def rank_histogram_figure(table: pd.DataFrame, *, title: str | None = None) -> Figure:
    """Where the alternatives to alpha rank in S1, per system: ``table`` is
    ``analysis.pool_alternative_ranks(tables, by=["system"])``. One panel per condition; at
    each S1 rank 2..16 one bar per system, the share of that system's alternatives (in that
    condition) at that rank; on a twin axis each system's RL success rate per rank as markers
    (a rank with nothing scored has none)."""
    _require(table, ("system", "condition", "rank", "share", "success_rate"), "rank histogram")
    systems = list(dict.fromkeys(table["system"]))
    if not systems:
        raise ConfigError("rank histogram: the table has no rows")
    ranks = np.arange(2, N_ANTIBODIES + 1)
    fig = new_figure(15.0, 3.8)
    fig.subplots_adjust(left=0.05, right=0.95, bottom=0.2, top=0.84, wspace=0.35)
    axes = fig.subplots(1, len(CONDITIONS))
    width = 0.8 / len(systems)
    colours = [f"C{i % 10}" for i in range(len(systems))]
    twins = [ax.twinx() for ax in axes]
    for ax, twin, condition in zip(axes, twins, CONDITIONS, strict=True):
        for i, (system, colour) in enumerate(zip(systems, colours, strict=True)):
            rows = table[(table["system"] == system) & (table["condition"] == condition)]
            by_rank = rows.set_index("rank")
            share = by_rank["share"].reindex(ranks).to_numpy(dtype=float)
            rate = by_rank["success_rate"].reindex(ranks).to_numpy(dtype=float)
            x = ranks + (i - (len(systems) - 1) / 2) * width
            ax.bar(x, np.nan_to_num(share, nan=0.0), width, color=colour, label=system)
            twin.plot(
                x,
                rate,
                ls="none",
                marker="D",
                ms=3.5,
                mec="black",
                mew=0.4,
                color=colour,
                label=f"{system} RL success",
            )
        ax.set_xticks(ranks)
        ax.tick_params(axis="x", labelsize=7)
        ax.set_xlabel("S1 rank of the executed alternative")
        ax.set_ylabel("share of the alternatives")
        twin.set_ylim(0.0, 1.05)
        twin.set_ylabel("RL success rate (markers)")
        ax.set_title(condition)
        ax.grid(axis="y", alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    marks, mark_labels = twins[0].get_legend_handles_labels()
    axes[-1].legend(handles + marks, labels + mark_labels, fontsize=7, loc="upper right")
    fig.suptitle(title or "S1 rank of the alternatives to alpha, and their RL success")
    return fig


def plot_rank_histogram(
    table: pd.DataFrame,
    path: str | Path,
    *,
    title: str | None = None,
    formats: Sequence[str] | None = None,
) -> list[Path]:
    return save_figure(rank_histogram_figure(table, title=title), path, formats)


def cycle_timeline_figure(
    runs: Sequence[tuple[str, Mapping[str, np.ndarray]]],
    *,
    k: int = 5,
    lock_k: int = 20,
    title: str | None = None,
) -> Figure:
    """One lane per labelled run over simulated time ``t``: every stall onset a grey tick,
    the repeated onsets (``analysis.limit_cycles(log, k)["repeated_rows"]``) red ticks, and
    the lock-ins (``analysis.lock_ins(log, lock_k)``) shaded bars from the first locked row's
    ``t`` to the last's plus one control interval (``analysis.time_step``)."""
    if not runs:
        raise ConfigError("cycle timeline: no runs to draw")
    fig = new_figure(10.0, 1.2 + 0.45 * len(runs))
    fig.subplots_adjust(left=0.14, right=0.98, bottom=0.3 if len(runs) < 3 else 0.15, top=0.85)
    ax = fig.add_subplot()
    labels = []
    for lane, (label, log) in enumerate(runs):
        step = time_step(log)  # checks 't' (a one-row log has no step: spans of width 0)
        step = 0.0 if math.isnan(step) else step
        t = np.asarray(log["t"], dtype=float)
        onsets = np.flatnonzero(stall_onsets(log))
        cycles = limit_cycles(log, k)
        locks = lock_ins(log, lock_k)
        y = float(len(runs) - 1 - lane)
        spans = [
            (float(t[s]), float(t[s + n - 1] - t[s] + step))
            for s, n in zip(locks["starts"], locks["lengths"], strict=True)
        ]
        if spans:
            ax.broken_barh(
                spans,
                (y - 0.35, 0.7),
                facecolors="tab:orange",
                alpha=0.35,
                label=f"lock-in (> {lock_k} rows)" if lane == 0 else None,
                gid=f"lock-ins {label}",
            )
        ax.plot(
            t[onsets],
            np.full(onsets.size, y),
            ls="none",
            marker="|",
            ms=12,
            mew=1.0,
            color="0.45",
            label="stall onset" if lane == 0 else None,
        )
        repeated = cycles["repeated_rows"]
        ax.plot(
            t[repeated],
            np.full(repeated.size, y),
            ls="none",
            marker="|",
            ms=12,
            mew=1.6,
            color="tab:red",
            label=f"repeated onset (within {k})" if lane == 0 else None,
        )
        labels.append(label)
    ax.set_yticks(range(len(runs)))
    ax.set_yticklabels(labels[::-1], fontsize=8)
    ax.set_ylim(-0.6, len(runs) - 0.4)
    ax.set_xlabel("t (s)")
    ax.grid(axis="x", alpha=0.3)
    # Lanes after the first carry no labels: one legend entry per kind.
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, 1.2), ncol=3, fontsize=7, frameon=False)
    if title:
        fig.suptitle(title, x=0.98, ha="right", fontsize=10)
    return fig


def plot_cycle_timeline(
    runs: Sequence[tuple[str, Mapping[str, np.ndarray]]],
    path: str | Path,
    *,
    k: int = 5,
    lock_k: int = 20,
    title: str | None = None,
    formats: Sequence[str] | None = None,
) -> list[Path]:
    return save_figure(cycle_timeline_figure(runs, k=k, lock_k=lock_k, title=title), path, formats)


def forest_figure(
    effects: pd.DataFrame,
    *,
    estimate: str = "a12",
    low: str = "a12_low",
    high: str = "a12_high",
    label: str = "label",
    group: str | None = None,
    reference: float = 0.5,
    xlabel: str = "A12",
    title: str | None = None,
) -> Figure:
    """A forest plot: one row per effect (top to bottom in table order, or grouped by
    ``group`` in order of first appearance, a colour per group and a line between groups),
    a point at ``estimate`` with a horizontal interval from ``low`` to ``high`` (a point only
    when either bound is NaN), and a vertical dotted line at ``reference``."""
    needed = [label, estimate, low, high] + ([group] if group is not None else [])
    _require(effects, needed, "forest")
    if len(effects) == 0:
        raise ConfigError("forest: the table has no rows")
    frame = effects.reset_index(drop=True)
    groups: list[Any] = list(dict.fromkeys(frame[group])) if group is not None else [None]
    height = 1.3 + 0.28 * len(frame)
    fig = new_figure(7.5, height)
    # Fixed margins in inches (x label below, title above), whatever the number of rows.
    fig.subplots_adjust(
        left=0.3,
        right=0.97 if group is None else 0.84,
        bottom=0.55 / height,
        top=1.0 - 0.4 / height,
    )
    ax = fig.add_subplot()
    ax.axvline(reference, ls=":", color="0.3", lw=1.0, gid="reference")
    y = float(len(frame))
    ticks: list[float] = []
    names: list[str] = []
    for g_index, value in enumerate(groups):
        rows = frame if group is None else frame[frame[group] == value]
        colour = f"C{g_index % 10}"
        ys = y - np.arange(1, len(rows) + 1, dtype=float)
        est = rows[estimate].to_numpy(dtype=float)
        lo = rows[low].to_numpy(dtype=float)
        hi = rows[high].to_numpy(dtype=float)
        if np.any(lo > hi):
            bad = rows[label].to_numpy()[np.flatnonzero(lo > hi)[0]]
            raise ConfigError(f"forest: row {bad!r} has {low} > {high}")
        both = np.isfinite(lo) & np.isfinite(hi)
        if both.any():
            ax.hlines(ys[both], lo[both], hi[both], color=colour, lw=1.4, gid="intervals")
        ax.plot(
            est,
            ys,
            ls="none",
            marker="o",
            ms=4.5,
            color=colour,
            label=None if group is None else str(value),
        )
        ticks.extend(ys)
        names.extend(str(v) for v in rows[label])
        y -= len(rows)
        if group is not None and g_index < len(groups) - 1:
            ax.axhline(y - 0.5, color="0.7", lw=0.6, gid="separator")
    ax.set_yticks(ticks)
    ax.set_yticklabels(names, fontsize=8)
    ax.set_ylim(-0.5, len(frame) - 0.5)
    ax.set_xlabel(xlabel)
    ax.grid(axis="x", alpha=0.3)
    if group is not None:
        # Outside the axes: intervals may reach any corner.
        ax.legend(
            fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), title=group, title_fontsize=7
        )
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def plot_forest(
    effects: pd.DataFrame,
    path: str | Path,
    *,
    formats: Sequence[str] | None = None,
    **options: Any,
) -> list[Path]:
    """:func:`forest_figure` saved with :func:`save_figure`."""
    return save_figure(forest_figure(effects, **options), path, formats)


def concentration_use_figure(
    log: Mapping[str, np.ndarray],
    *,
    decay: float = 0.9,
    antibodies: Sequence[int] | None = None,
    title: str | None = None,
) -> Figure:
    """I_D's concentrations against use (an I_D log only). Left: each chosen antibody's
    ``concentrations`` column against its ``analysis.usage_trace(log, decay)`` (one scatter
    per antibody, its Pearson r in the legend); right: the same antibodies' concentrations
    over ``t``. ``antibodies`` defaults to the four most executed (ties to the lowest
    index)."""
    table = concentration_vs_use(log, decay)  # refuses a log without concentrations
    conc = np.asarray(log["concentrations"], dtype=float)
    trace = usage_trace(log, decay)
    if antibodies is None:
        order = sorted(range(N_ANTIBODIES), key=lambda i: (-int(table["uses"][i]), i))
        chosen = order[:4]
    else:
        chosen = [int(a) for a in antibodies]
        if not chosen:
            raise ConfigError("concentration use: antibodies is empty")
        bad = [a for a in chosen if not 0 <= a < N_ANTIBODIES]
        if bad:
            raise ConfigError(f"concentration use: antibodies {bad} outside 0..{N_ANTIBODIES - 1}")
        if len(set(chosen)) != len(chosen):
            raise ConfigError(f"concentration use: antibodies {chosen} repeat one")
    t = np.asarray(log["t"], dtype=float)
    fig = new_figure(11.0, 3.8)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.14, top=0.86, wspace=0.25)
    left, right = fig.subplots(1, 2)
    for i, antibody in enumerate(chosen):
        colour = f"C{i % 10}"
        r = float(table["correlation"][antibody])
        name = f"antibody {antibody}"
        left.scatter(
            trace[:, antibody],
            conc[:, antibody],
            s=5,
            alpha=0.5,
            color=colour,
            label=f"{name} (r = {r:.2f})" if math.isfinite(r) else f"{name} (r undefined)",
            rasterized=True,
        )
        right.plot(t, conc[:, antibody], lw=0.8, color=colour, label=name)
    left.set_xlabel(f"usage trace (decay {decay:g})")
    left.set_ylabel("concentration")
    left.set_title("concentration against past use", fontsize=9)
    right.set_xlabel("t (s)")
    right.set_ylabel("concentration")
    right.set_title("concentration over time", fontsize=9)
    for ax in (left, right):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(title)
    return fig


def plot_concentration_use(
    log: Mapping[str, np.ndarray],
    path: str | Path,
    *,
    decay: float = 0.9,
    antibodies: Sequence[int] | None = None,
    title: str | None = None,
    formats: Sequence[str] | None = None,
) -> list[Path]:
    return save_figure(
        concentration_use_figure(log, decay=decay, antibodies=antibodies, title=title),
        path,
        formats,
    )


def grouped_bars_figure(
    frame: pd.DataFrame,
    *,
    x: str,
    value: str,
    group: str = "system",
    ylabel: str | None = None,
    title: str | None = None,
) -> Figure:
    """One bar per ``group`` value at every ``x`` value, of height ``value`` (a breakdown:
    seconds per course segment and system, T per paratope and system, ...). Missing
    combinations are gaps; groups keep their order of appearance."""
    for column in (x, value, group):
        if column not in frame.columns:
            raise ConfigError(f"grouped bars: missing column {column!r}")
    if frame.empty:
        raise ConfigError("grouped bars: no rows")
    xs = list(dict.fromkeys(frame[x].tolist()))
    groups = list(dict.fromkeys(frame[group].tolist()))
    fig = new_figure(max(6.0, 0.6 * len(xs) * max(1, len(groups)) / 3 + 3), 3.6)
    fig.subplots_adjust(left=0.09, right=0.82, bottom=0.15, top=0.87)
    ax = fig.add_subplot(1, 1, 1)
    width = 0.8 / len(groups)
    positions = np.arange(len(xs), dtype=float)
    for k, name in enumerate(groups):
        rows = frame[frame[group] == name]
        heights = {key: float(v) for key, v in zip(rows[x], rows[value], strict=True)}
        at = [i for i, key in enumerate(xs) if key in heights]
        ax.bar(
            positions[at] - 0.4 + width * (k + 0.5),
            [heights[xs[i]] for i in at],
            width=width,
            color=f"C{k % 10}",
            label=str(name),
        )
    ax.set_xticks(positions)
    ax.set_xticklabels([str(v) for v in xs])
    ax.set_xlabel(x)
    ax.set_ylabel(ylabel if ylabel is not None else value)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if title:
        ax.set_title(title)
    return fig


def memory_weight_figure(
    log: Mapping[str, np.ndarray],
    *,
    b: float = PAPER_B,
    k2: float = PAPER_K2,
    title: str | None = None,
) -> Figure:
    """I_D's concentration memory over one run (an I_D full log): the weight of the carried
    term ``(1 - k2) C`` against ``b Sg`` in Eq. (11) per iteration (log scale), with the
    iterations where beta differs from argmax(Sg), i.e. where the memory decided, marked
    (``analysis.concentration_memory``)."""
    memory = concentration_memory(log, b=b, k2=k2)
    t = np.asarray(log["t"], dtype=float)
    weight = np.asarray(memory["weight"], dtype=float)
    decided = np.asarray(log["executed"]) != np.argmax(np.asarray(log["sg"]), axis=1)
    fig = new_figure(10.0, 3.4)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.16, top=0.86)
    ax = fig.add_subplot(1, 1, 1)
    finite = np.isfinite(weight) & (weight > 0)
    ax.plot(t[finite], weight[finite], lw=0.7, color="C0", label="(1 - k2) |C| / (b |Sg|)")
    if decided.any():
        ax.plot(
            t[decided & finite],
            weight[decided & finite],
            "o",
            ms=4,
            color="C3",
            label=f"memory decided ({int(decided.sum())} of {t.size})",
        )
    ax.set_yscale("log")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("weight of the memory")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(
        title
        if title
        else f"median weight {memory['weight_median']:.3g}, memory share "
        f"{memory['memory_share']:.2%}",
        fontsize=9,
    )
    return fig


# -- screening and calibration ---------------------------------------------------------------


def mu_sigma_figure(morris: pd.DataFrame, outputs: Mapping[str, str]) -> Figure:
    """Morris's mu*-sigma plane, one panel per output of ``morris`` (columns ``output``,
    ``factor``, ``mu_star``, ``sigma``, ``noise_floor``, ``influential``): each factor a
    point, named when influential; the noise floor a dashed line."""
    _require(
        morris, ("output", "factor", "mu_star", "sigma", "noise_floor", "influential"), "mu-sigma"
    )
    names = [n for n in outputs if (morris["output"] == n).any()]
    if not names:
        raise ConfigError("mu-sigma: no rows")
    fig = new_figure(4.0 * len(names), 4.0)
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.14, top=0.86, wspace=0.3)
    for k, name in enumerate(names):
        rows = morris[morris["output"] == name]
        ax = fig.add_subplot(1, len(names), k + 1)
        hot = rows["influential"].astype(bool)
        ax.scatter(rows.loc[~hot, "mu_star"], rows.loc[~hot, "sigma"], s=14, color="0.6")
        ax.scatter(rows.loc[hot, "mu_star"], rows.loc[hot, "sigma"], s=18, color="C3")
        for factor, x, y in zip(
            rows.loc[hot, "factor"], rows.loc[hot, "mu_star"], rows.loc[hot, "sigma"], strict=True
        ):
            ax.annotate(str(factor), (float(x), float(y)), fontsize=6)
        ax.axvline(float(rows["noise_floor"].iloc[0]), color="0.3", ls="--", lw=0.8)
        ax.set_xlabel("mu*")
        ax.set_ylabel("sigma")
        ax.set_title(f"{name}\n{outputs[name]}", fontsize=7)
        ax.grid(alpha=0.3)
    return fig


def history_figure(trials: pd.DataFrame, title: str | None = None) -> Figure:
    """A calibration's history: each trial's value (``number``, ``value``, ``fit``; pruned
    trials at their last reported value, ``state``), the best so far as a line per fit."""
    _require(trials, ("fit", "number", "value", "state"), "history")
    fits = list(dict.fromkeys(trials["fit"].tolist()))
    if not fits:
        raise ConfigError("history: no trials")
    fig = new_figure(4.0 * len(fits), 3.6)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.14, top=0.84, wspace=0.3)
    for k, fit in enumerate(fits):
        rows = trials[trials["fit"] == fit].sort_values("number")
        ax = fig.add_subplot(1, len(fits), k + 1)
        done = rows[rows["state"] == "COMPLETE"]
        pruned = rows[rows["state"] != "COMPLETE"]
        ax.scatter(pruned["number"], pruned["value"], s=8, color="0.7", label="pruned")
        ax.scatter(done["number"], done["value"], s=12, color="C0", label="complete")
        if len(done):
            ax.plot(done["number"], done["value"].cummin(), color="C3", lw=1.2, label="best")
        ax.set_xlabel("trial")
        ax.set_ylabel("distance")
        ax.set_yscale("log")
        ax.set_title(str(fit), fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    if title:
        fig.suptitle(title, fontsize=9)
    return fig


def parallel_figure(
    points: pd.DataFrame, axes: Sequence[tuple[str, Sequence[str] | tuple[float, float, bool]]]
) -> Figure:
    """Parallel coordinates of calibration points (``value`` the distance, one column per
    axis): an axis is ``(name, levels)`` for a categorical factor or ``(name, (low, high,
    log))`` for a numeric one, drawn on [0, 1]; the lines coloured by distance, the best
    darkest and on top."""
    _require(points, ("value", *(a for a, _ in axes)), "parallel coordinates")
    if points.empty or not axes:
        raise ConfigError("parallel coordinates: no points or no axes")
    import matplotlib

    fig = new_figure(max(6.0, 0.75 * len(axes) + 2.0), 4.0)
    fig.subplots_adjust(left=0.05, right=0.9, bottom=0.25, top=0.92)
    ax = fig.add_subplot(1, 1, 1)
    columns = []
    for name, scale in axes:
        values = points[name]
        if isinstance(scale, tuple) and len(scale) == 3 and not isinstance(scale[0], str):
            low, high, log = float(scale[0]), float(scale[1]), bool(scale[2])
            v = values.astype(float).to_numpy()
            if log:
                u = (np.log(np.maximum(v, low)) - np.log(low)) / (np.log(high) - np.log(low))
            else:
                u = (v - low) / (high - low) if high > low else np.zeros_like(v)
        else:
            levels = [str(x) for x in scale]
            u = np.array([levels.index(str(x)) / max(1, len(levels) - 1) for x in values])
        columns.append(u)
    grid = np.column_stack(columns)
    value = points["value"].astype(float).to_numpy()
    order = np.argsort(-value)
    finite = value[np.isfinite(value)]
    low, high = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    cmap = matplotlib.colormaps["viridis"]
    xs = np.arange(len(axes))
    for i in order:
        shade = (value[i] - low) / (high - low) if high > low else 0.0
        ax.plot(xs, grid[i], color=cmap(float(shade)), lw=0.8, alpha=0.7)
    ax.set_xticks(xs)
    ax.set_xticklabels([a for a, _ in axes], rotation=60, ha="right", fontsize=7)
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("position in the factor's range")
    norm = matplotlib.colors.Normalize(vmin=low, vmax=high)
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="distance")
    return fig
