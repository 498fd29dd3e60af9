"""Running plans and keeping their results: the SQLite results store (:mod:`.store`), the
Parquet log datasets (:mod:`.logstore`) and the runners of plans and sweeps
(:mod:`.runner`, :mod:`.sweep_runner`).
"""

from __future__ import annotations

from idiorust.runs.logstore import (
    FORMAT_VERSION,
    LOG_IDENTITY,
    LogDataset,
    LoggingBackend,
    stream_logged_runs,
)
from idiorust.runs.runner import (
    PlanResult,
    execute_requests,
    run_plan,
)
from idiorust.runs.store import (
    SCHEMA_VERSION,
    ResultStore,
    StoreError,
)
from idiorust.runs.sweep_runner import (
    run_sweep,
)

__all__ = [
    "FORMAT_VERSION",
    "LOG_IDENTITY",
    "SCHEMA_VERSION",
    "LogDataset",
    "LoggingBackend",
    "PlanResult",
    "ResultStore",
    "StoreError",
    "execute_requests",
    "run_plan",
    "run_sweep",
    "stream_logged_runs",
]
