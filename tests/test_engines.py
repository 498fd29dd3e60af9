"""Execution engines: the local engine and the Dask engine on a LocalCluster of two worker
processes (identical results, work spread over processes, a killed worker's batch retried,
resume after an interruption, a clear error without dask)."""

from __future__ import annotations

import math
import os
import pickle
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from fakes import DyingBackend, FakeBackend, FirstRunFirst
from helpers import count_runs, fake_cli_command, subprocess_env
from idiorust.engines import (
    DASK_MISSING,
    STREAM_SECONDS,
    DaskEngine,
    LocalEngine,
    get_engine,
)
from idiorust.engines.backend import NativeBackend
from idiorust.engines.dask_worker import _RunStream
from idiorust.errors import ConfigError
from idiorust.experiments import (
    Params,
    Plan,
    RunRequest,
    World,
    execute_requests,
    run_plan,
)
from idiorust.runs.store import ResultStore
from idiorust.summary import Summary
from optional import require

SHORT = Params(t_max=30.0)


def small_plan(runs: int = 8, systems: tuple[str, ...] = ("ID", "R8")) -> Plan:
    return Plan(
        "engines",
        (World("M1", "m1", systems, ("D1", "D2"), runs=runs),),
        params=SHORT,
    )


def same(a: Summary, b: Summary) -> bool:
    if set(a) != set(b):
        return False
    for k, v in a.items():
        w = b[k]
        if isinstance(v, float) and isinstance(w, float) and math.isnan(v) and math.isnan(w):
            continue
        if v != w:
            return False
    return True


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    distributed = require("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        distributed.Client(cluster) as c,
    ):
        yield c


def test_get_engine() -> None:
    assert isinstance(get_engine(), LocalEngine)
    with pytest.raises(ConfigError, match="unknown engine"):
        get_engine("spark")
    with pytest.raises(ConfigError, match="dask engine only"):
        get_engine("local", "tcp://somewhere:8786")


def test_dask_missing_is_a_clear_config_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("idiorust.engines.dask_client.dask_available", lambda: False)
    with pytest.raises(ConfigError, match=r"install idiorust\[dask\]"):
        DaskEngine()
    with pytest.raises(ConfigError) as info:
        get_engine("dask")
    assert str(info.value) == DASK_MISSING


def test_bad_engine_options(client: Any) -> None:
    with pytest.raises(ConfigError, match="batch_size"):
        DaskEngine(client=client, batch_size=0)
    with pytest.raises(ConfigError, match="n_workers"):
        DaskEngine(n_workers=True)


def test_dask_matches_local_on_the_simulator(client: Any, tmp_path: Path) -> None:
    backend = NativeBackend()
    plan = small_plan()
    with ResultStore(tmp_path / "local.sqlite") as store:
        local = run_plan(plan, backend, store, progress=False, threads=2)
    engine = DaskEngine(client=client, batch_size=2)
    with ResultStore(tmp_path / "dask.sqlite") as store:
        remote = run_plan(plan, backend, store, progress=False, engine=engine)
        stored = store.get_many(list(remote.frame["key"]))
    assert local.executed == remote.executed == 16
    assert list(local.frame["key"]) == list(remote.frame["key"])
    assert local.frame.equals(remote.frame)
    local_by_key = {r["key"]: r for r in local.frame.to_dict("records")}
    for key, summary in stored.items():
        assert same({k: local_by_key[key][k] for k in summary}, summary)
    # the work ran in (at least) two worker processes, none of them this one
    assert len(engine.batch_pids) == 8
    assert len(set(engine.batch_pids)) >= 2
    assert os.getpid() not in engine.batch_pids


def fake_requests(n: int) -> list[RunRequest]:
    plan = Plan("fake", (World("M1", "m1", ("ID",), ("D1",), runs=n),))
    return plan.requests(plan.worlds[0])


