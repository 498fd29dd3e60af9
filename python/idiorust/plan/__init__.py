"""Experiments as data: parameters, run requests, worlds, plans, seeds and loaders
(:mod:`.plans`), and the sweep specification (:mod:`.sweep`).
"""

from __future__ import annotations

from idiorust.plan.plans import (
    MAX_REPLICATES,
    PAPER_RUNS,
    RUN_PARAMETERS,
    VARIANT_CHOICES,
    Params,
    Plan,
    PlanError,
    RunRequest,
    World,
    crn_seed,
    load_plan,
    paper_protocol,
    parameter_help,
    plan_from_dict,
    split_runs,
)
from idiorust.plan.sweep import (
    CLI_AXES,
    MAX_CELLS,
    MAX_VALUES,
    NETWORK_PARAMS,
    AxisValue,
    SweepError,
    SweepSpec,
    axis_value,
    cell_label,
    parse_param,
    parse_paratopes,
    parse_values,
    spec_from_options,
)

__all__ = [
    "CLI_AXES",
    "MAX_CELLS",
    "MAX_REPLICATES",
    "MAX_VALUES",
    "NETWORK_PARAMS",
    "PAPER_RUNS",
    "RUN_PARAMETERS",
    "VARIANT_CHOICES",
    "AxisValue",
    "Params",
    "Plan",
    "PlanError",
    "RunRequest",
    "SweepError",
    "SweepSpec",
    "World",
    "axis_value",
    "cell_label",
    "crn_seed",
    "load_plan",
    "paper_protocol",
    "parameter_help",
    "parse_param",
    "parse_paratopes",
    "parse_values",
    "plan_from_dict",
    "spec_from_options",
    "split_runs",
]
