"""The model variants: one native list, carried by RunSpec, Params, plans, sweeps and the
command line; each changes a real run only when selected."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from helpers import run_cli
from idiorust import _core
from idiorust.errors import ConfigError
from idiorust.plan.plans import VARIANT_CHOICES, Params, plan_from_dict
from idiorust.plan.sweep import cell_label, parse_param, spec_from_options

M1 = _core.Maze.load("m1")
SHORT: dict[str, Any] = {"t_max": 100.0}


def _summary(system: str = "ID", paratope: Any = "D1", **params: Any) -> dict[str, Any]:
    """A run's summary, NaN (a rate without samples) as None so that equal runs compare
    equal."""
    spec = _core.RunSpec(M1, system, paratope, 1, **SHORT, **params)
    summary = dict(_core.run(spec).summary)
    return {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in summary.items()}


def test_the_native_list_is_the_one_home_of_the_names() -> None:
    listed = {v["name"]: v for v in _core.variants()}
    fields = {f.name for f in dataclasses.fields(Params)}
    assert set(listed) <= fields
    assert set(VARIANT_CHOICES) == {n for n, v in listed.items() if v["values"]}
    for name, v in listed.items():
        assert v["alternatives"], name
        if v["values"]:
            assert v["values"][0] == v["default"]
            assert getattr(Params(), name) is None  # None: the documented model
    numbers = {n for n, v in listed.items() if not v["values"]}
    assert numbers == {"epsilon", "steer_gain", "progress_k", "turn_limit"}
    settings = [setting for _, setting, _ in _core.ablations()]
    assert settings == ["k1=0", "stimulation=off", "memory=off", "eta=0"]
    # The stub's Literal types accept exactly the native values.
    stub = Path(_core.__file__).with_name("_core.pyi").read_text()
    for name, values in VARIANT_CHOICES.items():
        literal = ", ".join(f'"{v}"' for v in values)
        assert f"{name}: Literal[{literal}] | None = None" in stub, name


def test_every_variant_is_documented_in_the_model_table() -> None:
    doc = (Path(__file__).parents[1] / "docs" / "model.md").read_text()
    for v in _core.variants():
        assert f"| `{v['name']}` |" in doc, v["name"]


def test_the_defaults_named_explicitly_are_the_default_run() -> None:
    plain = _core.RunSpec(M1, "ID", "D1", 1)
    named = _core.RunSpec(M1, "ID", "D1", 1, **{n: v[0] for n, v in VARIANT_CHOICES.items()})
    assert named.key() == plain.key()
    assert json.loads(plain.key())["key_version"] == _core.KEY_VERSION == 3
    assert '"variants":{' in plain.spec_json()
    assert _core.RunSpec(M1, "ID", "D1", 1, ties="random").key() != plain.key()


ALTERNATIVES = [
    {"idiotypic_sums": "presenting"},
    {"concentration_total": "one"},
    {"competitors": "matching"},
    {"stimulation": "off"},
    {"memory": "off"},
    {"epsilon": 0.1},
    {"steering": "proportional", "steer_gain": 0.5},
    {"steering": "cap"},
    {"away": "abeam"},
    {"open_space": "progress"},
    {"open_space": "progress_turn", "turn_limit": 10.0},
    {"k1": 0.0},
    {"eta": 0.0},
]


@pytest.mark.parametrize("variant", ALTERNATIVES, ids=lambda v: ",".join(map(str, v.items())))
def test_each_alternative_changes_a_real_run(variant: dict[str, Any]) -> None:
    default = _summary()
    changed = _summary(**variant)
    assert changed != default
    assert _summary(**variant) == changed, "deterministic"


def test_steering_changes_every_system_that_runs_the_variable_turns() -> None:
    for system in ("RL", "R8"):
        assert _summary(system, steering="cap") != _summary(system)


def test_random_ties_change_a_run_whose_paratope_ties_everywhere() -> None:
    flat = np.full((16, 8), 0.6)
    lowest = _summary(paratope=flat)
    random = _summary(paratope=flat, ties="random")
    assert random != lowest
    assert _summary(paratope=flat, ties="random") == random


def test_the_rl_scheme_names_the_existing_scores() -> None:
    with pytest.warns(UserWarning, match="no upper bound"):
        named = _core.RunSpec(M1, "ID", "D1", 1, rl_scheme="fixed", rl_magnitude=0.05)
    with pytest.warns(UserWarning, match="no upper bound"):
        implied = _core.RunSpec(M1, "ID", "D1", 1, rl_magnitude=0.05)
    assert named.key() == implied.key()
    assert _core.RunSpec(M1, "ID", "D1", 1, rl_scheme="bounded").key() == (
        _core.RunSpec(M1, "ID", "D1", 1).key()
    )
    with pytest.raises(ConfigError, match=r"rl_scheme.*needs `rl_magnitude`"):
        _core.RunSpec(M1, "ID", "D1", 1, rl_scheme="fixed")
    with pytest.raises(ConfigError, match=r"rl_magnitude.*contradicts"):
        _core.check_params(rl_scheme="bounded", rl_magnitude=0.1)
    with pytest.raises(ConfigError, match=r"rl_scheme.*expected one of bounded, fixed"):
        _core.check_params(rl_scheme="sarsa")


@pytest.mark.parametrize(
    ("params", "message"),
    [
        (
            {"ties": "highest"},
            'variant ties = "highest" is unknown: expected one of lowest, random',
        ),
        ({"memory": "no"}, 'variant memory = "no" is unknown: expected one of on, off'),
        ({"ties": 1}, "argument `ties`: expected a string"),
        ({"epsilon": 1.5}, "epsilon = 1.5 is invalid"),
        ({"steer_gain": -1.0}, "steer_gain = -1 is invalid"),
        ({"steering": "pid"}, "expected one of interval, proportional, cap"),
        ({"progress_k": 2.5}, "progress_k = 2.5 is invalid"),
        ({"open_space": "far"}, "expected one of forward, progress, progress_turn"),
    ],
)
def test_bad_values_are_refused_by_the_native_rules(params: dict[str, Any], message: str) -> None:
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        _core.RunSpec(M1, "ID", "D1", 1, **params)
    with pytest.raises(
        ConfigError, match=r"epsilon|steer_gain|ties|memory|steering|progress_k|open"
    ):
        Params(**params)


def test_params_plans_and_sweeps_carry_the_variants(tmp_path: Path) -> None:
    p = Params(memory="off", epsilon=0.05)
    assert p.as_dict()["memory"] == "off" and p.as_dict()["epsilon"] == 0.05
    assert "memory" not in Params().as_dict()
    plan = plan_from_dict(
        {
            "name": "v",
            "params": {"ties": "random", "stimulation": "off"},
            "worlds": [{"name": "M1", "maze": "m1", "systems": ["ID"], "paratopes": ["D1"]}],
        }
    )
    assert (plan.params.ties, plan.params.stimulation) == ("random", "off")
    with pytest.raises(ConfigError, match="ties"):
        plan_from_dict(
            {
                "name": "v",
                "params": {"ties": "sometimes"},
                "worlds": [{"name": "M1", "maze": "m1", "systems": ["ID"], "paratopes": ["D1"]}],
            }
        )
    assert parse_param("ties=lowest,random") == ("ties", ("lowest", "random"))
    spec = spec_from_options(
        system="ID",
        maze="m1",
        axes=[("memory", "on,off"), ("k1", "0,0.65")],
        runs=1,
        paratopes=["D1"],
        fixed={"t_max": 20.0, "ties": "random"},
    )
    labels = [cell_label(c) for c in spec.cells()]
    assert labels == [
        "memory=on,k1=0",
        "memory=on,k1=0.65",
        "memory=off,k1=0",
        "memory=off,k1=0.65",
    ]
    assert {r.params.ties for r in spec.requests()} == {"random"}
    with pytest.raises(ConfigError, match="memory"):
        spec_from_options(
            system="ID",
            maze="m1",
            axes=[("memory", "on,maybe")],
            runs=1,
            paratopes=["D1"],
            fixed={},
        )


def test_the_command_line_lists_selects_and_sweeps_variants(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = run_cli(["variants"], capsys)
    assert code == 0, err
    for v in _core.variants():
        assert out.count(f"{v['name']}: ") >= 1
    assert "no memory: memory=off" in out

    base = ["run", "--system", "ID", "--maze", "m1", "--seed", "1", "--t-max", "100"]
    code, out, err = run_cli(base, capsys)
    assert code == 0, err
    default = json.loads(out)
    code, out, err = run_cli([*base, "--variant", "memory=off", "--epsilon", "0.1"], capsys)
    assert code == 0, err
    changed = json.loads(out)
    assert changed != default
    assert changed == _summary(memory="off", epsilon=0.1)
    code, _, err = run_cli([*base, "--variant", "bogus=1"], capsys)
    assert code == 2 and "unknown variant 'bogus'" in err
    code, _, err = run_cli([*base, "--variant", "ties=highest"], capsys)
    assert code == 1 and "expected one of lowest, random" in err

    out_dir = tmp_path / "sweep"
    args = [
        "sweep",
        "--system",
        "ID",
        "--maze",
        "m1",
        "--param",
        "memory=on,off",
        "--param",
        "concentration_total=n,one",
        "--set",
        "t_max=20",
        "--variant",
        "ties=random",
        "--runs",
        "1",
        "--paratopes",
        "D1",
        "--out",
        str(out_dir),
        "--threads",
        "1",
        "--quiet",
    ]
    code, out, err = run_cli(args, capsys)
    assert code == 0, err
    cells = pd.read_csv(out_dir / "cells.csv")
    assert list(cells["label"]) == [
        "memory=on,concentration_total=n",
        "memory=on,concentration_total=one",
        "memory=off,concentration_total=n",
        "memory=off,concentration_total=one",
    ]
    assert list(out_dir.glob("heatmap-F*.png"))
