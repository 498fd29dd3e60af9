"""Per-iteration logs of many runs on disk: a directory of Parquet part files.

A :class:`LogDataset` keeps thousands of logged runs without holding them in memory. Each
:meth:`LogDataset.write` adds one new part file (written under a temporary name in the
directory, then renamed into place, so a part is either whole or absent); :meth:`LogDataset.runs`
reads the runs back one at a time, each log exactly as it was written (dtypes, ``(n, 16)``
shapes, NaN, ``None`` columns). :func:`stream_logged_runs` runs requests through a backend a
chunk at a time into a dataset and skips the runs already there, so an interrupted study
resumes where it stopped.

Layout
------
``DIR/part-SSSSSS-XXXXXXXXXXXX.parquet``: ``S`` a sequence number (the order in which
:meth:`LogDataset.runs` reads the parts), ``X`` random hex digits (two writers never pick the
same name). ``DIR/.part-*.parquet.tmp`` is a part being written; one left by a crashed writer
was never renamed into place and is ignored. ``DIR/manifest.json`` lists every part with the
SHA-256 of its bytes, its size and the keys of its runs; a part is read only after its bytes
match its entry, and its pages carry CRC checksums that Arrow verifies as it reads them, so a
changed byte is refused, never read as other values. A part that fails its check on a resume
(:func:`stream_logged_runs`) is renamed to ``DIR/part-*.parquet.corrupt`` and its runs run
again. Any other file in the directory is refused.

Schema of a part
----------------
One row per control iteration. One Parquet row group per run (a run's rows are contiguous
and nothing else is in its row group). The Arrow schema's metadata holds
``idiorust.runs.logstore = {"format": 2}``; a Parquet file without it is not a part.

* The identity, :data:`LOG_IDENTITY`, repeated on every row of the run and dictionary-encoded
  in the file: ``key``, ``world``, ``maze``, ``system``, ``paratope`` (Arrow
  ``dictionary<int32, string>``), ``replicate`` and ``seed`` (``int64``).
* Every column of the log under its own name: a 1-D column as its numpy dtype (``float64``,
  ``uint8``, ``int8``, ``uint16``, ``bool``, ...), an ``(n, w)`` column as
  ``fixed_size_list<w>`` of its dtype. A column that is ``None`` for a run (``concentrations``
  of a system without a network) is null on every row of that run; a column that is ``None``
  for every run of the part has Arrow type ``null``. Every run of a part has the same columns.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import uuid
from collections.abc import Callable, Collection, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Final, Protocol

import numpy as np

# pyarrow ships no type information.
import pyarrow as pa  # type: ignore[import-untyped]
import pyarrow.compute as pc  # type: ignore[import-untyped]
import pyarrow.parquet as pq  # type: ignore[import-untyped]

from idiorust.errors import ConfigError, InternalError, StoreError
from idiorust.plan.plans import RunRequest
from idiorust.summary import Summary

__all__ = [
    "FORMAT_VERSION",
    "LOG_IDENTITY",
    "MANIFEST",
    "CorruptPartError",
    "LogDataset",
    "LoggingBackend",
    "stream_logged_runs",
]

#: The identity columns of a run, repeated on each of its rows; ``key`` is its store key.
LOG_IDENTITY: Final = ("key", "world", "maze", "system", "paratope", "replicate", "seed")
_TEXT: Final = ("key", "world", "maze", "system", "paratope")
_INTEGER: Final = ("replicate", "seed")
#: The version of the part layout, in every part's schema metadata (2: page checksums and the
#: manifest).
FORMAT_VERSION: Final = 2
_META_KEY: Final = b"idiorust.runs.logstore"
_PART: Final = re.compile(r"part-(\d{6,})-[0-9a-f]{12}\.parquet")
_TEMP: Final = re.compile(r"\.part-\d{6,}-[0-9a-f]{12}\.parquet\.tmp")
_CORRUPT: Final = re.compile(r"part-\d{6,}-[0-9a-f]{12}\.parquet\.corrupt")
#: The manifest: each part's hash, size and keys.
MANIFEST: Final = "manifest.json"
_MANIFEST_TEMP: Final = ".manifest.json.tmp"
_HASH_BLOCK: Final = 1 << 20
_INT64_MAX: Final = 2**63 - 1
#: numpy kinds a log column may have: bool, signed, unsigned, float.
_KINDS: Final = "biuf"

#: One run's log: column name -> array (one row per iteration), or None.
Log = Mapping[str, np.ndarray | None]


class LoggingBackend(Protocol):
    """What :func:`stream_logged_runs` needs from a backend (the runner's ``Backend`` has it)."""

    def key(self, request: RunRequest) -> str: ...

    def run_logged_many(
        self, requests: Sequence[RunRequest], threads: int | None = None, full: bool = False
    ) -> Sequence[tuple[Summary, Log]]: ...


class CorruptPartError(StoreError):
    """A part whose bytes do not match the manifest (or that the manifest does not list)."""

    def __init__(self, message: str, file: Path) -> None:
        super().__init__(message)
        self.file = file


class _Part:
    """What a scan learnt of one part file: its row groups' keys (one run each)."""

    __slots__ = ("keys", "stamp")

    def __init__(self, stamp: tuple[int, int], keys: list[str]) -> None:
        self.stamp = stamp
        self.keys = keys


class LogDataset:
    """A directory of Parquet parts holding the per-iteration logs of many runs.

    The directory is created by the first :meth:`write`. Parts are never changed once
    written; a scan remembers each part's keys (until its size or modification time
    changes), so :meth:`keys` reads only the ``key`` column of the parts it has not seen.
    One writer at a time: two processes writing the same run would both store it, and the
    next read refuses the dataset (a key stored twice).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._parts: dict[str, _Part] = {}

    def __repr__(self) -> str:
        return f"LogDataset({str(self.path)!r})"

    def __len__(self) -> int:
        return len(self.keys())

    # -- reading ---------------------------------------------------------------------------

    def part_files(self) -> list[Path]:
        """The part files, in reading order. A file that is not a part is refused."""
        if not self.path.exists():
            return []
        if not self.path.is_dir():
            raise StoreError(f"log dataset {str(self.path)!r}: not a directory")
        found: list[tuple[int, str]] = []
        try:
            entries = sorted(os.scandir(self.path), key=lambda e: e.name)
        except OSError as exc:
            raise StoreError(f"log dataset {str(self.path)!r}: cannot list it: {exc}") from exc
        for entry in entries:
            match = _PART.fullmatch(entry.name)
            if match is not None and entry.is_file():
                found.append((int(match.group(1)), entry.name))
            elif entry.name in (MANIFEST, _MANIFEST_TEMP) and entry.is_file():
                continue
            elif _TEMP.fullmatch(entry.name) is None and _CORRUPT.fullmatch(entry.name) is None:
                raise StoreError(
                    f"log dataset {str(self.path)!r}: {entry.name!r} is not a part of a log "
                    "dataset (a foreign file or directory); move it out of the directory"
                )
        return [self.path / name for _, name in sorted(found)]

    def keys(self) -> set[str]:
        """The keys of the stored runs (reading only the ``key`` column of unseen parts).
        A key stored twice is a :class:`StoreError` naming both files."""
        return set(self._index())

    def _index(self) -> dict[str, Path]:
        files = self.part_files()
        seen = {f.name for f in files}
        for name in [n for n in self._parts if n not in seen]:
            del self._parts[name]
        where: dict[str, Path] = {}
        manifest = self._manifest() if files else {}
        for file in files:
            for key in self._part(file, manifest).keys:
                if key in where:
                    raise StoreError(
                        f"log dataset {str(self.path)!r}: run {key!r} is stored twice "
                        f"(in {where[key].name!r} and {file.name!r})"
                    )
                where[key] = file
        return where

    def _part(self, file: Path, manifest: Mapping[str, Mapping[str, Any]]) -> _Part:
        try:
            st = file.stat()
        except OSError as exc:
            raise StoreError(f"log dataset part {str(file)!r}: {exc}") from exc
        stamp = (st.st_size, st.st_mtime_ns)
        cached = self._parts.get(file.name)
        if cached is not None and cached.stamp == stamp:
            return cached
        entry = self._verify(file, manifest)
        with _open_part(file) as pf:
            keys = _row_group_keys(pf, file)
        if keys != entry["keys"]:
            raise CorruptPartError(
                f"log dataset part {str(file)!r}: its runs are not the manifest's "
                f"({_runs_named(entry['keys'])})",
                file,
            )
        part = _Part(stamp, keys)
        self._parts[file.name] = part
        return part

    def _manifest(self) -> dict[str, dict[str, Any]]:
        """The manifest's parts (empty when the dataset has none yet)."""
        path = self.path / MANIFEST
        if not path.exists():
            return {}
        where = f"log dataset {str(self.path)!r}: {MANIFEST}"
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise StoreError(f"{where}: unreadable ({type(exc).__name__})") from None
        parts = data.get("parts") if isinstance(data, dict) else None
        if data.get("format") != FORMAT_VERSION or not isinstance(parts, dict):
            raise StoreError(f"{where}: not a manifest of format {FORMAT_VERSION}")
        for name, entry in parts.items():
            ok = (
                isinstance(entry, dict)
                and isinstance(entry.get("sha256"), str)
                and isinstance(entry.get("bytes"), int)
                and isinstance(entry.get("keys"), list)
                and all(isinstance(k, str) for k in entry["keys"])
            )
            if not ok or _PART.fullmatch(str(name)) is None:
                raise StoreError(f"{where}: a malformed entry")
        return parts

    def _write_manifest(self, parts: Mapping[str, Mapping[str, Any]]) -> None:
        temp = self.path / _MANIFEST_TEMP
        text = json.dumps({"format": FORMAT_VERSION, "parts": parts}, indent=1, sort_keys=True)
        try:
            with temp.open("w", encoding="utf-8") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(temp, self.path / MANIFEST)
        except OSError as exc:
            temp.unlink(missing_ok=True)
            raise StoreError(
                f"log dataset {str(self.path)!r}: cannot write its {MANIFEST}: {exc}"
            ) from exc
        _fsync_dir(self.path)

    def _verify(self, file: Path, manifest: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
        """The part's entry in ``manifest`` (the dataset's, read once by the caller), once its
        bytes are the ones the entry records."""
        entry = manifest.get(file.name)
        if entry is None:
            raise CorruptPartError(
                f"log dataset part {str(file)!r}: not in the dataset's {MANIFEST} (a part "
                "whose writer stopped before recording it, or a foreign file)",
                file,
            )
        size, digest = _digest(file)
        if size != entry["bytes"] or digest != entry["sha256"]:
            raise CorruptPartError(
                f"log dataset part {str(file)!r}: its bytes changed since it was written "
                f"(holding {_runs_named(entry['keys'])})",
                file,
            )
        return dict(entry)

    def repair(self) -> list[tuple[Path, list[str]]]:
        """Set aside every part that fails its check, as ``part-*.parquet.corrupt`` beside the
        others, and drop it from the manifest: its runs are then missing, so the next
        :func:`stream_logged_runs` runs them again. Returns the parts set aside with the keys
        the manifest gave them."""
        out: list[tuple[Path, list[str]]] = []
        files = self.part_files()
        parts = self._manifest() if files else {}
        for file in files:
            try:
                self._verify(file, parts)
            except CorruptPartError:
                keys = list(parts.get(file.name, {}).get("keys", []))
                aside = file.with_name(file.name + ".corrupt")
                try:
                    os.replace(file, aside)
                except OSError as exc:
                    raise StoreError(f"log dataset part {str(file)!r}: {exc}") from exc
                parts.pop(file.name, None)
                self._write_manifest(parts)  # at once: the part is already set aside
                self._parts.pop(file.name, None)
                out.append((aside, keys))
        return out

    def runs(
        self,
        *,
        systems: Collection[str] | None = None,
        worlds: Collection[str] | None = None,
        keys: Collection[str] | None = None,
        columns: Sequence[str] | None = None,
    ) -> Iterator[tuple[dict[str, object], dict[str, np.ndarray | None]]]:
        """The stored runs, one at a time: ``(identity, log)``, identity the
        :data:`LOG_IDENTITY` fields (text and ints), log as written (same dtypes and shapes;
        ``None`` where the column was ``None``). ``systems``, ``worlds`` and ``keys`` keep only
        the runs whose field is in the collection; ``columns`` reads only those log columns
        (each must be in every part read). Parts are read in order and one run at a time, so
        memory is bounded by one run (and one part's identity columns)."""
        want_systems = _selection("systems", systems)
        want_worlds = _selection("worlds", worlds)
        want_keys = _selection("keys", keys)
        if columns is not None:
            if isinstance(columns, str):
                raise ConfigError("runs(columns=...): expected a sequence of column names")
            columns = list(columns)
            clash = [c for c in columns if c in LOG_IDENTITY]
            if clash:
                raise ConfigError(
                    f"runs(columns=...): {clash} are identity fields (always given), not log "
                    "columns"
                )
        self._index()  # a dataset with a key stored twice is refused before anything is read
        return self._runs(self.part_files(), want_systems, want_worlds, want_keys, columns)

    def _runs(
        self,
        files: list[Path],
        systems: frozenset[str] | None,
        worlds: frozenset[str] | None,
        wanted: frozenset[str] | None,
        columns: list[str] | None,
    ) -> Iterator[tuple[dict[str, object], dict[str, np.ndarray | None]]]:
        manifest = self._manifest() if files else {}
        for file in files:
            part = self._part(file, manifest)
            if wanted is not None and wanted.isdisjoint(part.keys):
                continue
            self._verify(file, manifest)  # the bytes about to be read, not only those scanned
            with _open_part(file) as pf:
                yield from _read_part(pf, file, part.keys, systems, worlds, wanted, columns)
            _release_arrow_memory()

    # -- writing ---------------------------------------------------------------------------

    def write(self, entries: Sequence[tuple[Mapping[str, object], Log]]) -> Path:
        """Write runs as one new part: each entry ``(identity, log)``, identity with the
        :data:`LOG_IDENTITY` fields, log a column name -> array (one row per iteration) or
        ``None``. Every log of one call has the same columns. The part is written under a
        temporary name and renamed into place. Returns the part's path."""
        entries = list(entries)
        if not entries:
            raise ConfigError("log dataset write: no runs given")
        checked = [_checked_entry(i, identity, log) for i, (identity, log) in enumerate(entries)]
        names = list(checked[0][1])
        for i, (identity, log, _) in enumerate(checked):
            if set(log) != set(names):
                raise ConfigError(
                    f"log dataset write: run {i} ({identity['key']!r}) has columns "
                    f"{sorted(log)}, run 0 has {sorted(names)}: every log of a part has the "
                    "same columns"
                )
        fields = [_column_field(name, [log[name] for _, log, _ in checked]) for name in names]
        schema = pa.schema(
            [_identity_field(name) for name in LOG_IDENTITY] + fields,
            metadata={_META_KEY: json.dumps({"format": FORMAT_VERSION}).encode()},
        )
        fresh: dict[str, int] = {}
        for i, (identity, _, _) in enumerate(checked):
            key = str(identity["key"])
            if key in fresh:
                raise ConfigError(
                    f"log dataset write: run {key!r} is given twice (runs {fresh[key]} and {i})"
                )
            fresh[key] = i
        stored = self._index()
        for key in fresh:
            if key in stored:
                raise StoreError(
                    f"log dataset {str(self.path)!r}: run {key!r} is already stored "
                    f"(in {stored[key].name!r})"
                )
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"log dataset {str(self.path)!r}: cannot create it: {exc}") from exc
        files = self.part_files()
        number = 1 + max((_part_number(f.name) for f in files), default=0)
        name = f"part-{number:06d}-{uuid.uuid4().hex[:12]}.parquet"
        final = self.path / name
        temp = self.path / f".{name}.tmp"
        try:
            with (
                temp.open("wb") as fh,
                pq.ParquetWriter(
                    fh,
                    schema,
                    compression="zstd",
                    use_dictionary=list(_TEXT),
                    write_page_checksum=True,
                ) as writer,
            ):
                for identity, log, n in checked:
                    table = _run_table(schema, identity, log, n)
                    # One row group per run: reading a run reads nothing else.
                    writer.write_table(table, row_group_size=n)
                writer.close()
                fh.flush()
                os.fsync(fh.fileno())
            size, digest = _digest(temp)
            os.replace(temp, final)
        except BaseException as exc:
            temp.unlink(missing_ok=True)
            if isinstance(exc, OSError):
                raise StoreError(
                    f"log dataset {str(self.path)!r}: cannot write {name!r}: {exc}"
                ) from exc
            raise
        _fsync_dir(self.path)
        # A part renamed into place but not yet recorded is refused on reading and set aside
        # by repair(): its runs run again, none is read unverified.
        parts = self._manifest()
        parts[name] = {
            "sha256": digest,
            "bytes": size,
            "keys": [str(i["key"]) for i, _, _ in checked],
        }
        self._write_manifest(parts)
        self._part(final, parts)
        _release_arrow_memory()
        return final


def stream_logged_runs(
    backend: LoggingBackend,
    requests: Sequence[RunRequest],
    dataset: LogDataset,
    *,
    threads: int | None = None,
    chunk: int = 32,
    full: bool = True,
    on_run: Callable[[RunRequest, str, Summary], None] | None = None,
    run_chunk: Callable[[Sequence[RunRequest]], Sequence[tuple[Summary, Any]]] | None = None,
) -> int:
    """Run the requests whose key is not in ``dataset`` yet, ``chunk`` at a time
    (``backend.run_logged_many(..., threads=threads, full=full)``, or ``run_chunk(requests)``
    when given: another executor of a chunk, e.g. an engine's, returning the runs in order),
    writing each chunk as one part; then ``on_run(request, key, summary)`` for every request
    of the chunk (after its part is on disk, so a committed summary always has its log).
    Requests sharing a key run once. Parts that fail their check are set aside first
    (:meth:`LogDataset.repair`), so their runs run again. Returns the number of runs executed
    (0 when every key is stored: a resumed study). Memory is bounded by one chunk's logs."""
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ConfigError(f"stream_logged_runs: chunk must be an integer >= 1, got {chunk!r}")
    keyed = [(r, backend.key(r)) for r in requests]  # every spec validated before any run
    dataset.repair()  # a part that fails its check is set aside: its runs run again
    stored = dataset.keys()
    pending: dict[str, list[RunRequest]] = {}
    for request, key in keyed:
        if key not in stored:
            pending.setdefault(key, []).append(request)
    todo = list(pending.items())
    for start in range(0, len(todo), chunk):
        part = todo[start : start + chunk]
        batch = [same[0] for _, same in part]
        results = (
            backend.run_logged_many(batch, threads=threads, full=full)
            if run_chunk is None
            else run_chunk(batch)
        )
        if len(results) != len(batch):
            raise InternalError(
                f"backend returned {len(results)} logged runs for {len(batch)} requests"
            )
        dataset.write(
            [
                (request_identity(r, key), log)
                for (key, _), r, (_, log) in zip(part, batch, results, strict=True)
            ]
        )
        if on_run is not None:
            for (key, same), (summary, _) in zip(part, results, strict=True):
                for request in same:
                    on_run(request, key, summary)
        # Dropped before the next chunk runs: otherwise two chunks' logs are alive at once.
        del results
    return len(todo)


def request_identity(request: RunRequest, key: str) -> dict[str, object]:
    """The :data:`LOG_IDENTITY` of a request whose store key is ``key``."""
    return {
        "key": key,
        "world": request.world,
        "maze": request.maze,
        "system": request.system,
        "paratope": request.paratope,
        "replicate": request.replicate,
        "seed": request.seed,
    }


# -- helpers ---------------------------------------------------------------------------------


def _selection(name: str, values: Collection[str] | None) -> frozenset[str] | None:
    if values is None:
        return None
    if isinstance(values, str):
        raise ConfigError(
            f"runs({name}=...): expected a collection of names, got the text {values!r}"
        )
    return frozenset(values)


def _checked_entry(
    index: int, identity: Mapping[str, object], log: Log
) -> tuple[dict[str, object], dict[str, np.ndarray | None], int]:
    """The identity and log of entry ``index`` checked, and the log's row count."""
    if not isinstance(identity, Mapping):
        raise ConfigError(f"log dataset write: run {index}: the identity is not a mapping")
    missing = [f for f in LOG_IDENTITY if f not in identity]
    if missing:
        raise ConfigError(
            f"log dataset write: run {index}: identity field {missing[0]!r} is missing"
        )
    extra = sorted(str(f) for f in identity if f not in LOG_IDENTITY)
    if extra:
        raise ConfigError(
            f"log dataset write: run {index}: unknown identity field {extra[0]!r} "
            f"(the identity is {', '.join(LOG_IDENTITY)})"
        )
    ident: dict[str, object] = {}
    for f in _TEXT:
        value = identity[f]
        if not isinstance(value, str) or not value:
            raise ConfigError(
                f"log dataset write: run {index}: identity field {f!r} must be non-empty text, "
                f"got {value!r}"
            )
        ident[f] = value
    for f in _INTEGER:
        value = identity[f]
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise ConfigError(
                f"log dataset write: run {index}: identity field {f!r} must be an integer, "
                f"got {value!r}"
            )
        if not 0 <= int(value) <= _INT64_MAX:
            raise ConfigError(
                f"log dataset write: run {index}: identity field {f!r} = {value} is outside "
                "[0, 2**63)"
            )
        ident[f] = int(value)
    key = ident["key"]
    if not isinstance(log, Mapping):
        raise ConfigError(f"log dataset write: run {key!r}: the log is not a mapping")
    columns: dict[str, np.ndarray | None] = {}
    rows: tuple[str, int] | None = None
    for name, value in log.items():
        if not isinstance(name, str) or not name:
            raise ConfigError(f"log dataset write: run {key!r}: column name {name!r} is not text")
        if name in LOG_IDENTITY:
            raise ConfigError(
                f"log dataset write: run {key!r}: log column {name!r} has the name of an "
                "identity field"
            )
        array = None if value is None else np.asarray(value)
        # The backend's logs hold a native None as a 0-d object array.
        if array is not None and array.dtype == object and array.ndim == 0 and array.item() is None:
            array = None
        if array is None:
            columns[name] = None
            continue
        if array.dtype.kind not in _KINDS or array.ndim not in (1, 2):
            raise ConfigError(
                f"log dataset write: run {key!r}: column {name!r} must be a 1-D or 2-D array "
                f"of booleans or numbers, got dtype {array.dtype} and shape {array.shape}"
            )
        if array.ndim == 2 and array.shape[1] < 1:
            raise ConfigError(
                f"log dataset write: run {key!r}: column {name!r} has shape {array.shape}"
            )
        if rows is None:
            rows = (name, array.shape[0])
        elif array.shape[0] != rows[1]:
            raise ConfigError(
                f"log dataset write: run {key!r}: column {name!r} has {array.shape[0]} rows, "
                f"column {rows[0]!r} has {rows[1]}: every column has one row per iteration"
            )
        columns[name] = np.ascontiguousarray(array, dtype=array.dtype.newbyteorder("="))
    if rows is None:
        raise ConfigError(f"log dataset write: run {key!r}: the log has no array column")
    if rows[1] == 0:
        raise ConfigError(f"log dataset write: run {key!r}: the log has no rows")
    return ident, columns, rows[1]


def _digest(file: Path) -> tuple[int, str]:
    """The size and SHA-256 of a file's bytes."""
    sha = hashlib.sha256()
    size = 0
    try:
        with file.open("rb") as fh:
            while block := fh.read(_HASH_BLOCK):
                sha.update(block)
                size += len(block)
    except OSError as exc:
        raise StoreError(f"log dataset part {str(file)!r}: cannot read it: {exc}") from exc
    return size, sha.hexdigest()


def _runs_named(keys: Sequence[str]) -> str:
    shown = ", ".join(repr(k) for k in keys[:3])
    more = f" and {len(keys) - 3} more" if len(keys) > 3 else ""
    return f"run{'s' if len(keys) != 1 else ''} {shown}{more}" if keys else "no run"


def _part_number(name: str) -> int:
    match = _PART.fullmatch(name)
    if match is None:  # part_files() lists parts only
        raise InternalError(f"{name!r} is not a part file name")
    return int(match.group(1))


def _identity_field(name: str) -> pa.Field:
    kind = pa.dictionary(pa.int32(), pa.string()) if name in _TEXT else pa.int64()
    return pa.field(name, kind, nullable=False)


def _column_field(name: str, arrays: list[np.ndarray | None]) -> pa.Field:
    """The Arrow field of log column ``name`` from its arrays in the runs of one part."""
    kinds = {(a.dtype, a.shape[1:]) for a in arrays if a is not None}
    if not kinds:
        return pa.field(name, pa.null())
    if len(kinds) > 1:
        shown = ", ".join(sorted(f"{d}{'' if not s else f' x {s[0]}'}" for d, s in kinds))
        raise ConfigError(
            f"log dataset write: column {name!r} has different dtypes or widths across the "
            f"runs of one part ({shown})"
        )
    ((dtype, shape),) = kinds
    value = pa.from_numpy_dtype(dtype)
    kind = pa.list_(value, shape[0]) if shape else value
    return pa.field(name, kind, nullable=any(a is None for a in arrays))


def _run_table(
    schema: pa.Schema, identity: Mapping[str, object], log: Mapping[str, np.ndarray | None], n: int
) -> pa.Table:
    columns: list[pa.Array] = []
    for name in LOG_IDENTITY:
        if name in _TEXT:
            columns.append(
                pa.DictionaryArray.from_arrays(
                    pa.array(np.zeros(n, dtype=np.int32)), pa.array([identity[name]], pa.string())
                )
            )
        else:
            columns.append(pa.array(np.full(n, identity[name], dtype=np.int64)))
    for field in schema:
        if field.name in LOG_IDENTITY:
            continue
        array = log[field.name]
        if array is None:
            columns.append(pa.nulls(n, field.type))
        elif array.ndim == 2:
            columns.append(
                pa.FixedSizeListArray.from_arrays(pa.array(array.reshape(-1)), array.shape[1])
            )
        else:
            columns.append(pa.array(array))
    return pa.Table.from_arrays(columns, schema=schema)


class _OpenPart:
    """A part opened for reading (a context manager that closes the file)."""

    def __init__(self, file: Path) -> None:
        self.file = file
        try:
            self.pf = pq.ParquetFile(file, page_checksum_verification=True)
        except (pa.ArrowException, OSError) as exc:
            raise StoreError(
                f"log dataset part {str(file)!r}: not a readable Parquet file ({exc})"
            ) from exc
        try:
            schema = self.pf.schema_arrow
        except pa.ArrowException as exc:
            self.pf.close()
            raise StoreError(f"log dataset part {str(file)!r}: unreadable schema ({exc})") from exc
        meta = (schema.metadata or {}).get(_META_KEY)
        try:
            version = json.loads(meta)["format"] if meta is not None else None
        except (ValueError, TypeError, KeyError):
            version = None
        if version is None:
            self.pf.close()
            raise StoreError(
                f"log dataset part {str(file)!r}: a Parquet file that is not a log dataset part "
                "(no idiorust.runs.logstore metadata)"
            )
        if version != FORMAT_VERSION:
            self.pf.close()
            raise StoreError(
                f"log dataset part {str(file)!r}: part format {version!r}, this version reads "
                f"format {FORMAT_VERSION}"
            )
        missing = [f for f in LOG_IDENTITY if f not in schema.names]
        if missing:
            self.pf.close()
            raise StoreError(
                f"log dataset part {str(file)!r}: missing identity column(s) {', '.join(missing)}"
            )

    def __enter__(self) -> pq.ParquetFile:
        return self.pf

    def __exit__(self, *exc: object) -> None:
        self.pf.close()


def _open_part(file: Path) -> _OpenPart:
    return _OpenPart(file)


def _row_groups(pf: pq.ParquetFile) -> list[tuple[int, int]]:
    """(first row, row count) of each row group."""
    out: list[tuple[int, int]] = []
    start = 0
    for i in range(pf.metadata.num_row_groups):
        n = pf.metadata.row_group(i).num_rows
        out.append((start, n))
        start += n
    return out


def _constant(
    column: pa.ChunkedArray, start: int, n: int, file: Path, group: int, name: str
) -> Any:
    """The one value of ``column`` over a run's rows."""
    values = pc.unique(column.slice(start, n)).to_pylist() if n else []
    if len(values) != 1 or values[0] is None:
        raise StoreError(
            f"log dataset part {str(file)!r}: row group {group} does not hold one run "
            f"(column {name!r} has {len(values)} values)"
        )
    return values[0]


def _row_group_keys(pf: pq.ParquetFile, file: Path) -> list[str]:
    try:
        column = pf.read(columns=["key"], use_threads=False).column("key")
    except (pa.ArrowException, OSError) as exc:
        raise StoreError(f"log dataset part {str(file)!r}: unreadable key column ({exc})") from exc
    return [
        str(_constant(column, start, n, file, i, "key"))
        for i, (start, n) in enumerate(_row_groups(pf))
    ]


def _read_part(
    pf: pq.ParquetFile,
    file: Path,
    keys: list[str],
    systems: frozenset[str] | None,
    worlds: frozenset[str] | None,
    wanted: frozenset[str] | None,
    columns: list[str] | None,
) -> Iterator[tuple[dict[str, object], dict[str, np.ndarray | None]]]:
    names = [n for n in pf.schema_arrow.names if n not in LOG_IDENTITY]
    if columns is not None:
        missing = [c for c in columns if c not in names]
        if missing:
            raise StoreError(
                f"log dataset part {str(file)!r}: no column(s) {', '.join(map(repr, missing))} "
                f"(it has {', '.join(names)})"
            )
        names = columns
    try:
        ident = pf.read(columns=list(LOG_IDENTITY), use_threads=False)
    except (pa.ArrowException, OSError) as exc:
        raise StoreError(f"log dataset part {str(file)!r}: unreadable identity ({exc})") from exc
    for group, (start, n) in enumerate(_row_groups(pf)):
        if wanted is not None and keys[group] not in wanted:
            continue
        identity: dict[str, object] = {
            f: _constant(ident.column(f), start, n, file, group, f) for f in LOG_IDENTITY
        }
        if systems is not None and identity["system"] not in systems:
            continue
        if worlds is not None and identity["world"] not in worlds:
            continue
        try:
            table = pf.read_row_group(group, columns=names, use_threads=False)
        except (pa.ArrowException, OSError) as exc:
            raise StoreError(
                f"log dataset part {str(file)!r}: unreadable run {keys[group]!r} ({exc})"
            ) from exc
        log = {name: _to_numpy(table.column(name), n, file, name) for name in names}
        yield identity, log


def _to_numpy(column: pa.ChunkedArray, n: int, file: Path, name: str) -> np.ndarray | None:
    if len(column) != n:
        raise StoreError(f"log dataset part {str(file)!r}: column {name!r} has a wrong row count")
    kind = column.type
    if pa.types.is_null(kind) or column.null_count == n:
        return None
    if column.null_count:
        raise StoreError(
            f"log dataset part {str(file)!r}: column {name!r} is null on some rows of a run only"
        )
    array = column.combine_chunks()
    if pa.types.is_fixed_size_list(kind):
        width = kind.list_size
        values = array.flatten()
        out = np.array(values.to_numpy(zero_copy_only=False)).reshape(n, width)
    else:
        out = np.array(array.to_numpy(zero_copy_only=False))
    if out.dtype.kind not in _KINDS:
        raise StoreError(
            f"log dataset part {str(file)!r}: column {name!r} has type {kind}, not a number column"
        )
    return out


def _release_arrow_memory() -> None:
    # Arrow's default allocator (mimalloc) keeps freed pages of every part read or written:
    # over a thousand parts that, not the logs, would set the process's peak RSS.
    pa.default_memory_pool().release_unused()


def _fsync_dir(path: Path) -> None:
    # The rename is durable once the directory entry is: best effort (not every platform
    # opens directories).
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
