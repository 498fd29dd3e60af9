"""The studies: the claims on crafted runs, and each section end to end on small real runs."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from idiorust import _core
from idiorust.engines.backend import NativeBackend
from idiorust.errors import ConfigError
from idiorust.plan.plans import Params
from idiorust.stats.common import ALPHA
from idiorust.study import sections as study
from idiorust.study.options import StudyOptions

#: Short runs: the sections' plumbing, not their findings, is under test.
SHORT = Params(t_max=40.0)


def crafted(
    units: int, f: dict[str, float], n: int = 8, spread: float = 5.0, unit: str = "unit"
) -> pd.DataFrame:
    """``n`` runs per system and unit with F = f[system] + an even spread (no ties)."""
    rows = []
    for u in range(units):
        for system, centre in f.items():
            for k in range(n):
                value = centre + spread * (k - n / 2) / n + 0.01 * u
                rows.append({"world": "W", unit: u, "system": system, "F": value})
    return pd.DataFrame(rows)


def test_a_claim_holds_its_opposite_holds_or_neither() -> None:
    runs = crafted(1, {"ID": 100.0, "R8": 200.0, "R7": 100.0, "R9": 0.0})
    got = study.claim_effects(runs, unit="unit", n_resamples=200).set_index("claim")
    assert got.loc["id_vs_r8", "verdict"] == "holds"
    assert got.loc["id_vs_r8", "a12"] == 0.0  # every I_D run beats every R8 run
    assert got.loc["id_vs_r8", "p_claim"] < ALPHA < got.loc["id_vs_r8", "p_opposite"]
    assert got.loc["r8_vs_r7", "verdict"] == "opposite"
    assert got.loc["r7_vs_r9", "verdict"] == "opposite"
    # the best R here is R9 (lowest mean F): I_D loses to it every time
    assert got.loc["id_vs_best", "other"] == "R9"
    assert got.loc["id_vs_best", "verdict"] == "opposite"
    # R8's best other probabilistic system is R9 too, not R8 itself
    assert got.loc["r8_vs_best", "other"] == "R9"


def test_identical_samples_are_neither() -> None:
    runs = crafted(1, {"ID": 100.0, "R8": 100.0})
    got = study.claim_effects(runs, unit="unit", n_resamples=200)
    row = got[got["claim"] == "id_vs_r8"].iloc[0]
    assert row["verdict"] == "neither" and row["a12"] == 0.5


def test_claims_skip_missing_systems_and_mark_small_samples() -> None:
    runs = crafted(1, {"ID": 1.0, "R8": 2.0}, n=1)
    got = study.claim_effects(runs, unit="unit", n_resamples=200)
    # R7 and R9 are missing; R8 has no other probabilistic system to be compared with
    assert set(got["claim"]) == {"id_vs_r8", "id_vs_best"}
    assert (got["verdict"] == "n/a").all()
    with pytest.raises(ConfigError, match="'block'"):
        study.claim_effects(runs, unit="block")


def test_labels_over_units() -> None:
    good = crafted(3, {"ID": 100.0, "R8": 200.0})
    per_unit = study.claim_effects(good, unit="unit", n_resamples=200)
    pooled = study.claim_effects(good.assign(unit="pooled"), unit="unit", n_resamples=200)
    labels = study.claim_labels(per_unit, pooled).set_index("claim")
    assert labels.loc["id_vs_r8", "holds_units"] == 3
    assert labels.loc["id_vs_r8", "label"] == "robust"
    bad = crafted(3, {"ID": 200.0, "R8": 100.0})
    labels = study.claim_labels(
        study.claim_effects(bad, unit="unit", n_resamples=200),
        study.claim_effects(bad.assign(unit="pooled"), unit="unit", n_resamples=200),
    ).set_index("claim")
    assert labels.loc["id_vs_r8", "label"] == "refuted"
    assert labels.loc["id_vs_r8", "opposite_units"] == 3


def test_fragile_when_it_holds_in_one_unit_only() -> None:
    one = crafted(1, {"ID": 100.0, "R8": 200.0})
    rest = crafted(3, {"ID": 100.0, "R8": 100.0}).assign(unit=lambda f: f["unit"] + 1)
    runs = pd.concat([one, rest], ignore_index=True)
    labels = study.claim_labels(
        study.claim_effects(runs, unit="unit", n_resamples=200),
        study.claim_effects(runs.assign(unit="pooled"), unit="unit", n_resamples=200),
    ).set_index("claim")
    assert labels.loc["id_vs_r8", "holds_units"] == 1
    assert labels.loc["id_vs_r8", "pooled_verdict"] == "neither"
    assert labels.loc["id_vs_r8", "label"] == "fragile"


def _labelled(verdicts: list[str], pooled: str) -> str:
    """The label of one claim with these per-unit verdicts and this pooled verdict."""
    per_unit = pd.DataFrame(
        {
            "claim": "id_vs_r8",
            "world": "W",
            "system": "ID",
            "other": "R8",
            "unit": range(len(verdicts)),
            "verdict": verdicts,
        }
    )
    pooled_row = pd.DataFrame(
        [{"claim": "id_vs_r8", "world": "W", "verdict": pooled, "a12": 0.4}]
    ).assign(a12_low=0.3, a12_high=0.5)
    return str(study.claim_labels(per_unit, pooled_row)["label"].iloc[0])


@pytest.mark.parametrize(
    ("verdicts", "pooled", "expected"),
    [
        # the disputed case: holds pooled, in at most half the units (the robustness rule)
        (["holds", "holds", "neither", "neither"], "holds", "inconclusive"),
        (["holds", "neither", "neither", "neither"], "holds", "inconclusive"),
        (["holds", "holds", "holds", "neither"], "holds", "robust"),
        (["holds", "neither", "neither", "neither"], "neither", "fragile"),
        (["holds", "holds", "holds", "holds"], "opposite", "refuted"),
        (["neither", "opposite", "neither", "neither"], "neither", "inconclusive"),
    ],
)
def test_units_are_labelled_by_the_one_rule(
    verdicts: list[str], pooled: str, expected: str
) -> None:
    assert _labelled(verdicts, pooled) == expected


def test_section_dir_refuses_unknown_sections(tmp_path: Path) -> None:
    assert study.section_dir(tmp_path, "mazes") == tmp_path / "study" / "mazes"
    with pytest.raises(ConfigError, match="no section 'luck'"):
        study.section_dir(tmp_path, "luck")


def test_robustness_study_end_to_end_and_resumes(tmp_path: Path) -> None:
    backend = NativeBackend()
    options = StudyOptions(params=SHORT, threads=2, n_resamples=100)
    result = study.robustness_study(backend, tmp_path, blocks=2, size=2, options=options)
    # blocks x worlds x (ID, R1-R9, RL, RM) x runs
    assert result.executed == 2 * 2 * 12 * 2
    for name in ("robustness.csv", "blocks.csv", "effects.csv", "claims.csv", "runs.csv"):
        assert (result.directory / name).is_file(), name
    assert (result.directory / "forest-M1.png").stat().st_size > 0
    report = (result.directory / "report.md").read_text()
    assert "2 disjoint seed blocks of 2 runs" in report
    assert "forest-M2.png" in report
    blocks = result.tables["blocks"]
    assert set(blocks["block"]) == {0, 1}
    effects = result.tables["effects"]
    assert set(effects["unit"]) == {"0", "1", "pooled"}
    # the pooled comparison has every block's runs
    pooled = effects[(effects["unit"] == "pooled") & (effects["claim"] == "id_vs_r8")]
    assert (pooled["n"] == 4).all()
    # RM runs beside the tables in both worlds and enters its claims, never the protocol's
    rm = effects[(effects["unit"] == "pooled") & (effects["claim"] == "rm_vs_r8")]
    assert set(rm["world"]) == {"M1", "M2"} and (rm["n"] == 4).all()
    assert "RM" not in set(result.tables["robustness"]["comparison"].str.cat(sep=" ").split())
    meta = json.loads((result.directory / "meta.json").read_text())
    assert meta["blocks"] == 2 and meta["size"] == 2 and meta["systems"] == "all"
    again = study.robustness_study(
        backend, tmp_path, blocks=2, size=2, options=replace(options, make_plots=False)
    )
    assert again.executed == 0 and again.reused == result.executed
    pd.testing.assert_frame_equal(again.tables["robustness"], result.tables["robustness"])


def test_mechanisms_study_end_to_end_and_resumes(tmp_path: Path) -> None:
    backend = NativeBackend()
    options = StudyOptions(params=SHORT, threads=2)
    result = study.mechanisms_study(backend, tmp_path, runs=2, options=options)
    runs = result.tables["runs"]
    assert len(runs) == 12 * 2 and result.executed == 24
    # the log's analyses agree with the run summaries and with each other
    assert (runs["sigma"] == runs["summary_sigma"]).all()
    assert (runs["cycle_iterations"] <= runs["iterations"]).all()
    assert (runs["repeated_onsets"] <= runs["sigma"]).all()
    ranks = result.tables["alternative_ranks"]
    assert set(ranks["rank"]) <= set(range(2, 17))
    for system, rows in ranks.groupby("system"):
        stall_or_previous = rows[rows["condition"] == "stall_or_previous"]["count"].sum()
        free = rows[rows["condition"] == "free"]["count"].sum()
        alternatives = runs.loc[runs["system"] == system, "alternatives"].sum()
        assert stall_or_previous + free == alternatives, system
    rooms = result.tables["rooms"]
    assert (rooms["room"] >= 0).all()
    assert set(result.tables["concentration_use"]["antibody"]) == set(range(16))
    pictures = (
        "rank-histograms.png",
        "rank-histograms-all.png",
        "cycle-timelines.png",
        "concentration-use.png",
        "memory-weight.png",
        "rooms.png",
        "paratopes-T.png",
        "paratopes-repeated_onsets.png",
    )
    for name in pictures:
        assert (result.directory / name).is_file(), name
    assert (result.directory / "logs").is_dir()
    again = study.mechanisms_study(
        backend, tmp_path, runs=2, options=replace(options, make_plots=False)
    )
    assert again.executed == 0
    pd.testing.assert_frame_equal(again.tables["runs"], runs)


def test_mazes_study_end_to_end(tmp_path: Path) -> None:
    backend = NativeBackend()
    family = study.MazeFamily(layouts=("chain", "ring"), count=1)
    result = study.mazes_study(
        backend,
        tmp_path,
        family=family,
        mazes=["m1"],
        runs=2,
        options=StudyOptions(params=SHORT, threads=2, n_resamples=100),
    )
    mazes = result.tables["mazes"]
    assert list(mazes["layout"]) == ["chain", "ring", "given"]
    assert (mazes["runs"] == 12 * 2).all()  # ID, R1-R9, RL, RM
    assert (result.directory / "worlds" / "gen-chain-4-s0.toml").is_file()
    effects = result.tables["effects"]
    assert set(effects["unit"]) == {*mazes["maze"], "pooled"}
    claims = result.tables["claims"]
    # every claim is labelled once, over the three mazes, pooled
    assert sorted(claims["claim"]) == sorted(c.name for c in study.CLAIMS)
    assert (claims["units"] == 3).all() and (claims["world"] == "pooled").all()
    assert set(claims["label"]) <= {"robust", "refuted", "fragile", "inconclusive"}
    findings = result.tables["findings"]
    # the findings a maze without the protocol's M2 can decide (6, 7, 8), in each maze
    assert sorted(findings["finding"]) == [6, 6, 6, 7, 7, 7, 8, 8, 8]
    assert set(findings["maze"]) == set(mazes["maze"])
    assert "3 mazes" in (result.directory / "report.md").read_text()
    with pytest.raises(ConfigError, match="no maze"):
        study.mazes_study(backend, tmp_path, family=None)


def test_family_is_deterministic_and_validated(tmp_path: Path) -> None:
    family = study.MazeFamily(layouts=("grid",), count=2, seed=5)
    first = [p.read_bytes() for p in family.generate(tmp_path / "a")]
    second = [p.read_bytes() for p in family.generate(tmp_path / "b")]
    assert first == second and len(first) == 2 and first[0] != first[1]
    with pytest.raises(ConfigError, match="layout 'maze'"):
        study.MazeFamily(layouts=("maze",)).generate(tmp_path / "c")
    with pytest.raises(ConfigError, match="count"):
        study.MazeFamily(count=0).generate(tmp_path / "d")
    for path in family.generate(tmp_path / "e"):  # each a maze that loads and can be completed
        maze = _core.Maze.load(path)
        course = maze.check_course()
        assert maze.doors > 0 and course["doors"] == maze.doors and not course["open_world"]
    other = [
        p.read_bytes()
        for p in study.MazeFamily(layouts=("grid",), count=2, seed=6).generate(tmp_path / "f")
    ]
    assert other[0] == first[1]  # the seed is the first maze's: seed 6 is seed 5's second


def test_a_section_refuses_the_options_it_does_not_read(tmp_path: Path) -> None:
    backend = NativeBackend()
    with pytest.raises(ConfigError, match=r"study robustness: option\(s\) paratopes, seed_salt"):
        study.robustness_study(
            backend, tmp_path, options=StudyOptions(paratopes=("D3",), seed_salt=1)
        )
    with pytest.raises(ConfigError, match=r"study mechanisms: option\(s\) n_resamples"):
        study.mechanisms_study(backend, tmp_path, options=StudyOptions(n_resamples=10))
    with pytest.raises(ConfigError, match="options must be a StudyOptions"):
        study.mazes_study(backend, tmp_path, options={"threads": 2})  # type: ignore[arg-type]
    assert not (tmp_path / "results.sqlite").exists()


@pytest.mark.parametrize(
    ("given", "message"),
    [
        ({"paratopes": "D1"}, "paratopes must be a sequence"),
        ({"paratopes": ()}, "paratopes must be non-empty"),
        ({"threads": 0}, "threads must be an int >= 1"),
        ({"n_resamples": 0}, "n_resamples must be an int >= 1"),
        ({"seed": -1}, "seed must be an int >= 0"),
        ({"seed_salt": 1.5}, "seed_salt must be an int"),
        ({"progress": 1}, "progress must be True or False"),
        ({"params": {"t_max": 1}}, "params must be a Params"),
    ],
)
def test_study_options_refuse_bad_values(given: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        StudyOptions(**given)  # type: ignore[arg-type]
