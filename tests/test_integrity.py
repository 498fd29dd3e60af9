"""Stored results prove their integrity: a changed byte of a log dataset's part or manifest is
refused or reads the same values, a resume sets a corrupt part aside and runs its runs again,
and a corrupt results store is refused when it is opened."""

from __future__ import annotations

import contextlib
import json
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from idiorust.engines.backend import NativeBackend
from idiorust.errors import StoreError
from idiorust.plan.plans import Params, RunRequest
from idiorust.runs.logstore import MANIFEST, LogDataset, stream_logged_runs
from idiorust.runs.store import ResultStore

SHORT = Params(t_max=20.0)
REQUESTS = [
    RunRequest("M1", "m1", s, "D1", k, 100 + k, SHORT) for s in ("ID", "R8") for k in range(2)
]


def entry(key: str, n: int, scale: float) -> tuple[dict[str, object], dict[str, np.ndarray | None]]:
    identity = {"key": key, "world": "W", "maze": "m1", "system": "ID", "paratope": "D1",
                "replicate": 0, "seed": 7}  # fmt: skip
    rng = np.random.default_rng(int(scale * 1000))
    log: dict[str, np.ndarray | None] = {
        "t": np.arange(n, dtype=np.float64) * 0.1,
        "x": rng.normal(scale, 1.0, n),
        "executed": rng.integers(0, 16, n).astype(np.uint8),
        "concentrations": rng.random((n, 16)),
    }
    return identity, log


def read_all(dataset: LogDataset) -> list[tuple[dict[str, object], dict[str, np.ndarray | None]]]:
    return list(dataset.runs())


def same(a: list, b: list) -> bool:  # type: ignore[type-arg]
    if [i for i, _ in a] != [i for i, _ in b]:
        return False
    for (_, x), (_, y) in zip(a, b, strict=True):
        if x.keys() != y.keys():
            return False
        for name in x:
            u, v = x[name], y[name]
            if (u is None) != (v is None):
                return False
            if u is not None and (u.dtype != v.dtype or not np.array_equal(u, v, equal_nan=True)):
                return False
    return True


@pytest.fixture
def dataset(tmp_path: Path) -> LogDataset:
    data = LogDataset(tmp_path / "logs")
    data.write([entry("a", 40, 1.0), entry("b", 25, 2.0)])
    data.write([entry("c", 30, 3.0)])
    return data


def test_every_flipped_byte_of_a_part_is_refused_or_reads_the_same(dataset: LogDataset) -> None:
    before = read_all(dataset)
    part = dataset.part_files()[0]
    original = part.read_bytes()
    offsets = np.unique(np.linspace(0, len(original) - 1, 150).astype(int))
    refused = 0
    for offset in offsets:
        flipped = bytearray(original)
        flipped[offset] ^= 0x5A
        part.write_bytes(bytes(flipped))
        fresh = LogDataset(dataset.path)  # nothing cached
        try:
            assert same(read_all(fresh), before), f"offset {offset} read other values"
        except StoreError as exc:
            refused += 1
            assert part.name in str(exc)
    part.write_bytes(original)
    assert same(read_all(LogDataset(dataset.path)), before)
    assert refused == len(offsets)  # the part's hash: no flip goes unseen


def test_every_flipped_byte_of_the_manifest_is_refused_or_reads_the_same(
    dataset: LogDataset,
) -> None:
    before = read_all(dataset)
    manifest = dataset.path / MANIFEST
    original = manifest.read_bytes()
    for offset in range(0, len(original), max(1, len(original) // 150)):
        flipped = bytearray(original)
        flipped[offset] ^= 0x01
        manifest.write_bytes(bytes(flipped))
        with contextlib.suppress(StoreError):
            assert same(read_all(LogDataset(dataset.path)), before), f"offset {offset}"
    manifest.write_bytes(original)


def test_the_error_names_the_file_and_its_runs(dataset: LogDataset) -> None:
    part = dataset.part_files()[0]
    data = bytearray(part.read_bytes())
    data[len(data) // 2] ^= 0xFF
    part.write_bytes(bytes(data))
    with pytest.raises(StoreError, match=rf"{part.name}'.*bytes changed.*runs 'a', 'b'"):
        read_all(LogDataset(dataset.path))


def test_a_resume_sets_a_corrupt_part_aside_and_runs_it_again(tmp_path: Path) -> None:
    backend = NativeBackend()
    data = LogDataset(tmp_path / "logs")
    assert stream_logged_runs(backend, REQUESTS, data, chunk=2) == 4
    before = {i["key"]: log for i, log in data.runs()}
    first = data.part_files()[0]
    raw = bytearray(first.read_bytes())
    raw[100] ^= 0x10
    first.write_bytes(bytes(raw))
    with pytest.raises(StoreError, match="bytes changed"):
        data.keys()
    assert stream_logged_runs(backend, REQUESTS, data, chunk=2) == 2  # that chunk, again
    assert (first.parent / (first.name + ".corrupt")).is_file()  # kept for a look
    after = {i["key"]: log for i, log in data.runs()}
    assert after.keys() == before.keys()
    for key, log in before.items():
        assert all(np.array_equal(log[c], after[key][c], equal_nan=True) for c in ("x", "t"))
    assert stream_logged_runs(backend, REQUESTS, data, chunk=2) == 0


def test_a_part_its_writer_did_not_record_is_run_again(tmp_path: Path) -> None:
    backend = NativeBackend()
    data = LogDataset(tmp_path / "logs")
    stream_logged_runs(backend, REQUESTS[:2], data, chunk=2)
    manifest = data.path / MANIFEST
    parts = json.loads(manifest.read_text())
    parts["parts"] = {}
    manifest.write_text(json.dumps(parts))  # as if the writer stopped before recording it
    with pytest.raises(StoreError, match="not in the dataset's manifest"):
        LogDataset(data.path).keys()
    assert stream_logged_runs(backend, REQUESTS[:2], data, chunk=2) == 2


def test_a_corrupt_results_store_is_refused_when_opened(tmp_path: Path) -> None:
    path = tmp_path / "results.sqlite"
    with ResultStore(path) as store:
        store.db.execute("CREATE TABLE filler(x TEXT)")
        store.db.executemany("INSERT INTO filler VALUES (?)", [("x" * 500,)] * 400)
    with sqlite3.connect(path) as db:
        page = db.execute("PRAGMA page_size").fetchone()[0]
        db.execute("PRAGMA journal_mode=DELETE")
    raw = bytearray(path.read_bytes())
    assert len(raw) > 4 * page
    for i in range(2 * page + 8, 2 * page + 200):  # a b-tree page's header and cells
        raw[i] ^= 0xFF
    path.write_bytes(bytes(raw))
    with pytest.raises(StoreError, match=r"results\.sqlite' is damaged") as caught:
        ResultStore(path)
    assert "\n" not in str(caught.value)  # one line
