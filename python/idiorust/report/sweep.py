"""The outputs of a parameter sweep: ``runs.csv``, ``cells.csv``, the heat maps and
``report.md`` (the earlier study's optimal region, its ~20 % idiotypic difference rate and the
b axis, on (b, k1) grids).

F uses one phi for the whole sweep (mean T / mean sigma over all its runs, the definition of
:func:`idiorust.stats.tables.fitness`), so F is comparable across cells.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
import pandas as pd

from idiorust._utils.markdown import fixed, md_table
from idiorust.build import build_line
from idiorust.paper import (
    ABOUT_TOLERANCE,
    EARLIER_OPTIMAL_B,
    EARLIER_OPTIMAL_K1,
    ID_DIFFERENCE_RATE,
    SIGNIFICANCE_LEVEL,
)
from idiorust.plan.plans import split_runs
from idiorust.plan.sweep import (
    NETWORK_PARAMS,
    AxisValue,
    SweepSpec,
    axis_text,
    axis_value,
    cell_label,
)
from idiorust.stats.tables import fitness, one_tailed_test
from idiorust.viz.plots import new_figure, plot_heatmap, save_figure

__all__ = [
    "SweepResult",
    "add_sweep_fitness",
    "cell_table",
    "region_findings",
    "render_sweep_report",
    "summary_lines",
    "write_sweep_outputs",
]


@dataclass(frozen=True)
class SweepResult:
    """What :func:`sweep` returns: the per-run and per-cell tables, the files written, and
    how many runs were executed and reused from the store."""

    spec: SweepSpec
    runs: pd.DataFrame
    cells: pd.DataFrame
    phi: float
    executed: int
    reused: int
    files: dict[str, Path]


def add_sweep_fitness(frame: pd.DataFrame) -> tuple[pd.DataFrame, float]:
    """F per run with one phi over the whole sweep (:func:`idiorust.stats.tables.fitness` over all
    its runs: phi = mean T / mean sigma; mean sigma 0: F = T / 2 and phi NaN)."""
    out = frame.copy()
    phi, f, _ = fitness(out["T"].to_numpy(dtype=float), out["sigma"].to_numpy(dtype=float))
    out["F"] = f
    return out, phi


def _in_region(b: float, k1: float) -> bool:
    tol = 1e-9
    return (
        EARLIER_OPTIMAL_B[0] - tol <= b <= EARLIER_OPTIMAL_B[1] + tol
        and EARLIER_OPTIMAL_K1[0] - tol <= k1 <= EARLIER_OPTIMAL_K1[1] + tol
    )


def cell_table(spec: SweepSpec, runs: pd.DataFrame) -> pd.DataFrame:
    """One row per cell: its parameter values, runs, completion %, mean and s.d. of T, sigma
    and F, the mean mu rate in percent (for I_D: the idiotypic difference rate) overall, in
    stall (stalled now), in stall now or at the previous iteration, and free, the stall share,
    and ``in_region`` (inside the earlier study's optimal region; (b, k1) sweeps only)."""
    rows = []
    for cell, group in runs.groupby("cell", sort=True):
        first = group.iloc[0]
        row: dict[str, Any] = {"cell": int(str(cell))}
        for name in spec.axis_names:
            row[name] = axis_value(name, first[name])
        row["label"] = cell_label({n: axis_value(n, first[n]) for n in spec.axis_names})
        row["runs"] = int(group.shape[0])
        row["completed_pct"] = 100.0 * float(group["completed"].astype(float).mean())
        for metric in ("T", "sigma", "F"):
            row[f"{metric}_mean"] = float(group[metric].astype(float).mean())
            row[f"{metric}_sd"] = float(group[metric].astype(float).std(ddof=1))
        for column, out in (
            ("mu_rate", "mu_pct"),
            ("mu_rate_stall", "mu_stall_pct"),
            ("mu_rate_stall_recent", "mu_stall_recent_pct"),
            ("mu_rate_free", "mu_free_pct"),
            ("stall_share", "stall_share_pct"),
        ):
            row[out] = 100.0 * float(group[column].astype(float).mean())
        if {"b", "k1"} <= set(spec.axis_names):
            row["in_region"] = _in_region(row["b"], row["k1"])
        rows.append(row)
    return pd.DataFrame(rows)


def _grid(
    cells: pd.DataFrame, x: str, y: str, column: str
) -> tuple[Any, list[AxisValue], list[AxisValue]]:
    xs = sorted({axis_value(x, v) for v in cells[x]})
    ys = sorted({axis_value(y, v) for v in cells[y]})
    grid = np.full((len(ys), len(xs)), np.nan)
    means = cells.groupby([y, x], sort=True)[column].mean()  # averaged over any other axes
    for pair, value in means.items():
        yv, xv = cast(tuple[object, object], pair)
        grid[ys.index(axis_value(y, yv)), xs.index(axis_value(x, xv))] = float(value)
    return grid, xs, ys


def _plots(spec: SweepSpec, cells: pd.DataFrame, out: Path) -> dict[str, Path]:
    files: dict[str, Path] = {}
    names = spec.axis_names
    metrics = (("F_mean", "mean F", "F"), ("mu_pct", "mu rate (%)", "mu"))
    if spec.system == "ID":
        metrics = (metrics[0], ("mu_pct", "idiotypic difference rate (%)", "mu"))
    if len(names) >= 2:
        x, y = ("b", "k1") if {"b", "k1"} <= set(names) else (names[0], names[1])
        region = (EARLIER_OPTIMAL_B, EARLIER_OPTIMAL_K1) if (x, y) == ("b", "k1") else None
        others = [n for n in names if n not in (x, y)]
        note = f" (mean over {', '.join(others)})" if others else ""
        for column, label, stem in metrics:
            grid, xs, ys = _grid(cells, x, y, column)
            paths = plot_heatmap(
                out / f"heatmap-{stem}",
                grid,
                xs,
                ys,
                x_label=x,
                y_label=y,
                title=f"{spec.system} on {spec.maze}: {label}{note}",
                colour_label=label,
                region=region,
            )
            for p in paths:
                files[p.name] = p
    else:
        (x,) = names
        fig = new_figure(8.0, 3.2)
        fig.subplots_adjust(left=0.08, right=0.98, bottom=0.16, top=0.88, wspace=0.25)
        for i, (column, label, _) in enumerate(metrics):
            ax = fig.add_subplot(1, 2, i + 1)
            ax.plot(cells[x], cells[column], marker="o")
            ax.set_xlabel(x)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        fig.suptitle(f"{spec.system} on {spec.maze}: sweep over {x}")
        for p in save_figure(fig, out / f"sweep-{x}"):
            files[p.name] = p
    return files


def _pct(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.1f}%"


def region_findings(spec: SweepSpec, runs: pd.DataFrame, cells: pd.DataFrame) -> list[str]:
    """The report's paragraphs on the earlier study's optimal region, its ~20 % rate and the
    b axis; empty unless the sweep has both ``b`` and ``k1`` axes."""
    if not {"b", "k1"} <= set(spec.axis_names) or cells.empty:
        return []
    (b0, b1), (k0, k1) = EARLIER_OPTIMAL_B, EARLIER_OPTIMAL_K1
    region = f"b {b0:g}..{b1:g}, k1 {k0:g}..{k1:g}"
    inside_cells = cells[cells["in_region"]]
    outside_cells = cells[~cells["in_region"]]
    mask = np.array([_in_region(b, k) for b, k in zip(runs["b"], runs["k1"], strict=True)])
    out: list[str] = []
    if inside_cells.empty:
        return [f"**Optimal region** ({region}): no cell of this grid lies inside it."]
    best = cells.sort_values(["F_mean", "cell"]).iloc[0]
    test = one_tailed_test(runs.loc[~mask, "F"], runs.loc[mask, "F"], equal_var=False)
    reason = f"; {test.reason}" if test.reason else ""
    if not test.available:
        verdict = "inconclusive"
    elif test.level >= SIGNIFICANCE_LEVEL:
        verdict = "holds"
    elif best["in_region"]:
        verdict = "inconclusive"
    else:
        verdict = "does not hold"
    out.append(
        f"**Optimal region ({region}): {verdict}.** Mean F inside the region "
        f"{fixed(float(inside_cells['F_mean'].mean()))} ({len(inside_cells)} cells, "
        f"{int(mask.sum())} runs) against {fixed(float(outside_cells['F_mean'].mean()))} "
        f"outside; Welch's one-tailed test that the runs outside are worse: level "
        f"{fixed(test.level)}% (holds at >= {SIGNIFICANCE_LEVEL:g}%; does not hold if the "
        f"region's best cell is not the grid's best and the level is below that{reason}). "
        f"The best cell by mean F is {best['label']} (F {fixed(float(best['F_mean']))}), "
        f"{'inside' if best['in_region'] else 'outside'} the region; the region's best cell "
        f"ranks {int(cells['F_mean'].rank(method='min')[inside_cells.index].min())} of "
        f"{len(cells)}."
    )
    rate_in = float(inside_cells["mu_pct"].mean())
    lo, hi = float(inside_cells["mu_pct"].min()), float(inside_cells["mu_pct"].max())
    stall_in = float(inside_cells["mu_stall_pct"].mean())
    holds = math.isfinite(rate_in) and abs(rate_in - ID_DIFFERENCE_RATE) <= ABOUT_TOLERANCE
    what = "idiotypic difference rate" if spec.system == "ID" else "mu rate"
    out.append(
        f"**~{ID_DIFFERENCE_RATE:g}% {what} in the region: "
        f"{'holds' if holds else 'does not hold'}** (within {ABOUT_TOLERANCE:g} points): "
        f"{_pct(rate_in)} on average over the region's cells (range {_pct(lo)}..{_pct(hi)}), "
        f"{_pct(stall_in)} in stall."
    )
    # The b axis: how much the rate moves along b (b >= 10) against along k1.
    big_b = cells[cells["b"] >= 10.0]
    if big_b["b"].nunique() >= 2 and cells["k1"].nunique() >= 2:
        along_b = big_b.groupby("k1")["mu_pct"].agg(lambda s: s.max() - s.min()).mean()
        along_k1 = cells.groupby("b")["mu_pct"].agg(lambda s: s.max() - s.min()).mean()
        f_along_b = big_b.groupby("k1")["F_mean"].agg(lambda s: s.max() - s.min()).mean()
        f_along_k1 = cells.groupby("b")["F_mean"].agg(lambda s: s.max() - s.min()).mean()
        per_b = cells.groupby("b")["mu_pct"].mean()
        listing = ", ".join(f"b={b:g}: {v:.1f}%" for b, v in per_b.items())
        flat = along_b < 0.5 * along_k1
        out.append(
            f"**The b axis {'is flat' if flat else 'is not flat'} above b = 10** (flat: b moves "
            f"the rate less than half as much as k1 does): across "
            f"b >= 10 the {what} moves by {fixed(float(along_b))} points on average at fixed "
            f"k1, against {fixed(float(along_k1))} points across k1 at fixed b (mean F: "
            f"{fixed(float(f_along_b))} vs {fixed(float(f_along_k1))}). Mean {what} per b "
            f"(over k1): {listing}. Expected: with concentrations rescaled to total N, b * Sg "
            "dominates the memory term once b exceeds about 10, so k1 should move the rate far "
            "more than b (a numpy check of the network alone: 12-13% for every b from 10 to "
            "320, 18% at b = 5)."
        )
    return out


def render_sweep_report(
    spec: SweepSpec,
    runs: pd.DataFrame,
    cells: pd.DataFrame,
    *,
    phi: float,
    executed: int,
    reused: int,
    files: Mapping[str, Path],
    meta: Mapping[str, str] | None = None,
) -> str:
    lines = [f"# Sweep: {spec.system} on {spec.maze}", ""]
    header = {
        "Sweep": str(spec.name),
        "Axes": "; ".join(
            f"{n} = {', '.join(axis_text(v) for v in vals)}" for n, vals in spec.axes
        ),
        "Cells": str(spec.cell_count()),
        "Runs per cell": f"{spec.runs} over {', '.join(spec.paratopes)} "
        f"({' + '.join(map(str, split_runs(spec.runs, len(spec.paratopes))))})",
        "Runs": f"{len(runs)} ({executed} executed, {reused} reused from the store)",
        "Fixed parameters": ", ".join(
            f"{k}={axis_text(v)}"
            for k, v in spec.params.as_dict().items()
            if k not in spec.axis_names
        ),
        "phi (whole sweep)": fixed(phi, 3),
        "Build": build_line(),
        **(meta or {}),
    }
    lines += [f"- **{k}**: {v}" for k, v in header.items()]
    ignored = [n for n in spec.axis_names if n in NETWORK_PARAMS and spec.system != "ID"]
    if ignored:
        lines += [
            "",
            f"Note: {', '.join(ignored)} only affect I_D's network; {spec.system} ignores them.",
        ]
    lines += ["", "## Findings", ""]
    findings = region_findings(spec, runs, cells)
    if findings:
        for paragraph in findings:
            lines += [paragraph, ""]
    else:
        lines += ["(The optimal-region checks need both b and k1 axes.)", ""]
    incomplete = int((~runs["completed"].astype(bool)).sum())
    if incomplete:
        lines += [
            f"{incomplete} of {len(runs)} runs did not complete within t_max: their T is "
            "t_max (completion per cell in the table below).",
            "",
        ]
    lines += ["## Cells (best mean F first)", ""]
    ordered = cells.sort_values(["F_mean", "cell"])
    headers = [
        *spec.axis_names,
        "runs",
        "done %",
        "T",
        "sigma",
        "F",
        "F sd",
        "mu %",
        "mu stall %",
        "mu free %",
    ]
    rows = []
    for _, c in ordered.iterrows():
        rows.append(
            [
                *(axis_text(axis_value(n, c[n])) for n in spec.axis_names),
                str(int(c["runs"])),
                fixed(float(c["completed_pct"]), 0),
                fixed(float(c["T_mean"])),
                fixed(float(c["sigma_mean"])),
                fixed(float(c["F_mean"])),
                fixed(float(c["F_sd"])),
                fixed(float(c["mu_pct"])),
                fixed(float(c["mu_stall_pct"])),
                fixed(float(c["mu_free_pct"])),
            ]
        )
    lines += [md_table(headers, rows), ""]
    plots = [p for name, p in files.items() if name.endswith(".png")]
    if plots:
        lines += ["## Plots", ""]
        lines += [f"![{p.stem}]({p.name})" for p in plots]
        lines += [""]
    lines += [
        "Definitions: F = (T + phi sigma) / 2 with one phi over the whole sweep; mu % = the "
        "share of iterations whose executed antibody differs from alpha (for I_D the idiotypic "
        "difference rate), mean over the cell's runs; stall = stalled now; seeds are shared "
        "by every cell (common random numbers).",
        "",
    ]
    return "\n".join(lines)


def write_sweep_outputs(
    spec: SweepSpec,
    frame: pd.DataFrame,
    out: Path,
    *,
    executed: int = 0,
    reused: int = 0,
    make_plots: bool = True,
    meta: Mapping[str, str] | None = None,
) -> SweepResult:
    """Write ``runs.csv``, ``cells.csv``, the plots and ``report.md`` into ``out``."""
    runs, phi = add_sweep_fitness(frame)
    cells = cell_table(spec, runs)
    files: dict[str, Path] = {}
    files["runs.csv"] = out / "runs.csv"
    runs.to_csv(files["runs.csv"], index=False)
    files["cells.csv"] = out / "cells.csv"
    cells.to_csv(files["cells.csv"], index=False)
    if make_plots:
        files.update(_plots(spec, cells, out))
    report = render_sweep_report(
        spec, runs, cells, phi=phi, executed=executed, reused=reused, files=files, meta=meta
    )
    files["report.md"] = out / "report.md"
    files["report.md"].write_text(report, encoding="utf-8")
    return SweepResult(
        spec=spec,
        runs=runs,
        cells=cells,
        phi=phi,
        executed=executed,
        reused=reused,
        files=files,
    )


def summary_lines(result: SweepResult) -> list[str]:
    """The command line's closing lines."""
    best = result.cells.sort_values(["F_mean", "cell"]).iloc[0]
    return [
        f"report: {result.files['report.md']}",
        f"cells: {len(result.cells)}, runs: {len(result.runs)} "
        f"({result.executed} executed, {result.reused} reused)",
        f"best cell by mean F: {best['label']} (F {best['F_mean']:.1f}, mu {best['mu_pct']:.1f}%)",
    ]
