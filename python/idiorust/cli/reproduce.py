"""``idiorust reproduce``: the paper's protocol, its report citing the robustness
study's labels when they speak for these runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import IO, Any

from idiorust.cli.experiment import experiment_options, run_experiment
from idiorust.engines.backend import Backend
from idiorust.plan.plans import Plan, paper_protocol
from idiorust.report.reproduction import read_robustness
from idiorust.study import sections as study

__all__ = ["add_parser", "command"]


def add_parser(sub: Any) -> None:
    """``idiorust reproduce``."""
    p = sub.add_parser(
        "reproduce",
        help="run the paper's protocol and write Tables 5 and 6 and the report",
        description="Run the paper's protocol (M1: I_D, R1-R9 and the RL baseline; M2: I_D, "
        "R8 and M1's best probabilistic system), storing every finished run, then write "
        "DIR/report.md, the CSVs, the plots and DIR/results.sqlite. Rerunning resumes.",
    )
    experiment_options(p, "out")
    p.add_argument(
        "--robustness",
        type=Path,
        default=None,
        metavar="FILE",
        help="a robustness table (robustness.csv of `idiorust study robustness`) whose label "
        "the report cites beside each finding (default: DIR/study/robustness/robustness.csv "
        "when it exists and was made with the same parameters and model)",
    )


def _robustness_table(
    args: argparse.Namespace, plan: Plan, out: Path, err: IO[str]
) -> tuple[Any, str | None]:
    """The robustness table the reproduce report cites, and its source: ``--robustness``, or
    the study's table in ``out`` when its ``meta.json`` says it was made with this plan's
    parameters and the current model (a table of another model or parameters is no evidence
    about these runs)."""
    explicit: Path | None = args.robustness
    path = explicit or study.section_path(out, "robustness") / "robustness.csv"
    if explicit is None and not path.is_file():
        return None, None
    meta_path = path.parent / "meta.json"
    problem = study.robustness_mismatch(meta_path, plan.params)
    if problem is not None:
        if explicit is None:
            err.write(f"note: not citing {path}: {problem}\n")
            return None, None
        err.write(f"warning: {path}: {problem}\n")
    return read_robustness(path), str(path)


def command(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    def cited(plan: Plan, out: Path) -> tuple[Any, str | None]:
        return _robustness_table(args, plan, out, err)

    return run_experiment(args, paper_protocol(), backend, err, robustness=cited)
