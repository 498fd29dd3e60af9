"""The studies behind ``idiorust study``: how robust the findings are, what mechanism decides
them, and whether they carry over to other worlds.

Three sections, each a function that runs what it needs into the results store
``OUT/results.sqlite`` (stored runs are reused, so an interrupted study resumes, and the
protocol's runs of ``idiorust reproduce --out OUT`` are block 0 of the robustness study) and
writes its tables (CSV), pictures (PNG) and ``report.md`` into ``OUT/study/<section>/``:

* :func:`robustness_study`: the paper's protocol in disjoint seed blocks
  (:mod:`idiorust.study.robustness`), the findings table with labels, and the claims' effect sizes
  per block and pooled (the forest plots);
* :func:`mechanisms_study`: full logs of every system in one world, streamed to a Parquet log
  dataset (:mod:`idiorust.runs.logstore`), and the mechanism analyses of
  :mod:`idiorust.stats.analysis` per run, per system, per paratope and per room (the paper's
  future-work table of the alternatives' S1 ranks, limit cycles, lock-ins, concentration memory);
* :func:`mazes_study`: a family of generated mazes (and any mazes given), the protocol's M1
  design on each, the claims per maze and pooled over the mazes, findings 6-8 per maze.

The claims (:data:`CLAIMS`) are the pairwise comparisons behind the paper's findings, tested
the same way everywhere (``docs/study.md`` defines them): one-tailed Mann-Whitney at
:data:`~idiorust.stats.common.ALPHA` in each unit (a block, a maze), Vargha-Delaney A12 with a
bootstrap interval, and a label over the units. Nothing here is tuned toward any system or the
paper: the sizes, levels and seeds are the arguments, and the report states them.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

import numpy as np
import pandas as pd
from scipy import stats as sps  # type: ignore[import-untyped]

from idiorust import _core
from idiorust._utils.files import output_dir, output_path, safe_name
from idiorust._utils.markdown import cell, interval, md_table, p_value
from idiorust.build import build_info, build_line
from idiorust.engines.backend import Backend
from idiorust.engines.local import LocalEngine
from idiorust.errors import ConfigError
from idiorust.plan.plans import PAPER_RUNS, Params, Plan, World
from idiorust.report.reproduction import classify_findings
from idiorust.runs.logstore import LogDataset, stream_logged_runs
from idiorust.runs.mcaplog import require_mcap, write_mcap
from idiorust.runs.runner import execute_requests, run_plan
from idiorust.runs.store import ResultStore
from idiorust.stats import analysis, inference
from idiorust.stats import tables as stats
from idiorust.stats.common import ALPHA, check_count
from idiorust.stats.labels import label
from idiorust.study.options import (
    DEFAULT_OPTIONS,
    MAX_MAZES,
    MAX_RUNS,
    STUDY_RESAMPLES,
    StudyOptions,
    study_options,
)
from idiorust.study.robustness import (
    DEFAULT_BLOCKS,
    block_plans,
    block_verdicts,
    protocol_frame,
    robustness,
)
from idiorust.systems import BASELINE_SYSTEMS, EXTENSION_SYSTEMS, PROBABILISTIC_SYSTEMS
from idiorust.viz import plots

__all__ = [
    "BESIDE_SYSTEMS",
    "BEST",
    "CLAIMS",
    "CLAIM_COLUMNS",
    "DEFAULT_FAMILY",
    "MCAP_LOGS",
    "SECTIONS",
    "Claim",
    "MazeFamily",
    "SectionWriter",
    "StudyResult",
    "claim_effects",
    "claim_labels",
    "mazes_study",
    "mcap_name",
    "mechanisms_study",
    "robustness_mismatch",
    "robustness_study",
    "section_dir",
    "section_meta",
    "section_path",
]

SECTIONS: Final = ("robustness", "mechanisms", "mazes", "mu", "rm", "sensitivity", "screen", "fit")
#: The comparator "the best probabilistic system" of a claim (lowest pooled mean F).
BEST: Final = "best R"
#: Every system the studies run by default: the table systems and the baseline.
TABLE_SYSTEMS: Final = ("ID", *PROBABILISTIC_SYSTEMS)
#: The systems every study runs beside the table systems, outside the paper's tables and
#: findings (their F uses the world's phi): the RL-only baseline and the extensions (RM).
BESIDE_SYSTEMS: Final = (*BASELINE_SYSTEMS, *EXTENSION_SYSTEMS)
#: Runs per system of the mechanism study (the issue's design: 48 logged runs per system).
MECHANISM_RUNS: Final = 48
#: Runs whose logs the cycle timelines draw, per system.
TIMELINE_RUNS: Final = 3
#: The systems of the focused rank histogram: I_D, the paper's best probabilistic system and
#: R1 (alternatives drawn uniformly, whatever their rank).
RANK_FOCUS: Final = ("ID", "R8", "R1")
#: The systems the cycle timelines compare.
TIMELINE_SYSTEMS: Final = ("ID", "R8")


def section_path(out: str | Path, section: str) -> Path:
    """``OUT/study/<section>`` (not created)."""
    if section not in SECTIONS:
        raise ConfigError(f"study: no section {section!r} (known: {', '.join(SECTIONS)})")
    return output_path(out, "study", section)


def section_dir(out: str | Path, section: str) -> Path:
    """``OUT/study/<section>``, created."""
    return output_dir(section_path(out, section))


def robustness_mismatch(meta_path: Path, params: Params) -> str | None:
    """Why a robustness study's table (its ``meta.json`` at ``meta_path``) does not speak
    for runs with ``params`` under the current model, or ``None`` when it does."""
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        return f"its {meta_path.name} cannot be read ({exc})"
    if not isinstance(meta, dict):
        return f"its {meta_path.name} is not a JSON object"
    versions = {k: meta.get(k) for k in _versions()}
    if versions != _versions():
        return f"made with versions {versions}, the current ones are {_versions()}"
    if meta.get("params") != params.as_dict():
        return f"made with parameters {meta.get('params')}, these runs have {params.as_dict()}"
    return None


@dataclass(frozen=True)
class StudyResult:
    """What a study returns: its section, directory, tables (as written to CSV), the files
    written (name -> path) and how many runs it executed and reused."""

    section: str
    directory: Path
    tables: Mapping[str, pd.DataFrame]
    files: Mapping[str, Path]
    executed: int
    reused: int
    meta: Mapping[str, Any] = field(default_factory=dict)


# -- claims ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Claim:
    """``system`` has a lower ``metric`` than ``other`` (a system, or :data:`BEST`: the
    probabilistic system other than ``system`` with the lowest mean over all the units)."""

    name: str
    text: str
    system: str
    other: str
    metric: str = "F"


#: The pairwise claims behind the paper's findings (lower F is better).
CLAIMS: Final = (
    Claim("id_vs_best", "I_D has a lower F than the best probabilistic system", "ID", BEST),
    Claim("id_vs_r8", "I_D has a lower F than R8", "ID", "R8"),
    Claim("r8_vs_best", "R8 has a lower F than the best other probabilistic system", "R8", BEST),
    Claim("r8_vs_r7", "R8 has a lower F than R7", "R8", "R7"),
    Claim("r7_vs_r9", "R7 has a lower F than R9", "R7", "R9"),
    # RM, the controller the paper's discussion asks for, against the paper's best R and I_D.
    Claim("rm_vs_r8", "RM has a lower F than R8", "RM", "R8"),
    Claim("id_vs_rm", "I_D has a lower F than RM", "ID", "RM"),
    # The earlier paper's claim, the seed of this one: I_D completes the course faster and with
    # fewer stalls than the RL-only baseline.
    Claim("id_vs_rl_T", "I_D completes the course faster than RL-only", "ID", "RL", "T"),
    Claim("id_vs_rl_sigma", "I_D stalls less than RL-only", "ID", "RL", "sigma"),
)
#: The columns of :func:`claim_effects`.
CLAIM_COLUMNS: Final = (
    "claim",
    "world",
    "unit",
    "system",
    "other",
    "n",
    "n_other",
    "mean",
    "mean_other",
    "a12",
    "a12_low",
    "a12_high",
    "p_claim",
    "p_opposite",
    "verdict",
    "p_student",
    "p_welch",
    "verdict_means",
)


def _values(runs: pd.DataFrame, system: str, metric: str) -> np.ndarray:
    rows = runs[runs["system"] == system]
    return rows[metric].dropna().to_numpy(dtype=float)


def _resolve(claim: Claim, runs: pd.DataFrame) -> str | None:
    """The claim's comparator on ``runs`` (:data:`BEST` resolved by mean over them all)."""
    if claim.other != BEST:
        return claim.other if (runs["system"] == claim.other).any() else None
    means = runs[runs["system"].isin(PROBABILISTIC_SYSTEMS)].groupby("system")[claim.metric]
    candidates = {str(s): float(m) for s, m in means.mean().items() if s != claim.system}
    if not candidates:
        return None
    return min(candidates, key=lambda s: (candidates[s], PROBABILISTIC_SYSTEMS.index(s)))


