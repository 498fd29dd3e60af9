"""The protocol as data, seeds and common random numbers, plan validation and the runner."""

from __future__ import annotations

import json
import zlib
from collections import Counter
from collections.abc import Iterator, Sequence
from pathlib import Path

import pytest

from fakes import FakeBackend
from idiorust import _core
from idiorust.errors import ConfigError
from idiorust.experiments import (
    PROBABILISTIC_SYSTEMS,
    Params,
    Plan,
    PlanError,
    RunRequest,
    World,
    crn_seed,
    load_plan,
    paper_protocol,
    plan_from_dict,
    run_plan,
    split_runs,
)
from idiorust.runs.store import ResultStore
from idiorust.summary import Summary


def test_paper_protocol_counts() -> None:
    plan = paper_protocol()
    m1, m2 = plan.worlds
    assert (m1.name, m1.maze, m1.paratopes, m2.name, m2.maze, m2.paratopes) == (
        "M1", "m1", ("D1", "D2"), "M2", "m2", ("D1", "D3"),
    )  # fmt: skip
    r1 = plan.requests(m1)
    assert len(r1) == 11 * 12
    table = [r for r in r1 if not r.baseline]
    assert len(table) == 120 and {r.system for r in r1 if r.baseline} == {"RL"}
    per_cell = Counter((r.system, r.paratope) for r in r1)
    assert set(per_cell.values()) == {6}
    r2 = plan.requests(m2)
    assert len(r2) == 24 and {r.system for r in r2} == {"ID", "R8"}
    assert m2.best_of == "M1"
    assert Counter(r.paratope for r in r2) == {"D1": 12, "D3": 12}


def test_seeds_are_common_random_numbers() -> None:
    plan = paper_protocol()
    for world in plan.worlds:
        by_cell: dict[tuple[str, int], set[int]] = {}
        for r in plan.requests(world):
            by_cell.setdefault((r.paratope, r.replicate), set()).add(r.seed)
        assert all(len(seeds) == 1 for seeds in by_cell.values())  # same for every system
        all_seeds = [next(iter(s)) for s in by_cell.values()]
        assert len(set(all_seeds)) == len(all_seeds)  # distinct across cells
        for (paratope, k), seeds in by_cell.items():
            assert seeds == {crn_seed(world.name, paratope, k)}


def test_seed_function_is_documented_and_stable() -> None:
    assert crn_seed("M1", "D1", 3) == zlib.crc32(b"0:M1:D1") * 2**20 + 3
    assert crn_seed("M1", "D1", 0, salt=1) == zlib.crc32(b"1:M1:D1") * 2**20
    assert crn_seed("M2", "D3", 11) < 2**52
    with pytest.raises(PlanError):
        crn_seed("M1", "D1", -1)
    with pytest.raises(PlanError):
        crn_seed("M1", "D1", True)


def test_reduced_runs_split_and_prefix() -> None:
    assert split_runs(12, 2) == (6, 6)
    assert split_runs(5, 2) == (3, 2)
    assert split_runs(1, 2) == (1, 0)
    full = paper_protocol()
    small = paper_protocol(runs=4)
    assert small.name == "paper-4runs" and full.name == "paper"
    small_m1 = small.requests(small.worlds[0])
    assert Counter(r.paratope for r in small_m1 if r.system == "ID") == {"D1": 2, "D2": 2}
    full_seeds = {(r.system, r.paratope, r.seed) for r in full.requests(full.worlds[0])}
    assert {(r.system, r.paratope, r.seed) for r in small_m1} <= full_seeds
    assert paper_protocol(runs=3).world("M1").runs_per_paratope() == (2, 1)


@pytest.mark.parametrize(
    ("world", "message"),
    [
        ({"systems": ("ID", "R10")}, "unknown system 'R10'"),
        ({"systems": ()}, "'systems' is empty"),
        ({"systems": ("ID", "ID")}, "duplicate system"),
        ({"baselines": ("ID",)}, "both system and baseline"),
        ({"paratopes": ("D9",)}, "unknown paratope 'D9'"),
        ({"paratopes": ("D1", "D1")}, "duplicate paratopes"),
        ({"runs": 0}, "'runs'"),
        ({"runs": 2.5}, "'runs'"),
        ({"maze": " "}, "'maze'"),
        ({"seeds": (1,), "runs": 4}, "'seeds' has 1 entries"),
        ({"seeds": (1, -2)}, r"seeds: argument `seed`: expected an integer in \[0, 2\*\*63\)"),
        ({"seeds": (1, 2**63)}, r"seeds: .*out of range"),
        ({"best_of": "M9"}, "earlier world"),
    ],
)
def test_plan_validation_names_what_and_where(world: dict[str, object], message: str) -> None:
    spec: dict[str, object] = {"name": "W1", "maze": "m1", "systems": ("ID",),
                               "paratopes": ("D1",), "runs": 2, **world}  # fmt: skip
    with pytest.raises(PlanError, match=message) as info:
        Plan(name="mine", worlds=(World(**spec),))  # type: ignore[arg-type]
    assert isinstance(info.value, ValueError) and isinstance(info.value, ConfigError)
    assert "plan 'mine'" in str(info.value) and "W1" in str(info.value)


