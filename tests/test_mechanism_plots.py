"""The mechanism figures of idiorust.viz.plots (rank histogram, cycle timeline, forest,
concentration against use): their content on crafted input whose answer is known by hand,
rendered to PNG (Agg), on real runs, and their errors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

import idiorust
from idiorust.errors import ConfigError
from idiorust.stats import analysis
from idiorust.viz import plots

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def rendered(files: list[Path]) -> None:
    (png,) = files
    assert png.read_bytes()[:8] == PNG_MAGIC and png.stat().st_size > 1000


def crafted(
    executed: list[int],
    alpha: list[int],
    stalled: list[bool],
    *,
    rank: list[int] | None = None,
    verdict: list[int] | None = None,
    presenting: list[int] | None = None,
) -> dict[str, Any]:
    """A log of len(executed) rows, t stepping by 0.5; stalled_previous follows from
    stalled; an alternative's rank is 2 unless given."""
    n = len(executed)
    stall = np.asarray(stalled, dtype=np.bool_)
    ranks = rank or [1 if e == a else 2 for e, a in zip(executed, alpha, strict=True)]
    return {
        "t": np.arange(n) * 0.5,
        "executed": np.asarray(executed, dtype=np.uint8),
        "alpha": np.asarray(alpha, dtype=np.uint8),
        "rank_executed": np.asarray(ranks, dtype=np.uint8),
        "rl_verdict": np.asarray(verdict or [-1] + [1] * (n - 1), np.int8),
        "stalled": stall,
        "stalled_previous": np.concatenate(([False], stall[:-1])),
        "presenting": np.asarray(presenting or [0] * n, np.uint8),
    }


# -- rank histogram --------------------------------------------------------------------------


def pooled_ranks() -> pd.DataFrame:
    # A: stall rank 2 (count 1, failure); stall_or_previous rank 2 (2, one success); free
    # rank 3 (2, one scored, a success). B: free ranks 2 (success) and 5 (unscored).
    a = analysis.alternative_ranks(
        crafted(
            [4, 5, 5, 0, 4],
            [0] * 5,
            [False, True, False, False, False],
            rank=[3, 2, 2, 1, 3],
            verdict=[-1, 1, 0, 1, 0],
        )
    )
    b = analysis.alternative_ranks(
        crafted([3, 3], [0, 0], [False, False], rank=[2, 5], verdict=[-1, 1])
    )
    return analysis.pool_alternative_ranks(
        [a.assign(system="ID"), b.assign(system="R8")], by=["system"]
    )


def test_rank_histogram_crafted(tmp_path: Path) -> None:
    table = pooled_ranks()
    fig = plots.rank_histogram_figure(table, title="M1")
    panels, twins = fig.axes[:3], fig.axes[3:]
    assert len(fig.axes) == 6
    assert [ax.get_title() for ax in panels] == list(analysis.CONDITIONS)
    for ax, twin in zip(panels, twins, strict=True):
        assert len(ax.patches) == 2 * 15  # a bar per system per rank 2..16
        assert len(twin.lines) == 2 and all(len(line.get_xdata()) == 15 for line in twin.lines)
    free, free_twin = panels[2], twins[2]
    heights = [p.get_height() for p in free.patches]
    # ID's bars first: both free alternatives at rank 3; R8's: one at 2, one at 5
    assert heights[:15] == [0.0, 1.0] + [0.0] * 13
    assert heights[15:] == [0.5, 0.0, 0.0, 0.5] + [0.0] * 11
    id_rate, r8_rate = (np.asarray(line.get_ydata(), float) for line in free_twin.lines)
    assert id_rate[1] == 1.0 and np.isnan(id_rate[0])
    assert r8_rate[0] == 1.0 and np.isnan(r8_rate[3])  # rank 5: unscored
    # R8 has no stall alternative: its stall bars are all 0
    assert all(p.get_height() == 0.0 for p in panels[0].patches[15:])
    assert panels[0].patches[0].get_height() == 1.0
    legend = fig.axes[2].get_legend()
    assert legend is not None
    assert [t.get_text() for t in legend.get_texts()] == [
        "ID",
        "R8",
        "ID RL success",
        "R8 RL success",
    ]
    assert fig.texts[0].get_text() == "M1"
    rendered(plots.plot_rank_histogram(table, tmp_path / "ranks.png"))


def test_rank_histogram_errors() -> None:
    with pytest.raises(ConfigError, match=r"no column\(s\) \['share'\]"):
        plots.rank_histogram_figure(pooled_ranks().drop(columns="share"))
    with pytest.raises(ConfigError, match="'system'"):
        plots.rank_histogram_figure(analysis.pool_alternative_ranks([pooled_ranks()]))
    with pytest.raises(ConfigError, match="no rows"):
        plots.rank_histogram_figure(pooled_ranks().iloc[:0])