def _verdict(p_claim: float, p_opposite: float) -> str:
    if not math.isfinite(p_claim):
        return "n/a"
    if p_claim < ALPHA:
        return "holds"
    if p_opposite < ALPHA:
        return "opposite"
    return "neither"


def _effect_row(
    claim: Claim,
    world: str,
    unit: str,
    other: str,
    x: np.ndarray,
    y: np.ndarray,
    seed: int,
    n_resamples: int,
) -> dict[str, object]:
    row: dict[str, object] = {
        "claim": claim.name,
        "world": world,
        "unit": unit,
        "system": claim.system,
        "other": other,
        "n": x.size,
        "n_other": y.size,
        "mean": float(x.mean()) if x.size else math.nan,
        "mean_other": float(y.mean()) if y.size else math.nan,
        "a12": math.nan,
        "a12_low": math.nan,
        "a12_high": math.nan,
        "p_claim": math.nan,
        "p_opposite": math.nan,
    }
    if x.size >= 2 and y.size >= 2:
        claimed = inference.mann_whitney(
            x, y, alternative="less", n_resamples=n_resamples, method="percentile", seed=seed
        )
        row.update(
            a12=claimed.a12,
            a12_low=claimed.interval.low,
            a12_high=claimed.interval.high,
            p_claim=claimed.pvalue,
            p_opposite=float(sps.mannwhitneyu(x, y, alternative="greater").pvalue),
        )
    row["verdict"] = _verdict(float(row["p_claim"]), float(row["p_opposite"]))  # type: ignore[arg-type]
    # The same claim on means: the paper's Student's t (its verdict) and Welch's t beside.
    row["p_student"] = row["p_welch"] = math.nan
    row["verdict_means"] = "n/a"
    if x.size >= 2 and y.size >= 2:
        student = inference.student_test(x, y, alternative="less").pvalue
        opposite = inference.student_test(x, y, alternative="greater").pvalue
        row["p_student"] = student
        row["p_welch"] = inference.welch_test(x, y, alternative="less").pvalue
        row["verdict_means"] = _verdict(student, opposite)
    return row


def claim_effects(
    runs: pd.DataFrame,
    *,
    unit: str,
    claims: Sequence[Claim] = CLAIMS,
    comparators: Mapping[tuple[str, str], str | None] | None = None,
    n_resamples: int = STUDY_RESAMPLES,
    seed: int = 0,
) -> pd.DataFrame:
    """Each claim in each (world, ``unit``) group of ``runs`` (table runs with ``F``): the
    rows of :data:`CLAIM_COLUMNS`. ``comparators[(claim.name, world)]`` fixes a claim's
    comparator per world (default: resolved over all of the world's runs, so every unit of a
    world compares the same pair). ``verdict``: ``holds`` (one-tailed Mann-Whitney p of the
    claim below ALPHA), ``opposite`` (that of the opposite below ALPHA), ``neither``, or
    ``n/a`` (fewer than two runs on a side)."""
    for column in ("world", "system", unit):
        if column not in runs.columns:
            raise ConfigError(f"runs: missing column {column!r}")
    records: list[dict[str, object]] = []
    for world, in_world in runs.groupby("world", sort=False):
        for claim in claims:
            key = (claim.name, str(world))
            other = comparators.get(key) if comparators is not None else _resolve(claim, in_world)
            if other is None or not (in_world["system"] == claim.system).any():
                continue
            for u, rows in in_world.groupby(unit, sort=False):
                x, y = _values(rows, claim.system, claim.metric), _values(rows, other, claim.metric)
                seed_here = seed + len(records)
                records.append(
                    _effect_row(claim, str(world), str(u), other, x, y, seed_here, n_resamples)
                )
    return pd.DataFrame.from_records(records, columns=list(CLAIM_COLUMNS))


