"""A results store that cannot be used says so in one line naming the file (StoreError, exit
code 1 on the command line, no traceback); one writer at a time, across processes."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from idiorust import _core
from idiorust.errors import IdiorustError, StoreError
from idiorust.experiments import Params, RunRequest
from idiorust.runs import store as store_module
from idiorust.runs.store import ResultStore


def env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}


def cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "idiorust", *args],
        capture_output=True,
        text=True,
        env=env(),
        timeout=timeout,
    )


def request(i: int) -> RunRequest:
    return RunRequest("W", "m1", "ID", "D1", i, 1000 + i, Params())


SUMMARY = {"completed": True, "T": 10.0, "sigma": 2.0}


def filled_store(path: Path, runs: int = 300) -> Path:
    with ResultStore(path) as store:
        for i in range(runs):
            store.put(f"key-{i}", request(i), {**SUMMARY, "T": float(i)}, backend="test", plan="p")
    return path


def truncated(tmp_path: Path) -> Path:
    path = filled_store(tmp_path / "results.sqlite")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 3])
    return path


def not_sqlite(tmp_path: Path) -> Path:
    path = tmp_path / "results.sqlite"
    path.write_text("runs,T\n1,2\n")
    return path


def a_directory(tmp_path: Path) -> Path:
    path = tmp_path / "results.sqlite"
    path.mkdir()
    return path


def someone_elses_database(tmp_path: Path) -> Path:
    path = tmp_path / "results.sqlite"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE photos (id INTEGER)")
    db.commit()
    db.close()
    return path


def another_schema(tmp_path: Path) -> Path:
    path = filled_store(tmp_path / "results.sqlite", runs=1)
    db = sqlite3.connect(path)
    db.execute("UPDATE meta SET value='99' WHERE name='schema'")
    db.commit()
    db.close()
    return path


BAD_STORES: dict[str, tuple[Callable[[Path], Path], str]] = {
    "truncated": (truncated, "corrupt (database disk image is malformed)"),
    "not sqlite": (not_sqlite, "not a results store (not an SQLite database)"),
    "directory": (a_directory, "is a directory, not a results store"),
    "foreign database": (someone_elses_database, "an SQLite database of something else"),
    "another schema": (another_schema, "schema 99, this version of idiorust reads schema 1"),
}


def _use(path: Path) -> None:
    with ResultStore(path) as store:
        store.load_runs()
        store.get_many([f"key-{i}" for i in range(300)])


@pytest.mark.parametrize("case", sorted(BAD_STORES))
def test_bad_store_is_a_store_error_naming_the_file(tmp_path: Path, case: str) -> None:
    make, reason = BAD_STORES[case]
    path = make(tmp_path)
    with pytest.raises(StoreError) as info:
        _use(path)
    message = str(info.value)
    assert isinstance(info.value, IdiorustError) and not isinstance(info.value, ValueError)
    assert message.startswith(f"results store {str(path)!r}") and reason in message, message
    assert "\n" not in message


@pytest.mark.parametrize("case", sorted(BAD_STORES))
def test_bad_store_on_the_command_line(tmp_path: Path, case: str) -> None:
    make, reason = BAD_STORES[case]
    path = make(tmp_path)
    result = cli("reproduce", "--runs", "1", "--out", str(tmp_path), "--no-plots", "--quiet")
    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith(f"idiorust reproduce: error: results store {str(path)!r}")
    assert reason in line


def test_read_only_store(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = filled_store(tmp_path / "results.sqlite", runs=2)
    # SQLite's own answer for a file it may not write (the tests may run as root, whom
    # permissions do not stop): the connection opened read-only.
    connect = store_module._connect
    monkeypatch.setattr(store_module, "_connect", lambda p, readonly: connect(p, True))
    with pytest.raises(StoreError) as info:
        ResultStore(path)
    assert str(info.value) == (
        f"results store {str(path)!r}: read-only: cannot write to it (check its and its "
        "directory's permissions)"
    )
    monkeypatch.undo()
    with ResultStore(path, readonly=True) as store:  # reading is fine
        assert len(store) == 2
        with pytest.raises(StoreError, match="read-only"):
            store.put("key-9", request(9), SUMMARY, backend="test")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes read-only files")
def test_read_only_file_on_the_command_line(tmp_path: Path) -> None:
    path = filled_store(tmp_path / "results.sqlite", runs=2)
    path.chmod(0o444)
    tmp_path.chmod(0o555)
    try:
        result = cli("reproduce", "--runs", "1", "--out", str(tmp_path), "--no-plots", "--quiet")
    finally:
        tmp_path.chmod(0o755)
    assert result.returncode == 1
    (line,) = result.stderr.strip().splitlines()
    assert f"results store {str(path)!r}" in line


def test_missing_store_read_only(tmp_path: Path) -> None:
    with pytest.raises(StoreError, match=r"missing.sqlite' does not exist"):
        ResultStore(tmp_path / "missing.sqlite", readonly=True)
    assert not (tmp_path / "missing.sqlite").exists()


# -- one writer at a time --------------------------------------------------------------------

HOLD = """
import sys, time
from idiorust.runs.store import ResultStore
with ResultStore(sys.argv[1]) as store:
    print("holding", flush=True)
    sys.stdin.read()
