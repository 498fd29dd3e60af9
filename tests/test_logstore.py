"""The Parquet log datasets: real runs round-trip bit-exactly (every column, dtype, shape,
NaN and None), a second pass runs nothing, the filters, every refused input or file, and a
write that leaves no temporary file behind."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from fakes import FakeBackend
from idiorust.engines.backend import NativeBackend
from idiorust.errors import ConfigError, StoreError
from idiorust.plan.plans import Params, RunRequest
from idiorust.runs.logstore import (
    LOG_IDENTITY,
    MANIFEST,
    LogDataset,
    request_identity,
    stream_logged_runs,
)
from idiorust.summary import Summary

SHORT = Params(t_max=20.0)
#: Two worlds, three systems (I_D with concentrations, R8 and RL without), two seeds each.
REQUESTS = [
    RunRequest(world, "m1", system, paratope, k, 10 + k, params=SHORT)
    for world, paratope in (("M1", "D1"), ("M1b", "D2"))
    for system in ("ID", "R8", "RL")
    for k in range(2)
]


@pytest.fixture(scope="module")
def backend() -> NativeBackend:
    return NativeBackend()


@pytest.fixture(scope="module")
def reference(backend: NativeBackend) -> dict[str, tuple[Summary, dict[str, Any]]]:
    """The native full logs of REQUESTS, by key, straight from the backend."""
    results = backend.run_logged_many(REQUESTS, threads=2, full=True)
    return {backend.key(r): res for r, res in zip(REQUESTS, results, strict=True)}


def assert_same_log(stored: Mapping[str, np.ndarray | None], native: Mapping[str, Any]) -> None:
    assert set(stored) == set(native)
    for name, value in native.items():
        got = stored[name]
        if value is None or (value.dtype == object and value.ndim == 0 and value.item() is None):
            assert got is None, name
            continue
        assert got is not None, name
        assert got.dtype == value.dtype, (name, got.dtype, value.dtype)
        assert got.shape == value.shape, (name, got.shape, value.shape)
        # Bit-exact: the bytes, so NaN payloads and signed zeros count too.
        assert got.tobytes() == np.ascontiguousarray(value).tobytes(), name


def identity(key: str, **changes: object) -> dict[str, object]:
    base: dict[str, object] = {
        "key": key,
        "world": "W",
        "maze": "m1",
        "system": "ID",
        "paratope": "D1",
        "replicate": 0,
        "seed": 1,
    }
    return {**base, **changes}


def small_log(n: int = 5, concentrations: bool = True) -> dict[str, np.ndarray | None]:
    return {
        "t": np.arange(n) * 0.5,
        "executed": np.arange(n, dtype=np.uint8),
        "concentrations": np.ones((n, 16)) if concentrations else None,
    }


def test_real_runs_round_trip_bit_exactly(
    tmp_path: Path,
    backend: NativeBackend,
    reference: dict[str, tuple[Summary, dict[str, Any]]],
) -> None:
    dataset = LogDataset(tmp_path / "logs")
    assert dataset.keys() == set() and len(dataset) == 0
    assert not dataset.path.exists()  # created by the first write only
    seen: list[tuple[RunRequest, str, Summary]] = []
    executed = stream_logged_runs(
        backend, REQUESTS, dataset, threads=2, chunk=5, on_run=lambda *a: seen.append(a)
    )
    assert executed == len(REQUESTS) == len(dataset)
    assert len(dataset.part_files()) == 3  # 12 runs, 5 a chunk
    assert dataset.keys() == set(reference)
    assert [(r, k) for r, k, _ in seen] == [(r, backend.key(r)) for r in REQUESTS]
    for _, key, summary in seen:
        assert summary == pytest.approx(reference[key][0], nan_ok=True)
    stored = list(dataset.runs())
    assert [i["key"] for i, _ in stored] == [backend.key(r) for r in REQUESTS]  # written order
    for (ident, log), request in zip(stored, REQUESTS, strict=True):
        key = backend.key(request)
        assert ident == request_identity(request, key)
        assert set(ident) == set(LOG_IDENTITY)
        assert_same_log(log, reference[key][1])
        assert (log["concentrations"] is None) == (request.system != "ID")
        assert log["tau"] is not None and np.isnan(log["tau"][0])
        assert log["s2"] is not None and np.isnan(log["s2"]).all() == (request.system != "ID")


def test_basic_logs_round_trip_too(
    tmp_path: Path,
    backend: NativeBackend,
    reference: dict[str, tuple[Summary, dict[str, Any]]],
) -> None:
    dataset = LogDataset(tmp_path / "logs")
    assert stream_logged_runs(backend, REQUESTS[:4], dataset, full=False) == 4
    for ident, log in dataset.runs():
        native = reference[str(ident["key"])][1]
        assert "ranking" not in log and "doors_passed" not in log
        assert_same_log(log, {name: native[name] for name in log})


def test_a_second_pass_runs_nothing_and_an_interrupted_one_resumes(
    tmp_path: Path, backend: NativeBackend
) -> None:
    dataset = LogDataset(tmp_path / "logs")
    first = REQUESTS[:5]
    assert stream_logged_runs(backend, first, dataset, chunk=2) == 5
    parts = dataset.part_files()
    calls: list[str] = []
    resumed = stream_logged_runs(
        backend, REQUESTS, dataset, chunk=4, on_run=lambda r, k, s: calls.append(k)
    )
    assert resumed == len(REQUESTS) - 5
    assert calls == [backend.key(r) for r in REQUESTS[5:]]
    assert dataset.part_files()[: len(parts)] == parts  # old parts untouched
    assert stream_logged_runs(backend, REQUESTS, dataset, on_run=lambda *a: calls.append("x")) == 0
    assert "x" not in calls and len(dataset) == len(REQUESTS)


def test_requests_sharing_a_key_run_once(tmp_path: Path, backend: NativeBackend) -> None:
    request = REQUESTS[0]
    twin = RunRequest("other", request.maze, request.system, request.paratope, 5, request.seed,
                      params=SHORT)  # fmt: skip
    assert backend.key(twin) == backend.key(request)
    dataset = LogDataset(tmp_path / "logs")
    calls: list[RunRequest] = []
    assert (
        stream_logged_runs(
            backend, [request, twin], dataset, on_run=lambda r, k, s: calls.append(r)
        )
        == 1
    )
    assert calls == [request, twin] and len(dataset) == 1


def test_filters_select_runs_and_columns(tmp_path: Path, backend: NativeBackend) -> None:
    dataset = LogDataset(tmp_path / "logs")
    stream_logged_runs(backend, REQUESTS, dataset, chunk=4)
    by_system = [i["system"] for i, _ in dataset.runs(systems={"R8"})]
    assert by_system == ["R8"] * 4
    by_world = {i["world"] for i, _ in dataset.runs(worlds=["M1b"])}
    assert by_world == {"M1b"}
    both = [(i["world"], i["system"]) for i, _ in dataset.runs(systems=["ID"], worlds=["M1"])]
    assert both == [("M1", "ID")] * 2
    key = backend.key(REQUESTS[7])
    ((ident, log),) = list(dataset.runs(keys={key}, columns=["x", "concentrations"]))
    assert ident["key"] == key and set(log) == {"x", "concentrations"}
    assert list(dataset.runs(keys={"no such key"})) == []
    with pytest.raises(StoreError, match=r"part-\d+-[0-9a-f]+\.parquet.*'nope'"):
        list(dataset.runs(columns=["nope"]))
    with pytest.raises(ConfigError, match="systems"):
        dataset.runs(systems="ID")
    with pytest.raises(ConfigError, match="identity"):
        dataset.runs(columns=["seed"])


def test_the_fake_backend_streams_too(tmp_path: Path) -> None:
    fake = FakeBackend()
    requests = [RunRequest("M1", "m1", "R8", "D1", k, k, params=SHORT) for k in range(3)]
    dataset = LogDataset(tmp_path / "logs")
    assert stream_logged_runs(fake, requests, dataset, chunk=2) == 3
    for (ident, log), request in zip(dataset.runs(), requests, strict=True):
        assert ident["seed"] == request.seed
        assert_same_log(log, fake.run_logged(request)[1])


def record(dataset: LogDataset, file: Path, keys: list[str]) -> None:
    """Enter a hand-made file in the manifest as if the dataset had written it, so that the
    checks past the manifest's see it."""
    path = dataset.path / MANIFEST
    data = json.loads(path.read_text())
    digest = hashlib.sha256(file.read_bytes()).hexdigest()
    data["parts"][file.name] = {"sha256": digest, "bytes": file.stat().st_size, "keys": keys}
    path.write_text(json.dumps(data))


