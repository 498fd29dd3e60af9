"""The experiment layer against the native module (skipped when it is not built)."""

from __future__ import annotations

from pathlib import Path

from idiorust import _core as core
from idiorust.engines.backend import NativeBackend
from idiorust.experiments import SYSTEMS, Params, RunRequest, paper_protocol
from idiorust.runs.store import ResultStore
from idiorust.summary import SUMMARY_FIELDS

SHORT = Params(t_max=20.0)


def request(system: str = "ID", seed: int = 1, **kw: object) -> RunRequest:
    return RunRequest("M1", "m1", system, "D1", 0, seed, params=SHORT.with_overrides(kw))


def test_system_and_maze_names_agree() -> None:
    assert tuple(core.systems()) == SYSTEMS
    assert {"m1", "m2"} <= set(NativeBackend().maze_names())


def test_keys_identify_specs() -> None:
    backend = NativeBackend()
    assert backend.key(request()) == backend.key(request())
    assert backend.key(request(seed=2)) != backend.key(request())
    assert backend.key(request(eta=0.2)) != backend.key(request())
    assert backend.key(request("R8")) != backend.key(request())


def test_short_runs_report_every_summary_field() -> None:
    backend = NativeBackend()
    reqs = [request(s) for s in ("ID", "R8", "RL")]
    out = dict(backend.run_batch(reqs, threads=2))
    assert set(out) == set(reqs)
    for summary in out.values():
        assert set(SUMMARY_FIELDS) <= set(summary)
        assert isinstance(summary["completed"], bool) and isinstance(summary["sigma"], int)
    summary, log = backend.run_logged(reqs[0])
    assert summary == out[reqs[0]]  # the logged re-run is the same run
    assert log["concentrations"].shape[1] == 16 and len(log["x"]) == len(log["t"])
    geometry = backend.load_maze("m1").geometry
    assert {"bounds", "walls", "doors", "start"} <= set(geometry)


def test_store_round_trip_of_a_native_run(tmp_path: Path) -> None:
    backend = NativeBackend()
    r = request()
    ((_, summary),) = list(backend.run_batch([r], threads=1))
    with ResultStore(tmp_path / "s.sqlite") as store:
        store.put(backend.key(r), r, summary, backend=backend.name)
        stored = store.get(backend.key(r))
    assert stored is not None and stored["T"] == summary["T"]


def test_protocol_specs_are_accepted() -> None:
    backend = NativeBackend()
    plan = paper_protocol(runs=2)
    keys = set()
    requests = [r for world in plan.worlds for r in plan.requests(world)]
    for world in plan.worlds:
        backend.load_maze(world.maze)
    for r in requests:
        spec = backend.spec(r)
        assert (spec.system, spec.seed) == (r.system, r.seed)
        keys.add(spec.key())
    # M1: I_D, R1-R9, RL; M2: I_D and R8 (its best R comes from M1's runs, later)
    assert len(requests) == 2 * (11 + 2)
    assert len(keys) == len(requests)  # no two requests are the same run