def claim_labels(per_unit: pd.DataFrame, pooled: pd.DataFrame) -> pd.DataFrame:
    """One row per claim and world: the units where it holds (``holds_units`` of ``units``,
    ``share``), where the opposite holds, the pooled effect (``pooled`` rows of
    :func:`claim_effects` or of the stratified pooling) and the label."""
    records = []
    for (claim, world), rows in per_unit.groupby(["claim", "world"], sort=False):
        units = len(rows)
        holds = int((rows["verdict"] == "holds").sum())
        opposite = int((rows["verdict"] == "opposite").sum())
        match = pooled[(pooled["claim"] == claim) & (pooled["world"] == world)]
        p = match.iloc[0] if len(match) else None
        verdict = str(p["verdict"]) if p is not None else "n/a"
        records.append(
            {
                "claim": claim,
                "world": world,
                "system": rows["system"].iloc[0],
                "other": rows["other"].iloc[0],
                "units": units,
                "holds_units": holds,
                "opposite_units": opposite,
                "share": holds / units if units else math.nan,
                "pooled_a12": float(p["a12"]) if p is not None else math.nan,
                "pooled_a12_low": float(p["a12_low"]) if p is not None else math.nan,
                "pooled_a12_high": float(p["a12_high"]) if p is not None else math.nan,
                "pooled_verdict": verdict,
                # the same claim on means (the paper's Student's t; Welch's beside)
                "pooled_p_student": math.nan if p is None else float(p.get("p_student", math.nan)),
                "pooled_p_welch": math.nan if p is None else float(p.get("p_welch", math.nan)),
                "pooled_verdict_means": "n/a" if p is None else str(p.get("verdict_means", "n/a")),
                "label": label(
                    holds_pooled=verdict == "holds",
                    share=holds / units if units else 0.0,
                    opposite_pooled=verdict == "opposite",
                ),
            }
        )
    return pd.DataFrame.from_records(records)


def _stratified_pool(
    per_unit: pd.DataFrame, runs: pd.DataFrame, unit: str, n_resamples: int, seed: int
) -> pd.DataFrame:
    """Claims pooled over units that must not be mixed (mazes): the mean of the per-unit A12
    with :func:`~idiorust.stats.inference.stratified_a12`'s (1 - 2 ALPHA) interval; ``holds`` when
    the interval lies below 0.5 (each bound a one-tailed test at ALPHA), ``opposite`` when it
    lies above."""
    records = []
    for i, (claim_name, rows) in enumerate(per_unit.groupby("claim", sort=False)):
        claim = next(c for c in CLAIMS if c.name == claim_name)
        strata = []
        for _, r in rows.iterrows():
            here = runs[runs[unit].astype(str) == r["unit"]]
            x, y = (
                _values(here, claim.system, claim.metric),
                _values(here, r["other"], claim.metric),
            )
            if x.size and y.size:
                strata.append((x, y))
        record: dict[str, object] = {
            "claim": claim_name,
            "world": "pooled",
            "unit": "pooled",
            "system": claim.system,
            "other": ", ".join(dict.fromkeys(rows["other"].astype(str))),
            "n": int(rows["n"].sum()),
            "n_other": int(rows["n_other"].sum()),
            "mean": math.nan,
            "mean_other": math.nan,
            "a12": math.nan,
            "a12_low": math.nan,
            "a12_high": math.nan,
            "p_claim": math.nan,
            "p_opposite": math.nan,
            "verdict": "n/a",
            "p_student": math.nan,
            "p_welch": math.nan,
            "verdict_means": "n/a",
        }
        if strata:
            ci = inference.stratified_a12(
                strata, confidence=1.0 - 2 * ALPHA, n_resamples=n_resamples, seed=seed + i
            )
            record.update(a12=ci.estimate, a12_low=ci.low, a12_high=ci.high)
            if math.isfinite(ci.high) and ci.high < 0.5:
                record["verdict"] = "holds"
            elif math.isfinite(ci.low) and ci.low > 0.5:
                record["verdict"] = "opposite"
            elif math.isnan(ci.low):  # no spread: the estimate is its own interval
                record["verdict"] = (
                    "holds" if ci.estimate < 0.5 else "opposite" if ci.estimate > 0.5 else "neither"
                )
            else:
                record["verdict"] = "neither"
        records.append(record)
    return pd.DataFrame.from_records(records, columns=list(CLAIM_COLUMNS))


# -- writing ---------------------------------------------------------------------------------


def _table_md(frame: pd.DataFrame, columns: Sequence[str], digits: int = 2) -> str:
    present = [c for c in columns if c in frame.columns]
    # column by column: a row of mixed dtypes would turn every integer into a float
    cells = [[cell(v, digits) for v in frame[c].tolist()] for c in present]
    rows = [list(r) for r in zip(*cells, strict=True)] if present else []
    return md_table(present, rows)


class SectionWriter:
    """Collects a section's files: CSVs, PNGs, meta.json, report.md."""

    def __init__(self, directory: Path) -> None:
        self.directory = directory
        self.files: dict[str, Path] = {}
        self.tables: dict[str, pd.DataFrame] = {}

    def csv(self, name: str, frame: pd.DataFrame) -> None:
        path = output_path(self.directory, f"{name}.csv")
        frame.to_csv(path, index=False)
        self.files[f"{name}.csv"] = path
        self.tables[name] = frame

    def figure(self, name: str, fig: Any) -> str:
        path = output_path(self.directory, f"{name}.png")
        plots.save_figure(fig, path)
        self.files[f"{name}.png"] = path
        return path.name

    def json(self, name: str, data: Mapping[str, Any]) -> None:
        path = output_path(self.directory, f"{name}.json")
        path.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n", encoding="utf-8")
        self.files[f"{name}.json"] = path

    def report(self, lines: Iterable[str]) -> None:
        path = output_path(self.directory, "report.md")
        text = "\n".join(lines).rstrip() + f"\n\nMade by {build_line()}.\n"
        path.write_text(text, encoding="utf-8")
        self.files["report.md"] = path


def section_meta(section: str, params: Params | None, **fields: Any) -> dict[str, Any]:
    """A section's ``meta.json``: its arguments, the run parameters and the versions."""
    return {
        "section": section,
        **fields,
        "params": (params or Params()).as_dict(),
        **_versions(),
        "build": dict(build_info()),
    }


def _versions() -> dict[str, int]:
    return {"key_version": int(_core.KEY_VERSION), "model_version": int(_core.MODEL_VERSION)}


