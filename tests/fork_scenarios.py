"""Scenarios of tests/test_fork.py, each run in a process of its own (``main(NAME)``, with
tests/ on the path). A scenario uses the native pools, forks, has the child use them
again, and prints one JSON line of what the child and the parent got; a scenario that hangs
is killed (with its children) by the test. The child exits through the interpreter's normal
shutdown, so its inherited pools and streams are finalised too."""

from __future__ import annotations

import hashlib
import json
import math
import multiprocessing
import os
import sys
import threading
from collections.abc import Callable
from typing import Any

import numpy as np

import held_controllers
import idiorust
from idiorust import _core

#: The controller of docs/controllers.md that executes Eq. 6's ranking.
PYTHON_R1 = "example_controllers:PythonR1"
#: Runs held in flight until gate "fork" opens.
HELD = "held_controllers:Held(gate='fork')"


def _plain(summary: Any) -> dict[str, Any]:
    """A summary comparable with ``==`` (NaN as None)."""
    return {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in summary.items()}


def _specs(system: str = "R8") -> list[idiorust.RunSpec]:
    maze = idiorust.Maze.load("m1")
    return [idiorust.RunSpec(maze, system, "D1", seed=k, t_max=60.0) for k in range(4)]


def _batch(specs: list[idiorust.RunSpec], threads: int = 2) -> list[dict[str, Any]]:
    return [_plain(r.summary) for r in idiorust.run_batch(specs, threads=threads)]


def _one_by_one(specs: list[idiorust.RunSpec]) -> list[dict[str, Any]]:
    """The runs on the calling thread, no pool involved: what any batch must give."""
    return [_plain(idiorust.run(s).summary) for s in specs]


def _in_child(work: Callable[[], Any]) -> tuple[Any, int]:
    """``work()`` in a forked child: its JSON result and the child's exit status. The child
    leaves through the normal shutdown of the interpreter (``SystemExit``)."""
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(read)
        try:
            out = json.dumps({"ok": work()})
        except BaseException as exc:
            out = json.dumps({"error": f"{type(exc).__name__}: {exc}"})
        with os.fdopen(write, "w") as fh:
            fh.write(out)
        raise SystemExit(0)
    os.close(write)
    with os.fdopen(read) as fh:
        got = json.loads(fh.read())
    _, status = os.waitpid(pid, 0)
    return got, os.waitstatus_to_exitcode(status)


def fork_after_batch() -> dict[str, Any]:
    specs = _specs()
    parent = _batch(specs)
    child, status = _in_child(lambda: _batch(specs))
    return {
        "expected": _one_by_one(specs),
        "parent": parent,
        "child": child,
        "status": status,
        "parent_after": _batch(specs),
    }


def _pool_work(system: str) -> list[dict[str, Any]]:
    return _batch(_specs(system))


def multiprocessing_pool_after_batch() -> dict[str, Any]:
    specs = _specs()
    parent = _batch(specs)
    pool = multiprocessing.get_context("fork").Pool(2)
    try:
        children = pool.map(_pool_work, ["R8", "R8", "ID"])
    finally:
        pool.close()
        pool.join()
    return {
        "expected": [_one_by_one(specs), _one_by_one(specs), _one_by_one(_specs("ID"))],
        "parent": parent,
        "children": children,
        "parent_after": _batch(specs),
    }


