"""A run's per-iteration log as a file: the one writer (:func:`write_log`, what ``idiorust run
--log`` writes) and the one reader (:func:`read_log`, what a replay reads), side by side so
that the format has one home.

``.npz``: the arrays as they are (compressed). ``.csv`` and ``.parquet``: one row per
iteration, a 2-D array's columns as ``name_0`` ... ``name_{w-1}``, stacked back on reading.
``.mcap``: ROS 2 messages (:mod:`idiorust.runs.mcaplog`, docs/mcap.md; a full log and the
run's maze, the ``mcap`` extra).
A file that is not a readable run log (empty, truncated, corrupt, too large, a column that is
no column) is a ``ConfigError`` naming it; nothing of it is echoed.
"""

from __future__ import annotations

import math
import zipfile
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from idiorust import _core
from idiorust.errors import ConfigError

__all__ = [
    "LOG_FORMATS",
    "MAX_LOG_BYTES",
    "MAX_NPZ_ARRAYS",
    "MAX_ROWS",
    "ROW_COLUMNS",
    "read_log",
    "read_log_identity",
    "write_log",
]

#: The log files' formats, by suffix.
LOG_FORMATS = (".csv", ".npz", ".parquet", ".mcap")
#: The largest log file read (its size on disk; an .npz's arrays also count uncompressed).
MAX_LOG_BYTES = 512 << 20
#: An .npz log with more arrays than this is not a run log.
MAX_NPZ_ARRAYS = 1_000
#: The most rows a log file read may have: what one native query at its poses takes (a run
#: of the default 1,200 s has 2,400).
MAX_ROWS: int = _core.MAX_QUERY_POSES
#: The per-iteration columns of every log, one value a row (never split into ``name_j``).
ROW_COLUMNS = ("t", "x", "y", "theta", "presenting", "dominant", "alpha", "executed")


def write_log(
    log: dict[str, np.ndarray],
    path: Path,
    *,
    maze: _core.Maze | None = None,
    identity: Mapping[str, object] | None = None,
) -> None:
    """Write a per-iteration log as CSV / Parquet (2-D arrays become columns ``name_j``), as
    a compressed ``.npz`` of the arrays, or as MCAP (a full log; ``maze`` the run's, for its
    sensors at the logged poses; ``identity`` into the file's metadata)."""
    if path.suffix == ".mcap":
        if maze is None:
            raise ConfigError(f"--log {path}: an MCAP log needs the run's maze")
        from idiorust.runs.mcaplog import write_mcap

        write_mcap(log, path, maze, identity)
        return
    if path.suffix == ".npz":
        arrays: dict[str, Any] = {k: np.asarray(v) for k, v in log.items()}
        np.savez_compressed(path, **arrays)
        return
    import pandas as pd

    columns: dict[str, np.ndarray] = {}
    for name, values in log.items():
        arr = np.asarray(values)
        if arr.ndim == 1:
            columns[name] = arr
        elif arr.ndim == 2:
            for j in range(arr.shape[1]):
                columns[f"{name}_{j}"] = arr[:, j]
    frame = pd.DataFrame(columns)
    if path.suffix == ".csv":
        frame.to_csv(path, index=False)
    else:
        frame.to_parquet(path, index=False, engine="pyarrow")


def read_log(path: Path) -> dict[str, np.ndarray | None]:
    """The columns of a log file :func:`write_log` wrote (2-D columns stacked back)."""
    return read_log_identity(path)[0]


def read_log_identity(path: Path) -> tuple[dict[str, np.ndarray | None], dict[str, str]]:
    """:func:`read_log`'s columns and what the file says of its run (an MCAP file's maze,
    system, paratope and seed; ``{}`` for the other formats)."""
    if not path.is_file():
        raise ConfigError(f"replay: no log file or log dataset at {path}")
    suffix = path.suffix.lower()
    if suffix not in LOG_FORMATS:
        raise ConfigError(
            f"replay: unsupported log format {path.suffix!r} of {path} (.csv, .npz, .parquet, "
            ".mcap, or a log dataset's directory)"
        )
    size = path.stat().st_size
    if size == 0:
        raise ConfigError(f"replay: {path} is empty, not a {suffix} log")
    if size > MAX_LOG_BYTES:
        raise ConfigError(
            f"replay: {path} is {size} bytes, more than the {MAX_LOG_BYTES} a log file may have"
        )
    if suffix == ".mcap":
        from idiorust.runs.mcaplog import read_mcap

        return read_mcap(path, limit=MAX_LOG_BYTES, max_rows=MAX_ROWS)
    return (_read_npz(path) if suffix == ".npz" else _read_table(path, suffix)), {}