def test_killed_worker_costs_only_its_batch(client: Any, tmp_path: Path) -> None:
    log = tmp_path / "exec.log"
    marker = tmp_path / "died"
    backend = DyingBackend(marker, 1, delay=0.02, exec_log=log)  # batch 1 dies once
    requests = fake_requests(16)
    keys = {backend.key(r) for r in requests}
    seen: list[str] = []
    engine = DaskEngine(client=client, batch_size=4, retries=1)
    with ResultStore(tmp_path / "store.sqlite") as store:
        executed, reused = execute_requests(
            requests,
            backend,
            store,
            plan="kill",
            engine=engine,
            on_done=lambda r, k, s: seen.append(k),
        )
        assert store.keys() == keys and len(store) == 16
    assert marker.exists()  # a worker really died mid-batch
    assert (executed, reused) == (16, 0)
    assert sorted(seen) == sorted(keys)  # every run reported once: nothing lost or doubled
    lines = log.read_text().splitlines()
    # the dead worker had finished half its batch (2 runs): the retry ran only the other 2
    assert len(lines) == 16
    assert len(engine.batch_pids) == 4


def test_runs_stream_in_before_their_batch_ends(client: Any, tmp_path: Path) -> None:
    log, marker = tmp_path / "exec.log", tmp_path / "first-stored"
    # the batch's later runs wait until the first is stored (the marker): only a first run
    # that travels before its batch ends lets them go
    backend = FirstRunFirst(marker, exec_log=log)
    finished_at_first_commit: list[int] = []

    def on_done(request: RunRequest, key: str, summary: Summary) -> None:
        if not finished_at_first_commit:
            finished_at_first_commit.append(len(log.read_text().splitlines()))
            marker.touch()

    engine = DaskEngine(client=client, batch_size=4)
    with ResultStore(tmp_path / "s.sqlite") as store:
        execute_requests(fake_requests(4), backend, store, plan="p", engine=engine, on_done=on_done)
        assert len(store) == 4
    # one batch of four runs: the first was stored while the other three waited
    assert finished_at_first_commit == [1]


