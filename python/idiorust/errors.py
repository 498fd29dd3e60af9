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
    """A maze file that is malformed or invalid; the message names the file, line and field."""


class SimulationError(IdiorustError):
    """A simulation that could not be carried out (for example a pose inside a wall)."""


class InternalError(IdiorustError):
    """A bug in idiorust itself (a Rust panic caught at the boundary). Please report it."""


__all__ = ["ConfigError", "IdiorustError", "InternalError", "MazeError", "SimulationError"]
