"""The per-iteration log through the binding: the basic and full levels, their columns,
dtypes and shapes, NaN network columns for R8, and what the levels leave alone."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import idiorust
from helpers import run_cli
from idiorust import _core

BASIC: dict[str, type] = {
    "t": np.float64,
    "x": np.float64,
    "y": np.float64,
    "theta": np.float64,
    "presenting": np.uint8,
    "dominant": np.uint8,
    "alpha": np.uint8,
    "executed": np.uint8,
    "tau": np.float64,
}
#: The full columns: dtype and whether the column has 16 values per row.
FULL: dict[str, tuple[type, bool]] = {
    "ranking": (np.uint8, True),
    "rank_executed": (np.uint8, False),
    "rank_beta": (np.uint8, False),
    "s1": (np.float64, True),
    "s2": (np.float64, True),
    "s3": (np.float64, True),
    "sg": (np.float64, True),
    "paratope_dominant": (np.float64, True),
    "rl_verdict": (np.int8, False),
    "stalled": (np.bool_, False),
    "stalled_previous": (np.bool_, False),
    "doors_passed": (np.uint16, False),
    "linear": (np.float64, False),
    "angular": (np.float64, False),
}


@pytest.fixture(scope="module")
def m1() -> idiorust.Maze:
    return idiorust.Maze.load("m1")


def logged(maze: idiorust.Maze, system: str, log: Any, seed: int = 1) -> dict[str, Any]:
    result = idiorust.run(idiorust.RunSpec(maze, system, "D1", seed, t_max=60.0, log=log))
    assert result.log is not None
    return dict(result.log)


@pytest.mark.parametrize("system", ["ID", "R8"])
def test_full_log_columns_dtypes_and_shapes(m1: idiorust.Maze, system: str) -> None:
    log = logged(m1, system, "full")
    n = len(log["t"])
    assert n > 10
    assert set(log) == set(BASIC) | {"concentrations"} | set(FULL)
    for name, dtype in BASIC.items():
        assert log[name].dtype == dtype and log[name].shape == (n,), name
    for name, (dtype, wide) in FULL.items():
        assert log[name].dtype == dtype, name
        assert log[name].shape == ((n, 16) if wide else (n,)), name
        assert log[name].flags.c_contiguous, name
    ranks = log["rank_executed"]
    assert ((ranks >= 1) & (ranks <= 16)).all()
    np.testing.assert_array_equal(ranks == 1, log["executed"] == log["alpha"])
    np.testing.assert_array_equal(log["ranking"][:, 0], log["alpha"])
    rows = np.arange(n)
    np.testing.assert_array_equal(log["ranking"][rows, ranks.astype(np.intp) - 1], log["executed"])
    assert log["rl_verdict"][0] == -1 and set(np.unique(log["rl_verdict"][1:])) <= {0, 1}
    np.testing.assert_array_equal(np.isnan(log["tau"]), log["rl_verdict"] == -1)
    np.testing.assert_array_equal(log["stalled"], (log["presenting"] >> 5) & 1 == 1)
    np.testing.assert_array_equal(log["stalled_previous"][1:], log["stalled"][:-1])
    assert not log["stalled_previous"][0]
    assert np.isfinite(log["s1"]).all()
    assert ((log["paratope_dominant"] >= 0) & np.isfinite(log["paratope_dominant"])).all()


def test_id_network_columns(m1: idiorust.Maze) -> None:
    log = logged(m1, "ID", "full")
    np.testing.assert_array_equal(log["rank_beta"], log["rank_executed"])
    k1 = idiorust.defaults()["k1"]
    np.testing.assert_array_equal(log["sg"], log["s1"] - k1 * log["s2"] + log["s3"])
    assert (log["s2"] >= 0).all() and (log["s3"] >= 0).all()
    assert log["concentrations"].shape == (len(log["t"]), 16)


def test_r8_network_columns_are_nan(m1: idiorust.Maze) -> None:
    log = logged(m1, "R8", "full")
    for name in ("s2", "s3", "sg"):
        assert np.isnan(log[name]).all(), name
    assert (log["rank_beta"] == 0).all()
    assert log["concentrations"] is None
    assert (log["rank_executed"] > 1).any(), "R8 draws alternatives"


@pytest.mark.parametrize("system", ["ID", "R8"])
def test_basic_log_is_the_full_log_without_its_columns(m1: idiorust.Maze, system: str) -> None:
    full = logged(m1, system, "full", seed=2)
    for level in (True, "basic"):
        basic = logged(m1, system, level, seed=2)
        assert set(basic) == set(BASIC) | {"concentrations"}
        for name in basic:
            np.testing.assert_array_equal(basic[name], full[name], err_msg=name)


def test_log_levels_leave_the_run_and_its_key_alone(m1: idiorust.Maze) -> None:
    specs = {
        level: idiorust.RunSpec(m1, "ID", "D1", 3, t_max=30.0, log=level)
        for level in (None, False, "off", True, "basic", "full")
    }
    assert len({s.key() for s in specs.values()}) == 1
    assert len({s.spec_json() for s in specs.values()}) == 1
    results = {level: idiorust.run(s) for level, s in specs.items()}
    for level in (None, False, "off"):
        assert results[level].log is None, level
    # repr: NaN rates compare equal as text.
    assert len({repr(sorted(r.summary.items())) for r in results.values()}) == 1


@pytest.mark.parametrize("bad", ["yes", "FULL", "", 1])
def test_an_unknown_log_level_is_a_config_error(m1: idiorust.Maze, bad: object) -> None:
    with pytest.raises(idiorust.ConfigError, match="log"):
        _core.RunSpec(m1, "ID", log=bad)  # type: ignore[arg-type]


def test_cli_run_writes_the_full_log(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    base = ["run", "--system", "R8", "--maze", "m1", "--seed", "1", "--t-max", "20"]
    for level, expected in (("basic", set(BASIC)), ("full", set(BASIC) | set(FULL))):
        path = tmp_path / f"{level}.npz"
        code, _, err = run_cli([*base, "--log", str(path), "--log-level", level], capsys)
        assert code == 0, err
        with np.load(path) as saved:
            assert set(saved.files) - {"concentrations"} == expected, level
            if level == "full":
                assert saved["ranking"].shape == (len(saved["t"]), 16)
                assert np.isnan(saved["sg"]).all()
    code, _, err = run_cli([*base, "--log", str(tmp_path / "x.npz"), "--log-level", "all"], capsys)
    assert code == 2 and "--log-level" in err
