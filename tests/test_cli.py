"""The command line: its parsing and errors on the native backend, its pipeline (runs, store,
report, resume) on the fake backend of the tests, passed in through ``main(backend=...)``."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import idiorust
from fakes import FakeBackend
from helpers import run_cli
from idiorust.cli import build_parser


def commands(
    parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()
) -> list[tuple[str, ...]]:
    """Every command and subcommand the parser has, found by walking it (so a new command is
    covered without being listed here)."""
    found = [prefix]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found += commands(sub, (*prefix, name))
    return found


COMMANDS = commands(build_parser())


def test_the_walk_finds_the_commands() -> None:
    assert {("run",), ("mazes", "list"), ("study", "robustness"), ("replay",)} <= set(COMMANDS)


@pytest.mark.parametrize("args", COMMANDS, ids=" ".join)
def test_help_everywhere(args: tuple[str, ...], capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli([*args, "--help"], capsys)
    assert code == 0
    assert out.startswith(" ".join(("usage: idiorust", *args)))  # this command's own help


def test_run_prints_the_summary(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["run", "--system", "ID", "--maze", "m1", "--paratope", "D1", "--seed", "3"]
    code, out, _ = run_cli(args, capsys)
    assert code == 0
    summary = json.loads(out)

    # exactly the native run the options describe, NaN as null
    def native(seed: int) -> dict[str, object]:
        spec = idiorust.RunSpec(idiorust.Maze.load("m1"), "ID", "D1", seed=seed)
        return {k: None if v != v else v for k, v in idiorust.run(spec).summary.items()}

    assert summary == native(3)
    other = json.loads(run_cli([*args[:-1], "4"], capsys)[1])
    assert other == native(4) and other != summary


@pytest.mark.parametrize("suffix", [".csv", ".npz", ".parquet"])
def test_run_writes_plot_and_log(
    tmp_path: Path, suffix: str, capsys: pytest.CaptureFixture[str]
) -> None:
    log = tmp_path / f"log{suffix}"
    plot = tmp_path / "course.png"
    args = ["run", "--system", "R8", "--maze", "m2", "--seed", "1", "--eta", "0.2",
            "--plot", str(plot), "--log", str(log)]  # fmt: skip
    code, out, _ = run_cli(args, capsys, FakeBackend())
    assert code == 0 and "T" in json.loads(out)
    assert plot.read_bytes()[:4] == b"\x89PNG"
    if suffix == ".npz":
        arrays = np.load(log)
        assert arrays["concentrations"].shape[1] == 16
    else:
        frame = pd.read_csv(log) if suffix == ".csv" else pd.read_parquet(log)
        assert {"t", "x", "y", "alpha", "concentrations_15", "presenting"} <= set(frame.columns)


@pytest.mark.parametrize(
    ("args", "message", "exit_code"),
    [
        # The command line does not parse (argparse's checks): 2.
        (["run", "--system", "R10", "--maze", "m1"], "unknown system 'R10'", 2),
        (["run", "--system", "ID", "--maze", "m1", "--seed", "-1"], "[0, 2**63)", 2),
        (["run", "--system", "ID", "--maze", "m1", "--seed", str(2**63)], "[0, 2**63)", 2),
        (["run", "--system", "ID", "--maze", "m1", "--seed", "x"], "integer seed", 2),
        (["run", "--system", "ID", "--maze", "m1", "--log", "l.txt"], "unsupported format", 2),
        (["reproduce", "--runs", "0"], "positive integer", 2),
        (["reproduce", "--threads", "-2"], "positive integer", 2),
        (["frobnicate"], "invalid choice", 2),
        # It parses, but what it names or sets is refused: 1.
        (["run", "--system", "ID", "--maze", "nowhere"], "nowhere: no such maze", 1),
        (["run", "--system", "ID", "--maze", "m1", "--paratope", "D7"], "unknown paratope", 1),
        (["run", "--system", "ID", "--maze", "m1", "--eta", "-1"], "eta = -1 is invalid", 1),
        (["run", "--system", "ID", "--maze", "m1", "--mu-stall", "20"], "R9 and RM only", 1),
        (["experiment", "missing.toml"], "cannot read plan file", 1),
        (["mazes", "show", "nowhere"], "nowhere: no such maze", 1),
    ],
)
def test_bad_input_is_one_line_with_its_exit_code(
    args: list[str], message: str, exit_code: int, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run_cli(args, capsys)  # the native backend: nothing here runs
    assert code == exit_code
    assert err.count("\n") == 1 and message in err and "Traceback" not in err
    assert err.startswith("idiorust")


def test_reproduce_end_to_end_and_resume(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out_dir = tmp_path / "out"
    args = ["reproduce", "--out", str(out_dir), "--runs", "2", "--threads", "2"]
    # The fake favours R8, so M1's best probabilistic system is R8 and M2 adds no system:
    # M1 11 systems x 2 runs, M2 I_D and R8 x 2.
    fake = FakeBackend(favour=("R8",))
    code, out, err = run_cli(args, capsys, fake)
    assert code == 0, err
    assert "26 executed" in out and "finding 8 (M1):" in out
    assert "26/26 runs" in err  # progress on stderr
    report = (out_dir / "report.md").read_text()
    assert "## Table 5" in report and "fake (synthetic test data" in report
    assert (out_dir / "results.sqlite").exists()
    assert (out_dir / "plots" / "M1-maze.svg").stat().st_size > 0
    code, out, _ = run_cli([*args, "--no-plots", "--quiet"], capsys, fake)
    assert code == 0 and "0 executed, 26 reused" in out


def test_experiment_from_a_plan_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan = tmp_path / "plan.toml"
    plan.write_text(
        'name = "mine"\n[params]\neta = 0.2\n'
        '[[worlds]]\nname = "A"\nmaze = "m1"\nsystems = ["ID", "R7", "R8", "R9"]\n'
        'paratopes = ["D1", "D2"]\nruns = 4\n'
        '[[worlds]]\nname = "B"\nmaze = "m2"\nsystems = ["ID"]\nparatopes = ["D3"]\n'
        'runs = 2\nbest_of = "A"\n'
    )
    out_dir = tmp_path / "exp"
    code, out, err = run_cli(
        ["experiment", str(plan), "--out", str(out_dir), "--no-plots", "--quiet"],
        capsys,
        FakeBackend(favour=("R8",)),
    )
    assert code == 0, err
    assert "20 executed" in out  # 4 x 4 in A, I_D and the best of A (R8, favoured) x 2 in B
    runs = pd.read_csv(out_dir / "runs.csv")
    assert set(runs[runs["world"] == "B"]["system"]) == {"ID", "R8"}
    assert "finding 8 (A)" in out


def test_python_dash_m_entry_point() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "idiorust", "--help"], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0 and "reproduce" in proc.stdout


def test_sweep_defaults_are_the_sweep_spec_s() -> None:
    """``idiorust sweep`` writes none of its defaults: each is ``SweepSpec``'s."""
    import dataclasses

    from idiorust.cli.main import build_parser
    from idiorust.sweep import SweepSpec, parse_paratopes

    defaults = {f.name: f.default for f in dataclasses.fields(SweepSpec)}
    args = build_parser().parse_args(["sweep", "--system", "ID", "--out", "x"])
    given = {"maze": args.maze, "runs": args.runs, "seed_salt": args.seed_salt}
    assert given == {k: defaults[k] for k in given}
    assert parse_paratopes(args.paratopes) == defaults["paratopes"]
