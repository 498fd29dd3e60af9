"""A process that forks after using the native pools: the child runs batches and steps
vectors again, with the same results, and exits normally (crates/idio-sim/src/pool.rs).

Each scenario of fork_scenarios.py runs in a process of its own, in a session of its own: a
child that hangs (on a pool inherited without its threads) would hang the suite, so a
scenario still running after a generous delay is killed with its children and the test
fails."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

from helpers import subprocess_env
from optional import require

TESTS = Path(__file__).resolve().parent

#: Seconds after which a scenario counts as hung: only a hang reaches it (each takes a few
#: seconds, a loaded machine several times that).
HANG_GUARD = 120.0


def scenario(name: str) -> dict[str, Any]:
    """What scenario ``name`` of fork_scenarios.py printed, once it exited with status 0."""
    proc = subprocess.Popen(
        [sys.executable, "-c", "import fork_scenarios; fork_scenarios.main()", name],
        cwd=TESTS,
        env=subprocess_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=HANG_GUARD)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        raise AssertionError(f"{name} hung: killed after {HANG_GUARD:.0f} s\n{err}") from None
    assert proc.returncode == 0, err
    result: dict[str, Any] = json.loads(out.splitlines()[-1])
    return result


def test_a_child_forked_after_a_batch_runs_batches() -> None:
    got = scenario("fork_after_batch")
    assert got["status"] == 0
    assert got["child"] == {"ok": got["expected"]}
    assert got["parent"] == got["expected"] == got["parent_after"]


def test_a_fork_context_pool_runs_batches_after_a_batch() -> None:
    got = scenario("multiprocessing_pool_after_batch")
    assert got["children"] == got["expected"]
    assert got["parent"] == got["expected"][0] == got["parent_after"]


def test_a_fork_while_a_batch_runs_in_another_thread() -> None:
    got = scenario("fork_while_a_batch_runs")
    assert got["status"] == 0
    assert got["child"] == {"ok": got["expected"]}
    # the parent's batch, held in flight across the fork, finishes with its own results
    assert len(got["batch"]) == 3
    assert got["batch"] == got["batch_expected"]
    assert got["parent"] == got["expected"][0]
    assert got["parent_after"] == [got["expected"][0], got["expected"][0]]


def test_a_stream_started_before_a_fork_is_refused_in_the_child() -> None:
    got = scenario("a_stream_of_the_parent_is_refused_in_the_child")
    assert got["status"] == 0
    refused = (
        "this run stream was started before the process forked and its runs stay in the "
        "parent: start the runs again in this process"
    )
    assert got["child"] == {"ok": {"next": refused, "len": refused, "batch": got["expected"]}}
    assert got["parent_stream"] == [0, 1]  # the parent's stream delivers every run


def test_a_child_forked_after_a_vector_env_steps_vectors() -> None:
    require("gymnasium")
    got = scenario("fork_after_a_vector_env")
    assert got["status"] == 0
    two, one = got["before"]
    assert two == one and len(set(two)) == 5
    child = got["child"]["ok"]
    assert child["threads"] == [2, 2]
    inherited, single, fresh = child["steps"]
    assert inherited == single == fresh and len(set(inherited) | set(two)) == 10
    assert got["parent_after"] == [inherited, single]


def test_a_child_forked_after_a_python_controller_batch_runs_batches() -> None:
    got = scenario("fork_after_a_python_controller_batch")
    assert got["status"] == 0
    assert got["child"] == {"ok": got["expected"]}
    assert got["parent"] == got["expected"] == got["parent_after"]


#: What makes a value on first use: a fork while another thread is making one leaves the
#: child waiting forever for a build that stayed in the parent (a stream's first runs fill
#: such values in the very moments a caller may fork).
LAZY = re.compile(r"\b(OnceLock|LazyLock|OnceCell|Once::new|lazy_static!|once_cell::)")


def test_nothing_on_the_run_path_is_made_on_first_use() -> None:
    crates = TESTS.parent / "crates"
    found = [
        f"{path.relative_to(crates)}:{n}"
        for name in ("idio-core", "idio-sim")
        for path in sorted((crates / name / "src").rglob("*.rs"))
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if LAZY.search(line) and not line.lstrip().startswith("//")
    ]
    assert found == []
