"""Findings classification on synthetic data, and the report."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from fakes import FakeBackend
from idiorust import paper
from idiorust.build import build_line
from idiorust.experiments import PlanResult, paper_protocol, plan_from_dict, run_plan
from idiorust.report.reproduction import (
    FINDINGS,
    Analysis,
    FindingResult,
    LoggedRun,
    Verdict,
    classify_findings,
    plot_requests,
    render_report,
    write_outputs,
)
from idiorust.runs.store import ResultStore
from synthetic import paper_like, runs, spread


def verdicts(frame: pd.DataFrame) -> dict[tuple[int, str], Verdict]:
    return {(f.number, f.world): f.verdict for f in classify_findings(frame)}


def test_every_finding_holds_on_paper_like_data() -> None:
    v = verdicts(paper_like())
    expected_worlds = {1: {"M1"}, 2: {"M1"}, 3: {"M1"}, 4: {"M1"}, 5: {"M2"},
                       6: {"M1", "M2"}, 7: {"M1", "M2"}, 8: {"M1"}}  # fmt: skip
    for number, worlds in expected_worlds.items():
        assert {w for n, w in v if n == number} == worlds
    assert set(v.values()) == {Verdict.HOLDS}, v
    assert len(FINDINGS) == 8


def test_findings_that_do_not_hold() -> None:
    frame = paper_like(
        {
            ("M1", "R5"): (190.0, 19.0),  # beats I_D: 1, 2, 4 (best R) fail; 3 see below
            ("M1", "R9"): (270.0, 30.0),  # F order R8 < R7 < R9 broken
            ("M2", "R8"): (290.0, 17.0),  # M2: I_D no longer beats R8
        },
        mu={"R2": 0.4, "ID": 0.1},
        mu_stall={"ID": 0.6},
    )
    v = verdicts(frame)
    for number in (1, 2, 4, 5, 6, 7, 8):
        assert v[(number, "M1" if number != 5 else "M2")] == Verdict.DOES_NOT_HOLD, number
    # R5 and I_D both have every run good (F below the world's mean): a tie, which finding 3
    # allows, and I_D still has no bad run
    assert v[(3, "M1")] == Verdict.HOLDS
    assert v[(6, "M2")] == Verdict.HOLDS
    assert v[(7, "M2")] == Verdict.DOES_NOT_HOLD  # ID's mu 10% everywhere


def test_bad_run_for_id_breaks_finding_3() -> None:
    frame = paper_like()
    worst = (frame["world"] == "M1") & (frame["system"] == "ID")
    frame.loc[worst[worst].index[0], "T"] = 2000.0
    assert verdicts(frame)[(3, "M1")] == Verdict.DOES_NOT_HOLD


def test_inconclusive_without_the_systems_or_runs() -> None:
    frame = paper_like(worlds=("M1",))
    v = verdicts(frame)
    assert not [w for n, w in v if n == 5]  # M2 was not run: finding 5 is not evaluated
    assert "Not evaluated: findings 5 (about the paper's world M2, maze m2" in render_report(frame)
    no_r5 = frame[frame["system"] != "R5"]
    v = verdicts(no_r5)
    for number in (1, 2, 3, 4):
        assert v[(number, "M1")] == Verdict.INCONCLUSIVE
    assert v[(8, "M1")] == Verdict.HOLDS
    one_run = paper_like(n=1)
    assert set(verdicts(one_run).values()) == {Verdict.INCONCLUSIVE}


def test_zero_variance_makes_significance_inconclusive() -> None:
    frames = [runs("M1", "ID", [200.0] * 4, [20.0] * 4)]
    for i, s in enumerate(("R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8", "R9")):
        frames.append(runs("M1", s, [300.0 + i] * 4, [40.0] * 4))
    v = verdicts(pd.concat(frames, ignore_index=True))
    assert v[(2, "M1")] == Verdict.INCONCLUSIVE
    assert v[(1, "M1")] == Verdict.HOLDS


def test_id_without_stall_iterations_is_inconclusive_for_finding_7() -> None:
    frame = runs("M1", "ID", spread(200, 4), spread(20, 4), mu_stall=float("nan"))
    assert verdicts(frame)[(7, "M1")] == Verdict.INCONCLUSIVE


def test_findings_figures_quote_ours_and_the_paper() -> None:
    results = {(f.number, f.world): f for f in classify_findings(paper_like())}
    f3: FindingResult = results[(3, "M1")]
    assert f"I_D good {paper.TABLE5[('M1', 'ID')].good:g}%" in f3.paper
    assert "I_D good 100%" in f3.ours
    f5 = results[(5, "M2")]
    assert f"T {paper.TABLE6[('M2', 'R8')].T:.1f}" in f5.paper
    assert "22 of the 22 pairs" in results[(2, "M1")].ours


def test_render_report_sections() -> None:
    frame = paper_like(
        {("M1", "R5"): (190.0, 19.0)},
    )
    text = render_report(frame, meta={"Backend": "synthetic"})
    for heading in (
        "## Table 5",
        "## Table 6",
        "## The paper's findings",
        "## Where our results differ from the paper's",
        "**Backend**: synthetic",
    ):
        assert heading in text
    for finding in FINDINGS:
        assert finding.claim in text and finding.criterion in text
    assert "**M1: does not hold**" in text and "**M1: holds**" in text
    assert "Finding 1 does not hold on M1" in text
    assert "ranking by mean F" in text
    # our F next to the paper's recomputed F
    analysis = Analysis(frame)
    recomputed = f"{paper.paper_recomputed_f('M1', 'ID'):.1f}"
    assert recomputed in text and len(analysis.t5) == 13


def plot_inputs(
    result: PlanResult, backend: FakeBackend
) -> tuple[list[LoggedRun], dict[str, dict[str, Any]]]:
    """What the command line runs for the report's plots."""
    requests = plot_requests(result)
    runs = backend.run_logged_many(requests)
    logged = [LoggedRun(r, s, log) for r, (s, log) in zip(requests, runs, strict=True)]
    return logged, {w.maze: backend.load_maze(w.maze).geometry for w in result.plan.worlds}


