"""``idiorust study fit`` end to end on the simulator: the factor space, the split of shared
and own factors, identifiability (a fit recovers a point from its own table) and a killed fit
that resumes without losing or repeating a trial."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from helpers import run_cli, subprocess_env
from idiorust import _core
from idiorust.engines.backend import NativeBackend
from idiorust.errors import ConfigError
from idiorust.plan.plans import Params
from idiorust.runs.store import ResultStore
from idiorust.stats.distance import target_from_frame
from idiorust.study.factors import FACTORS, OWN, SHARED, Point, select_factors
from idiorust.study.points import Protocol, protocol_frames
from optional import require

KILLER = Path(__file__).with_name("fit_killer.py")


def test_every_variant_is_a_factor_with_the_native_levels() -> None:
    by_name = {f.name: f for f in FACTORS}
    for v in _core.variants():
        assert v["name"] in by_name, v["name"]
        if v["values"]:
            assert set(by_name[v["name"]].levels) == set(v["values"])
            assert by_name[v["name"]].levels[0] == v["default"]
    assert {f.scope for f in FACTORS} == {SHARED, OWN}
    for f in FACTORS:
        assert f.why
        if not f.categorical:
            assert f.low <= f.default <= f.high, f.name  # the documented model is inside


def test_a_point_gives_every_system_but_id_its_shared_factors_only() -> None:
    p = Point({"b": 20.0, "memory": "off", "steering": "cap", "noise": 0.02})
    assert p.params("ID") == Params(
        b=20.0, memory="off", steering="cap", laser_noise=0.02, sonar_noise=0.02
    )
    assert p.params("R3") == Params(steering="cap", laser_noise=0.02, sonar_noise=0.02)
    # a factor whose condition fails changes nothing
    assert Point({"steer_gain": 5.0}).params("ID") == Params()
    assert Point({"steering": "proportional", "steer_gain": 5.0}).params("R1").steer_gain == 5.0
    with pytest.raises(ConfigError, match="unknown factor"):
        Point({"bogus": 1.0})
    with pytest.raises(ConfigError, match="steering must be one of"):
        Point({"steering": "<b>"})
    with pytest.raises(ConfigError, match="unknown factor"):
        select_factors(["b", "nope"])


def test_the_other_systems_runs_do_not_depend_on_id_s_own_factors(tmp_path: Path) -> None:
    """The claim behind the split: an own factor changes I_D's runs, not R1's or RL's."""
    backend = NativeBackend()
    short = Params(t_max=60.0)
    own = Point({f.name: f.from_unit(0.9) for f in FACTORS if f.scope == OWN})
    with ResultStore(tmp_path / "r.sqlite") as store:
        got = protocol_frames(
            [Point({}), own], [0], backend, store, protocol=Protocol(size=2, base=short)
        )
    a, b = got.frames[(0, 0)], got.frames[(1, 0)]
    columns = ["T", "sigma", "stalled_iterations", "contacts", "distance"]
    for system in ("R1", "R8", "RL"):
        x = a[a["system"] == system][columns].reset_index(drop=True)
        y = b[b["system"] == system][columns].reset_index(drop=True)
        pd.testing.assert_frame_equal(x, y)
    ids = a["system"] == "ID"
    assert (
        not a[ids][columns]
        .reset_index(drop=True)
        .equals(b[b["system"] == "ID"][columns].reset_index(drop=True))
    )