# -- cycle timeline --------------------------------------------------------------------------


def cycle_log() -> dict[str, Any]:
    # Onsets at rows 2, 5 and 12 (t = 1.0, 2.5, 6.0), each caused by antibody 7 (not alpha)
    # at rows 1, 4 and 11 from presenting 0b11: 5 repeats 2 within k = 5, 12 does not.
    n = 14
    stalled = [i in (2, 5, 12) for i in range(n)]
    executed = [7 if i in (1, 4, 11) else 1 for i in range(n)]
    presenting = [0b11 if i in (1, 4, 11) else 0 for i in range(n)]
    return crafted(executed, [1] * n, stalled, presenting=presenting)


def test_cycle_timeline_crafted(tmp_path: Path) -> None:
    quiet = crafted([0] * 6, [0] * 6, [False] * 6)
    runs = [("ID seed 1", cycle_log()), ("R8 seed 1", quiet)]
    fig = plots.cycle_timeline_figure(runs, k=5, lock_k=0, title="M1")
    (ax,) = fig.axes
    assert [t.get_text() for t in ax.get_yticklabels()] == ["R8 seed 1", "ID seed 1"]
    onsets, repeated, quiet_onsets, quiet_repeated = ax.lines
    assert list(onsets.get_xdata()) == [1.0, 2.5, 6.0]
    assert list(onsets.get_ydata()) == [1.0, 1.0, 1.0]  # the first run is the top lane
    assert list(repeated.get_xdata()) == [2.5]
    assert len(quiet_onsets.get_xdata()) == 0 and len(quiet_repeated.get_xdata()) == 0
    # lock_k = 0: each one-row run of antibody 7 is a lock-in, one control interval wide
    (spans,) = ax.collections
    boxes = [p.get_extents() for p in spans.get_paths()]
    assert [(b.x0, b.x1) for b in boxes] == [(0.5, 1.0), (2.0, 2.5), (5.5, 6.0)]
    legend = ax.get_legend()
    assert legend is not None
    assert [t.get_text() for t in legend.get_texts()] == [
        "lock-in (> 0 rows)",
        "stall onset",
        "repeated onset (within 5)",
    ]
    # the default lock-in length (20) finds none here; a wider k repeats 12 as well
    wide = plots.cycle_timeline_figure(runs, k=7)
    assert len(wide.axes[0].collections) == 0
    assert list(wide.axes[0].lines[1].get_xdata()) == [2.5, 6.0]
    rendered(plots.plot_cycle_timeline(runs, tmp_path / "cycles.png", lock_k=0))


def test_cycle_timeline_errors() -> None:
    with pytest.raises(ConfigError, match="no runs"):
        plots.cycle_timeline_figure([])
    log = cycle_log()
    del log["t"]
    with pytest.raises(ConfigError, match="missing column 't'"):
        plots.cycle_timeline_figure([("x", log)])
    log = cycle_log()
    del log["presenting"]
    with pytest.raises(ConfigError, match="missing column 'presenting'"):
        plots.cycle_timeline_figure([("x", log)])


# -- forest ----------------------------------------------------------------------------------


def effects() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "label": ["a", "b", "c", "d"],
            "world": ["M1", "M2", "M1", "M2"],
            "a12": [0.7, 0.4, 0.55, 0.3],
            "a12_low": [0.6, 0.3, 0.45, np.nan],
            "a12_high": [0.8, 0.5, 0.65, 0.4],
        }
    )


def test_forest_grouped(tmp_path: Path) -> None:
    fig = plots.forest_figure(effects(), group="world", title="A12 of I_D against R8")
    (ax,) = fig.axes
    # grouped in order of first appearance: M1's a, c, then M2's b, d, top to bottom
    assert [t.get_text() for t in ax.get_yticklabels()] == ["a", "c", "b", "d"]
    assert list(ax.get_yticks()) == [3.0, 2.0, 1.0, 0.0]
    by_gid = {line.get_gid(): line for line in ax.lines if line.get_gid()}
    assert list(by_gid["reference"].get_xdata()) == [0.5, 0.5]
    assert list(by_gid["separator"].get_ydata()) == [1.5, 1.5]
    points = [line for line in ax.lines if not line.get_gid()]
    assert [line.get_label() for line in points] == ["M1", "M2"]
    assert list(points[0].get_xdata()) == [0.7, 0.55]
    assert list(points[1].get_xdata()) == [0.4, 0.3]
    m1, m2 = ax.collections  # d's interval has a NaN bound: drawn as a point only
    assert [seg.tolist() for seg in m1.get_segments()] == [
        [[0.6, 3], [0.8, 3]],
        [[0.45, 2], [0.65, 2]],
    ]
    assert [seg.tolist() for seg in m2.get_segments()] == [[[0.3, 1], [0.5, 1]]]
    assert ax.get_xlabel() == "A12" and ax.get_title() == "A12 of I_D against R8"
    rendered(plots.plot_forest(effects(), tmp_path / "forest.png", group="world"))