def _means_cell(r: pd.Series) -> str:
    """The pooled claim on means, marked where its verdict is not the ranks'."""
    verdict = str(r.get("pooled_verdict_means", "n/a"))
    if verdict == "n/a":
        return "n/a"
    text = f"{verdict} ({p_value(r['pooled_p_student'])}, {p_value(r['pooled_p_welch'])})"
    return f"**{text}, disagrees**" if verdict != str(r["pooled_verdict"]) else text


def _claims_md(labels: pd.DataFrame, unit_name: str) -> list[str]:
    rows = []
    for _, r in labels.iterrows():
        claim = next(c for c in CLAIMS if c.name == r["claim"])
        rows.append(
            [
                claim.text,
                str(r["world"]),
                f"{r['system']} vs {r['other']}",
                f"{int(r['holds_units'])} of {int(r['units'])}",
                str(int(r["opposite_units"])),
                interval(r["pooled_a12"], r["pooled_a12_low"], r["pooled_a12_high"]),
                str(r["pooled_verdict"]),
                _means_cell(r),
                str(r["label"]),
            ]
        )
    head = [
        "claim",
        "world",
        "comparison",
        f"holds in ({unit_name})",
        "opposite in",
        "pooled A12 [interval]",
        "pooled (ranks)",
        "pooled on means: Student p, Welch p",
        "label",
    ]
    return [md_table(head, rows)]


_LEVELS_TEXT: Final = (
    f"Every test is one-tailed at {ALPHA:g} (the paper's 99% level), Mann-Whitney U on F; A12 "
    "below 0.5 means the first system's F tends to be lower (better). Labels: *robust* (holds "
    "pooled and in more than half of the units), *refuted* (the opposite holds pooled), "
    "*fragile* (holds in some unit but not pooled), *inconclusive* (neither). No correction "
    "for multiple tests is applied to the per-unit verdicts: read them as a share, not as "
    "separate discoveries."
)


# -- robustness ------------------------------------------------------------------------------


def robustness_study(
    backend: Backend,
    out: str | Path,
    *,
    blocks: int = DEFAULT_BLOCKS,
    size: int = PAPER_RUNS,
    systems: str = "all",
    options: StudyOptions = DEFAULT_OPTIONS,
) -> StudyResult:
    """The paper's protocol in ``blocks`` disjoint seed blocks of ``size`` runs per system
    and world (``systems="all"``: every system in both worlds, the protocol's runs among
    them; ``"paper"``: the protocol only), into ``OUT/results.sqlite``, with ``options``'
    parameters, threads, engine and bootstrap (the protocol fixes the paratopes and seeds);
    writes to
    ``OUT/study/robustness``: ``robustness.csv`` (the findings table of
    :func:`~idiorust.study.robustness.robustness`), ``blocks.csv`` (each finding's verdict per
    block), ``effects.csv`` (the claims per block and pooled), ``claims.csv`` (their labels),
    ``runs.csv``, ``meta.json``, the forest plots and ``report.md``."""
    o = study_options(options, "robustness")
    params, n_resamples, seed = o.params, o.n_resamples, o.seed
    directory = section_dir(out, "robustness")
    frames: list[pd.DataFrame] = []
    plans = block_plans(blocks, size, params, systems=systems)  # its counts checked first
    with ResultStore(output_path(out, "results.sqlite")) as store:
        before = len(store)
        for b, plan in enumerate(plans):
            result = run_plan(
                plan, backend, store, threads=o.threads, progress=o.progress, engine=o.engine
            )
            frames.append(result.frame.assign(block=b))
        executed = len(store) - before
    protocol = [protocol_frame(f) for f in frames]
    verdicts = block_verdicts(protocol)
    table = robustness(protocol, verdicts=verdicts)
    write = SectionWriter(directory)
    write.csv("robustness", table.assign(size=size))
    write.csv("blocks", verdicts)
    all_runs = pd.concat(frames, ignore_index=True)
    per_block = pd.concat([stats.add_fitness(f) for f in frames], ignore_index=True)
    pooled_runs = stats.add_fitness(all_runs)
    pooled_runs = pooled_runs.assign(block="pooled")
    comparators = {
        (c.name, str(w)): _resolve(c, rows)
        for w, rows in pooled_runs.groupby("world", sort=False)
        for c in CLAIMS
    }
    effects_blocks = claim_effects(
        per_block, unit="block", comparators=comparators, n_resamples=n_resamples, seed=seed
    )
    effects_pooled = claim_effects(
        pooled_runs, unit="block", comparators=comparators, n_resamples=n_resamples, seed=seed
    )
    effects = pd.concat([effects_blocks, effects_pooled], ignore_index=True)
    write.csv("effects", effects)
    labels = claim_labels(effects_blocks, effects_pooled)
    write.csv("claims", labels)
    write.csv("runs", all_runs)
    meta = section_meta(
        "robustness",
        params,
        blocks=blocks,
        size=size,
        systems=systems,
        alpha=ALPHA,
        n_resamples=n_resamples,
        seed=seed,
        runs=len(all_runs),
    )
    write.json("meta", meta)
    pictures = []
    if o.make_plots:
        for world in pd.unique(effects["world"]):
            rows = effects[effects["world"] == world].assign(
                label=lambda f: (
                    f["system"] + " vs " + f["other"] + " · " + f["unit"].map(_unit_label)
                )
            )
            fig = plots.forest_figure(
                rows,
                group="claim",
                title=f"{world}: A12 of F per block and pooled (below 0.5: the first is better)",
            )
            pictures.append((world, write.figure(f"forest-{safe_name(str(world))}", fig)))
    lines = _robustness_report(table, labels, meta, pictures)
    write.report(lines)
    reused = int(all_runs["key"].nunique()) - executed
    return StudyResult("robustness", directory, write.tables, write.files, executed, reused, meta)


def _unit_label(unit: object) -> str:
    return "pooled" if str(unit) == "pooled" else f"block {unit}"