def test_list_factors_prints_the_space(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(["study", "fit", "--list-factors"], capsys)
    assert code == 0
    lines = out.splitlines()
    assert len(lines) == len(FACTORS) + 1
    assert lines[1].split("\t")[0] == FACTORS[0].name


def test_a_bad_target_or_factor_fails_before_anything_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "t.csv"
    bad.write_text("world,system\nM1,ID\n", encoding="utf-8")
    code, _, err = run_cli(
        ["study", "fit", "--out", str(tmp_path / "o"), "--target", str(bad)], capsys
    )
    assert code != 0 and "missing column" in err and len(err.strip().splitlines()) == 1
    code, _, err = run_cli(
        ["study", "screen", "--out", str(tmp_path / "o"), "--target", str(tmp_path)], capsys
    )
    assert code != 0 and "is a directory" in err
    code, _, err = run_cli(
        ["study", "fit", "--out", str(tmp_path / "o"), "--factors", "b,zz"], capsys
    )
    assert code != 0 and "unknown factor" in err
    assert not (tmp_path / "o" / "results.sqlite").exists()


#: The point the identifiability test hides in a table: a categorical choice and a number.
TRUTH = {"steering": "cap", "stall_epsilon": 0.03}


@pytest.mark.slow
def test_a_fit_recovers_a_point_from_its_own_table(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    require("optuna")
    backend = NativeBackend()
    protocol = Protocol(size=4)
    with ResultStore(tmp_path / "reference.sqlite") as store:
        got = protocol_frames([Point(TRUTH)], range(500, 504), backend, store, protocol=protocol)
    target = target_from_frame(pd.concat(got.frames.values(), ignore_index=True))
    path = tmp_path / "table5.csv"
    target.to_csv(path, index=False)
    out = tmp_path / "fit"
    code, _, err = run_cli(
        [
            "study",
            "fit",
            "--out",
            str(out),
            "--fits",
            "joint",
            "--factors",
            "steering,stall_epsilon",
            "--trials",
            "24",
            "--size",
            "4",
            "--confirm-blocks",
            "2",
            "--target",
            str(path),
            "--no-plots",
            "--quiet",
        ],
        capsys,
    )
    assert code == 0, err
    trials = pd.read_csv(out / "study" / "fit" / "trials.csv")
    done = trials[trials["state"] == "COMPLETE"].sort_values(["value", "number"])
    best = done.iloc[0]
    assert best["steering"] == TRUTH["steering"]
    assert abs(math.log(best["stall_epsilon"] / TRUTH["stall_epsilon"])) < math.log(1.5)
    # the joint fit's best point, as a preset would take it
    fitted = json.loads((out / "study" / "fit" / "paper-fit.json").read_text(encoding="utf-8"))
    assert Params().with_overrides(fitted["overrides"]).steering == TRUTH["steering"]


@pytest.mark.slow
def test_a_killed_fit_resumes_without_losing_or_repeating_a_trial(tmp_path: Path) -> None:
    optuna = require("optuna")
    out = tmp_path / "fit"
    args = [
        "study",
        "fit",
        "--out",
        str(out),
        "--fits",
        "shared",
        "--factors",
        "steering,stall_epsilon",
        "--trials",
        "10",
        "--size",
        "2",
        "--confirm-blocks",
        "1",
        "--no-plots",
        "--quiet",
    ]
    killed = subprocess.run(
        [sys.executable, str(KILLER), "4", *args],
        env=subprocess_env(),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    storage = f"sqlite:///{out / 'fit.sqlite'}"
    before = optuna.load_study(study_name="fit-shared", storage=storage).get_trials()
    states = {t.state.name for t in before}
    assert "RUNNING" in states and len(before) == 10, states
    asked = {t.number: t.params for t in before}
    resumed = subprocess.run(
        [sys.executable, "-m", "idiorust", *args],
        env=subprocess_env(),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert resumed.returncode == 0, resumed.stderr
    after = optuna.load_study(study_name="fit-shared", storage=storage).get_trials()
    assert sorted(t.number for t in after) == list(range(10))  # none lost, none asked again
    assert {t.number: t.params for t in after} == asked
    assert {t.state.name for t in after} <= {"COMPLETE", "PRUNED"}
    told_before = {t.number: t.value for t in before if t.state.name == "COMPLETE"}
    assert all(after[n].value == v for n, v in told_before.items())
