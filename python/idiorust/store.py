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
"""

from __future__ import annotations

import json
import math
import sqlite3
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, Final

from idiorust._closing import Closing
from idiorust.backend import SUMMARY_FIELDS, Summary, normalise_summary

if TYPE_CHECKING:
    import pandas as pd

    from idiorust.experiments import RunRequest

__all__ = ["SCHEMA_VERSION", "ResultStore"]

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


class ResultStore(Closing):
    """The results store at ``path`` (created if missing). Use as a context manager."""

    def __init__(self, path: str | Path, *, durable: bool = False) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(self.path, timeout=60.0, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute(f"PRAGMA synchronous={'FULL' if durable else 'NORMAL'}")
        self._db.execute("PRAGMA foreign_keys=ON")
        with self._transaction():
            for statement in _SCHEMA.split(";"):
                if statement.strip():
                    self._db.execute(statement)
            row = self._db.execute("SELECT value FROM meta WHERE name='schema'").fetchone()
            if row is None:
                self._db.execute(
                    "INSERT INTO meta(name, value) VALUES ('schema', ?)", (str(SCHEMA_VERSION),)
                )
            elif int(row[0]) != SCHEMA_VERSION:
                raise RuntimeError(
                    f"{self.path}: results store schema {row[0]}, this version reads "
                    f"{SCHEMA_VERSION}"
                )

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
        return ResultStore._Tx(self._db)

    def close(self) -> None:
        self._db.close()

    # -- writing ----------------------------------------------------------------------------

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
            cur = self._db.execute(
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
        self._db.execute(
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

    def add_member(self, plan: str, request: RunRequest, key: str) -> None:
        """Record that ``plan`` uses the stored run ``key`` for ``request``."""
        with self._transaction():
            self._add_member(plan, request, key)

    def add_members(self, plan: str, members: Sequence[tuple[RunRequest, str]]) -> None:
        """:meth:`add_member` for many (request, key) pairs in one transaction."""
        if not members:
            return
        with self._transaction():
            for request, key in members:
                self._add_member(plan, request, key)

    def record_plan(self, name: str, description: Mapping[str, Any]) -> None:
        """Store (or update) a plan's description."""
        with self._transaction():
            self._db.execute(
                "INSERT INTO plans(name, description, updated) VALUES (?, ?, ?)"
                " ON CONFLICT(name) DO UPDATE SET description=excluded.description,"
                " updated=excluded.updated",
                (name, json.dumps(description, sort_keys=True), time.time()),
            )

    # -- reading ----------------------------------------------------------------------------

    def __len__(self) -> int:
        (n,) = self._db.execute("SELECT COUNT(*) FROM runs").fetchone()
        return int(n)

    def __contains__(self, key: object) -> bool:
        if not isinstance(key, str):
            return False
        return self._db.execute("SELECT 1 FROM runs WHERE key=?", (key,)).fetchone() is not None

    def keys(self) -> set[str]:
        return {k for (k,) in self._db.execute("SELECT key FROM runs")}

    def get(self, key: str) -> Summary | None:
        row = self._db.execute("SELECT summary FROM runs WHERE key=?", (key,)).fetchone()
        return None if row is None else _decode(row[0])

    def get_many(self, keys: Iterable[str]) -> dict[str, Summary]:
        """The stored summaries of those ``keys`` that are stored."""
        wanted = list(dict.fromkeys(keys))
        out: dict[str, Summary] = {}
        for i in range(0, len(wanted), 500):
            chunk = wanted[i : i + 500]
            marks = ",".join("?" * len(chunk))
            for key, text in self._db.execute(
                f"SELECT key, summary FROM runs WHERE key IN ({marks})", chunk
            ):
                out[key] = _decode(text)
        return out

    def plans(self) -> dict[str, dict[str, Any]]:
        return {
            name: json.loads(desc)
            for name, desc in self._db.execute("SELECT name, description FROM plans")
        }

    def load_runs(self) -> pd.DataFrame:
        """Every stored run: spec columns, parameter columns and summary columns."""
        rows = self._db.execute(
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

    def load_plan(self, plan: str) -> pd.DataFrame:
        """The runs recorded for ``plan``, with their world, replicate and baseline flag."""
        rows = self._db.execute(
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