def test_the_write_leaves_no_temporary_file(tmp_path: Path) -> None:
    dataset = LogDataset(tmp_path / "logs")
    path = dataset.write([(identity("a"), small_log()), (identity("b"), small_log(3, False))])
    assert path.parent == dataset.path and path.exists()
    assert sorted(os.listdir(dataset.path)) == [MANIFEST, path.name]
    runs = list(dataset.runs())
    assert [i["key"] for i, _ in runs] == ["a", "b"]
    assert runs[1][1]["concentrations"] is None and runs[1][1]["t"] is not None
    assert runs[1][1]["t"].shape == (3,)


def test_a_failed_write_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    dataset = LogDataset(tmp_path / "logs")
    dataset.write([(identity("a"), small_log())])

    def broken(*args: object, **kwargs: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(pq.ParquetWriter, "write_table", broken)
    with pytest.raises(StoreError, match="disk full"):
        dataset.write([(identity("b"), small_log())])
    assert len(os.listdir(dataset.path)) == 2 and dataset.keys() == {"a"}  # a part, the manifest


def test_a_temporary_file_of_a_crashed_writer_is_ignored(tmp_path: Path) -> None:
    dataset = LogDataset(tmp_path / "logs")
    dataset.write([(identity("a"), small_log())])
    (dataset.path / ".part-000002-0123456789ab.parquet.tmp").write_bytes(b"half a part")
    assert dataset.keys() == {"a"} and len(list(dataset.runs())) == 1


def test_a_foreign_or_corrupt_file_is_refused(tmp_path: Path) -> None:
    dataset = LogDataset(tmp_path / "logs")
    dataset.write([(identity("a"), small_log())])
    notes = dataset.path / "notes.txt"
    notes.write_text("mine")
    with pytest.raises(StoreError, match=r"'notes\.txt' is not a part"):
        dataset.keys()
    notes.unlink()
    corrupt = dataset.path / "part-000007-0123456789ab.parquet"
    corrupt.write_bytes(b"PAR1 not really")
    with pytest.raises(StoreError, match=r"part-000007-0123456789ab\.parquet.*not in the"):
        dataset.keys()  # a part the dataset did not write
    record(dataset, corrupt, ["b"])
    with pytest.raises(StoreError, match=r"part-000007-0123456789ab\.parquet.*not a readable"):
        dataset.keys()
    corrupt.unlink()
    foreign = dataset.path / "part-000008-0123456789ab.parquet"
    pd.DataFrame({"key": ["b"], "x": [1.0]}).to_parquet(foreign)
    record(dataset, foreign, ["b"])
    with pytest.raises(StoreError, match=r"part-000008.*not a log dataset part"):
        len(dataset)
    foreign.unlink()
    (tmp_path / "file").write_text("x")
    with pytest.raises(StoreError, match=r"file': not a directory"):
        LogDataset(tmp_path / "file").write([(identity("a"), small_log())])


def test_a_part_missing_columns_is_refused(tmp_path: Path) -> None:
    dataset = LogDataset(tmp_path / "logs")
    part = dataset.write([(identity("a"), small_log())])
    table = pq.read_table(part)
    without = table.drop_columns(["seed"]).replace_schema_metadata(table.schema.metadata)
    part.unlink()
    pq.write_table(without, part)
    with pytest.raises(StoreError, match=rf"{part.name}.*its bytes changed.*run 'a'"):
        dataset.keys()
    record(dataset, part, ["a"])
    with pytest.raises(StoreError, match=rf"{part.name}.*missing identity column\(s\) seed"):
        dataset.keys()


def test_a_key_stored_twice_is_refused(tmp_path: Path) -> None:
    dataset = LogDataset(tmp_path / "logs")
    part = dataset.write([(identity("a"), small_log())])
    with pytest.raises(StoreError, match=rf"'a' is already stored \(in '{part.name}'\)"):
        dataset.write([(identity("a"), small_log())])
    with pytest.raises(ConfigError, match="'b' is given twice"):
        dataset.write([(identity("b"), small_log()), (identity("b"), small_log())])
    copy = dataset.path / "part-000009-0123456789ab.parquet"
    shutil.copy(part, copy)
    record(dataset, copy, ["a"])
    with pytest.raises(StoreError, match=rf"'a' is stored twice.*{part.name}.*{copy.name}"):
        dataset.keys()
    with pytest.raises(StoreError, match="stored twice"):
        dataset.runs()


def test_a_log_with_columns_of_different_lengths_is_refused(tmp_path: Path) -> None:
    dataset = LogDataset(tmp_path / "logs")
    log = small_log(5)
    log["x"] = np.zeros(4)
    with pytest.raises(ConfigError, match="'x' has 4 rows, column 't' has 5"):
        dataset.write([(identity("a"), log)])
    with pytest.raises(ConfigError, match="no rows"):
        dataset.write([(identity("a"), small_log(0))])
    with pytest.raises(ConfigError, match=r"'t'.*dtype object"):
        dataset.write([(identity("a"), {"t": np.array(["x"], dtype=object)})])
    with pytest.raises(ConfigError, match="same columns"):
        dataset.write([(identity("a"), small_log()), (identity("b"), {"t": np.zeros(2)})])
    wide = small_log()
    wide["concentrations"] = np.ones((5, 8))
    with pytest.raises(ConfigError, match="'concentrations' has different dtypes or widths"):
        dataset.write([(identity("a"), small_log()), (identity("b"), wide)])
    with pytest.raises(ConfigError, match="'seed' has the name of an identity field"):
        dataset.write([(identity("a"), {**small_log(), "seed": np.zeros(5)})])
    assert not dataset.path.exists()  # nothing was written


@pytest.mark.parametrize("field", LOG_IDENTITY)
def test_an_identity_missing_a_field_is_refused(tmp_path: Path, field: str) -> None:
    ident = identity("a")
    del ident[field]
    with pytest.raises(ConfigError, match=f"identity field '{field}' is missing"):
        LogDataset(tmp_path / "logs").write([(ident, small_log())])


@pytest.mark.parametrize(
    ("field", "value"),
    [("seed", -1), ("seed", 2**63), ("replicate", True), ("system", ""), ("world", 3)],
)
def test_a_bad_identity_value_is_refused(tmp_path: Path, field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=f"identity field '{field}'"):
        LogDataset(tmp_path / "logs").write([(identity("a", **{field: value}), small_log())])
    with pytest.raises(ConfigError, match="unknown identity field 'extra'"):
        LogDataset(tmp_path / "logs").write([(identity("a", extra=1), small_log())])


def test_stream_refuses_a_bad_chunk(tmp_path: Path, backend: NativeBackend) -> None:
    for chunk in (0, -1, True, 2.0):
        with pytest.raises(ConfigError, match="chunk"):
            stream_logged_runs(backend, REQUESTS[:1], LogDataset(tmp_path), chunk=chunk)  # type: ignore[arg-type]


def test_the_arrow_schema_is_documented_on_disk(tmp_path: Path) -> None:
    part = LogDataset(tmp_path / "logs").write([(identity("a"), small_log())])
    schema = pq.ParquetFile(part).schema_arrow
    assert schema.names[: len(LOG_IDENTITY)] == list(LOG_IDENTITY)
    assert schema.field("key").type == pa.dictionary(pa.int32(), pa.string())
    assert schema.field("seed").type == pa.int64()
    assert schema.field("concentrations").type == pa.list_(pa.float64(), 16)
    assert schema.metadata[b"idiorust.runs.logstore"] == b'{"format": 2}'
    assert pq.ParquetFile(part).metadata.num_row_groups == 1