def test_forest_ungrouped_and_renamed() -> None:
    frame = effects().rename(columns={"a12": "d", "a12_low": "lo", "a12_high": "hi"})
    fig = plots.forest_figure(
        frame, estimate="d", low="lo", high="hi", reference=0.0, xlabel="mean difference"
    )
    (ax,) = fig.axes
    assert [t.get_text() for t in ax.get_yticklabels()] == ["a", "b", "c", "d"]
    points = [line for line in ax.lines if not line.get_gid()]
    assert len(points) == 1 and list(points[0].get_xdata()) == [0.7, 0.4, 0.55, 0.3]
    assert not [line for line in ax.lines if line.get_gid() == "separator"]
    assert [line.get_xdata()[0] for line in ax.lines if line.get_gid() == "reference"] == [0.0]
    assert len(ax.collections[0].get_segments()) == 3
    assert ax.get_legend() is None and ax.get_xlabel() == "mean difference"


def test_forest_errors() -> None:
    with pytest.raises(ConfigError, match=r"no column\(s\) \['a12_low'\]"):
        plots.forest_figure(effects().drop(columns="a12_low"))
    with pytest.raises(ConfigError, match="'system'"):
        plots.forest_figure(effects(), group="system")
    bad = effects()
    bad.loc[1, "a12_low"] = 0.9
    with pytest.raises(ConfigError, match="row 'b' has a12_low > a12_high"):
        plots.forest_figure(bad)
    with pytest.raises(ConfigError, match="no rows"):
        plots.forest_figure(effects().iloc[:0])


# -- concentration against use ---------------------------------------------------------------


def concentration_log() -> dict[str, Any]:
    # uses: antibody 2 five times, 3 three, 7 two, 9 and 1 once (1 before 9 on the tie)
    executed = np.array([2, 2, 2, 2, 2, 3, 3, 3, 7, 7, 9, 1], np.uint8)
    log: dict[str, Any] = {"t": np.arange(12) * 0.5, "executed": executed}
    conc = np.ones((12, 16))
    conc[:, 2] = 2.0 * analysis.usage_trace(log, 0.9)[:, 2] + 1.0  # linear in use: r = 1
    conc[:, 3] = np.linspace(1.0, 2.0, 12)
    log["concentrations"] = conc
    return log


def test_concentration_use_crafted(tmp_path: Path) -> None:
    log = concentration_log()
    trace = analysis.usage_trace(log, 0.9)
    fig = plots.concentration_use_figure(log, title="ID")
    left, right = fig.axes
    assert len(left.collections) == 4 and len(right.lines) == 4
    labels = [t.get_text() for t in right.get_legend().get_texts()]
    assert labels == ["antibody 2", "antibody 3", "antibody 7", "antibody 1"]
    for scatter, line, antibody in zip(left.collections, right.lines, (2, 3, 7, 1), strict=True):
        offsets = scatter.get_offsets()
        np.testing.assert_array_equal(offsets[:, 0], trace[:, antibody])
        np.testing.assert_array_equal(offsets[:, 1], log["concentrations"][:, antibody])
        np.testing.assert_array_equal(line.get_xdata(), log["t"])
        np.testing.assert_array_equal(line.get_ydata(), log["concentrations"][:, antibody])
    scatter_labels = [t.get_text() for t in left.get_legend().get_texts()]
    assert scatter_labels[0] == "antibody 2 (r = 1.00)"
    assert scatter_labels[2] == "antibody 7 (r undefined)"  # constant concentration
    chosen = plots.concentration_use_figure(log, antibodies=[3], decay=0.5)
    assert len(chosen.axes[0].collections) == 1
    np.testing.assert_array_equal(
        chosen.axes[0].collections[0].get_offsets()[:, 0], analysis.usage_trace(log, 0.5)[:, 3]
    )
    assert chosen.axes[0].get_xlabel() == "usage trace (decay 0.5)"
    rendered(plots.plot_concentration_use(log, tmp_path / "use.png"))


def test_concentration_use_errors() -> None:
    log = concentration_log()
    log["concentrations"] = None
    with pytest.raises(ConfigError, match="'concentrations' is None"):
        plots.concentration_use_figure(log)
    for antibodies, message in (([16], "outside 0..15"), ([], "empty"), ([2, 2], "repeat")):
        with pytest.raises(ConfigError, match=message):
            plots.concentration_use_figure(concentration_log(), antibodies=antibodies)


