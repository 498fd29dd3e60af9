"""The sensitivity table: its settings, plans, comparisons and flips on crafted runs, and the
section end to end on small real runs."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest
from tests.synthetic import paper_like

from idiorust import _core
from idiorust.cli.main import main
from idiorust.engines.backend import NativeBackend
from idiorust.errors import ConfigError
from idiorust.plan.plans import Params
from idiorust.stats.tables import add_fitness
from idiorust.study import sensitivity as study_sensitivity
from idiorust.study.options import StudyOptions
from idiorust.study.sections import MazeFamily
from idiorust.study.sensitivity import (
    BASELINE_SETTING,
    Setting,
    comparison_table,
    default_settings,
    findings_table,
    select_settings,
    sensitivity_plan,
)

#: Short runs: the section's plumbing, not its findings, is under test.
SHORT = Params(t_max=40.0)


def test_default_settings_cover_every_alternative_and_ablation() -> None:
    settings = default_settings()
    names = [s.name for s in settings]
    assert names[0] == BASELINE_SETTING and settings[0].overrides == {}
    assert len(set(names)) == len(names)
    overrides = [dict(s.overrides) for s in settings]
    for variant in _core.variants():
        for value, _ in variant["alternatives"] if variant["values"] else ():
            assert any(o.get(variant["name"]) == value for o in overrides), variant["name"]
    for name, _, _ in _core.ablations():
        assert name in names
    # stimulation=off is both a variant's alternative and an ablation: once, as the ablation
    assert sum(o == {"stimulation": "off"} for o in overrides) == 1
    assert next(s for s in settings if s.name == "rl_scheme=fixed").overrides == {
        "rl_scheme": "fixed",
        "rl_magnitude": _core.defaults()["eta"],
    }
    # every setting is a valid parameter set that differs from the documented model
    for s in settings[1:]:
        assert Params().with_overrides(dict(s.overrides)) != Params(), s.name


def test_select_settings_keeps_the_baseline_first_and_refuses_unknown_names() -> None:
    chosen = select_settings(["no memory", "baseline", "ties=random", "no memory"])
    assert [s.name for s in chosen] == [BASELINE_SETTING, "no memory", "ties=random"]
    with pytest.raises(ConfigError, match=r"unknown 'luck'.*known: baseline"):
        select_settings(["luck"])


def test_every_setting_draws_the_same_seeds() -> None:
    family = [("gen-a", "m1"), ("gen-b", "m2"), ("gen-c", "m1")]
    plans = [sensitivity_plan(s, family, runs=4) for s in select_settings(["no memory", "b=20"])]
    seeds = [[(r.world, r.system, r.seed) for w in p.worlds for r in p.requests(w)] for p in plans]
    assert seeds[0] == seeds[1] == seeds[2]
    assert [p.params.memory for p in plans] == [None, "off", None]
    assert plans[2].params.b == 20.0
    per_world = {w.name: w.runs for w in plans[0].worlds}
    assert per_world == {"M1": 4, "M2": 4, "gen-a": 2, "gen-b": 2, "gen-c": 2}  # ceil(4 / 3)
    with pytest.raises(ConfigError, match="setting 'bad'"):
        sensitivity_plan(Setting("bad", "numeric", {"eta": -1.0}, ""), family)


def _frame(f: dict[str, float], worlds: tuple[str, ...] = ("M1",), n: int = 8) -> pd.DataFrame:
    rows = []
    for world in worlds:
        for system, centre in f.items():
            for k in range(n):
                rows.append({"world": world, "system": system, "F": centre + k, "baseline": False})
    return pd.DataFrame(rows)


def test_comparisons_report_effects_holm_and_the_best_r() -> None:
    clear = _frame({"ID": 100.0, "R8": 110.0, "R3": 105.0, "R7": 250.0, "R9": 400.0}, n=20)
    same = _frame({"ID": 100.0, "R8": 101.0, "R3": 200.0, "R7": 250.0, "R9": 400.0}, n=20)
    settings = select_settings(["no memory"])
    table = comparison_table(list(zip(settings, (clear, same), strict=True)), n_resamples=200)
    by = table.set_index(["setting", "comparison"])
    r8 = by.loc[(BASELINE_SETTING, "id_vs_r8")]
    # ID's F 100..119 against R8's 110..129: 45 pairs where ID is larger, 10 ties, of 400
    assert r8["a12"] == pytest.approx((45 + 0.5 * 10) / 400)
    assert r8["difference"] == pytest.approx(-10.0)
    assert r8["a12_low"] < r8["a12"] < r8["a12_high"] < 0.5
    assert r8["outcome"] == "I_D better"
    assert by.loc[(BASELINE_SETTING, "id_vs_best"), "other"] == "R3"
    assert by.loc[("no memory", "id_vs_r8"), "outcome"] == "no difference shown"
    # Holm over the whole table: never below the raw p, and the smallest multiplied by m
    assert (table["p_holm"] >= table["p"]).all()
    assert table["p_holm"].min() == pytest.approx(min(1.0, table["p"].min() * len(table)))


def test_identical_runs_give_identical_rows_in_every_setting() -> None:
    frame = _frame({"ID": 100.0, "R8": 104.0, "R7": 250.0, "R9": 400.0}, ("M1", "gen-x"))
    settings = select_settings(["ties=random"])
    table = comparison_table([(s, frame) for s in settings], n_resamples=200)
    numbers = ["a12", "a12_low", "a12_high", "difference", "difference_low", "difference_high"]
    first, second = (table[table["setting"] == s.name][numbers] for s in settings)
    pd.testing.assert_frame_equal(first.reset_index(drop=True), second.reset_index(drop=True))
    assert set(table["group"]) == {"M1", "family"}


def test_a_finding_flips_when_its_verdict_changes() -> None:
    base = add_fitness(paper_like())
    # R9 the best: R8 < R7 < R9 (finding 8) no longer holds in M1
    worse = add_fitness(paper_like({("M1", "R9"): (150.0, 10.0)}))
    settings = select_settings(["b=20"])
    table = findings_table(list(zip(settings, (base, worse), strict=True)))
    assert set(table["finding"]) == {1, 5, 8}
    row = table[(table["setting"] == "b=20") & (table["finding"] == 8) & (table["world"] == "M1")]
    assert row["baseline_verdict"].item() == "holds" and row["verdict"].item() == "does not hold"
    assert bool(row["flipped"].item())
    assert not table[table["setting"] == BASELINE_SETTING]["flipped"].any()


def test_sensitivity_study_end_to_end_and_resumes(tmp_path: Path) -> None:
    backend = NativeBackend()
    family = MazeFamily(layouts=("chain",), count=2)
    options = StudyOptions(params=SHORT, threads=2, n_resamples=100)
    kwargs = {"settings": ["no memory"], "runs": 2, "family": family}
    result = study_sensitivity.sensitivity_study(backend, tmp_path, options=options, **kwargs)  # type: ignore[arg-type]
    # settings x (M1, M2, 2 mazes) x ten systems x runs (one per maze: ceil(2 / 2))
    assert result.executed == 2 * 10 * (2 + 2 + 1 + 1)
    directory = tmp_path / "study" / "sensitivity"
    for name in ("settings.csv", "comparisons.csv", "findings.csv", "runs.csv", "report.md"):
        assert (directory / name).is_file(), name
    assert (directory / "forest-family.png").stat().st_size > 0
    comparisons = result.tables["comparisons"]
    assert set(comparisons["group"]) == {"M1", "M2", "family"}
    assert set(comparisons["setting"]) == {BASELINE_SETTING, "no memory"}
    assert comparisons["p_holm"].map(lambda p: math.isnan(p) or 0.0 <= p <= 1.0).all()
    report = (directory / "report.md").read_text()
    assert "## M1" in report and "## family" in report and "| no memory | ablation |" in report
    meta = json.loads((directory / "meta.json").read_text())
    assert meta["settings"] == [BASELINE_SETTING, "no memory"]
    assert meta["params"]["t_max"] == 40.0
    again = study_sensitivity.sensitivity_study(
        backend,
        tmp_path,
        options=replace(options, make_plots=False),
        **kwargs,  # type: ignore[arg-type]
    )
    assert again.executed == 0 and again.reused == result.executed
    pd.testing.assert_frame_equal(again.tables["comparisons"], comparisons)


def test_sensitivity_needs_the_compared_systems(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="needs R7"):
        study_sensitivity.sensitivity_study(NativeBackend(), tmp_path, systems=("ID", "R8"))


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_lists_and_refuses_settings(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "study", "sensitivity", "--settings", "list")
    assert code == 0
    assert [line.split("\t")[0] for line in out.splitlines()] == [
        s.name for s in default_settings()
    ]
    code, _, err = run(capsys, "study", "sensitivity", "--settings", "luck")
    assert code != 0 and "unknown 'luck'" in err


def test_cli_runs_the_study_with_set_and_variant(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = run(
        capsys,
        "study",
        "sensitivity",
        "--out",
        str(tmp_path),
        "--runs",
        "2",
        "--settings",
        "eta=0.2",
        "--no-family",
        "--set",
        "t_max=40",
        "--variant",
        "away=abeam",
        "--quiet",
        "--no-plots",
        "--resamples",
        "100",
        "--threads",
        "2",
    )
    assert code == 0, out
    assert "runs: 80 executed, 0 reused" in out  # 2 settings x 2 worlds x 10 systems x 2
    meta = json.loads((tmp_path / "study" / "sensitivity" / "meta.json").read_text())
    assert meta["params"]["t_max"] == 40.0 and meta["params"]["away"] == "abeam"
    runs = pd.read_csv(tmp_path / "study" / "sensitivity" / "runs.csv")
    assert set(runs["world"]) == {"M1", "M2"}


def test_study_commands_take_set_and_variant(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, _ = run(
        capsys,
        "study",
        "mechanisms",
        "--out",
        str(tmp_path),
        "--runs",
        "1",
        "--set",
        "t_max=20",
        "--variant",
        "ties=random",
        "--quiet",
        "--no-plots",
    )
    assert code == 0
    meta = json.loads((tmp_path / "study" / "mechanisms" / "meta.json").read_text())
    assert meta["params"]["t_max"] == 20.0 and meta["params"]["ties"] == "random"
    code, _, err = run(capsys, "study", "mechanisms", "--set", "t_max=soon")
    assert code != 0 and "--set: expected NAME=NUMBER" in err
    code, _, err = run(capsys, "study", "mechanisms", "--variant", "ties=sometimes")
    assert code != 0 and "ties" in err
