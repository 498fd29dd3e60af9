"""A crash-safe results store on SQLite (standard library).

Design
------
* One table ``runs``: one row per finished run, primary key = the run's full spec key (the
  native ``RunSpec.key()``: canonical JSON of the whole spec, the maze's content hash
  included). The spec fields are columns; the summary is a JSON object (NaN stored as null).
* One table ``members``: which plan / world / replicate asked for which key (provenance, and
  :meth:`ResultStore.load_plan`). A run shared by several plans is stored once.
* One table ``plans``: the JSON description of every plan run against the store.
* WAL journal, ``synchronous=NORMAL``: every run is committed in its own transaction as soon
  as it has finished. A killed process (SIGKILL, Ctrl-C) loses at most the runs that had not
  been committed; an interrupted transaction is rolled back by SQLite on the next open. With
  ``durable=True`` the store uses ``synchronous=FULL`` (survives power loss too, slower).
* Inserts are ``ON CONFLICT DO NOTHING``: a run is never stored twice, even by two processes
  sharing the store.
* One writer at a time: a store opened for writing holds an exclusive lock
  (``fcntl.flock``) on ``<store>.lock`` beside it until it is closed; a second process
  opening the same store for writing is refused at once (:class:`StoreError`, naming the
  store and the holder's pid) instead of running every run a second time. The kernel drops
  the lock when its process dies, so a killed run never leaves a stale lock.
  ``ResultStore(path, readonly=True)`` reads without the lock, beside a running writer.
* Every failure of the file (not a results store, corrupt, a directory, read-only, locked,
  another schema) is a :class:`~idiorust.errors.StoreError` with a one-line message naming
  the file.
"""

from __future__ import annotations

import functools
import json
import math
import os
import sqlite3
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import IO, TYPE_CHECKING, Any, Concatenate, Final, ParamSpec, TypeVar

from idiorust import _core
from idiorust._utils.closing import Closing
from idiorust.errors import StoreError
from idiorust.summary import SUMMARY_FIELDS, Summary, normalise_summary

try:
    import fcntl
except ImportError:  # not on Unix: no lock
    fcntl = None  # type: ignore[assignment]

if TYPE_CHECKING:
    import pandas as pd

    from idiorust.plan.plans import RunRequest

__all__ = ["SCHEMA_VERSION", "ResultStore", "StoreError"]

SCHEMA_VERSION: Final = 1

_SCHEMA: Final = """
CREATE TABLE IF NOT EXISTS meta (
    name TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
    key TEXT PRIMARY KEY,
    maze TEXT NOT NULL,
    system TEXT NOT NULL,
    paratope TEXT NOT NULL,
    seed INTEGER NOT NULL,
    params TEXT NOT NULL,
    summary TEXT NOT NULL,
    backend TEXT NOT NULL,
    created REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS members (
    plan TEXT NOT NULL,
    world TEXT NOT NULL,
    system TEXT NOT NULL,
    paratope TEXT NOT NULL,
    replicate INTEGER NOT NULL,
    baseline INTEGER NOT NULL,
    key TEXT NOT NULL REFERENCES runs(key),
    PRIMARY KEY (plan, world, key)
);
CREATE TABLE IF NOT EXISTS plans (
    name TEXT PRIMARY KEY,
    description TEXT NOT NULL,
    updated REAL NOT NULL
);
"""


def _json_safe(summary: Mapping[str, Any]) -> dict[str, Any]:
    return {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v)
        for k, v in summary.items()
    }


def _decode(text: str) -> Summary:
    return normalise_summary(json.loads(text))


#: SQLite's messages, said for a user (first match wins).
_REASONS: Final = (
    ("file is not a database", "not a results store (not an SQLite database)"),
    ("malformed", "corrupt (database disk image is malformed); move it away to start afresh"),
    ("readonly", "read-only: cannot write to it (check its and its directory's permissions)"),
    ("unable to open", "cannot open it (check its directory exists and is writable)"),
    ("locked", "locked by another process for too long"),
    ("disk i/o", "a disk I/O error"),
    ("full", "the disk is full"),
)


def _store_error(path: Path, exc: Exception) -> StoreError:
    text = " ".join(str(exc).split()) or type(exc).__name__
    reason = next((r for key, r in _REASONS if key in text.lower()), text)
    return StoreError(f"results store {str(path)!r}: {reason}")


_P = ParamSpec("_P")
_R = TypeVar("_R")


def _guarded(
    method: Callable[Concatenate[ResultStore, _P], _R],
) -> Callable[Concatenate[ResultStore, _P], _R]:
    """SQLite errors and undecodable rows of ``method`` as :class:`StoreError`."""

    @functools.wraps(method)
    def wrapper(self: ResultStore, /, *args: _P.args, **kwargs: _P.kwargs) -> _R:
        try:
            return method(self, *args, **kwargs)
        except (sqlite3.Error, json.JSONDecodeError) as exc:
            raise _store_error(self.path, exc) from exc

    return wrapper


