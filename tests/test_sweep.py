"""Parameter sweeps: value lists, validation before any work, outputs, resume, the CLI."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from fakes import FakeBackend
from helpers import run_cli
from idiorust.build import build_line
from idiorust.experiments import Params, crn_seed
from idiorust.sweep import (
    SweepError,
    SweepSpec,
    cell_label,
    parse_param,
    parse_values,
    sweep,
)
from idiorust.viz.plots import heatmap_figure
from optional import require

# -- value lists ----------------------------------------------------------------------------


def test_value_lists() -> None:
    assert parse_values("1,2,5,10") == (1.0, 2.0, 5.0, 10.0)
    assert parse_values(" 80 ") == (80.0,)
    k1 = parse_values("0.5:0.7:0.025")
    assert len(k1) == 9 and k1[0] == 0.5 and k1[-1] == 0.7
    assert k1[3] == 0.575 and k1[6] == 0.65  # decimal steps: exact, no float drift
    assert parse_values("0:1:0.1") == tuple(i / 10 for i in range(11))
    assert parse_values("1:2:0.3") == (1.0, 1.3, 1.6, 1.9)  # stop not on the grid
    assert parse_values("5:5:1") == (5.0,)
    assert parse_values("0:0.3:0.1")[-1] == 0.3
    assert parse_values("1e1:3e1:1e1") == (10.0, 20.0, 30.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty value list"),
        ("1,,2", "empty item"),
        ("a,b", "not a number"),
        ("nan", "not a finite number"),
        ("1,inf", "not a finite number"),
        ("1:2", "start:stop:step"),
        ("1:2:3:4", "start:stop:step"),
        ("1:2:0", "step must be > 0"),
        ("1:2:-0.5", "step must be > 0"),
        ("2:1:0.5", "empty range"),
        ("0:1:nan", "not a finite number"),
        ("1,2,1", "duplicate"),
        ("0:1000:0.001", "at most"),
    ],
)
def test_bad_value_lists(text: str, message: str) -> None:
    with pytest.raises(SweepError, match=message):
        parse_values(text, "k1")


def test_parse_param() -> None:
    assert parse_param("mu_stall=25:75:25") == ("mu_stall", (25.0, 50.0, 75.0))
    assert parse_param("t-max=30,60") == ("t_max", (30.0, 60.0))
    with pytest.raises(SweepError, match="unknown parameter 'speed'"):
        parse_param("speed=1,2")
    with pytest.raises(SweepError, match="NAME=VALUES"):
        parse_param("b")


# -- specifications -------------------------------------------------------------------------


def test_spec_cells_and_common_seeds() -> None:
    spec = SweepSpec("ID", {"b": "5,80", "k1": (0.55, 0.65)}, runs=3, params=Params(t_max=30))
    cells = list(spec.cells())
    assert cells == [
        {"b": 5.0, "k1": 0.55},
        {"b": 5.0, "k1": 0.65},
        {"b": 80.0, "k1": 0.55},
        {"b": 80.0, "k1": 0.65},
    ]
    assert cell_label(cells[1]) == "b=5,k1=0.65"
    requests = spec.requests()
    assert len(requests) == 12
    assert [r.paratope for r in requests[:3]] == ["D1", "D1", "D2"]  # 3 runs: 2 + 1
    # the same seeds in every cell (common random numbers), the reproduction's M1 seeds
    seeds = [[r.seed for r in requests[i : i + 3]] for i in range(0, 12, 3)]
    assert all(s == seeds[0] for s in seeds)
    assert seeds[0][0] == crn_seed("M1", "D1", 0)
    assert {(r.params.b, r.params.k1, r.params.t_max) for r in requests} == {
        (5.0, 0.55, 30.0),
        (5.0, 0.65, 30.0),
        (80.0, 0.55, 30.0),
        (80.0, 0.65, 30.0),
    }


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"system": "R10"}, "unknown system"),
        ({"axes": {}}, "nothing to sweep"),
        ({"axes": {"speed": (1,)}}, "unknown parameter"),
        ({"axes": (("b", (1,)), ("b", (2,)))}, "swept twice"),
        ({"axes": {"b": ()}}, "no values"),
        ({"axes": {"b": (1.0, float("nan"))}}, "not a finite number"),
        ({"axes": {"b": (1.0, 1.0)}}, "duplicate"),
        ({"axes": {"eta": (0.1, -0.1)}}, "eta = -0.1 is invalid"),
        ({"axes": {"k2": "0:2:1"}}, "k2 = 2 is invalid"),
        ({"axes": {"mu_stall": (25, 50)}}, "applies to R7, R8, R9 and RM only, not to ID"),
        ({"system": "R8", "axes": {"mu_stall": (50, 150)}}, "mu_stall = 150 is invalid"),
        ({"axes": {"b": (1.0, 2e9)}}, r"b = 2e9 is invalid: must be in \[0, 1e9\]"),
        ({"runs": 0}, "runs"),
        ({"paratopes": ()}, "paratopes is empty"),
        ({"paratopes": ("D9",)}, "unknown paratope"),
        ({"axes": {"b": "2:1:1"}}, "empty range"),
    ],
)
def test_bad_specs(kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = {"system": "ID", "axes": {"b": (1.0, 2.0)}, **kwargs}
    with pytest.raises(SweepError, match=message):
        SweepSpec(**args)  # type: ignore[arg-type]


def test_stall_mu_sweep_for_r8() -> None:
    spec = SweepSpec("R8", {"mu_stall": "25:75:25"}, runs=2)
    assert [r.params.mu_stall for r in spec.requests()] == [25.0, 25.0, 50.0, 50.0, 75.0, 75.0]


# -- running and outputs --------------------------------------------------------------------


def test_sweep_outputs_and_resume(tmp_path: Path) -> None:
    log = tmp_path / "exec.log"
    backend = FakeBackend(exec_log=log)
    spec = SweepSpec("ID", {"b": "5,40,80,160", "k1": "0.55:0.65:0.05"}, runs=4)
    result = sweep(spec, tmp_path / "out", backend=backend, progress=False)
    out = tmp_path / "out"
    for name in ("runs.csv", "cells.csv", "report.md", "heatmap-F.png", "heatmap-mu.svg"):
        assert (out / name).is_file(), name
    runs = pd.read_csv(out / "runs.csv")
    cells = pd.read_csv(out / "cells.csv")
    assert len(runs) == 48 and len(cells) == 12
    assert {"b", "k1", "paratope", "replicate", "seed", "T", "sigma", "F", "mu_rate"} <= set(
        runs.columns
    )
    for column in ("T_mean", "sigma_mean", "F_mean", "completed_pct", "mu_pct", "mu_stall_pct"):
        assert column in cells.columns
    # (b, k1) in the earlier study's region: b 40..160 and k1 0.575..0.65
    inside = set(cells.loc[cells["in_region"], "label"])
    assert inside == {"b=40,k1=0.6", "b=40,k1=0.65", "b=80,k1=0.6", "b=80,k1=0.65"} | {
        "b=160,k1=0.6",
        "b=160,k1=0.65",
    }
    row = cells[cells["label"] == "b=80,k1=0.6"].iloc[0]
    group = runs[(runs["b"] == 80) & (runs["k1"] == 0.6)]
    assert row["T_mean"] == pytest.approx(group["T"].mean())
    assert row["mu_pct"] == pytest.approx(100 * group["mu_rate"].mean())
    report = (out / "report.md").read_text()
    assert "Optimal region (b 40..160, k1 0.575..0.65)" in report
    assert f"- **Build**: {build_line()}" in report
    assert "idiotypic difference rate in the region" in report
    assert "b axis" in report
    assert result.executed == 48 and len(log.read_text().splitlines()) == 48
    # resume: nothing runs twice
    again = sweep(spec, tmp_path / "out", backend=backend, progress=False, make_plots=False)
    assert (again.executed, again.reused) == (0, 48)
    assert len(log.read_text().splitlines()) == 48
    pd.testing.assert_frame_equal(again.runs, result.runs)


def test_heatmap_outlines_the_region() -> None:
    import numpy as np
    from matplotlib.patches import Rectangle

    fig = heatmap_figure(
        np.arange(6.0).reshape(2, 3),
        [10.0, 80.0, 320.0],
        [0.6, 0.7],
        x_label="b",
        y_label="k1",
        title="t",
        colour_label="F",
        region=((40.0, 160.0), (0.575, 0.65)),
    )
    patches = [p for p in fig.axes[0].patches if isinstance(p, Rectangle)]
    assert len(patches) == 1
    assert patches[0].get_xy() == (0.5, -0.5) and patches[0].get_width() == 1


# -- command line ---------------------------------------------------------------------------


def test_cli_sweep_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "sweep"
    args = [
        "sweep",
        "--system",
        "ID",
        "--maze",
        "m1",
        "--b",
        "5,80",
        "--k1",
        "0.6:0.65:0.05",
        "--runs",
        "2",
        "--set",
        "t_max=20",
        "--out",
        str(out),
    ]
    code, stdout, stderr = run_cli(args, capsys)
    assert code == 0, stderr
    assert "cells: 4, runs: 8 (8 executed, 0 reused)" in stdout
    assert "4/4 cells" in stderr  # the progress bar counts cells
    cells = pd.read_csv(out / "cells.csv")
    assert len(cells) == 4 and set(cells["b"]) == {5.0, 80.0}
    assert (out / "heatmap-F.png").is_file()
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 8 and (runs["T"] <= 20.0).all()
    code, stdout, _ = run_cli([*args, "--quiet"], capsys)
    assert code == 0 and "(0 executed, 8 reused)" in stdout


def test_cli_generic_param_and_stall_mu(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["sweep", "--system", "R8", "--mu-stall", "25,50"]
    args += ["--param", "eta=0.05,0.1", "--runs", "2", "--out", str(tmp_path), "--quiet"]
    code, _, stderr = run_cli(args, capsys, FakeBackend())
    assert code == 0, stderr
    cells = pd.read_csv(tmp_path / "cells.csv")
    assert list(zip(cells["mu_stall"], cells["eta"], strict=True)) == [
        (25.0, 0.05),
        (25.0, 0.1),
        (50.0, 0.05),
        (50.0, 0.1),
    ]
    assert (tmp_path / "heatmap-F.png").is_file()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--k1", "0.7:0.5:0.1"], "empty range"),
        (["--k1", "0.5:0.7:0"], "step must be > 0"),
        (["--b", "1,x"], "not a number"),
        (["--param", "speed=1,2"], "unknown parameter"),
        (["--mu-stall", "10,20"], "applies to R7, R8, R9 and RM only"),
        (["--b", "1,2", "--set", "b=3"], "both swept and fixed"),
        (["--b", "1,2", "--set", "t_max=abc"], "NAME=NUMBER"),
        (["--b", "1,2", "--scheduler", "tcp://x:1"], "dask engine only"),
        ([], "nothing to sweep"),
    ],
)
def test_cli_sweep_rejects_bad_specs(
    extra: list[str],
    message: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    log = tmp_path / "exec.log"
    args = ["sweep", "--system", "ID", "--out", str(tmp_path / "o"), *extra]
    code, _, stderr = run_cli(args, capsys, FakeBackend(exec_log=log))
    assert code == 1
    assert message in stderr and len(stderr.strip().splitlines()) == 1
    assert not log.exists()


def test_cli_dask_without_dask(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("idiorust.engines.dask_client.dask_available", lambda: False)
    fake = FakeBackend()
    args = ["sweep", "--system", "ID", "--b", "1,2", "--runs", "1"]
    code, _, stderr = run_cli([*args, "--out", str(tmp_path), "--engine", "dask"], capsys, fake)
    assert code == 1 and "install idiorust[dask]" in stderr
    code, _, stderr = run_cli(["reproduce", "--engine", "dask"], capsys, fake)
    assert code == 1 and "install idiorust[dask]" in stderr


def test_cli_sweep_on_dask(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    require("distributed")
    base = ["sweep", "--system", "ID", "--b", "5,80", "--k1", "0.6,0.65", "--runs", "2"]
    base += ["--set", "t_max=20", "--quiet"]
    code, _, err = run_cli([*base, "--out", str(tmp_path / "local")], capsys)
    assert code == 0, err
    code, _, err = run_cli(
        [*base, "--out", str(tmp_path / "dask"), "--engine", "dask", "--workers", "2"], capsys
    )
    assert code == 0, err
    local = (tmp_path / "local" / "runs.csv").read_bytes()
    assert local == (tmp_path / "dask" / "runs.csv").read_bytes()
    assert "dask (LocalCluster)" in (tmp_path / "dask" / "report.md").read_text()


# -- the report's verdicts on crafted data -------------------------------------------------------


#: Six runs' deviations from their cell's centre: mean exactly zero, never zero variance.
_PATTERN = np.array([-1.0, 0.5, 1.0, -0.5, 0.25, -0.25])


def _crafted(
    f_inside: float, f_outside: float, noise: float, mu: dict[tuple[float, float], float]
) -> tuple[Any, pd.DataFrame, pd.DataFrame]:
    """A 3 x 3 (b, k1) grid with one cell (b 80, k1 0.6) inside the earlier study's region,
    six runs a cell with F exactly ``f_inside`` / ``f_outside`` on average (spread
    ``noise``), and mu rates per cell."""
    from idiorust.report.sweep import _in_region

    spec = SweepSpec("ID", {"b": "20,80,320", "k1": "0.5,0.6,0.7"}, runs=6)
    runs, cells = [], []
    for b in (20.0, 80.0, 320.0):
        for k1 in (0.5, 0.6, 0.7):
            inside = _in_region(b, k1)
            f = (f_inside if inside else f_outside) + noise * _PATTERN
            runs += [{"b": b, "k1": k1, "F": x} for x in f]
            label = f"b={b:g},k1={k1:g}"
            cells.append(
                {
                    "b": b,
                    "k1": k1,
                    "cell": label,
                    "label": label,
                    "in_region": inside,
                    "F_mean": float(f.mean()),
                    "mu_pct": mu[(b, k1)],
                    "mu_stall_pct": 2 * mu[(b, k1)],
                }
            )
    return spec, pd.DataFrame(runs), pd.DataFrame(cells)


def _flat_mu(rate_inside: float) -> dict[tuple[float, float], float]:
    # The rate follows k1 only (flat in b), and equals rate_inside at k1 = 0.6.
    grid = [(b, k1) for b in (20.0, 80.0, 320.0) for k1 in (0.5, 0.6, 0.7)]
    return {(b, k1): rate_inside + 100 * (0.6 - k1) for b, k1 in grid}


def test_region_findings_holds() -> None:
    from idiorust.sweep import region_findings

    spec, runs, cells = _crafted(100.0, 300.0, 10.0, _flat_mu(21.0))
    region, rate, axis = region_findings(spec, runs, cells)
    assert region.startswith("**Optimal region (b 40..160, k1 0.575..0.65): holds.**")
    assert "**~20% idiotypic difference rate in the region: holds**" in rate
    assert "**The b axis is flat above b = 10**" in axis


def test_region_findings_does_not_hold() -> None:
    from idiorust.sweep import region_findings

    mu = {(b, k1): 40.0 + b / 10 for b in (20.0, 80.0, 320.0) for k1 in (0.5, 0.6, 0.7)}
    spec, runs, cells = _crafted(300.0, 100.0, 10.0, mu)
    region, rate, axis = region_findings(spec, runs, cells)
    assert "holds.**" not in region and ": does not hold.**" in region
    assert "rate in the region: does not hold**" in rate
    assert "**The b axis is not flat above b = 10**" in axis


def test_region_findings_inconclusive_when_the_region_is_best_but_not_significant() -> None:
    from idiorust.sweep import region_findings

    # the region's cell is the grid's best (195 against 200) but far within the noise
    spec, runs, cells = _crafted(195.0, 200.0, 60.0, _flat_mu(21.0))
    assert cells.sort_values("F_mean").iloc[0]["in_region"]
    region, _, _ = region_findings(spec, runs, cells)
    assert ": inconclusive.**" in region