def test_write_outputs_with_the_fake_backend(tmp_path: Path) -> None:
    backend = FakeBackend()
    with ResultStore(tmp_path / "s.sqlite") as store:
        result = run_plan(paper_protocol(runs=2), backend, store, progress=False)
    logged, geometries = plot_inputs(result, backend)
    # I_D and the best R system of each world, replicate 0 of the first paratope
    assert {(r.request.world, r.request.replicate, r.request.paratope) for r in logged} == {
        ("M1", 0, "D1"),
        ("M2", 0, "D1"),
    }
    assert {r.request.system for r in logged} >= {"ID"} and len(logged) in (3, 4)
    outputs = write_outputs(result, tmp_path / "out", logged=logged, geometries=geometries)
    report = (tmp_path / "out" / "report.md").read_text()
    assert f"- **Build**: {build_line()}" in report
    for name in ("runs.csv", "runs.parquet", "table5.csv", "table6.csv", "mechanism.csv",
                 "worlds.csv", "tests.csv", "findings.csv", "report.md"):  # fmt: skip
        assert (tmp_path / "out" / name).stat().st_size > 0, name
    for files in outputs.plots.values():
        for f in files:
            assert f.stat().st_size > 0
            assert f"]({f.relative_to(tmp_path / 'out').as_posix()})" in report
    assert any("maze" in caption for caption in outputs.plots)
    assert any("concentrations" in caption for caption in outputs.plots)
    assert "not reproducible" not in report
    t5 = pd.read_csv(tmp_path / "out" / "table5.csv")
    assert {"T", "T_paper", "F_paper_recomputed", "completed_pct"} <= set(t5.columns)
    # a logged run that disagrees with the stored one is reported, not hidden
    first = logged[0]
    changed = LoggedRun(first.request, {**first.summary, "T": -1.0}, first.log)
    write_outputs(result, tmp_path / "again", logged=[changed, *logged[1:]], make_plots=True)
    report = (tmp_path / "again" / "report.md").read_text()
    assert f"{first.request.system} seed {first.request.seed} gave T = -1.0" in report
    assert "runs are not reproducible" in report


