"""The report's robustness column and its section on what one draw can and cannot show."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps  # type: ignore[import-untyped]
from statsmodels.stats.power import TTestIndPower  # type: ignore[import-untyped]

from fakes import FakeBackend
from idiorust import paper
from idiorust.errors import ConfigError
from idiorust.experiments import paper_protocol, run_plan
from idiorust.report.reproduction import (
    ROBUSTNESS_REQUIRED,
    Analysis,
    read_robustness,
    render_report,
    write_outputs,
)
from idiorust.runs.store import ResultStore
from idiorust.stats import inference
from idiorust.stats.labels import LABELS
from idiorust.study.robustness import ROBUSTNESS_COLUMNS
from synthetic import paper_like

ALPHA = 1.0 - paper.SIGNIFICANCE_LEVEL / 100.0


def crafted(rows: list[tuple[int, str, int, str, str]], blocks: int = 20) -> pd.DataFrame:
    """A robustness table with every column of the real one: (finding, world, holds_blocks,
    pooled_verdict, label) per row, the rest filler."""
    records = []
    for finding, world, holds, pooled, label in rows:
        record: dict[str, object] = {c: math.nan for c in ROBUSTNESS_COLUMNS}
        record.update(
            finding=finding,
            world=world,
            blocks=blocks,
            holds_blocks=holds,
            decided_blocks=blocks,
            share=holds / blocks,
            protocol_verdict="holds",
            pooled_verdict=pooled,
            comparison="",
            metric="F",
            n=12 * blocks,
            n_other=12 * blocks,
            opposite=False,
            label=label,
        )
        records.append(record)
    return pd.DataFrame.from_records(records, columns=list(ROBUSTNESS_COLUMNS))


TABLE = crafted(
    [
        (4, "M1", 1, "does not hold", "fragile"),
        (6, "M2", 20, "holds", "robust"),
        (1, "M1", 0, "does not hold", "refuted"),
    ]
)


def finding_row(text: str, number: int, world: str) -> list[str]:
    """The cells of the findings table's row for ``number`` on ``world``."""
    rows = [line for line in text.splitlines() if line.startswith(f"| {number} | {world} |")]
    assert len(rows) == 1, rows
    return [cell.strip() for cell in rows[0].strip("|").split("|")]


def test_the_report_reads_the_robustness_modules_columns() -> None:
    assert set(ROBUSTNESS_REQUIRED) <= set(ROBUSTNESS_COLUMNS)


def test_labels_stand_beside_the_right_finding_and_world() -> None:
    text = render_report(paper_like(), robustness=TABLE, robustness_source="out/rob.csv")
    header = finding_row(text.replace("| Finding | World |", "| 0 | header |"), 0, "header")
    assert header == ["0", "header", "Verdict (one draw)", "Robustness (20 blocks)"]
    assert finding_row(text, 4, "M1") == [
        "4",
        "M1",
        "holds",
        "fragile: holds in 1 of 20 blocks, pooled: does not hold",
    ]
    assert finding_row(text, 6, "M2")[3] == "robust: holds in 20 of 20 blocks, pooled: holds"
    assert finding_row(text, 1, "M1")[3].startswith("refuted: holds in 0 of 20")
    # no row in the table: a dash, on the same world of another row too
    assert finding_row(text, 6, "M1")[3] == "-"
    assert finding_row(text, 8, "M1")[3] == "-"
    note = next(line for line in text.splitlines() if line.startswith("Robustness: from"))
    assert "out/rob.csv" in note and "20 disjoint seed blocks (block 0" in note
    for label, meaning in LABELS.items():
        assert f"*{label}*: {meaning}" in note
    assert "No robustness study is cited" not in text
    assert "the robustness study cited above" in text


def test_the_block_size_is_named_when_the_table_carries_it() -> None:
    table = TABLE.assign(size=12)
    text = render_report(paper_like(), robustness=table, robustness_source="s.csv")
    assert "| Robustness (20 blocks x 12) |" in text
    assert "20 disjoint seed blocks of 12 runs per system" in text


@pytest.mark.parametrize("column", ROBUSTNESS_REQUIRED)
def test_a_missing_column_is_named_with_the_source(column: str) -> None:
    with pytest.raises(ConfigError, match=rf"robustness table rob\.csv: missing .*\b{column}\b"):
        render_report(
            paper_like(), robustness=TABLE.drop(columns=column), robustness_source="rob.csv"
        )


def test_bad_robustness_tables_are_refused(tmp_path: Path) -> None:
    frame = paper_like()
    bad_label = TABLE.assign(label=["fragile", "sturdy", "robust"])
    with pytest.raises(ConfigError, match=r"row 1: label must be one of .*got 'sturdy'"):
        render_report(frame, robustness=bad_label)
    with pytest.raises(ConfigError, match=r"blocks must be one value"):
        render_report(frame, robustness=TABLE.assign(blocks=[20, 20, 10]))
    with pytest.raises(ConfigError, match=r"second row for finding 4 on M1"):
        render_report(frame, robustness=pd.concat([TABLE, TABLE.iloc[:1]]))
    with pytest.raises(ConfigError, match=r"holds_blocks 21 exceeds blocks 20"):
        render_report(frame, robustness=TABLE.assign(holds_blocks=[1, 21, 0]))
    with pytest.raises(ConfigError, match=r"no rows"):
        render_report(frame, robustness=TABLE.iloc[:0])
    missing = tmp_path / "none.csv"
    with pytest.raises(ConfigError, match=rf"robustness table {missing}: cannot be read"):
        read_robustness(missing)


