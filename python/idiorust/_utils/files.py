"""File names and file reading for user input: the one place that turns a name into a file
name, keeps outputs under their directory, and reads an input file with a size cap.

* :func:`safe_name` turns a world or maze name (free text from a plan or a maze file) into a
  single file-name component. A name made only of letters, digits, ``.``, ``_`` and ``-``
  that starts with a letter or digit (and is at most 100 characters) is kept as it is; any
  other name has every other character replaced by ``_`` and gets ``-`` and the first eight
  hex digits of its SHA-256 appended, so two different names never share a file.
* :func:`output_path` joins parts under an output directory and refuses a result outside it
  (an absolute part, ``..``).
* :func:`read_text_capped` reads a UTF-8 text file of at most ``limit`` bytes and refuses
  anything that is not a regular file (a FIFO, a device, a directory) before reading it, so
  ``/dev/zero`` or a named pipe fails at once instead of eating memory or blocking.
"""

from __future__ import annotations

import hashlib
import os
import re
import stat
from pathlib import Path
from typing import Final

from idiorust.errors import ConfigError, IdiorustError

__all__ = [
    "MAX_NAME_CHARS",
    "MAX_PLAN_BYTES",
    "OutputPathError",
    "output_dir",
    "output_path",
    "read_text_capped",
    "safe_name",
]

MAX_NAME_CHARS: Final = 100
#: The largest plan file read, the same cap as a maze file.
MAX_PLAN_BYTES: Final = 8 * 1024 * 1024
_PLAIN: Final = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
_OTHER: Final = re.compile(r"[^A-Za-z0-9._-]")


class OutputPathError(ConfigError):
    """An output file name that would land outside its output directory."""


def safe_name(text: str) -> str:
    """``text`` as one file-name component (see the module documentation)."""
    if len(text) <= MAX_NAME_CHARS and _PLAIN.fullmatch(text):
        return text
    digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()[:8]
    stem = _OTHER.sub("_", text).lstrip("._-")[: MAX_NAME_CHARS - 9]
    return f"{stem}-{digest}" if stem else digest


def output_path(out: str | os.PathLike[str], *parts: str | os.PathLike[str]) -> Path:
    """``out / parts...``, refused (:class:`OutputPathError`) unless it lies inside ``out``.

    The check is on the names (no ``..``, no absolute part), not on the file system, so an
    output directory reached through a symbolic link stays usable."""
    base = Path(out)
    path = base.joinpath(*parts)
    for part in parts:
        p = Path(part)
        if p.is_absolute() or ".." in p.parts:
            raise OutputPathError(f"output file {str(path)!r} would lie outside {str(base)!r}")
    if os.path.normpath(path) == os.path.normpath(base):
        raise OutputPathError(f"output file {str(path)!r} is the output directory itself")
    return path


def output_dir(out: str | os.PathLike[str]) -> Path:
    """The output directory ``out``, created with its parents if missing; a path that exists
    and is not a directory (a file, ``/dev/null``) is refused (:class:`OutputPathError`)."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise OutputPathError(f"output directory {str(path)!r} exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputPathError(
            f"cannot create output directory {str(path)!r}: {exc.strerror}"
        ) from None
    return path


def read_text_capped(
    path: str | os.PathLike[str],
    limit: int,
    what: str,
    error: type[IdiorustError] = ConfigError,
) -> str:
    """The UTF-8 text of the regular file ``path``, at most ``limit`` bytes.

    Every failure raises ``error`` with a one-line message naming ``what`` and the file: a
    missing or unreadable file, a FIFO, device or directory, a file over the limit, or one
    that is not UTF-8 text."""
    name = os.fspath(path)
    # O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then refuses it.
    try:
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise error(f"cannot read {what} {name!r}: {exc.strerror}") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        kind = "a directory" if stat.S_ISDIR(info.st_mode) else "not a regular file"
        raise error(f"{what} {name!r} is {kind}")
    with os.fdopen(fd, "rb") as f:
        if info.st_size > limit:
            raise error(f"{what} {name!r} has {info.st_size} bytes; the limit is {limit}")
        try:
            data = f.read(limit + 1)
        except OSError as exc:
            raise error(f"cannot read {what} {name!r}: {exc.strerror}") from None
    if len(data) > limit:
        raise error(f"{what} {name!r} has more than {limit} bytes; the limit is {limit}")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(
            f"{what} {name!r} is not UTF-8 text (invalid byte at offset {exc.start})"
        ) from None