def test_write_outputs_without_plots(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "s.sqlite") as store:
        result = run_plan(paper_protocol(runs=2), FakeBackend(), store, progress=False)
    outputs = write_outputs(result, tmp_path, make_plots=False)
    assert outputs.plots == {} and "## Plots" not in outputs.files["report.md"].read_text()


def renamed(frame: pd.DataFrame, names: dict[str, str]) -> pd.DataFrame:
    out = frame.copy()
    out["world"] = out["world"].map(lambda w: names.get(w, w))
    return out


def test_finding_5_on_m2_running_all_ten_systems() -> None:
    # M2 runs all ten systems as M1 does: finding 5 is decided there, on I_D and R8 (the
    # worst of the ten in this M2), and findings 1-4 stay with M1
    others = ("R1", "R2", "R3", "R4", "R5", "R6", "R7", "R9")
    frame = paper_like({("M2", s): (330.0 + 5 * i, 30.0 + i) for i, s in enumerate(others)})
    assert len(set(frame.loc[frame["world"] == "M2", "system"])) == 10
    v = verdicts(frame)
    assert v[(5, "M2")] == Verdict.HOLDS
    assert {w for n, w in v if n in (1, 2, 3, 4)} == {"M1"}
    assert {w for n, w in v if n == 5} == {"M2"}
    assert {w for n, w in v if n == 8} == {"M1", "M2"}
    result = next(f for f in classify_findings(frame) if f.number == 5)
    assert "levels T" in result.ours and "missing" not in result.ours


def test_a_user_plan_gets_a_report_about_its_own_worlds() -> None:
    frame = renamed(paper_like(), {"M1": "big", "M2": "small"})
    results = classify_findings(frame)
    assert {f.number for f in results} == {6, 7, 8}  # the claims about systems only
    assert {f.world for f in results} == {"big", "small"}
    # no world of the paper here: no Table 5 figures quoted beside ours
    assert [f.paper for f in results if f.number in (6, 8)] == ["", "", ""]
    text = render_report(frame)
    assert text.startswith("# Experiment report")
    assert "was not run" not in text and "**M1" not in text and "**M2" not in text
    assert (
        "Not evaluated: findings 1, 2, 3, 4 (about the paper's world M1, maze m1, which these "
        "runs do not include); 5 (about the paper's world M2, maze m2, which these runs do not "
        "include)."
    ) in text
    for finding in FINDINGS:
        assert (finding.claim in text) == (finding.number in (6, 7, 8)), finding.number


def test_a_world_named_m1_in_another_maze_is_not_the_papers() -> None:
    frame = paper_like()
    frame["maze"] = frame["world"].map({"M1": "m9", "M2": "m2"})
    v = verdicts(frame)
    assert not [w for n, w in v if n in (1, 2, 3, 4)]  # M1 here is not the paper's M1
    assert v[(5, "M2")] == Verdict.HOLDS
    frame["maze"] = frame["world"].map({"M1": "m1", "M2": "m2"})
    assert {w for n, w in verdicts(frame) if n == 1} == {"M1"}


def test_world_names_stay_under_the_output_directory(tmp_path: Path) -> None:
    plan = plan_from_dict(
        {
            "name": "escape",
            "worlds": [
                {
                    "name": "../../outside",
                    "maze": "m1",
                    "systems": ["ID", "R8"],
                    "paratopes": ["D1"],
                    "runs": 2,
                },
                {
                    "name": "/tmp/absolute",
                    "maze": "m2",
                    "systems": ["ID"],
                    "paratopes": ["D1"],
                    "runs": 2,
                },
            ],
        }
    )
    backend = FakeBackend()
    out = tmp_path / "a" / "b" / "out"
    with ResultStore(tmp_path / "s.sqlite") as store:
        result = run_plan(plan, backend, store, progress=False)
    logged, geometries = plot_inputs(result, backend)
    outputs = write_outputs(result, out, logged=logged, geometries=geometries)
    files = [f for group in outputs.plots.values() for f in group]
    assert len(files) == 2 * 4 * 2  # worlds x (boxplots, mu rates, maze, I_D) x (PNG, SVG)
    for f in files:
        assert f.resolve().parent == (out / "plots").resolve(), f
        assert f.stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "s.sqlite", "s.sqlite.lock"]
    assert not Path("/tmp/absolute-maze.png").exists()
