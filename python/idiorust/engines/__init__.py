"""The execution engines by name: :func:`get_engine` (``"local"`` or ``"dask"``), and the
engine classes and constants re-exported from :mod:`idiorust.engines.local`,
:mod:`idiorust.engines.dask_client` and :mod:`idiorust.engines.dask_worker`."""

from __future__ import annotations

from typing import Any

from idiorust.engines.dask_client import (
    GUIDED_SHARE,
    LOCAL_CLUSTER_CONFIG,
    POLL_SECONDS,
    DaskEngine,
)
from idiorust.engines.dask_worker import STREAM_SECONDS, BatchOutcome, run_batch_task
from idiorust.engines.local import DASK_MISSING, ENGINES, Engine, LocalEngine, dask_available
from idiorust.errors import ConfigError

__all__ = [
    "DASK_MISSING",
    "ENGINES",
    "GUIDED_SHARE",
    "LOCAL_CLUSTER_CONFIG",
    "POLL_SECONDS",
    "STREAM_SECONDS",
    "BatchOutcome",
    "DaskEngine",
    "Engine",
    "LocalEngine",
    "dask_available",
    "get_engine",
    "run_batch_task",
]


def get_engine(name: str = "local", scheduler: str | None = None, **options: Any) -> Engine:
    """``"local"`` or ``"dask"`` (``scheduler``: a Dask scheduler address; none: a
    LocalCluster). Raises :class:`ConfigError` for unknown names and for dask without
    dask installed."""
    if name == "local":
        if scheduler is not None:
            raise ConfigError("--scheduler applies to the dask engine only (use --engine dask)")
        return LocalEngine()
    if name == "dask":
        return DaskEngine(scheduler, **options)
    raise ConfigError(f"unknown engine {name!r} (known: {', '.join(ENGINES)})")
