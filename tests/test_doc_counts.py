"""The counts the docs state (systems per study, runs per section) are the code's: each is
computed here from the plans the studies run, and the docs must say that number."""

from __future__ import annotations

from pathlib import Path

import pytest

from idiorust.plan.plans import PAPER_RUNS
from idiorust.study.robustness import DEFAULT_BLOCKS, block_plans
from idiorust.study.sections import DEFAULT_FAMILY, MECHANISM_RUNS
from idiorust.study.sensitivity import default_settings, sensitivity_plan

ROOT = Path(__file__).resolve().parents[1]


def text(name: str) -> str:
    return (ROOT / name).read_text(encoding="utf-8")


def robustness_counts() -> tuple[int, int]:
    """(systems, runs) of the default robustness study (every system in both worlds)."""
    plans = block_plans(DEFAULT_BLOCKS, PAPER_RUNS, systems="all")
    requests = [r for plan in plans for world in plan.worlds for r in plan.requests(world)]
    return len({r.system for r in requests}), len(requests)


def test_the_robustness_study_counts() -> None:
    systems, runs = robustness_counts()
    blocks, size = DEFAULT_BLOCKS, PAPER_RUNS
    assert f"{blocks} seed blocks x {size} runs, {systems} systems, M1 and M2" in text("README.md")
    study = f"{systems} systems x 2 worlds x B x n runs, {runs:,} at {blocks} x {size}"
    assert study in " ".join(text("docs/study.md").split())
    sim = f"{blocks} blocks x {size} runs x {systems} systems, M1 and M2: {runs:,} runs"
    assert sim in " ".join(text("docs/sim.md").split())


def test_the_sensitivity_table_counts() -> None:
    settings = default_settings()
    mazes = [
        (f"family-{k}", "m1") for k in range(DEFAULT_FAMILY.count * len(DEFAULT_FAMILY.layouts))
    ]
    plan = sensitivity_plan(settings[0], mazes)
    requests = [r for world in plan.worlds for r in plan.requests(world)]
    systems = len({r.system for r in requests})
    per_system = len(requests) // systems
    total = len(settings) * len(requests)
    stated = f"{len(settings)} settings x {systems} systems x {per_system} runs = {total:,} runs"
    assert stated in " ".join(text("docs/study.md").split())
    assert f"the sensitivity table is {total:,} runs" in " ".join(text("README.md").split())


@pytest.mark.parametrize(
    "phrase",
    [
        f"# {MECHANISM_RUNS} full logs per system on M1",
        f"# {DEFAULT_FAMILY.count * len(DEFAULT_FAMILY.layouts)} generated mazes",
    ],
)
def test_the_readme_states_the_sections_sizes(phrase: str) -> None:
    assert phrase in text("README.md")
