"""The results store: round trips, exports, and a SIGKILL in the middle of an experiment."""

from __future__ import annotations

import math
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
import pytest

from fakes import FakeBackend
from helpers import count_runs, fake_cli_command, subprocess_env
from idiorust.cli.main import main
from idiorust.experiments import RunRequest, paper_protocol
from idiorust.runs.store import ResultStore

REQUEST = RunRequest(world="M1", maze="m1", system="ID", paratope="D1", replicate=0, seed=5)


def test_put_get_round_trip(tmp_path: Path) -> None:
    summary = FakeBackend().summary(REQUEST)
    summary["rl_success_alt_stall"] = math.nan
    with ResultStore(tmp_path / "s.sqlite") as store:
        assert store.put("k1", REQUEST, summary, backend="fake", plan="p")
        assert not store.put("k1", REQUEST, {**summary, "T": 1.0}, backend="fake")  # no overwrite
        got = store.get("k1")
        assert got is not None
        assert math.isnan(float(got.pop("rl_success_alt_stall")))
        summary.pop("rl_success_alt_stall")
        assert got == summary
        assert type(got["completed"]) is bool and type(got["sigma"]) is int
        assert "k1" in store and "k2" not in store and len(store) == 1
        assert store.keys() == {"k1"}
        assert store.get("k2") is None
        assert set(store.get_many(["k1", "k2"])) == {"k1"}
        (mode,) = store._db.execute("PRAGMA journal_mode").fetchone()
        assert mode == "wal"


def test_load_and_export(tmp_path: Path) -> None:
    backend = FakeBackend()
    with ResultStore(tmp_path / "s.sqlite") as store:
        assert store.load_runs().empty
        for k in range(3):
            r = RunRequest("M1", "m1", "R8", "D2", k, 100 + k, baseline=False)
            store.put(f"key{k}", r, backend.summary(r), backend="fake", plan="p")
        runs = store.load_runs()
        assert list(runs["seed"]) == [100, 101, 102]
        assert runs["completed"].dtype == bool and runs["sigma"].dtype == "int64"
        assert runs["param_b"].iloc[0] == 80.0
        members = store.load_plan("p")
        assert list(members["replicate"]) == [0, 1, 2] and set(members["world"]) == {"M1"}
        csv = pd.read_csv(store.export_csv(tmp_path / "runs.csv"))
        parquet = pd.read_parquet(store.export_parquet(tmp_path / "runs.parquet"))
        assert len(csv) == len(parquet) == 3
        assert list(parquet["T"]) == list(runs["T"])
        store.record_plan("p", {"name": "p"})
        store.record_plan("p", {"name": "p", "v": 2})
        assert store.plans() == {"p": {"name": "p", "v": 2}}


def _lines(path: Path) -> list[str]:
    return path.read_text().splitlines() if path.exists() else []


@pytest.mark.slow
def test_sigkill_mid_experiment_loses_and_repeats_nothing(
    tmp_path: Path,
) -> None:
    out = tmp_path / "out"
    db = out / "results.sqlite"
    log1, log2 = tmp_path / "exec1.log", tmp_path / "exec2.log"
    env = subprocess_env()
    args = ["reproduce", "--runs", "2", "--out", str(out), "--quiet", "--no-plots"]
    # the run after the 7th waits to be killed: the experiment is certainly mid-way
    cmd = fake_cli_command(args, log1, hold_after=7)
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120  # a hang guard: the held experiment waits
        while count_runs(db) < 7:
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            assert time.monotonic() < deadline, "the experiment did not store its first 7 runs"
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        if proc.stderr is not None:
            proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    with ResultStore(db) as store:
        before = store.keys()
    executed_first = _lines(log1)
    plan = paper_protocol(runs=2)
    # M1: 11 systems x 2 runs; M2: I_D and R8 x 2 (the subprocess's fake favours R8, so R8 is
    # M1's best R system and M2 adds none)
    total = len(plan.requests(plan.worlds[0])) + len(plan.requests(plan.worlds[1]))
    assert total == 26
    assert len(before) == 7
    # every run executed was committed (the eighth was held before it ran)
    assert len(executed_first) == len(before)

    assert main(args, backend=FakeBackend(exec_log=log2, favour=("R8",))) == 0
    executed_again = _lines(log2)
    with ResultStore(db) as store:
        after = store.keys()
        assert len(store.load_plan("paper-2runs")) == total
    assert len(after) == total  # nothing lost
    assert len(executed_again) == total - len(before)  # nothing repeated
    assert not set(executed_again) & before
    assert set(executed_again) | before == after