def test_plan_level_validation() -> None:
    w = World("A", "m1", ("ID",), ("D1",), runs=1)
    with pytest.raises(PlanError, match="duplicate world"):
        Plan("p", (w, w))
    with pytest.raises(PlanError, match="no worlds"):
        Plan("p", ())
    with pytest.raises(PlanError, match="non-empty name"):
        Plan("", (w,))
    with pytest.raises(PlanError, match="sequence of names"):
        World("A", "m1", "ID", ("D1",))  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"eta": -0.1}, "eta = -0.1 is invalid"),
        ({"b": float("nan")}, "b = NaN is invalid: must be finite"),
        ({"t_max": "long"}, "`t_max`: expected a number"),
        ({"k2": 2.0}, "k2 = 2 is invalid"),
        ({"b": True}, "`b`"),
    ],
)
def test_params_validation_is_the_native_one(overrides: dict[str, object], message: str) -> None:
    # The rules are the native module's (one home): the same error as RunSpec's, named.
    with pytest.raises(ConfigError, match=message) as info:
        Params().with_overrides(overrides, "here")
    assert str(info.value).startswith("here: ")
    with pytest.raises(ConfigError, match=message):
        _core.check_params(**overrides)


def test_params_unknown_name_is_a_plan_error() -> None:
    with pytest.raises(PlanError, match="unknown parameter"):
        Params().with_overrides({"speed": 3})


def test_params_learning_off_and_noise_off() -> None:
    # eta = 0 switches learning off (the Rust tests use it); exact switches the noise off
    assert Params(eta=0).eta == 0.0
    assert Params(exact=True).as_dict()["exact"] is True
    assert "exact" not in Params().as_dict()  # a noisy run's stored parameters are unchanged


def test_system_dependent_rules_name_the_world_and_system() -> None:
    params = Params(mu_stall=50.0)
    params.check("R8")
    with pytest.raises(PlanError, match=r"world 'A', ID: .*mu_stall applies to R7, R8, R9 and RM"):
        Plan("p", (World("A", "m1", ("R8", "ID"), ("D1",), runs=1),), params=params)
    with pytest.raises(ConfigError, match="mu_stall = 150 is invalid"):
        Params(mu_stall=150.0).check("R8")


def test_system_names_are_spelt_as_the_api_accepts_them() -> None:
    world = World("A", "m1", ("id", "r8"), ("D1",), runs=1, baselines=("rl",))
    assert (world.systems, world.baselines) == (("ID", "R8"), ("RL",))
    assert World("A", "m1", ("I_D",), ("D1",)).systems == ("ID",)


def test_params_defaults_are_the_papers() -> None:
    p = Params()
    assert (p.b, p.k1, p.k2, p.eta, p.interval, p.t_max) == (80.0, 0.65, 0.05, 0.1, 0.5, 1200.0)
    assert Params(b=40).b == 40.0 and isinstance(Params(b=40).b, float)


def test_plan_round_trip_and_files(tmp_path: Path) -> None:
    plan = Plan(
        "study",
        (
            World("A", "m1", ("ID", "R8"), ("D1", "D2"), runs=4, baselines=("RL",)),
            World("B", "m2", ("ID",), ("D3",), runs=2, best_of="A", seeds=(7, 8)),
        ),
        params=Params(eta=0.2),
        seed_salt=5,
    )
    assert plan_from_dict(plan.to_dict()) == plan
    toml = tmp_path / "plan.toml"
    toml.write_text(
        'name = "t"\n[params]\neta = 0.2\n[[worlds]]\nname = "A"\nmaze = "m1"\n'
        'systems = ["ID", "R1"]\nparatopes = ["D1"]\nruns = 3\n'
    )
    loaded = load_plan(toml)
    assert loaded.params.eta == 0.2 and loaded.world("A").runs == 3
    js = tmp_path / "plan.json"
    js.write_text(json.dumps(plan.to_dict()))
    assert load_plan(js) == plan
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "t"\n[[worlds]]\nname = "A"\nmaze = "m1"\nsystems = ["X"]\n')
    with pytest.raises(PlanError, match="lacks 'paratopes'"):
        load_plan(bad)
    bad.write_text("name = [")
    with pytest.raises(PlanError, match="not a valid plan file"):
        load_plan(bad)
    with pytest.raises(PlanError, match="cannot read"):
        load_plan(tmp_path / "missing.toml")
    with pytest.raises(PlanError, match="unknown key"):
        plan_from_dict({"name": "x", "worlds": [], "colour": 1})


