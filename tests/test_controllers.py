"""Controllers written in Python on the real simulator: the same loop as the built-in
systems, naming by import path, identity in the store, the examples of docs/controllers.md
(R1 against Table 4, the Q-learner), plans, sweeps, the study, Dask and the errors."""

from __future__ import annotations

import json
import math
import sqlite3
import sys
import types
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy import stats

import example_controllers
import idiorust
import probe_controllers
from helpers import run_cli
from idiorust import _core, controllers
from idiorust.engines.backend import NativeBackend
from idiorust.experiments import Params, Plan, World, load_plan, paper_protocol, run_plan
from idiorust.plan.plans import PlanError
from idiorust.runs.store import ResultStore
from idiorust.sweep import SweepSpec, sweep
from idiorust.systems import TABLE4
from optional import require

R1 = "example_controllers:PythonR1"


def same(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Equal summaries, NaN equal to NaN."""
    nan = {k for k, v in a.items() if isinstance(v, float) and math.isnan(v)}
    return a.keys() == b.keys() and all((k in nan and math.isnan(b[k])) or a[k] == b[k] for k in a)


@pytest.fixture(scope="module")
def m1() -> idiorust.Maze:
    return idiorust.Maze.load("m1")


def test_a_python_alpha_controller_runs_exactly_as_rl(m1: idiorust.Maze) -> None:
    for seed in (1, 2):
        rl = idiorust.RunSpec(m1, "RL", "D1", seed=seed, t_max=300.0, log="full")
        py = idiorust.RunSpec(
            m1, "probe_controllers:Alpha", "D1", seed=seed, t_max=300.0, log="full"
        )
        a, b = idiorust.run(rl), idiorust.run(py)
        assert same(a.summary, b.summary)
        assert a.log is not None and b.log is not None
        for column in ("x", "theta", "executed", "presenting", "rl_verdict"):
            assert np.array_equal(a.log[column], b.log[column])  # type: ignore[literal-required]
        assert py.key() != rl.key()
        assert json.loads(py.key())["system"] == "probe_controllers:Alpha"
        assert py.system == "probe_controllers:Alpha"


def test_the_built_in_specs_hold_no_controller(m1: idiorust.Maze) -> None:
    for system in ("ID", "R8", "RL", "RM"):
        assert "controller" not in json.loads(idiorust.RunSpec(m1, system, "D1").spec_json())
    spec = json.loads(idiorust.RunSpec(m1, example_controllers.QLearner, "D1").spec_json())
    assert spec["system"] == "External"
    assert spec["controller"] == {
        "name": "example_controllers:QLearner",
        "params": {},
        "version": "1",
    }


def test_names_are_canonical_and_their_parameters_are_in_the_key(m1: idiorust.Maze) -> None:
    name = controllers.named("example_controllers:QLearner(learning_rate=0.5, epsilon=0.1)")
    assert name == "example_controllers:QLearner(epsilon=0.1, learning_rate=0.5)"
    assert controllers.named(example_controllers.QLearner, epsilon=0.1, learning_rate=0.5) == name
    keys = {
        idiorust.RunSpec(m1, n, "D1", seed=1).key()
        for n in (name, "example_controllers:QLearner", "example_controllers:QLearner(epsilon=0.1)")
    }
    assert len(keys) == 3
    one_bit = math.nextafter(0.1, 1.0)
    assert controllers.named("example_controllers:QLearner", epsilon=one_bit) != controllers.named(
        "example_controllers:QLearner", epsilon=0.1
    )
    assert controllers.system_name("i_d") == "ID"


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("nomodule_here:X", "cannot import module 'nomodule_here'"),
        ("probe_controllers:Missing", "has no 'Missing'"),
        ("probe_controllers:NOT_A_CLASS", "is not a class"),
        ("probe_controllers:NoSelect", "lacks select"),
        ("probe_controllers:Broken", "parameters do not fit"),
        ("probe_controllers:Alpha(3)", "by keyword only"),
        ("probe_controllers:Alpha(x=len)", "not a literal"),
        ("probe_controllers:Broken(mode=float('nan'))", "not a literal"),
        ("probe_controllers:Broken(mode={'a': 1})", "is not a bool"),
        ("1bad:X", "expected an import path"),
        ("probe_controllers:", "expected an import path"),
    ],
)
def test_a_controller_that_cannot_be_used_is_a_config_error_naming_it(
    m1: idiorust.Maze, name: str, message: str
) -> None:
    with pytest.raises(idiorust.ConfigError, match="controller") as info:
        idiorust.RunSpec(m1, name, "D1")
    assert message in str(info.value)
    with pytest.raises(idiorust.ConfigError, match=message.replace("(", r"\(")):
        World("M1", "m1", (name,), ("D1",), runs=1).validate("plan")


def test_a_class_defined_in_a_function_is_refused() -> None:
    class Local(probe_controllers.Alpha):
        pass

    with pytest.raises(idiorust.ConfigError, match="top level of a module"):
        controllers.resolve(Local)


def test_parameters_of_other_systems_are_refused_naming_the_controller() -> None:
    with pytest.raises(
        idiorust.ConfigError, match=r"controller probe_controllers:Alpha: .*mu_stall"
    ):
        _core.check_params("probe_controllers:Alpha", mu_stall=40.0)
    _core.check_params("probe_controllers:Alpha", eta=0.2, t_max=30.0)
    with pytest.raises(idiorust.ConfigError, match="RunSpec"):
        idiorust.Controller("probe_controllers:Alpha")


def _rank_counts(maze: idiorust.Maze, system: Any, seeds: range) -> np.ndarray:
    counts = np.zeros(16, dtype=np.int64)
    for seed in seeds:
        result = idiorust.run(
            idiorust.RunSpec(maze, system, "D1", seed=seed, t_max=600.0, log="full")
        )
        assert result.log is not None
        ranks = result.log["rank_executed"]  # type: ignore[typeddict-item]
        counts += np.bincount(np.asarray(ranks, dtype=np.int64) - 1, minlength=16)
    return counts


def _shares(system: str) -> np.ndarray:
    """Table 4's shares over S1 ranks 1..16 of a system with one regime."""
    regime = TABLE4[system]["regimes"]["always"]
    alpha = regime["alpha"] / 100.0
    out = np.zeros(16)
    out[0] = alpha
    if regime["alternative"] == "uniform":
        out[1:] = (1.0 - alpha) / 15.0
    else:
        out[1:4] = np.asarray(regime["ranked"]) / 100.0
    return out


def test_python_r1_selects_with_table4_frequencies(m1: idiorust.Maze) -> None:
    counts = _rank_counts(m1, R1, range(1, 7))
    n = counts.sum()
    assert n > 3000  # six runs of up to 1200 iterations (some complete the course sooner)
    assert stats.chisquare(counts, n * _shares("R1")).pvalue > 0.001
    # The same counts are refused against neighbouring rules, so the test can fail: R4's
    # row never draws the 4th best or lower, and R1's draw with R6's lower alpha share
    # (its regime after a failure) does not fit either.
    r4 = _shares("R4")
    assert r4[3:].sum() == 0 and counts[3:].sum() > 0
    unsuccessful = TABLE4["R6"]["regimes"]["unsuccessful"]["alpha"] / 100.0
    shifted = np.array([unsuccessful, *[(1.0 - unsuccessful) / 15.0] * 15])
    assert stats.chisquare(counts, n * shifted).pvalue < 0.001
    # And the native R1, measured the same way, agrees.
    native = _rank_counts(m1, "R1", range(1, 7))
    assert stats.chisquare(native, native.sum() * _shares("R1")).pvalue > 0.001


def test_table4_is_the_native_table() -> None:
    assert set(TABLE4) == set(idiorust.experiments.PROBABILISTIC_SYSTEMS)
    for row in TABLE4.values():
        for regime in row["regimes"].values():
            ranked = regime["ranked"] or [100.0 - regime["alpha"]]
            assert math.isclose(regime["alpha"] + sum(ranked), 100.0)


def test_the_q_learner_learns_from_the_verdicts_and_is_deterministic(m1: idiorust.Maze) -> None:
    def run(name: str, seed: int = 4) -> dict[str, Any]:
        return dict(idiorust.run(idiorust.RunSpec(m1, name, "D1", seed=seed, t_max=300.0)).summary)

    q = "example_controllers:QLearner(epsilon=0.1)"
    first = run(q)
    assert same(first, run(q))
    assert not same(first, run(q, seed=5))
    assert not same(first, run("example_controllers:QLearner(epsilon=0.1, learning_rate=0.0)"))
    assert first["mu_rate"] > 0.0


@pytest.mark.parametrize(
    ("mode", "iteration", "message", "cause"),
    [
        ("raise", 3, "select raised ValueError: boom", ValueError),
        ("str", 3, "select returned '3' (str), expected an antibody index", None),
        ("bool", 3, "select returned True (bool)", None),
        ("float", 3, "select returned 3.0 (float)", None),
        ("none", 3, "select returned None (NoneType)", None),
        ("range", 3, "select returned antibody 16, expected an index in 0..15", None),
        ("learn", 1, "learn raised ArithmeticError: cannot learn", ArithmeticError),
        ("reset", 0, "building it or its reset(seed) raised RuntimeError", RuntimeError),
    ],
)
def test_a_misbehaving_controller_is_named_with_the_iteration(
    m1: idiorust.Maze, mode: str, iteration: int, message: str, cause: type | None
) -> None:
    name = f"probe_controllers:Broken(mode={mode!r})"
    with pytest.raises(idiorust.ControllerError) as info:
        idiorust.run(idiorust.RunSpec(m1, name, "D1", seed=1, t_max=30.0))
    text = str(info.value)
    assert text.startswith(f"controller {name}: "), text
    assert message in text and text.endswith(f"at iteration {iteration}"), text
    assert info.value.controller == name
    assert info.value.iteration == iteration
    if cause is None:
        assert info.value.__cause__ is None
    else:
        assert isinstance(info.value.__cause__, cause)


def test_a_failing_controller_loses_nothing_stored(tmp_path: Path) -> None:
    good = Plan(
        "good",
        (World("M1", "m1", ("ID", "probe_controllers:Alpha"), ("D1",), runs=2),),
        params=Params(t_max=30.0),
    )
    broken = Plan(
        "broken",
        (World("M1", "m1", ("R8", "probe_controllers:Broken(mode='raise')"), ("D1",), runs=2),),
        params=Params(t_max=30.0),
    )
    path = tmp_path / "results.sqlite"
    with ResultStore(path) as store:
        first = run_plan(good, NativeBackend(), store, progress=False, threads=2)
        with pytest.raises(idiorust.ControllerError, match=r"Broken\(mode='raise'\)"):
            run_plan(broken, NativeBackend(), store, progress=False, threads=1)
    with ResultStore(path) as store:
        assert set(first.frame["key"]) <= set(store.keys())
        systems = set(store.load_runs()["system"])
    assert {"ID", "probe_controllers:Alpha"} <= systems
    assert not any("Broken" in s for s in systems)
    db = sqlite3.connect(path)
    try:
        assert db.execute("SELECT COUNT(*) FROM runs").fetchone()[0] >= 4
    finally:
        db.close()


def test_python_r1_runs_in_the_paper_protocol_and_its_report(tmp_path: Path) -> None:
    from idiorust.report.reproduction import write_outputs

    protocol = paper_protocol(runs=2, params=Params(t_max=40.0))
    m1, m2 = protocol.worlds
    systems = tuple(R1 if s == "R1" else s for s in m1.systems)
    plan = Plan(
        "paper-python-r1", (World(**{**m1.__dict__, "systems": systems}), m2), protocol.params
    )
    with ResultStore(tmp_path / "results.sqlite") as store:
        result = run_plan(plan, NativeBackend(), store, progress=False, threads=2)
        again = run_plan(plan, NativeBackend(), store, progress=False, threads=2)
    assert again.executed == 0 and again.reused == result.executed + result.reused
    assert (result.frame["system"] == R1).sum() == 2
    write_outputs(result, tmp_path / "out")
    report = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    assert R1 in report
    table5 = (tmp_path / "out" / "table5.csv").read_text(encoding="utf-8")
    assert R1 in table5


def test_a_plan_file_a_sweep_and_the_study_take_a_controller(tmp_path: Path) -> None:
    plan_file = tmp_path / "plan.toml"
    plan_file.write_text(
        "name = 'q'\n[params]\nt_max = 30.0\n[[worlds]]\nname = 'M1'\nmaze = 'm1'\n"
        "systems = ['ID', 'example_controllers:QLearner(epsilon=0.05)']\n"
        "paratopes = ['D1']\nruns = 1\n",
        encoding="utf-8",
    )
    with pytest.raises(PlanError, match="names the Python controller 'example_controllers:Q"):
        load_plan(plan_file)  # code to run: only when trusted
    plan = load_plan(plan_file, trust=True)
    assert plan.worlds[0].systems[1] == "example_controllers:QLearner(epsilon=0.05)"
    spec = SweepSpec(
        example_controllers.PythonR1,
        {"eta": "0.05,0.2"},
        maze="m1",
        runs=2,
        params=Params(t_max=30.0),
    )
    assert spec.system == R1
    result = sweep(spec, tmp_path / "sweep", engine="local", threads=2, progress=False)
    assert len(result.runs) == 4 and set(result.runs["system"]) == {R1}
    from idiorust.study import StudyOptions
    from idiorust.study import sections as study

    mech = study.mechanisms_study(
        NativeBackend(),
        tmp_path / "study",
        runs=2,
        systems=("ID", R1),
        baselines=(),
        options=StudyOptions(params=Params(t_max=30.0), threads=2, make_plots=False),
    )
    assert set(mech.tables["systems"]["system"]) == {"ID", R1}


def test_the_command_line_runs_a_controller(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run_cli(
        ["run", "--system", R1, "--maze", "m1", "--seed", "2", "--t-max", "20"], capsys
    )
    assert code == 0, err
    assert json.loads(out)["iterations"] == 40
    code, _, err = run_cli(["run", "--system", "nomodule_here:X", "--maze", "m1"], capsys)
    assert code == 2 and "cannot import module 'nomodule_here'" in err


def test_a_python_controller_runs_on_dask_workers(tmp_path: Path) -> None:
    distributed = require("distributed")
    from idiorust.engines import DaskEngine

    plan = Plan("dask-q", (World("M1", "m1", (R1,), ("D1",), runs=4),), params=Params(t_max=30.0))
    # A class this process knows but the workers cannot import: a clear error.
    hidden = types.ModuleType("only_in_this_process")
    exec(
        "class Hidden:\n    def reset(self, seed): pass\n"
        "    def select(self, o, i): return o['alpha']\n",
        hidden.__dict__,
    )
    hidden.Hidden.__module__ = "only_in_this_process"
    sys.modules["only_in_this_process"] = hidden
    try:
        lost = Plan(
            "dask-hidden",
            (World("M1", "m1", ("only_in_this_process:Hidden",), ("D1",), runs=1),),
            params=Params(t_max=30.0),
        )
        with (
            distributed.LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
            ) as cluster,
            distributed.Client(cluster) as client,
        ):
            engine = DaskEngine(client=client, batch_size=2)
            with ResultStore(tmp_path / "dask.sqlite") as store:
                remote = run_plan(plan, NativeBackend(), store, progress=False, engine=engine)
                with pytest.raises(
                    idiorust.ConfigError, match=r"only_in_this_process.*cannot import module"
                ):
                    run_plan(
                        lost,
                        NativeBackend(),
                        store,
                        progress=False,
                        engine=DaskEngine(client=client, batch_size=1, retries=0),
                    )
                assert set(store.keys()) >= set(remote.frame["key"])
    finally:
        del sys.modules["only_in_this_process"]
    with ResultStore(tmp_path / "local.sqlite") as store:
        local = run_plan(plan, NativeBackend(), store, progress=False, threads=2)
    assert remote.executed == 4
    assert local.frame.equals(remote.frame)