# -- real runs -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def real_logs() -> dict[str, dict[str, Any]]:
    m1 = idiorust.Maze.load("m1")
    out = {}
    for system in ("ID", "R8"):
        result = idiorust.run(idiorust.RunSpec(m1, system, "D1", 3, t_max=200.0, log="full"))
        assert result.log is not None
        out[system] = dict(result.log)
    return out


def test_mechanism_figures_on_real_runs(
    real_logs: dict[str, dict[str, Any]], tmp_path: Path
) -> None:
    tables = [analysis.alternative_ranks(log).assign(system=s) for s, log in real_logs.items()]
    pooled = analysis.pool_alternative_ranks(tables, by=["system"])
    fig = plots.rank_histogram_figure(pooled)
    for ax in fig.axes[:3]:
        assert len(ax.patches) == 30
        assert sum(p.get_height() for p in ax.patches) == pytest.approx(
            pooled[pooled["condition"] == ax.get_title()]["share"].sum()
        )
    runs = list(real_logs.items())
    fig = plots.cycle_timeline_figure(runs)
    ax = fig.axes[0]
    for lane, (_, log) in enumerate(runs):
        onsets = ax.lines[2 * lane].get_xdata()
        assert list(onsets) == list(log["t"][analysis.stall_onsets(log)])
        repeated = analysis.limit_cycles(log)["repeated_rows"]
        assert list(ax.lines[2 * lane + 1].get_xdata()) == list(log["t"][repeated])
    fig = plots.concentration_use_figure(real_logs["ID"])
    uses = np.bincount(real_logs["ID"]["executed"], minlength=16)
    drawn = [int(t.get_text().split()[1]) for t in fig.axes[1].get_legend().get_texts()]
    assert sorted(uses[drawn].tolist(), reverse=True) == sorted(uses.tolist(), reverse=True)[:4]
    with pytest.raises(ConfigError, match="'concentrations' is None"):
        plots.concentration_use_figure(real_logs["R8"])
    rendered(plots.plot_cycle_timeline(runs, tmp_path / "real-cycles.png"))


# -- breakdowns and the concentration memory -------------------------------------------------


def test_grouped_bars_one_bar_per_group_and_x(tmp_path: Path) -> None:
    frame = pd.DataFrame(
        {
            "system": ["ID", "ID", "ID", "R8", "R8"],
            "room": [0, 1, 2, 0, 2],
            "seconds": [10.0, 20.0, 30.0, 5.0, 15.0],
        }
    )
    fig = plots.grouped_bars_figure(frame, x="room", value="seconds", title="rooms")
    (ax,) = fig.axes
    heights = {
        (str(p.get_label()), round(float(r.get_height()), 6))
        for p in ax.containers
        for r in p.patches
    }
    assert heights == {("ID", 10.0), ("ID", 20.0), ("ID", 30.0), ("R8", 5.0), ("R8", 15.0)}
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0", "1", "2"]
    # R8 has no room 1: its bars sit at rooms 0 and 2
    r8 = next(c for c in ax.containers if c.get_label() == "R8")
    centres = sorted(round(r.get_x() + r.get_width() / 2) for r in r8.patches)
    assert centres == [0, 2]
    rendered(plots.save_figure(fig, tmp_path / "bars.png"))
    with pytest.raises(ConfigError, match="'value'"):
        plots.grouped_bars_figure(frame, x="room", value="value")
    with pytest.raises(ConfigError, match="no rows"):
        plots.grouped_bars_figure(frame.iloc[:0], x="room", value="seconds")


def test_memory_weight_marks_where_the_memory_decided(tmp_path: Path) -> None:
    n = 4
    sg = np.zeros((n, 16))
    sg[:, 3] = 1.0  # argmax Sg is antibody 3 at every row
    executed = np.array([3, 5, 3, 5], dtype=np.uint8)  # the memory decided at rows 1 and 3
    log = {
        "t": np.arange(n) * 0.5,
        "executed": executed,
        "sg": sg,
        "concentrations": np.ones((n, 16)),
    }
    fig = plots.memory_weight_figure(log, b=80.0, k2=0.05)
    (ax,) = fig.axes
    weight, marks = ax.get_lines()
    # the weight: 16 x 0.95 x 1 against 80 x 1 at every row
    np.testing.assert_allclose(weight.get_ydata(), [16 * 0.95 / 80.0] * n)
    np.testing.assert_array_equal(marks.get_xdata(), [0.5, 1.5])
    assert "2 of 4" in str(marks.get_label())
    assert ax.get_yscale() == "log"
    rendered(plots.save_figure(fig, tmp_path / "memory.png"))
    with pytest.raises(ConfigError, match="sg"):
        plots.memory_weight_figure({k: v for k, v in log.items() if k != "sg"})