def test_explicit_seeds_replace_the_function() -> None:
    plan = Plan("s", (World("A", "m1", ("ID", "R1"), ("D1", "D2"), runs=4, seeds=(11, 12)),))
    seeds = {(r.system, r.paratope, r.replicate): r.seed for r in plan.requests(plan.worlds[0])}
    assert seeds[("ID", "D1", 1)] == seeds[("R1", "D2", 1)] == 12


class RankedBackend(FakeBackend):
    """The fake backend with a chosen best probabilistic system in M1."""

    def __init__(self, best: str) -> None:
        super().__init__()
        self.best = best

    def summary(self, request: RunRequest) -> Summary:
        out = super().summary(request)
        if request.world == "M1" and request.system == self.best:
            out["T"], out["sigma"] = 150.0, 5
        return out


@pytest.mark.parametrize("best", ["R3", "R8"])
def test_m2_runs_r8_and_the_best_of_m1(tmp_path: Path, best: str) -> None:
    with ResultStore(tmp_path / "s.sqlite") as store:
        result = run_plan(paper_protocol(runs=2), RankedBackend(best), store, progress=False)
    expected = ("ID", "R8") if best == "R8" else ("ID", "R8", best)
    assert result.systems["M2"] == expected
    m2 = result.frame[result.frame["world"] == "M2"]
    assert tuple(dict.fromkeys(m2["system"])) == expected
    assert len(m2) == 2 * len(expected)
    # CRN: the added system met the same seeds as I_D
    seeds = m2.groupby("system")["seed"].apply(tuple)
    assert len(set(seeds)) == 1


def test_runner_resumes_and_reuses(tmp_path: Path) -> None:
    backend = FakeBackend(favour=("R8",))  # M1's best R system is R8: M2 adds none
    with ResultStore(tmp_path / "s.sqlite") as store:
        first = run_plan(paper_protocol(runs=2), backend, store, progress=False)
        assert first.executed == len(first.frame) == 26 and first.reused == 0
        again = run_plan(paper_protocol(runs=2), backend, store, progress=False)
        assert again.executed == 0 and again.reused == 26
        assert again.frame.equals(first.frame)
        bigger = run_plan(paper_protocol(runs=4), backend, store, progress=False)
        assert bigger.reused == 26 and bigger.executed == 52 - 26
        assert len(store) == 52
        assert len(store.load_plan("paper-4runs")) == 52


class InterruptingBackend(FakeBackend):
    def __init__(self, after: int) -> None:
        super().__init__(favour=("R8",))
        self.after = after

    def run_batch(
        self, requests: Sequence[RunRequest], threads: int | None = None
    ) -> Iterator[tuple[RunRequest, Summary]]:
        for i, item in enumerate(super().run_batch(requests, threads)):
            if i == self.after:
                raise KeyboardInterrupt
            yield item


def test_interrupt_keeps_finished_runs(tmp_path: Path) -> None:
    path = tmp_path / "s.sqlite"
    with ResultStore(path) as store, pytest.raises(KeyboardInterrupt):
        run_plan(paper_protocol(runs=2), InterruptingBackend(after=7), store, progress=False)
    with ResultStore(path) as store:
        assert len(store) == 7
        backend = FakeBackend(favour=("R8",))  # M1's best R system is R8: 26 runs in all
        resumed = run_plan(paper_protocol(runs=2), backend, store, progress=False)
        assert (resumed.reused, resumed.executed) == (7, 19)


def test_frame_order_and_columns(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "s.sqlite") as store:
        frame = run_plan(paper_protocol(runs=2), FakeBackend(), store, progress=False).frame
    m1 = frame[frame["world"] == "M1"]
    assert list(dict.fromkeys(m1["system"])) == ["ID", *PROBABILISTIC_SYSTEMS, "RL"]
    assert list(m1["paratope"][:2]) == ["D1", "D2"]
    for column in ("world", "maze", "system", "baseline", "paratope", "replicate", "seed", "key",
                   "T", "sigma", "mu_rate"):  # fmt: skip
        assert column in frame.columns
