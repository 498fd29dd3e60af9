"""Reports: the reproduction report with the paper's findings tested one by one
(:mod:`.reproduction`) and the sweep report (:mod:`.sweep`).
"""

from __future__ import annotations

from idiorust.report.reproduction import (
    FINDINGS,
    MIN_RUNS,
    MU_TOLERANCE,
    PAPER_MAZES,
    POWER_EFFECTS,
    ROBUSTNESS_REQUIRED,
    Analysis,
    Finding,
    FindingResult,
    LoggedRun,
    Outputs,
    Verdict,
    classify_findings,
    plot_requests,
    read_robustness,
    render_report,
    write_outputs,
)
from idiorust.report.sweep import (
    SweepResult,
    add_sweep_fitness,
    cell_table,
    region_findings,
    render_sweep_report,
    summary_lines,
    write_sweep_outputs,
)

__all__ = [
    "FINDINGS",
    "MIN_RUNS",
    "MU_TOLERANCE",
    "PAPER_MAZES",
    "POWER_EFFECTS",
    "ROBUSTNESS_REQUIRED",
    "Analysis",
    "Finding",
    "FindingResult",
    "LoggedRun",
    "Outputs",
    "SweepResult",
    "Verdict",
    "add_sweep_fitness",
    "cell_table",
    "classify_findings",
    "plot_requests",
    "read_robustness",
    "region_findings",
    "render_report",
    "render_sweep_report",
    "summary_lines",
    "write_outputs",
    "write_sweep_outputs",
]