def _bad_file(path: Path, suffix: str, exc: BaseException) -> ConfigError:
    reason = " ".join(str(exc).split()) or type(exc).__name__
    return ConfigError(f"replay: {path} is not a readable {suffix} log ({reason:.200})")


def _read_npz(path: Path) -> dict[str, np.ndarray | None]:
    """The arrays of an .npz log, each member's header checked (shape, type, size) before
    its data is read; a damaged archive (truncated, bad CRC, not a zip) is named."""
    fmt = np.lib.format
    columns: dict[str, np.ndarray | None] = {}
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
            if len(members) > MAX_NPZ_ARRAYS:
                raise ConfigError(
                    f"replay: {path} holds {len(members)} arrays, more than a run log's "
                    f"{MAX_NPZ_ARRAYS}"
                )
            total = sum(m.file_size for m in members)
            if total > MAX_LOG_BYTES:
                raise ConfigError(
                    f"replay: {path} holds {total} bytes of arrays, more than the "
                    f"{MAX_LOG_BYTES} a log may have"
                )
            for member in members:
                name = member.filename.removesuffix(".npy")
                with archive.open(member) as f:
                    version = fmt.read_magic(f)
                    if version == (1, 0):
                        shape, fortran, dtype = fmt.read_array_header_1_0(f)
                    elif version in ((2, 0), (3, 0)):
                        shape, fortran, dtype = fmt.read_array_header_2_0(f)
                    else:
                        raise ValueError(f"array {name!r}: unsupported .npy version {version}")
                    if dtype.hasobject:
                        raise ValueError(f"array {name!r} holds Python objects")
                    if len(shape) > 2 or (shape and shape[0] > MAX_ROWS):
                        raise ValueError(f"array {name!r} has shape {shape}")
                    count = math.prod(shape)
                    if count * dtype.itemsize > member.file_size:
                        raise ValueError(f"array {name!r} is truncated")
                    data = f.read(count * dtype.itemsize)
                    if len(data) != count * dtype.itemsize:
                        raise ValueError(f"array {name!r} is truncated")
                    flat = np.frombuffer(data, dtype=dtype)
                    columns[name] = (
                        flat.reshape(shape, order="F") if fortran else flat.reshape(shape)
                    )
    except ConfigError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, TypeError) as exc:
        raise _bad_file(path, ".npz", exc) from None
    return columns


def _read_table(path: Path, suffix: str) -> dict[str, np.ndarray | None]:
    import pandas as pd

    try:
        if suffix == ".parquet":
            import pyarrow as pa  # type: ignore[import-untyped]
            import pyarrow.parquet as pq  # type: ignore[import-untyped]

            try:
                rows = pq.ParquetFile(path).metadata.num_rows
            except pa.ArrowException as exc:
                raise ValueError(str(exc)) from exc
            if rows > MAX_ROWS:
                raise ConfigError(
                    f"replay: {path} has {rows} rows, more than the {MAX_ROWS} a replay takes"
                )
            try:
                frame = pd.read_parquet(path, engine="pyarrow")
            except pa.ArrowException as exc:
                raise ValueError(str(exc)) from exc
        else:
            frame = pd.read_csv(path, nrows=MAX_ROWS + 1)
            if len(frame) > MAX_ROWS:
                raise ConfigError(
                    f"replay: {path} has more than the {MAX_ROWS} rows a replay takes"
                )
    except ConfigError:
        raise
    except (OSError, ValueError, TypeError) as exc:
        raise _bad_file(path, suffix, exc) from None
    columns: dict[str, np.ndarray | None] = {}
    wide: dict[str, dict[int, np.ndarray]] = {}
    for name in frame.columns:
        base, _, index = str(name).rpartition("_")
        values = frame[name].to_numpy()
        if base and index.isdigit() and str(name) not in ROW_COLUMNS:
            wide.setdefault(base, {})[int(index)] = values
        else:
            columns[str(name)] = values
    for base, parts in wide.items():
        if sorted(parts) != list(range(len(parts))):
            raise ConfigError(
                f"replay: {path}: the columns {base}_j are not numbered 0 to {len(parts) - 1}"
            )
        columns[base] = np.stack([parts[j] for j in range(len(parts))], axis=1)
    return columns