def fork_while_a_batch_runs() -> dict[str, Any]:
    """After a batch on 2 threads, a batch on 3 runs in another thread: two runs held in
    their first ``select`` until the child is done (so certainly in flight at the fork) and a
    long open-world one (about two seconds) on the third worker. The child runs batches on
    both pools."""
    specs, python_specs = _specs(), _specs(PYTHON_R1)
    parent = _batch(specs)
    maze, long_maze = idiorust.Maze.load("m1"), idiorust.Maze.load("bench-open20")
    running = [idiorust.RunSpec(maze, HELD, "D1", seed=k, t_max=60.0) for k in range(2)]
    running.append(idiorust.RunSpec(long_maze, "R8", "D1", seed=0, t_max=100000.0))
    results: list[dict[str, Any]] = []
    batch = threading.Thread(target=lambda: results.extend(_batch(running, threads=3)))
    batch.start()
    held = held_controllers.gate_named("fork")
    held.wait_for(2)
    child, status = _in_child(
        lambda: [_batch(specs), _batch(python_specs), _batch(specs, threads=3)]
    )
    held.open()
    batch.join()
    return {
        "expected": [_one_by_one(specs), _one_by_one(python_specs), _one_by_one(specs)],
        "parent": parent,
        "child": child,
        "status": status,
        "batch": results,
        "batch_expected": _one_by_one(running),
        "parent_after": [_batch(specs), _batch(specs, threads=3)],
    }


def a_stream_of_the_parent_is_refused_in_the_child() -> dict[str, Any]:
    long_maze = idiorust.Maze.load("bench-open20")
    stream = _core.run_stream(
        [idiorust.RunSpec(long_maze, "R8", "D1", seed=k, t_max=10000.0) for k in range(2)], 2
    )

    def use_it() -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name, call in (("next", lambda: next(stream)), ("len", lambda: len(stream))):
            try:
                call()
                out[name] = "no error"
            except idiorust.SimulationError as exc:
                out[name] = str(exc)
        out["batch"] = _batch(_specs())
        return out

    child, status = _in_child(use_it)
    return {
        "expected": _one_by_one(_specs()),
        "child": child,
        "status": status,
        "parent_stream": sorted(index for index, _ in stream),
    }


def _steps(env: Any, start: int, stop: int) -> list[str]:
    """Steps ``start`` to ``stop`` (the action of step k: antibody (3 + k) mod 16 for every
    robot): a digest of each step's observations and rewards."""
    digests = []
    for k in range(start, stop):
        obs, reward, *_ = env.step(np.full(env.num_envs, (3 + k) % 16))
        digest = hashlib.sha256(reward.tobytes())
        for name in sorted(obs):
            digest.update(np.ascontiguousarray(obs[name]).tobytes())
        digests.append(digest.hexdigest())
    return digests


def fork_after_a_vector_env() -> dict[str, Any]:
    """Vectors of 2 threads and of 1 stepped 5 steps, then 5 more in the child (the inherited
    ones and a fresh one of 2 threads) and in the parent."""
    from idiorust.gym import MazeVectorEnv

    def env(threads: int) -> MazeVectorEnv:
        e = MazeVectorEnv(6, "m1", threads=threads)
        e.reset(seed=1)
        return e

    two, one = env(2), env(1)
    before = [_steps(two, 0, 5), _steps(one, 0, 5)]

    def in_child() -> dict[str, Any]:
        fresh = env(2)
        _steps(fresh, 0, 5)
        return {
            "threads": [two.threads, fresh.threads],
            "steps": [_steps(two, 5, 10), _steps(one, 5, 10), _steps(fresh, 5, 10)],
        }

    child, status = _in_child(in_child)
    return {
        "before": before,
        "child": child,
        "status": status,
        "parent_after": [_steps(two, 5, 10), _steps(one, 5, 10)],
    }


def fork_after_a_python_controller_batch() -> dict[str, Any]:
    specs = _specs(PYTHON_R1)
    parent = _batch(specs)
    child, status = _in_child(lambda: _batch(specs))
    return {
        "expected": _one_by_one(specs),
        "parent": parent,
        "child": child,
        "status": status,
        "parent_after": _batch(specs),
    }


SCENARIOS: dict[str, Callable[[], dict[str, Any]]] = {
    f.__name__: f
    for f in (
        fork_after_batch,
        multiprocessing_pool_after_batch,
        fork_while_a_batch_runs,
        a_stream_of_the_parent_is_refused_in_the_child,
        fork_after_a_vector_env,
        fork_after_a_python_controller_batch,
    )
}


def main() -> None:
    """Runs the scenario named by the first argument and prints its JSON line."""
    print(json.dumps(SCENARIOS[sys.argv[1]]()))