def test_the_csv_read_back_renders_the_same(tmp_path: Path) -> None:
    path = tmp_path / "robustness.csv"
    table = pd.concat([TABLE, crafted([(7, "M1", 0, "", "inconclusive")])], ignore_index=True)
    table.to_csv(path, index=False)
    frame = paper_like()
    direct = render_report(frame, robustness=table, robustness_source=str(path))
    assert render_report(frame, robustness=read_robustness(path), robustness_source=str(path)) == (
        direct
    )
    # an undecided pooled verdict (empty, NaN once read back) is said
    assert (
        finding_row(direct, 7, "M1")[3]
        == "inconclusive: holds in 0 of 20 blocks, pooled: not decided"
    )


def test_write_outputs_cites_the_table_and_leaves_the_csvs_alone(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "s.sqlite") as store:
        result = run_plan(paper_protocol(runs=2), FakeBackend(), store, progress=False)
    meta = {"Generated": "fixed"}
    plain = write_outputs(result, tmp_path / "plain", make_plots=False, meta=meta)
    cited = write_outputs(
        result,
        tmp_path / "cited",
        make_plots=False,
        meta=meta,
        robustness=TABLE,
        robustness_source="rob.csv",
    )
    for name, path in plain.files.items():
        if name not in ("report.md", "runs.parquet"):
            assert path.read_bytes() == cited.files[name].read_bytes(), name
    assert "Robustness: from rob.csv" in cited.files["report.md"].read_text()
    assert "No robustness study is cited" in plain.files["report.md"].read_text()
    # a bad table is refused before anything is written
    with pytest.raises(ConfigError, match=r"rob\.csv: missing column"):
        write_outputs(
            result,
            tmp_path / "never",
            make_plots=False,
            robustness=TABLE.drop(columns="label"),
            robustness_source="rob.csv",
        )
    assert not (tmp_path / "never").exists()


def one_draw_section(text: str) -> str:
    start = text.index("## What one draw of")
    return text[start : text.index("## Where our results differ", start)]


def test_the_power_section_is_computed_from_inference() -> None:
    frame = paper_like()
    text = render_report(frame)
    section = one_draw_section(text)
    assert section.startswith("## What one draw of 12 can and cannot show")
    assert "12 runs per system in M1, M2 (the paper's design)" in section
    for d in (0.5, 0.8, 1.2):
        assert f"d = {d:g} with probability {inference.power(d, 12, alpha=ALPHA):.3f}" in section
    need = inference.n_per_group(0.8, power=0.8, alpha=ALPHA)
    assert f"needs {math.ceil(need)} runs per group ({need:.2f})" in section
    mde = inference.minimum_detectable_effect(12, power=0.8, alpha=ALPHA)
    assert f"80% of the time is {mde:.2f}" in section
    tests = Analysis(frame).tests
    m = int(tests["student_p"].notna().sum())
    assert m == 3 * 11  # R1-R9 and the RL baseline in M1, R8 in M2
    assert f"makes {m} tests at the 1% level: " in section
    assert f"= {1 - (1 - ALPHA) ** m:.2f}, assuming independent tests" in section
    # the section stands without a robustness study, with the line saying how to get one
    assert "No robustness study is cited: `idiorust study robustness --out DIR`" in text
    assert "`idiorust reproduce --robustness FILE`" in text


def test_the_power_figures_by_hand() -> None:
    # the one-tailed two-sample t-test at 1% with 12 per group, effect 0.8: noncentral t
    n, d = 12, 0.8
    df = 2 * n - 2
    critical = sps.t.ppf(1 - 0.01, df)
    by_hand = 1 - sps.nct.cdf(critical, df, d * np.sqrt(n / 2))
    statsmodels = TTestIndPower().power(effect_size=d, nobs1=n, alpha=0.01, alternative="larger")
    assert abs(by_hand - statsmodels) < 1e-9
    assert f"d = 0.8 with probability {by_hand:.3f}" in render_report(paper_like())
    assert f"{by_hand:.3f}" == "0.313"
    # the chance of a false positive among Table 6's 33 tests, by hand
    assert "1 - (1 - 0.01)^33 = 0.28," in render_report(paper_like())


def test_the_section_follows_the_runs_in_the_report() -> None:
    frame = paper_like(n=4)
    section = one_draw_section(render_report(frame))
    assert section.startswith("## What one draw of 4 can and cannot show")
    assert "4 runs per system in M1, M2." in section and "paper's design" not in section
    assert f"probability {inference.power(0.8, 4, alpha=ALPHA):.3f}" in section
    # unequal sizes: each is stated
    mixed = pd.concat([paper_like(worlds=("M1",)), paper_like(n=6, worlds=("M2",))])
    section = one_draw_section(render_report(mixed))
    assert section.startswith("## What one draw of 6-12 can and cannot show")
    assert "6 runs per system in M2; 12 runs per system in M1 (the paper's design)" in section
    assert "With 6 runs per group" in section and "With 12 runs per group" in section


def test_a_user_plan_gets_the_section_but_no_study_line() -> None:
    frame = paper_like()
    frame["world"] = frame["world"].map({"M1": "big", "M2": "small"})
    text = render_report(frame)
    assert "## What one draw of 12 can and cannot show" in text
    assert "No robustness study is cited" not in text