def test_a_lost_stream_loses_nothing(
    client: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The runs' events never reach the client: every run still arrives once, from its
    batch's outcome."""
    monkeypatch.setattr(client, "subscribe_topic", lambda topic, handler: None)
    backend = FakeBackend()
    requests = fake_requests(12)
    seen: list[str] = []
    engine = DaskEngine(client=client, batch_size=4)
    with ResultStore(tmp_path / "s.sqlite") as store:
        executed, _ = execute_requests(
            requests, backend, store, plan="p", engine=engine,
            on_done=lambda r, k, s: seen.append(k),
        )  # fmt: skip
        assert len(store) == 12
    assert executed == 12
    assert sorted(seen) == sorted(backend.key(r) for r in requests)


class _Loop:
    """A worker's event loop, as the run stream uses it: callbacks at once, timers by hand."""

    def __init__(self) -> None:
        self.timers: list[Any] = []

    def add_callback(self, fn: Any, *args: Any) -> None:
        fn(*args)

    def call_later(self, delay: float, fn: Any) -> None:
        assert 0 < delay <= STREAM_SECONDS
        self.timers.append(fn)


class _Worker:
    def __init__(self) -> None:
        self.loop = _Loop()
        self.events: list[tuple[str, list[Any]]] = []

    def log_event(self, topic: str, msg: bytes) -> None:
        self.events.append((topic, pickle.loads(msg)))


def test_run_stream_coalesces_quick_runs() -> None:
    now = [100.0]
    worker = _Worker()
    stream = _RunStream(worker, "topic", clock=lambda: now[0])
    stream.publish((0, 0, "k0", {"T": 1.0}))  # the first run goes out at once
    assert worker.events == [("topic", [(0, 0, "k0", {"T": 1.0})])]
    now[0] += STREAM_SECONDS / 4
    stream.publish((0, 1, "k1", {"T": 2.0}))  # quicker ones wait for one timer
    stream.publish((0, 2, "k2", {"T": 3.0}))
    assert len(worker.events) == 1 and len(worker.loop.timers) == 1
    now[0] += STREAM_SECONDS
    worker.loop.timers.pop()()
    assert worker.events[1] == ("topic", [(0, 1, "k1", {"T": 2.0}), (0, 2, "k2", {"T": 3.0})])
    now[0] += 2 * STREAM_SECONDS
    stream.publish((0, 3, "k3", {"T": 4.0}))  # a slow run goes out at once
    assert len(worker.events) == 3 and not worker.loop.timers
    now[0] += STREAM_SECONDS / 4
    stream.publish((0, 4, "k4", {"T": 5.0}))
    stream.close()  # the rest travels in the batch's outcome
    worker.loop.timers.pop()()
    assert len(worker.events) == 3


def test_a_run_leaves_no_event_topic_behind(client: Any, tmp_path: Path) -> None:
    def topics() -> set[str]:
        names = client.run_on_scheduler(lambda dask_scheduler: list(dask_scheduler._broker._topics))
        return {t for t in names if t.startswith("idiorust-")}

    before = topics()
    engine = DaskEngine(client=client, batch_size=2)
    with ResultStore(tmp_path / "s.sqlite") as store:
        ran = execute_requests(fake_requests(4), FakeBackend(), store, plan="p", engine=engine)
        assert ran == (4, 0)
    assert topics() <= before  # the scheduler dropped the sweep's topic
    assert not [t for t in client._event_handlers if t.startswith("idiorust-")]


def test_interrupted_sweep_resumes(client: Any, tmp_path: Path) -> None:
    backend = FakeBackend(delay=0.01)
    requests = fake_requests(24)
    committed = 0

    def stop_after_five(request: RunRequest, key: str, summary: Summary) -> None:
        nonlocal committed
        committed += 1
        if committed == 5:
            raise KeyboardInterrupt

    path = tmp_path / "store.sqlite"
    engine = DaskEngine(client=client, batch_size=1)
    with ResultStore(path) as store, pytest.raises(KeyboardInterrupt):
        execute_requests(requests, backend, store, plan="p", engine=engine, on_done=stop_after_five)
    with ResultStore(path) as store:
        assert len(store) == 5
        executed, reused = execute_requests(
            requests, backend, store, plan="p", engine=DaskEngine(client=client)
        )
        assert (executed, reused) == (19, 5)
        assert len(store) == 24
        # a third pass executes nothing
        assert execute_requests(requests, backend, store, plan="p", engine=LocalEngine()) == (
            0,
            24,
        )


def test_bad_spec_rejected_before_any_work(client: Any, tmp_path: Path) -> None:
    log = tmp_path / "exec.log"
    backend = FakeBackend(exec_log=log)
    good = fake_requests(3)
    bad = RunRequest("M1", "m1", "XX", "D1", 0, 1)
    engine = DaskEngine(client=client)
    with ResultStore(tmp_path / "s.sqlite") as store, pytest.raises(ConfigError, match="XX"):
        execute_requests([*good, bad], backend, store, plan="p", engine=engine)
    assert not log.exists()
    assert engine.batch_pids == []


def test_engine_owns_and_closes_its_local_cluster(tmp_path: Path) -> None:
    require("distributed")
    with DaskEngine(n_workers=1) as engine:
        backend = FakeBackend()
        with ResultStore(tmp_path / "s.sqlite") as store:
            ran = execute_requests(fake_requests(2), backend, store, plan="p", engine=engine)
            assert ran == (2, 0)
        cluster = engine._cluster
        assert cluster is not None
    assert engine._cluster is None and engine._client is None
    assert cluster.status.name == "closed"


@pytest.mark.slow
def test_sigkill_of_a_dask_sweep_loses_and_repeats_nothing(tmp_path: Path) -> None:
    """Kill a running ``sweep --engine dask`` (client, scheduler and workers: the whole
    process group, as a closed terminal would), rerun it, and find every run stored once."""
    import signal
    import subprocess
    import time

    require("distributed")
    out = tmp_path / "out"
    db = out / "results.sqlite"
    log1, log2 = tmp_path / "exec1.log", tmp_path / "exec2.log"
    args = ["sweep", "--system", "ID", "--b", "5,80", "--k1", "0.6,0.65",
            "--runs", "6", "--out", str(out), "--quiet", "--no-plots"]  # fmt: skip
    # the workers hold the runs after the 8th (one more may slip in: two workers read the
    # log at once), so the sweep is certainly mid-way when it is killed
    cmd = fake_cli_command([*args, "--engine", "dask", "--workers", "2"], log1, hold_after=8)

    proc = subprocess.Popen(
        cmd,
        env=subprocess_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120  # a hang guard: the held sweep waits to be killed
        while count_runs(db) < 8:
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline, "the sweep did not store its first 8 runs"
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    with ResultStore(db) as store:
        before = store.keys()
    total = 4 * 6
    assert 8 <= len(before) <= 9

    from idiorust.cli.main import main

    assert main(args, backend=FakeBackend(exec_log=log2)) == 0
    with ResultStore(db) as store:
        after = store.keys()
    executed_again = log2.read_text().splitlines()
    assert len(after) == total  # nothing lost
    assert len(executed_again) == total - len(before)  # nothing repeated
    assert not set(executed_again) & before


def test_dask_logged_runs_match_the_local_engine(client: Any) -> None:
    import numpy as np

    backend = NativeBackend()
    plan = small_plan(runs=3)
    requests = plan.requests(plan.worlds[0])
    local = LocalEngine().run_logged(backend, requests, threads=2, full=True)
    engine = DaskEngine(client=client)
    remote = engine.run_logged(backend, requests, full=True)
    assert len(remote) == len(local) == 6
    for (s_local, log_local), (s_remote, log_remote) in zip(local, remote, strict=True):
        assert same(s_local, s_remote)
        assert set(log_local) == set(log_remote) and "doors_passed" in log_remote
        for name, column in log_local.items():
            if column is None or column.dtype == object:
                assert log_remote[name] is None or log_remote[name].dtype == object
            else:
                np.testing.assert_array_equal(column, log_remote[name], err_msg=name)
    assert engine.run_logged(backend, [], full=True) == []


def test_mechanisms_study_on_dask_is_the_local_study(client: Any, tmp_path: Path) -> None:
    from idiorust.study import StudyOptions
    from idiorust.study import sections as study

    backend = NativeBackend()
    options = StudyOptions(params=SHORT, make_plots=False)
    local = study.mechanisms_study(
        backend, tmp_path / "local", runs=2, options=replace(options, threads=2)
    )
    remote = study.mechanisms_study(
        backend,
        tmp_path / "dask",
        runs=2,
        options=replace(options, engine=DaskEngine(client=client)),
    )
    assert remote.executed == local.executed == 24  # 12 systems (RL, RM beside) x 2
    assert local.tables["runs"].equals(remote.tables["runs"])
    assert local.tables["alternative_ranks"].equals(remote.tables["alternative_ranks"])


def test_a_fit_on_dask_is_the_local_fit(client: Any, tmp_path: Path) -> None:
    """The fit's trials (asked, pruned, told) are a pure function of its seed and its runs,
    whichever engine runs them."""
    require("optuna")
    from idiorust.study import StudyOptions
    from idiorust.study.fit import fit_study

    backend = NativeBackend()
    options = StudyOptions(params=SHORT, make_plots=False)
    kwargs: dict[str, Any] = {
        "fits": ("joint",),
        "factors": ("steering", "stall_epsilon"),
        "trials": 6,
        "size": 1,
        "confirm_blocks": 1,
    }
    local = fit_study(backend, tmp_path / "local", options=replace(options, threads=2), **kwargs)
    remote = fit_study(
        backend,
        tmp_path / "dask",
        options=replace(options, engine=DaskEngine(client=client)),
        **kwargs,
    )
    assert len(local.tables["trials"]) == 6
    pd.testing.assert_frame_equal(local.tables["trials"], remote.tables["trials"])
    pd.testing.assert_frame_equal(local.tables["confirmation"], remote.tables["confirmation"])
