"""RM's optimum study end to end on short real runs: the two forms' stall mu sweeps, the
weight sweeps, resuming, and its argument errors."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from idiorust.cli.main import main
from idiorust.engines.backend import NativeBackend
from idiorust.errors import ConfigError
from idiorust.plan.plans import Params
from idiorust.runs.store import ResultStore
from idiorust.study.mu import RM_FORMS, rm_optimum_study
from idiorust.study.options import StudyOptions

SHORT = Params(t_max=40.0)
TINY: dict[str, object] = {
    "mu_stall": (0.0, 50.0, 100.0),
    "weight_values": (0.0, 1.0, 4.0),
    "runs": 2,
}
OPTIONS = StudyOptions(params=SHORT, n_resamples=99)


def test_rm_study_writes_both_parts_and_resumes(tmp_path: Path) -> None:
    result = rm_optimum_study(
        NativeBackend(),
        tmp_path,
        options=replace(OPTIONS, threads=2),
        **TINY,  # type: ignore[arg-type]
    )
    # 2 forms x 3 stall rates + 3 weights x 3 values, 2 runs each; weight 1 is the same spec
    # in all three weight sweeps, so two of them reuse its runs
    assert result.executed == 2 * (2 * 3 + 3 * 3) - 2 * 2
    assert result.reused == 2 * 2
    directory = tmp_path / "study" / "rm"
    for name in ("mu-optimum.csv", "weight-optimum.csv", "runs.csv", "report.md", "rm-mu.png"):
        assert (directory / name).is_file(), name
    mu = result.tables["mu-optimum"]
    assert set(mu["system"]) == {label for label, _ in RM_FORMS}
    for _, row in mu.iterrows():
        assert row["low"] <= row["best"] <= row["high"] and row["best"] in (0.0, 50.0, 100.0)
    weights = result.tables["weight-optimum"]
    assert set(weights["system"]) == {"memory_weight", "match_weight", "similarity_weight"}
    runs = result.tables["runs"]
    # one phi over the whole section
    assert runs["phi"].nunique() == 1
    report = (directory / "report.md").read_text()
    assert "moves the optimal stall mu rate by" in report
    meta = json.loads((directory / "meta.json").read_text())
    assert meta["forms"][RM_FORMS[1][0]] == {"memory_weight": 0.0, "similarity_weight": 0.0}
    again = rm_optimum_study(
        NativeBackend(),
        tmp_path,
        options=replace(OPTIONS, make_plots=False),
        **TINY,  # type: ignore[arg-type]
    )
    assert again.executed == 0
    pd.testing.assert_frame_equal(again.tables["mu-optimum"], mu)


def test_the_forms_differ_only_in_the_weights(tmp_path: Path) -> None:
    result = rm_optimum_study(
        NativeBackend(),
        tmp_path,
        mu_stall=(0.0, 100.0),
        weights=("similarity_weight",),
        weight_values=(0.0, 1.0),
        runs=2,
        options=replace(OPTIONS, make_plots=False),
    )
    runs = result.tables["runs"]
    forms = [runs[runs["system"] == label] for label, _ in RM_FORMS]
    # the same seeds in both forms (common random numbers) ...
    assert list(forms[0]["seed"]) == list(forms[1]["seed"])
    # ... and the weights change which alternatives are drawn, so the runs differ
    sigma = [f["sigma"].to_numpy() for f in forms]
    assert (sigma[0] != sigma[1]).any()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"weights": ("luck_weight",)}, "weights"),
        ({"weight_values": (1.0,)}, "at least two distinct"),
        ({"mu_stall": "0:100:x"}, "mu.stall"),
        ({"params": Params(memory_weight=2.0)}, "sets RM's weights"),
        ({"params": Params(mu_stall=20.0)}, "mu_stall"),
        ({"runs": 0}, "runs"),
    ],
)
def test_bad_arguments_fail_before_anything_runs(
    tmp_path: Path, kwargs: dict[str, object], message: str
) -> None:
    args = {**TINY, **kwargs}
    options = replace(OPTIONS, params=args.pop("params", SHORT))
    with pytest.raises(ConfigError, match=message):
        rm_optimum_study(NativeBackend(), tmp_path, options=options, **args)  # type: ignore[arg-type]
    store = tmp_path / "results.sqlite"
    if store.exists():
        with ResultStore(store) as s:
            assert len(s) == 0


def test_rm_study_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = [
        "study",
        "rm",
        "--out",
        str(tmp_path),
        "--runs",
        "2",
        "--mu-stall",
        "0,100",
        "--weights",
        "similarity_weight",
        "--weight-values",
        "0,1",
        "--set",
        "t_max=30",
        "--quiet",
        "--no-plots",
        "--resamples",
        "99",
    ]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "runs: 12 executed, 0 reused" in out
    assert "optimum RM without memory and similarity:" in out
    assert "optimum similarity_weight:" in out
