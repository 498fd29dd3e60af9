"""Experiments in one import: the plan data (:mod:`idiorust.plan.plans`), the runner
(:mod:`idiorust.runs.runner`), the progress bar and the system names, re-exported for users.

The paper's protocol (Section 4) is :func:`paper_protocol`; any other experiment is a
:class:`Plan` built the same way (by hand, or with :func:`plan_from_dict` from a TOML / JSON
document). :func:`run_plan` executes a plan into a :class:`~idiorust.runs.store.ResultStore`.
Nothing inside the package imports this module: it sits above everything it re-exports.
"""

from __future__ import annotations

from idiorust._utils.progress import Progress
from idiorust.plan.plans import (
    MAX_REPLICATES,
    PAPER_RUNS,
    Params,
    Plan,
    PlanError,
    RunRequest,
    World,
    crn_seed,
    load_plan,
    paper_protocol,
    plan_from_dict,
    split_runs,
)
from idiorust.runs.runner import PlanResult, execute_requests, run_plan
from idiorust.systems import (
    BASELINE_SYSTEMS,
    EXTENSION_SYSTEMS,
    PARATOPES,
    PROBABILISTIC_SYSTEMS,
    SYSTEMS,
)

__all__ = [
    "BASELINE_SYSTEMS",
    "EXTENSION_SYSTEMS",
    "MAX_REPLICATES",
    "PAPER_RUNS",
    "PARATOPES",
    "PROBABILISTIC_SYSTEMS",
    "SYSTEMS",
    "Params",
    "Plan",
    "PlanError",
    "PlanResult",
    "Progress",
    "RunRequest",
    "World",
    "crn_seed",
    "execute_requests",
    "load_plan",
    "paper_protocol",
    "plan_from_dict",
    "run_plan",
    "split_runs",
]
