"""Execution engines: where the runs of a plan or a sweep are carried out.

The runner (:func:`idiorust.runs.runner.execute_requests`, used by ``run_plan`` and the sweeps)
hands an :class:`Engine` the requests that are not yet in the results store and commits each
``(request, summary)`` the engine yields, as soon as it is yielded. This module holds the
protocol and :class:`LocalEngine`, the backend's own batch path on this machine's cores; the
Dask engine is :mod:`idiorust.engines.dask_client` (client side) and
:mod:`idiorust.engines.dask_worker` (what its workers run); :func:`idiorust.engines.get_engine`
picks one by name.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any, Final, Protocol

from idiorust._utils.closing import Closing
from idiorust.errors import ConfigError

if TYPE_CHECKING:
    from idiorust.engines.backend import Backend, RunLog
    from idiorust.plan.plans import RunRequest
    from idiorust.summary import Summary

__all__ = ["DASK_MISSING", "ENGINES", "Engine", "LocalEngine", "dask_available", "distributed"]

#: The engine names the command line accepts.
ENGINES: Final = ("local", "dask")
#: The message of the error raised when the dask engine is asked for without dask.
DASK_MISSING: Final = (
    "the dask engine needs Dask distributed: install idiorust[dask] (pip install 'idiorust[dask]')"
)


class Engine(Protocol):
    """Runs requests through a backend and yields each ``(request, summary)`` as it
    finishes, in any order. ``close`` releases whatever the engine started."""

    name: str

    def run(
        self, backend: Backend, requests: Sequence[RunRequest], threads: int | None = None
    ) -> Iterator[tuple[RunRequest, Summary]]: ...

    def run_logged(
        self,
        backend: Backend,
        requests: Sequence[RunRequest],
        threads: int | None = None,
        full: bool = False,
    ) -> list[tuple[Summary, RunLog]]:
        """Every request run with its per-iteration log (``full``: every column), in the
        order given (a chunk of logged runs: logs are large, callers pass a few at a time)."""
        ...

    def describe(self) -> str:
        """One line for reports and logs."""
        ...

    def close(self) -> None: ...


class LocalEngine(Closing):
    """This machine's cores: the backend's own ``run_batch`` (``threads`` workers)."""

    name = "local"

    def run(
        self, backend: Backend, requests: Sequence[RunRequest], threads: int | None = None
    ) -> Iterator[tuple[RunRequest, Summary]]:
        return backend.run_batch(requests, threads=threads)

    def run_logged(
        self,
        backend: Backend,
        requests: Sequence[RunRequest],
        threads: int | None = None,
        full: bool = False,
    ) -> list[tuple[Summary, RunLog]]:
        return backend.run_logged_many(requests, threads=threads, full=full)

    def describe(self) -> str:
        return "local"

    def close(self) -> None:
        pass


def dask_available() -> bool:
    """Whether ``distributed`` can be imported."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


def distributed() -> Any:
    """The ``distributed`` module (untyped, hence ``Any``)."""
    try:
        return importlib.import_module("distributed")
    except ImportError as exc:
        raise ConfigError(DASK_MISSING) from exc