def _connect(path: Path, readonly: bool) -> sqlite3.Connection:
    if readonly:
        uri = Path(os.path.abspath(path)).as_uri() + "?mode=ro"
        return sqlite3.connect(uri, uri=True, timeout=60.0, isolation_level=None)
    return sqlite3.connect(path, timeout=60.0, isolation_level=None)


def _lock(path: Path) -> IO[str] | None:
    """An exclusive lock on ``<path>.lock``, held until the returned file is closed."""
    if fcntl is None:
        return None
    lock_path = path.with_name(path.name + ".lock")
    try:
        handle = open(lock_path, "a+", encoding="utf-8")  # noqa: SIM115 (held open)
    except OSError as exc:
        raise StoreError(
            f"results store {str(path)!r}: cannot create its lock file: {exc.strerror}"
        ) from exc
    try:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.seek(0)
        holder = handle.read().strip()
        handle.close()
        who = f" (pid {holder})" if holder.isdigit() else ""
        raise StoreError(
            f"results store {str(path)!r} is in use by another idiorust process{who}; wait "
            "for it to finish, or use another output directory"
        ) from None
    handle.seek(0)
    handle.truncate()
    handle.write(str(os.getpid()))
    handle.flush()
    return handle


class ResultStore(Closing):
    """The results store at ``path`` (created if missing). Use as a context manager.

    Opened for writing (the default) it holds the store's lock until :meth:`close`; with
    ``readonly=True`` it neither locks nor writes (the file must exist)."""

    def __init__(self, path: str | Path, *, durable: bool = False, readonly: bool = False) -> None:
        self.path = Path(path)
        self.readonly = readonly
        self._lock: IO[str] | None = None
        self._db: sqlite3.Connection | None = None
        try:
            self._open(durable)
        except BaseException:
            self.close()
            raise

    def _open(self, durable: bool) -> None:
        where = f"results store {str(self.path)!r}"
        if self.path.is_dir():
            raise StoreError(f"{where} is a directory, not a results store")
        if self.path.exists() and not self.path.is_file():
            raise StoreError(f"{where} is not a regular file, not a results store")
        if self.readonly:
            if not self.path.is_file():
                raise StoreError(f"{where} does not exist")
        else:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise StoreError(f"{where}: cannot create its directory: {exc.strerror}") from exc
            self._lock = _lock(self.path)
        try:
            self._db = _connect(self.path, self.readonly)
            self._check_and_create(durable)
        except sqlite3.Error as exc:
            raise _store_error(self.path, exc) from exc

    def _check_and_create(self, durable: bool) -> None:
        db = self.db
        tables = {name for (name,) in db.execute("SELECT name FROM sqlite_master")}
        if tables and not self.readonly:
            # a store being resumed: its pages are checked before a run is added to them
            found = [row[0] for row in db.execute("PRAGMA quick_check(1)")]
            if found != ["ok"]:
                first = " ".join(str(found[0]).split())
                raise StoreError(
                    f"results store {str(self.path)!r} is damaged (SQLite's quick_check: "
                    f"{first}); move it away, or use another output directory"
                )
        if tables and "meta" not in tables:
            raise StoreError(
                f"results store {str(self.path)!r}: an SQLite database of something else, not "
                "a results store"
            )
        if not self.readonly:
            db.execute("PRAGMA journal_mode=WAL")
            db.execute(f"PRAGMA synchronous={'FULL' if durable else 'NORMAL'}")
            db.execute("PRAGMA foreign_keys=ON")
            with self._transaction():
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        db.execute(statement)
                # a write even when nothing is new: a store that cannot be written fails here,
                # not at its first run
                db.execute("UPDATE meta SET value=value WHERE name='schema'")
                row = db.execute("SELECT value FROM meta WHERE name='schema'").fetchone()
                if row is None:
                    db.execute(
                        "INSERT INTO meta(name, value) VALUES ('schema', ?)",
                        (str(SCHEMA_VERSION),),
                    )
        row = db.execute("SELECT value FROM meta WHERE name='schema'").fetchone()
        if row is None or row[0] != str(SCHEMA_VERSION):
            raise StoreError(
                f"results store {str(self.path)!r}: schema {row[0] if row else 'missing'}, "
                f"this version of idiorust reads schema {SCHEMA_VERSION}"
            )
        self._check_versions()

    def _check_versions(self) -> None:
        """Refuse a store whose runs are of another model or key layout than the native
        module's: they are not runs of this code (reusing them would mix two models). A
        store opened read-only is only read, so it is not refused."""
        db = self.db
        meta = dict(
            db.execute(
                "SELECT name, value FROM meta WHERE name IN ('key_version', 'model_version')"
            )
        )
        current = (int(_core.KEY_VERSION), int(_core.MODEL_VERSION))
        stored: tuple[int, int] | str | None = None
        if len(meta) == 2:
            stored = (int(meta["key_version"]), int(meta["model_version"]))
        else:  # a store written before versions were recorded: its keys tell
            row = db.execute("SELECT key FROM runs ORDER BY rowid LIMIT 1").fetchone()
            if row is not None:
                try:
                    stored = _core.key_versions(row[0])
                except ValueError:
                    stored = "unknown"
        if stored is None or (stored == current and len(meta) != 2):
            if not self.readonly:
                with self._transaction():
                    db.executemany(
                        "INSERT OR REPLACE INTO meta(name, value) VALUES (?, ?)",
                        [("key_version", str(current[0])), ("model_version", str(current[1]))],
                    )
            return
        if stored != current and not self.readonly:  # reading them is no reuse
            if isinstance(stored, str):
                held = "runs whose keys idiorust cannot read"
            elif stored[1] == 0:
                held = f"runs of an earlier idiorust (key version {stored[0]}, no model version)"
            else:
                held = f"runs of model version {stored[1]} (key version {stored[0]})"
            raise StoreError(
                f"results store {str(self.path)!r} holds {held}, this idiorust runs model "
                f"version {current[1]} (key version {current[0]}): they are not reused; move "
                "the store away, or use another output directory, to run afresh"
            )

    @property
    def db(self) -> sqlite3.Connection:
        if self._db is None:
            raise StoreError(f"results store {str(self.path)!r} is closed")
        return self._db

    # -- transactions -----------------------------------------------------------------------

    class _Tx:
        def __init__(self, db: sqlite3.Connection) -> None:
            self.db = db

        def __enter__(self) -> None:
            self.db.execute("BEGIN IMMEDIATE")

        def __exit__(
            self,
            exc_type: type[BaseException] | None,
            exc: BaseException | None,
            tb: TracebackType | None,
        ) -> None:
            self.db.execute("ROLLBACK" if exc_type is not None else "COMMIT")

    def _transaction(self) -> ResultStore._Tx:
        return ResultStore._Tx(self.db)

    def close(self) -> None:
        """Close the database and release the lock (idempotent)."""
        db, self._db = self._db, None
        lock, self._lock = self._lock, None
        try:
            if db is not None:
                db.close()
        finally:
            if lock is not None:
                lock.close()  # releases the flock

    # -- writing ----------------------------------------------------------------------------

    @_guarded
    def put(
        self,
        key: str,
        request: RunRequest,
        summary: Mapping[str, Any],
        *,
        backend: str,
        plan: str | None = None,
    ) -> bool:
        """Commit one finished run (and its plan membership) in one transaction. Returns
        ``False`` when the key was already stored (nothing is overwritten)."""
        with self._transaction():
            cur = self.db.execute(
                "INSERT INTO runs(key, maze, system, paratope, seed, params, summary, backend,"
                " created) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT(key) DO NOTHING",
                (
                    key,
                    request.maze,
                    request.system,
                    request.paratope,
                    request.seed,
                    json.dumps(request.params.as_dict(), sort_keys=True),
                    json.dumps(_json_safe(summary), sort_keys=True, allow_nan=False),
                    backend,
                    time.time(),
                ),
            )
            if plan is not None:
                self._add_member(plan, request, key)
        return cur.rowcount == 1

    def _add_member(self, plan: str, request: RunRequest, key: str) -> None:
        self.db.execute(
            "INSERT INTO members(plan, world, system, paratope, replicate, baseline, key)"
            " VALUES (?, ?, ?, ?, ?, ?, ?) ON CONFLICT DO NOTHING",
            (
                plan,
                request.world,
                request.system,
                request.paratope,
                request.replicate,
                int(request.baseline),
                key,
            ),
        )

    @_guarded
    def add_member(self, plan: str, request: RunRequest, key: str) -> None:
        """Record that ``plan`` uses the stored run ``key`` for ``request``."""
        with self._transaction():
            self._add_member(plan, request, key)

    @_guarded
    def add_members(self, plan: str, members: Sequence[tuple[RunRequest, str]]) -> None:
        """:meth:`add_member` for many (request, key) pairs in one transaction."""
        if not members:
            return
        with self._transaction():
            for request, key in members:
                self._add_member(plan, request, key)

    @_guarded
    def record_plan(self, name: str, description: Mapping[str, Any]) -> None:
        """Store (or update) a plan's description."""
        with self._transaction():
            self.db.execute(
                "INSERT INTO plans(name, description, updated) VALUES (?, ?, ?)"
                " ON CONFLICT(name) DO UPDATE SET description=excluded.description,"
                " updated=excluded.updated",
                (name, json.dumps(description, sort_keys=True), time.time()),
            )

    # -- reading ----------------------------------------------------------------------------

    @_guarded
    def __len__(self) -> int:
        (n,) = self.db.execute("SELECT COUNT(*) FROM runs").fetchone()
        return int(n)

    @_guarded
    def __contains__(self, key: object) -> bool:
        if not isinstance(key, str):
            return False
        return self.db.execute("SELECT 1 FROM runs WHERE key=?", (key,)).fetchone() is not None

    @_guarded
    def keys(self) -> set[str]:
        return {k for (k,) in self.db.execute("SELECT key FROM runs")}

    @_guarded
    def get(self, key: str) -> Summary | None:
        row = self.db.execute("SELECT summary FROM runs WHERE key=?", (key,)).fetchone()
        return None if row is None else _decode(row[0])

    @_guarded
    def get_many(self, keys: Iterable[str]) -> dict[str, Summary]:
        """The stored summaries of those ``keys`` that are stored."""
        wanted = list(dict.fromkeys(keys))
        out: dict[str, Summary] = {}
        for i in range(0, len(wanted), 500):
            chunk = wanted[i : i + 500]
            marks = ",".join("?" * len(chunk))
            for key, text in self.db.execute(
                f"SELECT key, summary FROM runs WHERE key IN ({marks})", chunk
            ):
                out[key] = _decode(text)
        return out

    @_guarded
    def plans(self) -> dict[str, dict[str, Any]]:
        return {
            name: json.loads(desc)
            for name, desc in self.db.execute("SELECT name, description FROM plans")
        }

    @_guarded
    def load_runs(self) -> pd.DataFrame:
        """Every stored run: spec columns, parameter columns and summary columns."""
        rows = self.db.execute(
            "SELECT key, maze, system, paratope, seed, params, summary, backend, created"
            " FROM runs ORDER BY rowid"
        ).fetchall()
        records = []
        for key, maze, system, paratope, seed, params, summary, backend, created in rows:
            records.append(
                {
                    "key": key,
                    "maze": maze,
                    "system": system,
                    "paratope": paratope,
                    "seed": seed,
                    **{f"param_{k}": v for k, v in json.loads(params).items()},
                    **_decode(summary),
                    "backend": backend,
                    "created": created,
                }
            )
        return _typed_frame(records, ["key", "maze", "system", "paratope", "seed"])

    @_guarded
    def load_plan(self, plan: str) -> pd.DataFrame:
        """The runs recorded for ``plan``, with their world, replicate and baseline flag."""
        rows = self.db.execute(
            "SELECT m.world, m.system, m.paratope, m.replicate, m.baseline, r.maze, r.seed,"
            " r.key, r.summary FROM members m JOIN runs r ON r.key = m.key WHERE m.plan = ?"
            " ORDER BY m.rowid",
            (plan,),
        ).fetchall()
        records = [
            {
                "world": world,
                "maze": maze,
                "system": system,
                "baseline": bool(baseline),
                "paratope": paratope,
                "replicate": replicate,
                "seed": seed,
                "key": key,
                **_decode(summary),
            }
            for world, system, paratope, replicate, baseline, maze, seed, key, summary in rows
        ]
        return _typed_frame(records, ["world", "maze", "system", "baseline", "paratope"])

    # -- export -----------------------------------------------------------------------------

    def export_csv(self, path: str | Path, frame: pd.DataFrame | None = None) -> Path:
        """Write ``frame`` (default: every stored run) as CSV."""
        out = Path(path)
        (self.load_runs() if frame is None else frame).to_csv(out, index=False)
        return out

    def export_parquet(self, path: str | Path, frame: pd.DataFrame | None = None) -> Path:
        """Write ``frame`` (default: every stored run) as Parquet (pyarrow)."""
        out = Path(path)
        (self.load_runs() if frame is None else frame).to_parquet(
            out, index=False, engine="pyarrow"
        )
        return out


def _typed_frame(records: list[dict[str, Any]], head: list[str]) -> pd.DataFrame:
    import pandas as pd

    frame = pd.DataFrame.from_records(records)
    if frame.empty:
        return pd.DataFrame(columns=head + list(SUMMARY_FIELDS))
    for name, kind in SUMMARY_FIELDS.items():
        if name not in frame.columns:
            continue
        if kind is float:
            frame[name] = frame[name].astype("float64")
        elif kind is int and frame[name].notna().all():
            frame[name] = frame[name].astype("int64")
        elif kind is bool and frame[name].notna().all():
            frame[name] = frame[name].astype("bool")
    return frame