def _robustness_report(
    table: pd.DataFrame,
    labels: pd.DataFrame,
    meta: Mapping[str, Any],
    pictures: Sequence[tuple[object, str]],
) -> list[str]:
    blocks, size = meta["blocks"], meta["size"]
    lines = [
        "# Robustness of the paper's findings",
        "",
        f"The paper's protocol in {blocks} disjoint seed blocks of {size} runs per system and "
        f"world ({meta['runs']} runs; systems: {meta['systems']}). Block 0 has the protocol's "
        "own seeds. The findings are decided by the reproduce report's criteria on each "
        "block's protocol runs and on all blocks pooled; "
        f"bootstrap intervals have {meta['n_resamples']} resamples.",
        "",
        "## The findings",
        "",
        _table_md(
            table,
            (
                "finding",
                "world",
                "holds_blocks",
                "blocks",
                "protocol_verdict",
                "pooled_verdict",
                "comparison",
                "a12",
                "a12_low",
                "a12_high",
                "opposite_p",
                "label",
            ),
        ),
        "",
        "`holds_blocks` of `blocks`: the blocks where the finding holds; `protocol_verdict`: "
        "block 0 (what `idiorust reproduce` reports); `a12` [low, high]: the pooled main "
        "comparison's A12 with its 95% interval; `opposite_p`: the one-tailed p of the "
        f"opposite (refuted below {ALPHA:g}). The definitions are in docs/robustness.md.",
        "",
        "## The claims per block",
        "",
        *_claims_md(labels, "blocks"),
        "",
        _LEVELS_TEXT,
        "",
    ]
    for world, name in pictures:
        lines += [f"![forest plot {world}]({name})", ""]
    lines += [
        "Files: `robustness.csv` (the findings), `blocks.csv` (verdict per block), "
        "`effects.csv` (each claim per block and pooled), `claims.csv` (the labels), "
        "`runs.csv` (every run), `meta.json`.",
    ]
    return lines


# -- mechanisms ------------------------------------------------------------------------------


def _mechanism_plan(
    world: str,
    maze: str,
    runs: int,
    systems: Sequence[str],
    baselines: Sequence[str],
    paratopes: Sequence[str],
    params: Params | None,
    seed_salt: int,
) -> Plan:
    w = World(
        name=world,
        maze=maze,
        systems=tuple(systems),
        baselines=tuple(baselines),
        paratopes=tuple(paratopes),
        runs=runs,
    )
    return Plan(
        name=f"mechanisms-{safe_name(world)}-{runs}",
        worlds=(w,),
        params=params if params is not None else Params(),
        seed_salt=seed_salt,
    )


