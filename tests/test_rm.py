"""RM, the memory controller: a system of every list but the paper's, its parameters, a plan
and a sweep on the real simulator."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

import idiorust
from helpers import run_cli
from idiorust import _core
from idiorust.engines.backend import NativeBackend
from idiorust.experiments import (
    EXTENSION_SYSTEMS,
    PROBABILISTIC_SYSTEMS,
    SYSTEMS,
    Params,
    Plan,
    PlanError,
    World,
    paper_protocol,
    run_plan,
)
from idiorust.runs.store import ResultStore
from idiorust.sweep import SweepSpec, sweep

RM_PARAMS = ("memory_decay", "memory_weight", "match_weight", "similarity_weight")


def test_rm_is_an_extension_outside_the_paper_s_protocol() -> None:
    assert EXTENSION_SYSTEMS == ("RM",)
    assert SYSTEMS[-1] == "RM" and "RM" not in PROBABILISTIC_SYSTEMS
    assert _core.system_name("rm") == "RM"
    protocol = paper_protocol()
    assert all("RM" not in (*w.systems, *w.baselines) for w in protocol.worlds)


def test_rm_parameters_are_checked_in_rust_and_name_themselves() -> None:
    for name in RM_PARAMS:
        with pytest.raises(idiorust.ConfigError, match=f"{name} applies to RM only, not to R8"):
            _core.check_params("R8", **{name: 0.5})
        with pytest.raises(idiorust.ConfigError, match=name):
            _core.check_params("RM", **{name: -1.0})
        with pytest.raises(idiorust.ConfigError, match=name):
            Params(**{name: 101.0})  # type: ignore[arg-type]
    with pytest.raises(idiorust.ConfigError, match="memory_decay"):
        Params(memory_decay=1.5)
    # mu_stall and mu_free are RM's too, in percent.
    _core.check_params("RM", mu_stall=40.0, mu_free=10.0, memory_weight=2.0)
    with pytest.raises(idiorust.ConfigError, match="mu_stall"):
        _core.check_params("RM", mu_stall=100.5)
    with pytest.raises(idiorust.ConfigError, match="mu_stall applies to R7, R8, R9 and RM only"):
        _core.check_params("ID", mu_stall=40.0)
    with pytest.raises(idiorust.ConfigError, match="memory_weight"):
        idiorust.Controller("RM", memory_weight="high")


def test_a_run_spec_of_rm_states_its_whole_rule() -> None:
    maze = idiorust.Maze.load("m1")
    default = idiorust.RunSpec(maze, "RM", "D1", seed=1)
    rule = json.loads(default.spec_json())["selection"]["Memory"]
    assert set(rule) == {"mu_stall", "mu_free", "decay", *RM_PARAMS[1:]}
    assert rule["decay"] == pytest.approx(0.95)
    heavier = idiorust.RunSpec(maze, "RM", "D1", seed=1, memory_weight=2.0)
    assert json.loads(heavier.spec_json())["selection"]["Memory"]["memory_weight"] == 2.0
    assert heavier.key() != default.key()
    # The other systems' specs do not change: no memory rule in them.
    assert json.loads(idiorust.RunSpec(maze, "R8", "D1", seed=1).spec_json())["selection"] is None


def test_rm_runs_through_a_plan_on_the_simulator(tmp_path: Path) -> None:
    world = World(name="M1", maze="m1", systems=("ID", "rm"), paratopes=("D1", "D2"), runs=2)
    plan = Plan(name="rm-plan", worlds=(world,), params=Params(t_max=60.0))
    assert plan.world("M1").systems == ("ID", "RM")
    with ResultStore(tmp_path / "results.sqlite") as store:
        result = run_plan(plan, NativeBackend(), store, progress=False, threads=2)
        again = run_plan(plan, NativeBackend(), store, progress=False, threads=2)
    frame = result.frame
    rm = frame[frame["system"] == "RM"]
    assert result.executed == 4 and again.reused == 4 and len(rm) == 2
    assert (rm["iterations"] == 120).all()
    # RM draws alternatives to alpha; the two paratopes' runs are different runs.
    assert (rm["mu_rate"] > 0).all() and rm["key"].nunique() == 2
    # A memory parameter in a plan with I_D is refused, naming the system and parameter.
    with pytest.raises(PlanError, match=r"ID: .*memory_weight applies to RM only"):
        Plan(name="bad", worlds=(world,), params=Params(memory_weight=2.0))


def test_rm_is_deterministic_per_seed() -> None:
    maze = idiorust.Maze.load("m1")
    spec = idiorust.RunSpec(maze, "RM", "D1", seed=5, t_max=60.0, log=True)
    first, second = idiorust.run_batch([spec, spec], threads=2)
    assert first.summary == second.summary
    assert (first.log is not None) and (second.log is not None)
    assert (first.log["executed"] == second.log["executed"]).all()
    other = idiorust.run(idiorust.RunSpec(maze, "RM", "D1", seed=6, t_max=60.0, log=True))
    assert other.log is not None
    assert list(other.log["executed"]) != list(first.log["executed"])


def test_a_sweep_over_an_rm_weight(tmp_path: Path) -> None:
    spec = SweepSpec("RM", {"memory_weight": "0,4"}, runs=2, params=Params(t_max=40.0))
    assert [r.params.memory_weight for r in spec.requests()] == [0.0, 0.0, 4.0, 4.0]
    result = sweep(
        spec, tmp_path / "api", backend=NativeBackend(), progress=False, make_plots=False
    )
    assert result.executed == 4
    cells = pd.read_csv(tmp_path / "api" / "cells.csv")
    assert list(cells["memory_weight"]) == [0.0, 4.0]


def test_cli_sweep_over_an_rm_weight(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cli"
    args = ["sweep", "--system", "RM", "--param", "similarity_weight=0,3", "--runs", "2"]
    args += ["--set", "t_max=40", "--out", str(out), "--quiet", "--no-plots"]
    code, stdout, stderr = run_cli(args, capsys)
    assert code == 0, stderr
    assert "cells: 2, runs: 4 (4 executed, 0 reused)" in stdout
    runs = pd.read_csv(out / "runs.csv")
    assert sorted(set(runs["similarity_weight"])) == [0.0, 3.0] and (runs["T"] <= 40.0).all()
    code, _, stderr = run_cli(
        ["sweep", "--system", "R8", "--param", "memory_weight=0,1", "--out", str(tmp_path / "x")],
        capsys,
    )
    assert code != 0 and "memory_weight applies to RM only" in stderr
