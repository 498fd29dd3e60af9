"""The command line end to end on the real simulator, on a reduced protocol."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from helpers import run_cli


def test_reproduce_reduced_protocol(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out_dir = tmp_path / "paper"
    args = ["reproduce", "--out", str(out_dir), "--runs", "2", "--threads", "2", "--quiet"]
    code, out, err = run_cli(args, capsys)
    assert code == 0, err
    report = (out_dir / "report.md").read_text()
    assert "**Backend**: native" in report
    for section in (
        "## Table 5",
        "## Table 6",
        "## The paper's findings",
        "## Where our results differ",
    ):
        assert section in report
    for k in (1, 2, 3, 4, 6, 7, 8):
        assert f"finding {k} (M1):" in out
    assert "finding 5 (M2):" in out
    runs = pd.read_csv(out_dir / "runs.csv")
    # M1: ten table systems and RL, 2 runs each; M2: I_D, R8 and maybe M1's best R system.
    m1 = runs[runs["world"] == "M1"]
    assert len(m1) == 22 and set(m1["system"]) == {"ID", *(f"R{k}" for k in range(1, 10)), "RL"}
    assert set(runs[runs["world"] == "M2"]["system"]) >= {"ID", "R8"}
    assert runs["T"].between(0, 1200).all()
    pngs = list((out_dir / "plots").glob("*.png"))
    assert pngs and all(p.stat().st_size > 0 for p in pngs)
    # Rerunning reuses every stored run.
    code, out, _ = run_cli(args, capsys)
    assert code == 0 and f"(0 executed, {len(runs)} reused)" in out


def test_run_with_plot_and_log(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plot, log = tmp_path / "run.png", tmp_path / "run.csv"
    args = ["run", "--system", "ID", "--maze", "m1", "--paratope", "D1", "--seed", "3"]
    code, out, err = run_cli([*args, "--plot", str(plot), "--log", str(log)], capsys)
    assert code == 0, err
    summary = json.loads(out)
    assert {"completed", "T", "sigma", "mu_rate"} <= set(summary)
    assert plot.stat().st_size > 0
    frame = pd.read_csv(log)
    assert len(frame) == summary["iterations"]


def test_unknown_system_is_a_clean_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli(["run", "--system", "R10", "--maze", "m1"], capsys)
    assert code == 2 and "R10" in err and "Traceback" not in err


def test_mazes_commands_on_the_real_mazes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = run_cli(["mazes", "list"], capsys)
    assert code == 0, err
    for name in ("m1", "m2", "bench-open20", "bench-open240"):
        assert name in out
    code, out, err = run_cli(["mazes", "show", "m2"], capsys)
    assert code == 0 and "m2" in out, err
    code, out, err = run_cli(["mazes", "validate", "m1", "m2"], capsys)
    assert code == 0, err
    bad = tmp_path / "bad.toml"
    bad.write_text('format = "idiorust-maze"\nversion = 1\n')
    code, out, err = run_cli(["mazes", "validate", str(bad)], capsys)
    assert code == 1 and f"{bad}: invalid" in out and "Traceback" not in out + err
    out_png = tmp_path / "m1.png"
    code, _, err = run_cli(["mazes", "render", "m1", "--out", str(out_png)], capsys)
    assert code == 0 and out_png.stat().st_size > 0, err