def _group_means(frame: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    columns = [
        "T",
        "sigma",
        "repeated_onsets",
        "sigma_without_cycles",
        "cycle_share",
        "lock_ins",
        "lock_in_share",
        "alternative_share",
        "alternative_rank_mean",
        "memory_share",
        "weight_median",
    ]
    grouped = frame.groupby(list(by), sort=False)
    out = grouped[[c for c in columns if c in frame.columns]].mean()
    out.insert(0, "runs", grouped.size())
    out.insert(1, "completed", grouped["completed"].mean())
    return out.reset_index()


#: The folder of a mechanisms study's MCAP logs (``--mcap``), beside ``logs``.
MCAP_LOGS: Final = "logs-mcap"


def mcap_name(identity: Mapping[str, object]) -> str:
    """The MCAP file name of a logged run (its log dataset identity): system, paratope,
    replicate and the first 12 hex digits of the SHA-256 of its key, so two runs never share
    a name (and one name is one component, :func:`safe_name`)."""
    digest = hashlib.sha256(str(identity["key"]).encode()).hexdigest()[:12]
    stem = f"{identity['system']}_{identity['paratope']}_r{identity['replicate']}_{digest}"
    return f"{safe_name(stem)}.mcap"


def mechanisms_study(
    backend: Backend,
    out: str | Path,
    *,
    runs: int = MECHANISM_RUNS,
    world: str = "M1",
    maze: str = "m1",
    systems: Sequence[str] = TABLE_SYSTEMS,
    baselines: Sequence[str] = BESIDE_SYSTEMS,
    options: StudyOptions = DEFAULT_OPTIONS,
    cycle_k: int = 5,
    lock_k: int = 20,
    decay: float = 0.9,
    chunk: int = 32,
    on_run: Callable[[int], None] | None = None,
) -> StudyResult:
    """``runs`` full-logged runs of every system of ``systems`` and ``baselines`` in one world
    (M1 by default, any maze), logs streamed to ``OUT/study/mechanisms/logs`` (a
    :class:`~idiorust.runs.logstore.LogDataset`; runs already there are not run again) and
    summaries to the store; then the mechanism analyses run over the logs one run at a time.
    Writes ``runs.csv`` (one row per run: its summary and
    :func:`~idiorust.stats.analysis.run_mechanisms`),
    ``systems.csv`` and ``paratopes.csv`` (their means per system, and per system and
    paratope), ``alternative_ranks.csv`` (the paper's future-work table per system),
    ``rooms.csv`` (time and stalls per course segment), ``concentration_use.csv`` (I_D),
    the pictures and ``report.md``. ``options`` give the runs' parameters, paratopes and seed
    salt; their engine (default: this machine's cores) runs the logged runs, a chunk of
    ``chunk`` at a time; the logs come back to this process and are written here. With
    ``options.mcap`` every run read from the logs (run now or before) is also written as
    one MCAP file in ``logs-mcap`` (:func:`mcap_name`; docs/mcap.md)."""
    o = study_options(options, "mechanisms")
    params, paratopes, seed_salt = o.params, o.paratopes, o.seed_salt
    threads, engine = o.threads, o.engine
    if o.mcap:
        require_mcap("study mechanisms --mcap")  # before any run, not after them all
    backend.load_maze(maze)
    check_count("runs", runs, MAX_RUNS)
    plan = _mechanism_plan(world, maze, runs, systems, baselines, paratopes, params, seed_salt)
    directory = section_dir(out, "mechanisms")
    dataset = LogDataset(output_path(directory, "logs"))
    mcap_dir = output_dir(output_path(directory, MCAP_LOGS)) if o.mcap else None
    native_maze = _core.Maze.load(maze) if o.mcap else None  # the sensors at the logged poses
    requests = plan.requests(plan.worlds[0])
    with ResultStore(output_path(out, "results.sqlite")) as store:

        def commit(request: Any, key: str, summary: Any) -> None:
            store.put(key, request, summary, backend=backend.name, plan=plan.name)
            if on_run is not None:
                on_run(1)

        runner = engine if engine is not None else LocalEngine()
        executed = stream_logged_runs(
            backend,
            requests,
            dataset,
            threads=threads,
            chunk=chunk,
            full=True,
            on_run=commit,
            run_chunk=lambda batch: runner.run_logged(backend, batch, threads=threads, full=True),
        )
        summaries: dict[str, Any] = {}

        def keep(request: Any, key: str, summary: Any) -> None:
            summaries[key] = summary

        store.record_plan(plan.name, plan.to_dict())
        execute_requests(
            requests, backend, store, plan=plan.name, engine=engine, threads=threads, on_done=keep
        )
    keys = {backend.key(r): r for r in requests}
    per_run: list[dict[str, object]] = []
    ranks: list[pd.DataFrame] = []
    rooms: list[pd.DataFrame] = []
    uses: list[pd.DataFrame] = []
    timelines: dict[str, list[tuple[str, dict[str, np.ndarray]]]] = {
        s: [] for s in TIMELINE_SYSTEMS
    }
    concentration_log: dict[str, np.ndarray] | None = None
    for identity, log in dataset.runs(keys=set(keys)):
        key = str(identity["key"])
        request = keys[key]
        summary = summaries[key]
        tag = {"system": request.system, "paratope": request.paratope, "key": key}
        if mcap_dir is not None and native_maze is not None:
            given = {k: v for k, v in log.items() if v is not None}
            write_mcap(given, output_path(mcap_dir, mcap_name(identity)), native_maze, identity)
        mech = analysis.run_mechanisms(log, cycle_k=cycle_k, lock_k=lock_k)
        per_run.append(
            {
                "system": request.system,
                "baseline": request.baseline,
                "paratope": request.paratope,
                "replicate": request.replicate,
                "seed": request.seed,
                "key": key,
                "completed": bool(summary["completed"]),
                "T": float(summary["T"]),
                "summary_sigma": int(summary["sigma"]),
                **mech,
            }
        )
        ranks.append(analysis.alternative_ranks(log).assign(system=request.system))
        rooms.append(analysis.room_times(log).assign(**tag))
        if log.get("concentrations") is not None:
            uses.append(analysis.concentration_vs_use(log, decay).assign(**tag))
            if concentration_log is None:
                concentration_log = {k: v for k, v in log.items() if v is not None}
        lane = timelines.get(request.system)
        if lane is not None and len(lane) < TIMELINE_RUNS:
            columns = ("t", "executed", "alpha", "presenting", "stalled", "stalled_previous")
            label = f"{request.system} {request.paratope} #{request.replicate}"
            lane.append((label, {c: np.asarray(log[c]) for c in columns}))
    order = {r: i for i, r in enumerate(requests)}
    run_table = pd.DataFrame(per_run)
    run_table = run_table.iloc[
        np.argsort([order[keys[k]] for k in run_table["key"]], kind="stable")
    ].reset_index(drop=True)
    write = SectionWriter(directory)
    write.csv("runs", run_table)
    by_system = _group_means(run_table, ["system"])
    write.csv("systems", by_system)
    by_paratope = _group_means(run_table, ["system", "paratope"])
    write.csv("paratopes", by_paratope)
    rank_table = analysis.pool_alternative_ranks(ranks, by=["system"])
    write.csv("alternative_ranks", rank_table)
    room_runs = pd.concat(rooms, ignore_index=True)
    room_table = (
        room_runs.groupby(["system", "room"], sort=False)
        .agg(
            runs=("key", "nunique"),
            seconds=("seconds", "mean"),
            stall_onsets=("stall_onsets", "mean"),
            alternatives=("alternatives", "mean"),
        )
        .reset_index()
    )
    write.csv("rooms", room_table)
    use_table = pd.DataFrame()
    if uses:
        use_runs = pd.concat(uses, ignore_index=True)
        use_table = (
            use_runs.groupby("antibody")
            .agg(
                runs_used=("uses", lambda u: int((u > 0).sum())),
                uses=("uses", "mean"),
                mean_concentration=("mean_concentration", "mean"),
                correlation=("correlation", "mean"),
            )
            .reset_index()
        )
        write.csv("concentration_use", use_table)
    meta = section_meta(
        "mechanisms",
        params,
        world=world,
        maze=maze,
        runs_per_system=runs,
        systems=[*systems, *baselines],
        paratopes=list(paratopes),
        seed_salt=seed_salt,
        cycle_k=cycle_k,
        lock_k=lock_k,
        decay=decay,
        runs=len(run_table),
        logs=str(dataset.path),
        **({"mcap_logs": str(mcap_dir)} if mcap_dir is not None else {}),
    )
    write.json("meta", meta)
    pictures: list[tuple[str, str]] = []
    if o.make_plots:
        focus = rank_table[rank_table["system"].isin(RANK_FOCUS)]
        if not focus.empty:
            fig = plots.rank_histogram_figure(
                focus, title=f"{world}: S1 rank of the alternatives ({', '.join(RANK_FOCUS)})"
            )
            pictures.append(("S1 rank of the alternatives", write.figure("rank-histograms", fig)))
        shown = rank_table[rank_table["system"] != "RL"]
        fig = plots.rank_histogram_figure(shown, title=f"{world}: S1 rank of the alternatives")
        pictures.append(
            ("S1 rank of the alternatives, every system", write.figure("rank-histograms-all", fig))
        )
        lanes = [lane for s in TIMELINE_SYSTEMS for lane in timelines[s]]
        if lanes:
            fig = plots.cycle_timeline_figure(
                lanes, k=cycle_k, lock_k=lock_k, title=f"{world}: stall onsets, cycles, lock-ins"
            )
            pictures.append(
                ("stall onsets, repeated onsets, lock-ins", write.figure("cycle-timelines", fig))
            )
        if concentration_log is not None:
            fig = plots.concentration_use_figure(
                concentration_log, decay=decay, title=f"{world}: I_D concentration vs past use"
            )
            pictures.append(
                ("I_D concentration vs past use", write.figure("concentration-use", fig))
            )
            fig = plots.memory_weight_figure(concentration_log)
            pictures.append(("I_D concentration memory", write.figure("memory-weight", fig)))
        fig = plots.grouped_bars_figure(
            room_table,
            x="room",
            value="seconds",
            ylabel="mean time in the segment (s)",
            title=f"{world}: time per course segment (0: the start room)",
        )
        pictures.append(("time per course segment", write.figure("rooms", fig)))
        for metric, label in (("T", "mean T (s)"), ("repeated_onsets", "repeated stall onsets")):
            fig = plots.grouped_bars_figure(
                by_paratope, x="paratope", value=metric, ylabel=label, title=f"{world}: {label}"
            )
            pictures.append((f"{label} per paratope", write.figure(f"paratopes-{metric}", fig)))
    write.report(_mechanisms_report(by_system, rank_table, room_table, use_table, meta, pictures))
    return StudyResult(
        "mechanisms", directory, write.tables, write.files, executed, len(requests) - executed, meta
    )


def _rank_summary(rank_table: pd.DataFrame) -> pd.DataFrame:
    """Per system and condition: alternatives, their mean S1 rank, the share at rank 2 and
    the RL success rate over all of them."""
    records = []
    for (system, condition), rows in rank_table.groupby(["system", "condition"], sort=False):
        count = int(rows["count"].sum())
        scored = int(rows["scored"].sum())
        records.append(
            {
                "system": system,
                "condition": condition,
                "alternatives": count,
                "mean_rank": float((rows["rank"] * rows["count"]).sum() / count)
                if count
                else math.nan,
                "rank_2_share": float(rows.loc[rows["rank"] == 2, "count"].sum() / count)
                if count
                else math.nan,
                "success_rate": float(rows["successes"].sum() / scored) if scored else math.nan,
            }
        )
    return pd.DataFrame.from_records(records)


def _mechanisms_report(
    by_system: pd.DataFrame,
    rank_table: pd.DataFrame,
    room_table: pd.DataFrame,
    use_table: pd.DataFrame,
    meta: Mapping[str, Any],
    pictures: Sequence[tuple[str, str]],
) -> list[str]:
    lines = [
        "# Mechanisms",
        "",
        f"{meta['runs_per_system']} full-logged runs per system in world {meta['world']} (maze "
        f"`{meta['maze']}`), split over the paratopes {', '.join(meta['paratopes'])} "
        f"({meta['runs']} runs). Limit cycles: a stall onset repeating the antibody and "
        f"presenting set of one within {meta['cycle_k']} iterations; lock-ins: the same non-alpha "
        f"antibody executed for more than {meta['lock_k']} consecutive iterations; usage trace "
        f"decay {meta['decay']:g}. Definitions: docs/analysis.md.",
        "",
        "## Per system (means over runs)",
        "",
        _table_md(
            by_system,
            (
                "system",
                "runs",
                "completed",
                "T",
                "sigma",
                "repeated_onsets",
                "sigma_without_cycles",
                "cycle_share",
                "lock_ins",
                "lock_in_share",
                "alternative_share",
                "memory_share",
                "weight_median",
            ),
        ),
        "",
        "`sigma_without_cycles` is sigma less the repeated onsets; `memory_share` (I_D only): "
        "the share of iterations where beta differs from argmax(Sg), i.e. where the carried "
        "concentrations decide; `weight_median`: the median weight of (1 - k2) C against b Sg "
        "in Eq. (11).",
        "",
        "## The alternatives' S1 rank (the paper's future work)",
        "",
        _table_md(
            _rank_summary(rank_table),
            ("system", "condition", "alternatives", "mean_rank", "rank_2_share", "success_rate"),
        ),
        "",
        "Per rank 2-16: `alternative_ranks.csv` (count, RL verdicts, success rate).",
        "",
    ]
    for caption, name in pictures:
        lines += [f"![{caption}]({name})", ""]
    if not use_table.empty:
        lines += [
            "## I_D: concentration against past use",
            "",
            _table_md(
                use_table, ("antibody", "runs_used", "uses", "mean_concentration", "correlation")
            ),
            "",
            "`correlation`: Pearson's r between an antibody's concentration and its decayed "
            "use, averaged over the runs where it is defined.",
            "",
        ]
    lines += [
        "## Per course segment",
        "",
        "Segment k is the stretch between the k-th and the (k+1)-th door (0: the start room): "
        "`rooms.csv` has, per system and segment, the runs reaching it, the mean time spent "
        "there (s), stall onsets and alternatives.",
        "",
        "Files: `runs.csv`, `systems.csv`, `paratopes.csv`, `alternative_ranks.csv`, "
        "`rooms.csv`, `concentration_use.csv`, `meta.json`; the logs: `logs/` (Parquet)"
        + (
            f", `{MCAP_LOGS}/` (one MCAP file per run, ROS 2 messages)."
            if "mcap_logs" in meta
            else "."
        ),
    ]
    return lines


# -- mazes -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class MazeFamily:
    """Generated mazes: ``count`` seeds (``seed``, ``seed + 1``, ...) of each layout, with the
    room counts of ``rooms`` (``"grid"``: ``rows`` rows) and the generator's defaults for the
    rest (two obstacles per room)."""

    layouts: tuple[str, ...] = ("chain", "ring", "grid")
    rooms: tuple[tuple[str, int], ...] = (("chain", 4), ("ring", 6), ("grid", 6))
    grid_rows: int = 2
    count: int = 3
    seed: int = 0

    def generate(self, directory: Path) -> list[Path]:
        """Write the family's mazes as ``directory/NAME.toml`` (the same bytes every time)
        and return their paths."""
        rooms = dict(self.rooms)
        directory = output_dir(directory)
        check_count("family: count", self.count, MAX_MAZES)
        paths = []
        for layout in self.layouts:
            if layout not in rooms:
                raise ConfigError(f"family: no room count for layout {layout!r}")
            for k in range(self.count):
                text, maze = _core.Maze.generate(
                    layout,
                    rooms[layout],
                    self.seed + k,
                    rows=self.grid_rows if layout == "grid" else None,
                )
                path = output_path(directory, f"{safe_name(maze.name)}.toml")
                path.write_text(text, encoding="utf-8")
                paths.append(path)
        return paths


DEFAULT_FAMILY: Final = MazeFamily()


def mazes_study(
    backend: Backend,
    out: str | Path,
    *,
    family: MazeFamily | None = DEFAULT_FAMILY,
    mazes: Sequence[str] = (),
    runs: int = PAPER_RUNS,
    systems: Sequence[str] = TABLE_SYSTEMS,
    baselines: Sequence[str] = BESIDE_SYSTEMS,
    options: StudyOptions = DEFAULT_OPTIONS,
) -> StudyResult:
    """M1's design (every system, ``runs`` each over ``options.paratopes``) on every maze of
    ``family`` (written to ``OUT/study/mazes/worlds``) and of ``mazes`` (builtin names or
    files), each maze its own world (named after the maze). Writes ``mazes.csv`` (each
    maze: layout, doors, obstacles, free area, completion, mean T), ``effects.csv`` (the
    claims per maze, and pooled over the mazes by
    :func:`~idiorust.stats.inference.stratified_a12`), ``claims.csv`` (labels over the mazes),
    ``findings.csv`` (findings 6-8, decided on every world, per maze), ``runs.csv``,
    ``meta.json``, a forest plot and ``report.md``."""
    o = study_options(options, "mazes")
    params, paratopes, seed_salt = o.params, o.paratopes, o.seed_salt
    n_resamples, seed = o.n_resamples, o.seed
    directory = section_dir(out, "mazes")
    check_count("runs", runs, MAX_RUNS)
    if mazes:
        check_count("mazes", len(mazes), MAX_MAZES)
    paths: list[str] = []
    if family is not None:
        paths += [str(p) for p in family.generate(output_dir(output_path(directory, "worlds")))]
    paths += list(mazes)
    if not paths:
        raise ConfigError("mazes study: no maze (give a family or mazes)")
    worlds = []
    names: dict[str, str] = {}
    info_rows = []
    for path in paths:
        loaded_name = backend.load_maze(path).name
        name = loaded_name if loaded_name not in names.values() else f"{loaded_name}-{len(names)}"
        names[path] = name
        loaded = _core.Maze.load(path)
        course = loaded.check_course()
        info_rows.append(
            {
                "maze": name,
                "file": path,
                "layout": name.split("-")[1] if name.startswith("gen-") else "given",
                "doors": int(loaded.doors),
                "obstacles": int(loaded.obstacles),
                "free_area_fraction": float(course["free_area_fraction"]),
            }
        )
        worlds.append(
            World(
                name=name,
                maze=path,
                systems=tuple(systems),
                baselines=tuple(baselines),
                paratopes=tuple(paratopes),
                runs=runs,
            )
        )
    plan = Plan(
        name=f"mazes-{runs}",
        worlds=tuple(worlds),
        params=params if params is not None else Params(),
        seed_salt=seed_salt,
    )
    with ResultStore(output_path(out, "results.sqlite")) as store:
        result = run_plan(
            plan, backend, store, threads=o.threads, progress=o.progress, engine=o.engine
        )
    frame = result.frame
    fitted = stats.add_fitness(frame)
    table_runs = fitted.assign(unit=fitted["world"])
    per_maze = claim_effects(table_runs, unit="unit", n_resamples=n_resamples, seed=seed)
    pooled = _stratified_pool(per_maze, table_runs, "unit", n_resamples, seed)
    labels = claim_labels(per_maze.assign(world="pooled"), pooled)
    info = pd.DataFrame(info_rows)
    grouped = fitted.groupby("world", sort=False)
    info["runs"] = info["maze"].map(grouped.size())
    info["completed"] = info["maze"].map(grouped["completed"].mean())
    info["mean_T"] = info["maze"].map(grouped["T"].mean())
    findings = pd.DataFrame(
        [
            {"finding": f.number, "maze": f.world, "verdict": str(f.verdict), "ours": f.ours}
            for f in classify_findings(frame)
        ]
    )
    write = SectionWriter(directory)
    write.csv("mazes", info)
    write.csv("effects", pd.concat([per_maze, pooled], ignore_index=True))
    write.csv("claims", labels)
    write.csv("findings", findings)
    write.csv("runs", frame)
    meta = section_meta(
        "mazes",
        params,
        mazes=[names[p] for p in paths],
        family=None
        if family is None
        else {
            "layouts": list(family.layouts),
            "rooms": dict(family.rooms),
            "grid_rows": family.grid_rows,
            "count": family.count,
            "seed": family.seed,
        },
        runs_per_system=runs,
        systems=[*systems, *baselines],
        paratopes=list(paratopes),
        seed_salt=seed_salt,
        alpha=ALPHA,
        n_resamples=n_resamples,
        seed=seed,
        runs=len(frame),
    )
    write.json("meta", meta)
    pictures = []
    if o.make_plots:
        rows = pd.concat([per_maze, pooled], ignore_index=True).assign(
            label=lambda f: f["system"] + " vs " + f["other"] + " · " + f["unit"]
        )
        fig = plots.forest_figure(
            rows,
            group="claim",
            title="A12 of F per maze and pooled (below 0.5: the first is better)",
        )
        pictures.append(write.figure("forest", fig))
    write.report(_mazes_report(info, labels, findings, meta, pictures))
    return StudyResult(
        "mazes", directory, write.tables, write.files, result.executed, result.reused, meta
    )


def _mazes_report(
    info: pd.DataFrame,
    labels: pd.DataFrame,
    findings: pd.DataFrame,
    meta: Mapping[str, Any],
    pictures: Sequence[str],
) -> list[str]:
    lines = [
        "# Many worlds",
        "",
        f"M1's design on {len(info)} mazes: every system ({', '.join(meta['systems'])}), "
        f"{meta['runs_per_system']} runs each over {', '.join(meta['paratopes'])}, "
        f"{meta['runs']} runs. F, phi and the good / bad thresholds are computed per maze.",
        "",
        "## The mazes",
        "",
        _table_md(
            info,
            (
                "maze",
                "layout",
                "doors",
                "obstacles",
                "free_area_fraction",
                "runs",
                "completed",
                "mean_T",
            ),
        ),
        "",
        "## The claims per maze and pooled",
        "",
        *_claims_md(labels, "mazes"),
        "",
        "Pooled over the mazes: the mean of the per-maze A12 (every maze weighs the same), with "
        f"a {100 * (1 - 2 * ALPHA):g}% interval resampling runs within each maze; *holds* when "
        "the interval lies below 0.5. " + _LEVELS_TEXT,
        "",
    ]
    for name in pictures:
        lines += [f"![forest plot]({name})", ""]
    if not findings.empty:
        tally = findings.groupby(["finding", "verdict"]).size().unstack(fill_value=0)
        rows = [
            [
                str(n),
                *(
                    str(int(tally.loc[n].get(v, 0)))
                    for v in ("holds", "does not hold", "inconclusive")
                ),
            ]
            for n in tally.index
        ]
        lines += [
            "## Findings decided on every world (6-8), per maze",
            "",
            md_table(["finding", "holds", "does not hold", "inconclusive"], rows),
            "",
            "Findings 1-5 are claims about the paper's two worlds and are not decided here; "
            "their comparisons are the claims above. Per maze: `findings.csv`.",
            "",
        ]
    lines.append(
        "Files: `mazes.csv`, `effects.csv`, `claims.csv`, `findings.csv`, `runs.csv`, "
        "`meta.json`; the generated mazes: `worlds/`."
    )
    return lines
