"""Every count of a study has a documented bound, checked before anything is built or run:
a count past it is a one-line error, never a study that runs for ever or exhausts memory."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from helpers import run_cli
from idiorust.engines.backend import NativeBackend
from idiorust.errors import ConfigError
from idiorust.stats import inference
from idiorust.stats.common import MAX_RESAMPLES
from idiorust.stats.optimum import optimum
from idiorust.study import StudyOptions
from idiorust.study import sections as study
from idiorust.study.mu import mu_optimum_study
from idiorust.study.options import MAX_BLOCKS, MAX_MAZES, MAX_RUNS
from idiorust.study.robustness import block_plans

HUGE = 10**9


def test_the_bounds_are_what_the_docs_say() -> None:
    text = (Path(__file__).resolve().parents[1] / "docs" / "study.md").read_text()
    for bound in (MAX_BLOCKS, MAX_RUNS, MAX_MAZES, MAX_RESAMPLES):
        assert f"{bound:,}" in text


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: block_plans(HUGE), "blocks: must be an int >= 1 and at most 1,000,"),
        (lambda: block_plans(2, HUGE), "size: must be an int >= 1 and at most 100,000,"),
        (lambda: block_plans(1000, 1000), r"blocks x size \(runs per system and world\)"),
        (lambda: StudyOptions(n_resamples=HUGE), "n_resamples must be at most 1,000,000"),
        (
            lambda: inference.bootstrap_ci(np.ones(5), np.ones(5), n_resamples=HUGE),
            "n_resamples: must be at most 1,000,000",
        ),
        (
            lambda: inference.mann_whitney(np.ones(5), np.ones(5), n_resamples=HUGE),
            "n_resamples: must be at most 1,000,000",
        ),
    ],
)
def test_a_count_past_its_bound_is_refused(call: object, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        call()  # type: ignore[operator]


def test_sections_refuse_before_they_build_anything(tmp_path: Path) -> None:
    backend = NativeBackend()
    with pytest.raises(ConfigError, match="blocks: must be an int >= 1 and at most"):
        study.robustness_study(backend, tmp_path, blocks=HUGE)
    with pytest.raises(ConfigError, match="family: count: must be an int >= 1 and at most"):
        study.mazes_study(backend, tmp_path, family=study.MazeFamily(count=HUGE))
    with pytest.raises(ConfigError, match="runs: must be an int >= 1 and at most"):
        study.mechanisms_study(backend, tmp_path, runs=HUGE)
    with pytest.raises(ConfigError, match=r"runs \(per cell\): must be an int >= 1 and at most"):
        mu_optimum_study(backend, tmp_path, runs=HUGE)
    assert not (tmp_path / "results.sqlite").exists()
    assert not list(tmp_path.rglob("*.toml"))  # not one maze of the family generated


def test_optimum_bounds_its_resamples() -> None:
    import pandas as pd

    runs = pd.DataFrame({"x": [1.0, 2.0], "F": [1.0, 2.0]})
    with pytest.raises(ConfigError, match="n_resamples: must be an integer >= 1 and at most"):
        optimum(runs, parameter="x", n_resamples=HUGE)


@pytest.mark.parametrize(
    "args",
    [
        ["study", "robustness", "--blocks", str(HUGE)],
        ["study", "mazes", "--count", str(HUGE)],
        ["study", "mazes", "--resamples", str(HUGE)],
    ],
)
def test_the_command_line_refuses_in_one_line(
    args: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run_cli([*args, "--out", str(tmp_path)], capsys)
    assert code == 1 and "at most" in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "results.sqlite").exists()
