"""The exception tree of idiorust: one base class, IdiorustError.

The native module raises these classes too (it looks them up here), so a caller can catch
every failure of the package with ``except idiorust.IdiorustError``, and bad input with
``except ValueError``.
"""

from __future__ import annotations


class IdiorustError(Exception):
    """Base class of every error raised by idiorust."""


class ConfigError(IdiorustError, ValueError):
    """A bad parameter, system name, paratope, sensor value or experiment plan."""


class MazeError(IdiorustError, ValueError):
    """A maze file that is malformed or invalid; the message names the file, line and field.

    Raised by the native module, it carries them as attributes too: ``kind`` (what is wrong,
    in snake case: ``"syntax"``, ``"unknown_field"``, ``"open_boundary"``...), ``file`` (the
    file or the name given for a string), ``line`` (1-based, or None) and ``field`` (the
    dotted field, or None). Raised from Python, they default to None.
    """

    kind: str | None = None
    file: str | None = None
    line: int | None = None
    field: str | None = None


class SimulationError(IdiorustError):
    """A simulation that could not be carried out (for example a pose inside a wall)."""


class ControllerError(IdiorustError):
    """A controller written in Python that failed during a run: its ``select`` (or
    ``reset``, ``learn``) raised, or ``select`` returned what is no antibody index. The
    message names the controller and the control iteration; so do the attributes
    ``controller`` (its name) and ``iteration`` (0-based). The exception raised inside the
    controller is the ``__cause__``."""

    controller: str | None = None
    iteration: int | None = None


class StoreError(IdiorustError):
    """A results store that cannot be used: not a results store, corrupt, a directory,
    read-only, in use by another process, or written by another version; the message names
    the file."""


class InternalError(IdiorustError):
    """A bug in idiorust itself (a Rust panic caught at the boundary). Please report it."""


__all__ = [
    "ConfigError",
    "ControllerError",
    "IdiorustError",
    "InternalError",
    "MazeError",
    "SimulationError",
    "StoreError",
]
