"""The run summary's one schema, the run key's versions and the native streaming runner."""

from __future__ import annotations

import _thread
import ast
import functools
import math
import os
import signal
import types
from pathlib import Path
from typing import Any, get_type_hints

import numpy as np
import pytest

import held_controllers
import idiorust
from idiorust import _core
from idiorust.engines.backend import NativeBackend
from idiorust.experiments import Params, RunRequest
from idiorust.summary import SUMMARY_FIELDS, normalise_summary

STUB = Path(idiorust.__file__).with_name("_core.pyi")


def _stub_typeddict(name: str) -> dict[str, str]:
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name == name:
            return {
                item.target.id: ast.unparse(item.annotation)
                for item in node.body
                if isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name)
            }
    raise AssertionError(f"{name} is not in {STUB}")


def test_the_summary_schema_is_the_rust_struct_everywhere() -> None:
    native = dict(_core.SUMMARY_FIELDS)
    assert list(native)[:3] == ["completed", "T", "sigma"]
    assert set(native.values()) == {"bool", "int", "float"}
    # The stub's TypedDict, the runtime TypedDict and summary.py all say the same.
    assert _stub_typeddict("RunSummary") == native
    assert {k: t.__name__ for k, t in get_type_hints(_core.RunSummary).items()} == native
    assert {k: t.__name__ for k, t in SUMMARY_FIELDS.items()} == native
    # And a real run reports exactly those fields, with those types.
    spec = _core.RunSpec(_core.Maze.load("m1"), "R8", "D1", 3, t_max=20.0)
    summary = _core.run(spec).summary
    assert set(summary) == set(native)
    for name, kind in SUMMARY_FIELDS.items():
        assert type(summary[name]) is kind, name


def test_normalise_summary_types_every_field_and_keeps_nan() -> None:
    raw: dict[str, Any] = {
        "completed": np.bool_(True),
        "T": 12,
        "sigma": np.int64(4),
        "mu_rate": None,
        "doors_passed": True,
        "extra": np.int32(2),
    }
    out = normalise_summary(raw)
    assert out["completed"] is True
    assert type(out["T"]) is float and out["T"] == 12.0
    assert type(out["sigma"]) is int and out["sigma"] == 4
    assert math.isnan(out["mu_rate"])
    assert type(out["doors_passed"]) is int and out["doors_passed"] == 1
    assert type(out["extra"]) is int


def test_the_log_columns_are_documented_in_the_stub() -> None:
    documented = _stub_typeddict("RunLog")
    full_only = {k for k, kind in documented.items() if kind.startswith("NotRequired[")}
    maze = _core.Maze.load("m1")
    log = _core.run(_core.RunSpec(maze, "ID", "D1", 3, t_max=10.0, log=True)).log
    assert log is not None
    # The basic log has the required columns; the full log adds the NotRequired ones.
    assert full_only and set(log) == set(documented) - full_only
    full = _core.run(_core.RunSpec(maze, "ID", "D1", 3, t_max=10.0, log="full")).log
    assert full is not None and set(full) == set(documented)
    assert log["presenting"].dtype == np.uint8 and log["concentrations"].shape[1] == 16
    assert math.isnan(log["tau"][0])


def test_key_versions_read_current_and_old_keys() -> None:
    key = _core.RunSpec(_core.Maze.load("m1"), "ID", "D1", 1).key()
    assert _core.key_versions(key) == (_core.KEY_VERSION, _core.MODEL_VERSION)
    assert _core.KEY_VERSION >= 2 and _core.MODEL_VERSION >= 1
    old = '{"maze":"m1","maze_hash":"0123456789abcdef","seed":1,"system":"ID","version":1}'
    assert _core.key_versions(old) == (1, 0)
    with pytest.raises(idiorust.ConfigError, match="not a run key"):
        _core.key_versions("garbage")


def _plain(summary: Any) -> dict[str, Any]:
    """A summary comparable with ``==`` (NaN as None)."""
    return {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in summary.items()}


def _specs(n: int, t_max: float = 20.0) -> list[_core.RunSpec]:
    maze = _core.Maze.load("m1")
    return [_core.RunSpec(maze, "R8", "D1", seed, t_max=t_max) for seed in range(n)]


def test_a_stream_yields_every_run_once_as_the_batch_does() -> None:
    specs = _specs(6)
    batch = [_plain(r.summary) for r in _core.run_batch(specs, threads=1)]
    stream = _core.run_stream(specs, threads=3)
    assert len(stream) == 6
    got: dict[int, Any] = {}
    for index, result in stream:
        assert index not in got
        got[index] = _plain(result.summary)
    assert len(stream) == 0
    assert [got[i] for i in range(6)] == batch


def test_ctrl_c_interrupts_a_waiting_stream() -> None:
    # The runs are held at their first select, so the stream can only wait. The test hook
    # makes Ctrl-C arrive (as the signal handler would: the main thread's SIGINT handler is
    # scheduled, no Python code runs) once the stream has waited its poll interval; the
    # stream's next look at Ctrl-C must honour it, before it waits again.
    on_wait = getattr(_core, "_on_stream_wait_for_tests", None)
    if on_wait is None:
        if os.environ.get("IDIORUST_REQUIRE_OPTIONAL"):
            pytest.fail("_core._on_stream_wait_for_tests is missing: build with test-hooks")
        pytest.skip("the native module was built without the test-hooks feature")
    maze = _core.Maze.load("m1")
    held = "held_controllers:Held(gate='ctrl-c')"
    specs = [_core.RunSpec(maze, held, "D1", seed, t_max=20.0) for seed in range(4)]
    stream = _core.run_stream(specs, threads=1)
    on_wait(functools.partial(_thread.interrupt_main, signal.SIGINT))
    try:
        with pytest.raises(KeyboardInterrupt):
            next(stream)
    finally:
        waits = on_wait(None)
        held_controllers.gate_named("ctrl-c").open()
    assert waits == 1
    assert len(stream) == 4  # nothing was delivered
    del stream  # cancels the runs not started


def _requests(n: int) -> list[RunRequest]:
    return [
        RunRequest("M1", "m1", "ID", "D1", k, k + 1, params=Params(t_max=20.0)) for k in range(n)
    ]


def test_native_backend_builds_each_spec_once_and_streams() -> None:
    backend = NativeBackend()
    built: list[str] = []

    def counting_spec(*args: Any, **kwargs: Any) -> _core.RunSpec:
        built.append(args[1])
        return _core.RunSpec(*args, **kwargs)

    backend._core = types.SimpleNamespace(  # type: ignore[assignment]
        **{
            **{k: getattr(_core, k) for k in dir(_core) if not k.startswith("__")},
            "RunSpec": counting_spec,
        }
    )
    requests = _requests(4)
    keys = [backend.key(r) for r in requests]
    assert len(built) == 4
    out = dict(backend.run_batch(requests, threads=2))
    assert len(built) == 4, "run_batch built the specs again"
    assert set(out) == set(requests)
    # Same summaries as one native batch of the same specs.
    specs = [_core.RunSpec(_core.Maze.load("m1"), "ID", "D1", k + 1, t_max=20.0) for k in range(4)]
    assert [_plain(out[r]) for r in requests] == [
        _plain(normalise_summary(x.summary)) for x in _core.run_batch(specs, threads=1)
    ]
    assert len(set(keys)) == 4