"""


def test_a_second_process_is_refused_while_the_first_holds_the_store(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(out / "results.sqlite")],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env(),
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "holding\n"
        result = cli("reproduce", "--runs", "1", "--out", str(out), "--no-plots", "--quiet")
        assert result.returncode == 1
        (line,) = result.stderr.strip().splitlines()
        assert line == (
            f"idiorust reproduce: error: results store {str(out / 'results.sqlite')!r} is in "
            f"use by another idiorust process (pid {holder.pid}); wait for it to finish, or "
            "use another output directory"
        )
        # refused before running anything: no report, and (below) no run in the store
        assert not (out / "report.md").exists()
        # in this process too, and reading beside the writer is allowed
        with pytest.raises(StoreError, match="in use by another idiorust process"):
            ResultStore(out / "results.sqlite")
        with ResultStore(out / "results.sqlite", readonly=True) as reader:
            assert len(reader) == 0
    finally:
        holder.communicate("", timeout=30)
    assert holder.returncode == 0
    with ResultStore(out / "results.sqlite") as store:  # released when the holder closed it
        assert len(store) == 0


def test_a_killed_holder_leaves_no_stale_lock(tmp_path: Path) -> None:
    path = tmp_path / "results.sqlite"
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(path)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env(),
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "holding\n"
        with pytest.raises(StoreError, match=f"pid {holder.pid}"):
            ResultStore(path)
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=30)
        for stream in (holder.stdin, holder.stdout):
            if stream is not None:
                stream.close()
    with ResultStore(path) as store:
        store.put("k", request(0), SUMMARY, backend="test")
        assert "k" in store


def test_close_releases_the_lock_and_is_idempotent(tmp_path: Path) -> None:
    path = tmp_path / "s.sqlite"
    first = ResultStore(path)
    with pytest.raises(StoreError, match="in use"):
        ResultStore(path)
    first.close()
    first.close()
    with pytest.raises(StoreError, match="is closed"):
        len(first)
    with ResultStore(path) as again:
        assert len(again) == 0


def test_a_refused_open_leaves_the_store_usable(tmp_path: Path) -> None:
    path = not_sqlite(tmp_path)
    with pytest.raises(StoreError):
        ResultStore(path)
    path.unlink()
    with ResultStore(path) as store:  # the failed open released its lock
        assert len(store) == 0


# -- runs of another model -------------------------------------------------------------------


def _legacy_store(tmp_path: Path) -> Path:
    """A store written before versions were recorded, keyed by layout 1 (no model version)."""
    path = filled_store(tmp_path / "results.sqlite", runs=0)
    db = sqlite3.connect(path)
    db.execute("DELETE FROM meta WHERE name IN ('key_version', 'model_version')")
    key = '{"maze":"m1","seed":1,"system":"ID","version":1}'
    db.execute(
        "INSERT INTO runs VALUES (?, 'm1', 'ID', 'D1', 1, '{}', '{\"T\": 1.0}', 'native', 0)",
        (key,),
    )
    db.commit()
    db.close()
    return path


def _other_model_store(tmp_path: Path) -> Path:
    path = filled_store(tmp_path / "results.sqlite", runs=1)
    db = sqlite3.connect(path)
    db.execute(
        "UPDATE meta SET value=? WHERE name='model_version'", (str(_core.MODEL_VERSION + 1),)
    )
    db.commit()
    db.close()
    return path


def test_a_new_store_records_the_native_versions(tmp_path: Path) -> None:
    path = filled_store(tmp_path / "results.sqlite", runs=1)
    db = sqlite3.connect(path)
    meta = dict(db.execute("SELECT name, value FROM meta"))
    db.close()
    assert meta["key_version"] == str(_core.KEY_VERSION)
    assert meta["model_version"] == str(_core.MODEL_VERSION)


@pytest.mark.parametrize(
    ("make", "held"),
    [
        (_legacy_store, "runs of an earlier idiorust (key version 1, no model version)"),
        (_other_model_store, f"runs of model version {_core.MODEL_VERSION + 1} (key version"),
    ],
)
def test_runs_of_another_model_are_refused_not_reused(
    tmp_path: Path, make: Callable[[Path], Path], held: str
) -> None:
    path = make(tmp_path)
    with pytest.raises(StoreError) as info:
        ResultStore(path)
    message = str(info.value)
    assert message.startswith(f"results store {str(path)!r} holds {held}")
    assert f"this idiorust runs model version {_core.MODEL_VERSION}" in message
    assert "they are not reused" in message
    with ResultStore(path, readonly=True) as store:  # reading them is allowed
        assert len(store) == 1
    result = cli("reproduce", "--runs", "1", "--out", str(tmp_path), "--no-plots", "--quiet")
    assert result.returncode == 1
    (line,) = result.stderr.strip().splitlines()
    assert line == f"idiorust reproduce: error: {message}"
