"""The sensitivity table behind ``idiorust study sensitivity``: which conclusions rest on which
of the reconstruction's open choices?

Every model variant's alternative (``_core.variants()``: the one list of them), the network's
ablations (``_core.ablations()``) and a few numeric settings (:data:`NUMERIC_SETTINGS`) are each
a :class:`Setting`: the run parameters with those overrides. Each setting runs the same design
(:func:`sensitivity_plan`): every table system ``runs`` times in M1 and in M2 and, over a family
of generated mazes (:class:`~idiorust.study.sections.MazeFamily`), at least ``runs`` times in
all, with the same seeds in every setting (common random numbers, so a difference between two
settings is the setting's, not the draw's). Per setting and world group (M1, M2, the family) it
reports I_D against R8 and against the best probabilistic system of that group and setting: the
Vargha-Delaney A12 of F and the difference of mean F, each with a 95% bootstrap interval, and
the two-sided Mann-Whitney p with Holm's correction over the whole table; and whether the
paper's findings 1, 5 and 8 keep the verdict they have under the documented model (``flipped``).
Definitions: ``docs/study.md``, "Sensitivity". Nothing here chooses a default: the table reports
each setting as it comes out.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np
import pandas as pd
from scipy import stats as sps  # type: ignore[import-untyped]

from idiorust import _core
from idiorust._utils.files import output_dir, output_path
from idiorust._utils.markdown import interval, md_table, p_value
from idiorust.engines.backend import Backend
from idiorust.errors import ConfigError
from idiorust.plan.plans import Params, Plan, World
from idiorust.report.reproduction import classify_findings
from idiorust.runs.runner import run_plan
from idiorust.runs.store import ResultStore
from idiorust.stats import inference
from idiorust.stats import tables as stats
from idiorust.stats.common import ALPHA, check_count
from idiorust.study.options import (
    DEFAULT_OPTIONS,
    MAX_RUNS,
    STUDY_PARATOPES,
    STUDY_RESAMPLES,
    StudyOptions,
    study_options,
)
from idiorust.study.sections import (
    DEFAULT_FAMILY,
    TABLE_SYSTEMS,
    MazeFamily,
    SectionWriter,
    StudyResult,
    section_dir,
    section_meta,
)
from idiorust.systems import PROBABILISTIC_SYSTEMS, STALL_SYSTEMS
from idiorust.viz import plots

__all__ = [
    "BASELINE_SETTING",
    "COMPARISONS",
    "FAMILY_GROUP",
    "FINDINGS",
    "NUMERIC_SETTINGS",
    "SENSITIVITY_RUNS",
    "Setting",
    "comparison_table",
    "default_settings",
    "findings_table",
    "select_settings",
    "sensitivity_plan",
    "sensitivity_study",
]

#: Runs per system in each of M1 and M2, and at least this many over the maze family.
SENSITIVITY_RUNS: Final = 48
#: The name of the setting with no override (the documented model).
BASELINE_SETTING: Final = "baseline"
#: The name of the maze family's world group.
FAMILY_GROUP: Final = "family"
#: The paper's worlds the design runs (world name, builtin maze).
PAPER_WORLDS: Final = (("M1", "m1"), ("M2", "m2"))
#: The comparisons (name, system, other): ``"best R"`` is the probabilistic system with the
#: lowest mean F in the group under the setting.
BEST_R: Final = "best R"
COMPARISONS: Final = (("id_vs_r8", "ID", "R8"), ("id_vs_best", "ID", BEST_R))
#: The paper's findings the table follows (1: M1, I_D lowest T, sigma and F; 5: M2, I_D beats
#: R8; 8: R8 < R7 < R9 by mean F, on every world).
FINDINGS: Final = (1, 5, 8)
#: Numeric settings beside the variants' alternatives: (name, overrides, why). Halving and
#: doubling eta (the RL magnitude the earlier paper's scheme leaves open), an exploration rate,
#: a shorter and a longer concentration memory b (the b sweep's range is 1-320; the default is
#: 80), proportional steering at half the gain that equals the interval steering, and b = 40
#: with k1 = 0.575, inside the region the earlier study found optimal.
NUMERIC_SETTINGS: Final[tuple[tuple[str, Mapping[str, float | str], str], ...]] = (
    ("eta=0.05", {"eta": 0.05}, "the RL magnitude is not given here: half the default"),
    ("eta=0.2", {"eta": 0.2}, "the RL magnitude is not given here: twice the default"),
    ("epsilon=0.05", {"epsilon": 0.05}, "I_D explores: does determinism cause its limit cycles?"),
    ("b=20", {"b": 20.0}, "a shorter concentration memory (a quarter of the default)"),
    ("b=320", {"b": 320.0}, "a longer concentration memory (the b sweep's upper end)"),
    (
        "steering=proportional,steer_gain=1",
        {"steering": "proportional", "steer_gain": 1.0},
        "a gentler proportional turn: at the default gain, 2 /s, proportional steering is "
        "the interval steering (bearing / 0.5 s)",
    ),
    (
        "b=40,k1=0.575",
        {"b": 40.0, "k1": 0.575},
        "inside the earlier study's optimal region of b and k1",
    ),
)
#: The columns of :func:`comparison_table`.
COMPARISON_COLUMNS: Final = (
    "setting",
    "kind",
    "group",
    "comparison",
    "system",
    "other",
    "n",
    "n_other",
    "mean",
    "mean_other",
    "difference",
    "difference_low",
    "difference_high",
    "a12",
    "a12_low",
    "a12_high",
    "p",
    "p_holm",
    "outcome",
)


@dataclass(frozen=True)
class Setting:
    """One row of the sensitivity table: a name, its kind (``baseline``, ``variant``,
    ``ablation`` or ``numeric``), the parameter overrides and why it is plausible."""

    name: str
    kind: str
    overrides: Mapping[str, float | str]
    why: str


def _value(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


def default_settings() -> tuple[Setting, ...]:
    """The baseline, every categorical variant's alternatives (the fixed RL scheme with the
    default eta as its magnitude), the ablations and :data:`NUMERIC_SETTINGS`; an ablation
    that is also a variant's alternative (``stimulation=off``) appears once, as the
    ablation."""
    defaults = _core.defaults()
    ablations: dict[tuple[tuple[str, float | str], ...], Setting] = {}
    for name, setting, what in _core.ablations():
        overrides: dict[str, float | str] = {}
        for part in setting.split(","):
            key, _, value = part.partition("=")
            overrides[key.strip()] = _value(value.strip())
        ablations[tuple(sorted(overrides.items()))] = Setting(name, "ablation", overrides, what)
    out = [Setting(BASELINE_SETTING, "baseline", {}, "the documented model (docs/model.md)")]
    for variant in _core.variants():
        if not variant["values"]:
            continue  # numbers: NUMERIC_SETTINGS picks their values
        for value, why in variant["alternatives"]:
            overrides = {str(variant["name"]): str(value)}
            if variant["name"] == "rl_scheme" and value == "fixed":
                overrides_fixed: dict[str, float | str] = {**overrides}
                overrides_fixed["rl_magnitude"] = float(defaults["eta"])
                out.append(Setting("rl_scheme=fixed", "variant", overrides_fixed, str(why)))
                continue
            if tuple(sorted(overrides.items())) in ablations:
                continue
            out.append(Setting(f"{variant['name']}={value}", "variant", overrides, str(why)))
    out.extend(ablations.values())
    out.extend(Setting(n, "numeric", dict(o), why) for n, o, why in NUMERIC_SETTINGS)
    return tuple(out)


def select_settings(names: Sequence[str] | None = None) -> tuple[Setting, ...]:
    """The settings named in ``names`` (all of :func:`default_settings` when ``None``), the
    baseline always first (every flip is judged against it); an unknown name is a
    :class:`~idiorust.errors.ConfigError` listing the known ones."""
    known = default_settings()
    if names is None:
        return known
    by_name = {s.name: s for s in known}
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise ConfigError(
            f"settings: unknown {', '.join(map(repr, unknown))} (known: {', '.join(by_name)})"
        )
    chosen = [BASELINE_SETTING, *(n for n in names if n != BASELINE_SETTING)]
    return tuple(by_name[n] for n in dict.fromkeys(chosen))


def sensitivity_plan(
    setting: Setting,
    family_mazes: Sequence[tuple[str, str]],
    *,
    runs: int = SENSITIVITY_RUNS,
    systems: Sequence[str] = TABLE_SYSTEMS,
    paratopes: Sequence[str] = STUDY_PARATOPES,
    params: Params | None = None,
    seed_salt: int = 0,
) -> Plan:
    """One setting's plan: ``systems`` ``runs`` times in M1 and M2 and ``ceil(runs / mazes)``
    times in each family maze (``(world name, maze file)`` pairs), with ``params`` and the
    setting's overrides. The seeds depend on the world, system, paratope, replicate and
    ``seed_salt`` only, so every setting draws the same starts and streams."""
    check_count("runs", runs, MAX_RUNS)
    base = params if params is not None else Params()
    here = base.with_overrides(dict(setting.overrides), f"setting {setting.name!r}")
    per_maze = math.ceil(runs / len(family_mazes)) if family_mazes else 0
    worlds = [
        World(name=w, maze=m, systems=tuple(systems), paratopes=tuple(paratopes), runs=runs)
        for w, m in PAPER_WORLDS
    ]
    worlds += [
        World(name=w, maze=m, systems=tuple(systems), paratopes=tuple(paratopes), runs=per_maze)
        for w, m in family_mazes
    ]
    return Plan(
        name=f"sensitivity-{runs}-{setting.name}",
        worlds=tuple(worlds),
        params=here,
        seed_salt=seed_salt,
    )


def _group_of(world: str) -> str:
    return world if world in dict(PAPER_WORLDS) else FAMILY_GROUP


def _best_r(rows: pd.DataFrame, system: str) -> str | None:
    means = rows[rows["system"].isin(PROBABILISTIC_SYSTEMS)].groupby("system")["F"].mean()
    candidates = {str(s): float(m) for s, m in means.items() if s != system and math.isfinite(m)}
    if not candidates:
        return None
    return min(candidates, key=lambda s: (candidates[s], PROBABILISTIC_SYSTEMS.index(s)))


def _f(rows: pd.DataFrame, system: str) -> np.ndarray:
    return rows.loc[rows["system"] == system, "F"].dropna().to_numpy(dtype=float)


def _comparison(
    rows: pd.DataFrame, system: str, other: str, n_resamples: int, seed: int
) -> dict[str, object]:
    """A12 and the mean difference of F (per world when several: the mean over the worlds,
    resampled within each) and the two-sided Mann-Whitney p (on all the group's runs, which is
    valid under no difference in any world since each world has as many runs of both)."""
    strata = [
        (_f(w_rows, system), _f(w_rows, other)) for _, w_rows in rows.groupby("world", sort=False)
    ]
    strata = [(x, y) for x, y in strata if x.size and y.size]
    x, y = _f(rows, system), _f(rows, other)
    out: dict[str, object] = {
        "n": int(x.size),
        "n_other": int(y.size),
        "mean": float(x.mean()) if x.size else math.nan,
        "mean_other": float(y.mean()) if y.size else math.nan,
    }
    nan = dict.fromkeys(
        ("difference", "difference_low", "difference_high", "a12", "a12_low", "a12_high", "p"),
        math.nan,
    )
    if x.size < 2 or y.size < 2 or not strata:
        return {**out, **nan}
    a12 = inference.stratified_a12(strata, n_resamples=n_resamples, seed=seed)
    diff = inference.stratified_mean_difference(strata, n_resamples=n_resamples, seed=seed + 1)
    p = float(sps.mannwhitneyu(x, y, alternative="two-sided").pvalue)
    return {
        **out,
        "difference": diff.estimate,
        "difference_low": diff.low,
        "difference_high": diff.high,
        "a12": a12.estimate,
        "a12_low": a12.low,
        "a12_high": a12.high,
        "p": p,
    }


def _outcome(a12: float, p_holm: float) -> str:
    if not math.isfinite(p_holm):
        return "n/a"
    if p_holm >= ALPHA:
        return "no difference shown"
    return "I_D better" if a12 < 0.5 else "I_D worse"


def comparison_table(
    frames: Sequence[tuple[Setting, pd.DataFrame]],
    *,
    n_resamples: int = STUDY_RESAMPLES,
    seed: int = 0,
) -> pd.DataFrame:
    """The rows of :data:`COMPARISON_COLUMNS` for every setting (its runs: one frame with F
    added per world), world group and comparison of :data:`COMPARISONS`; ``p_holm`` is Holm's
    correction over every row of the table, ``outcome`` reads it at
    :data:`~idiorust.study.robustness.ALPHA`."""
    records: list[dict[str, object]] = []
    # One bootstrap seed per (group, comparison), the same in every setting: identical runs
    # (a variant that never changes a choice) give identical intervals.
    seeds: dict[tuple[str, str], int] = {}
    for setting, frame in frames:
        groups = frame.assign(group=frame["world"].map(_group_of))
        for group, rows in groups.groupby("group", sort=False):
            for name, system, other in COMPARISONS:
                resolved = _best_r(rows, system) if other == BEST_R else other
                if resolved is None or not (rows["system"] == system).any():
                    continue
                cell = seeds.setdefault((str(group), name), seed + 2 * len(seeds))
                here = _comparison(rows, system, resolved, n_resamples, cell)
                records.append(
                    {
                        "setting": setting.name,
                        "kind": setting.kind,
                        "group": str(group),
                        "comparison": name,
                        "system": system,
                        "other": resolved,
                        **here,
                    }
                )
    table = pd.DataFrame.from_records(records, columns=list(COMPARISON_COLUMNS[:-2]))
    table["p_holm"] = inference.holm(table["p"].to_numpy(dtype=float)) if len(table) else []
    table["outcome"] = [
        _outcome(float(a), float(p)) for a, p in zip(table["a12"], table["p_holm"], strict=True)
    ]
    return table[list(COMPARISON_COLUMNS)]


def findings_table(frames: Sequence[tuple[Setting, pd.DataFrame]]) -> pd.DataFrame:
    """Findings 1, 5 and 8 under every setting on every world they apply to (the report's
    rules), beside their verdict under the baseline setting on that world (``flipped``: the
    verdict differs from it)."""
    records = []
    for setting, frame in frames:
        for f in classify_findings(frame):
            if f.number in FINDINGS:
                records.append(
                    {
                        "setting": setting.name,
                        "kind": setting.kind,
                        "finding": f.number,
                        "world": f.world,
                        "group": _group_of(f.world),
                        "verdict": str(f.verdict),
                        "ours": f.ours,
                    }
                )
    table = pd.DataFrame.from_records(
        records, columns=["setting", "kind", "finding", "world", "group", "verdict", "ours"]
    )
    base = table[table["setting"] == BASELINE_SETTING].set_index(["finding", "world"])["verdict"]
    table["baseline_verdict"] = [
        str(base.get((f, w), "")) for f, w in zip(table["finding"], table["world"], strict=True)
    ]
    table["flipped"] = (table["baseline_verdict"] != "") & (
        table["verdict"] != table["baseline_verdict"]
    )
    return table


def sensitivity_study(
    backend: Backend,
    out: str | Path,
    *,
    settings: Sequence[str] | None = None,
    runs: int = SENSITIVITY_RUNS,
    family: MazeFamily | None = DEFAULT_FAMILY,
    systems: Sequence[str] = TABLE_SYSTEMS,
    options: StudyOptions = DEFAULT_OPTIONS,
) -> StudyResult:
    """Run :func:`sensitivity_plan` for every setting of :func:`select_settings` (``settings``)
    into ``OUT/results.sqlite`` (stored runs are reused) and write ``OUT/study/sensitivity``:
    ``settings.csv``, ``comparisons.csv`` (:func:`comparison_table`), ``findings.csv``
    (:func:`findings_table`), ``runs.csv``, ``meta.json``, forest plots of A12 per group and
    ``report.md``. The ``options``' params are what every setting starts from (the settings
    override them)."""
    o = study_options(options, "sensitivity")
    params, paratopes, seed_salt = o.params, o.paratopes, o.seed_salt
    n_resamples, seed = o.n_resamples, o.seed
    for name in ("ID", *STALL_SYSTEMS):
        if name not in systems:
            raise ConfigError(f"systems: the sensitivity table needs {name}, got {list(systems)}")
    chosen = select_settings(settings)
    directory = section_dir(out, "sensitivity")
    family_mazes: list[tuple[str, str]] = []
    if family is not None:
        for path in family.generate(output_dir(output_path(directory, "worlds"))):
            family_mazes.append((backend.load_maze(str(path)).name, str(path)))
    frames: list[tuple[Setting, pd.DataFrame]] = []
    executed = reused = 0
    with ResultStore(output_path(out, "results.sqlite")) as store:
        for setting in chosen:
            plan = sensitivity_plan(
                setting,
                family_mazes,
                runs=runs,
                systems=systems,
                paratopes=paratopes,
                params=params,
                seed_salt=seed_salt,
            )
            result = run_plan(
                plan, backend, store, threads=o.threads, progress=o.progress, engine=o.engine
            )
            executed += result.executed
            reused += result.reused
            frames.append((setting, stats.add_fitness(result.frame).assign(setting=setting.name)))
    comparisons = comparison_table(frames, n_resamples=n_resamples, seed=seed)
    findings = findings_table(frames)
    settings_frame = pd.DataFrame(
        [
            {
                "setting": s.name,
                "kind": s.kind,
                "overrides": ",".join(
                    f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                    for k, v in s.overrides.items()
                ),
                "why": s.why,
            }
            for s in chosen
        ]
    )
    write = SectionWriter(directory)
    write.csv("settings", settings_frame)
    write.csv("comparisons", comparisons)
    write.csv("findings", findings)
    write.csv("runs", pd.concat([f for _, f in frames], ignore_index=True))
    meta = section_meta(
        "sensitivity",
        params,
        settings=[s.name for s in chosen],
        runs_per_system=runs,
        family_mazes=[w for w, _ in family_mazes],
        runs_per_family_maze=math.ceil(runs / len(family_mazes)) if family_mazes else 0,
        systems=list(systems),
        paratopes=list(paratopes),
        seed_salt=seed_salt,
        alpha=ALPHA,
        n_resamples=n_resamples,
        seed=seed,
        runs=int(sum(len(f) for _, f in frames)),
    )
    write.json("meta", meta)
    pictures = []
    if o.make_plots:
        for group in pd.unique(comparisons["group"]):
            rows = comparisons[comparisons["group"] == group].assign(
                label=lambda f: f["setting"] + " · vs " + f["other"]
            )
            fig = plots.forest_figure(
                rows,
                group="comparison",
                title=f"{group}: A12 of F, I_D against R8 and the best R per setting "
                "(below 0.5: I_D better)",
            )
            pictures.append((str(group), write.figure(f"forest-{group}", fig)))
    write.report(_report(settings_frame, comparisons, findings, meta, pictures))
    return StudyResult("sensitivity", directory, write.tables, write.files, executed, reused, meta)


def _finding_cell(findings: pd.DataFrame, setting: str, number: int, group: str) -> str:
    rows = findings[
        (findings["setting"] == setting)
        & (findings["finding"] == number)
        & (findings["group"] == group)
    ]
    if rows.empty:
        return "-"
    if len(rows) == 1:
        r = rows.iloc[0]
        return f"{r['verdict']}{' (flipped)' if bool(r['flipped']) else ''}"
    holds = int((rows["verdict"] == "holds").sum())
    flipped = int(rows["flipped"].sum())
    return f"holds in {holds}/{len(rows)}" + (f", {flipped} flipped" if flipped else "")


def _report(
    settings: pd.DataFrame,
    comparisons: pd.DataFrame,
    findings: pd.DataFrame,
    meta: Mapping[str, Any],
    pictures: Sequence[tuple[str, str]],
) -> list[str]:
    lines = [
        "# Sensitivity: which conclusions rest on which choice",
        "",
        f"Each setting changes one open choice of the reconstruction (or removes a part of the "
        f"network) and runs the same design: {meta['runs_per_system']} runs per system in M1 "
        f"and in M2, {meta['runs_per_family_maze']} in each of {len(meta['family_mazes'])} "
        "generated mazes, the same seeds in every setting. I_D is compared on F with R8 and "
        "with the best probabilistic system of the group under that setting: A12 (below 0.5: "
        "I_D better) and the difference of mean F (I_D minus the other), each with a 95% "
        "bootstrap interval (over the family: the mean over its mazes, resampled within each), "
        f"and the two-sided Mann-Whitney p with Holm's correction over all "
        f"{len(comparisons)} comparisons of the table, read at alpha = {ALPHA:g}. A finding "
        "is *flipped* when its verdict differs from the baseline setting's on the same world. "
        'Definitions: docs/study.md, "Sensitivity".',
        "",
    ]
    finding_of = {"M1": (1, 8), "M2": (5, 8), FAMILY_GROUP: (8,)}
    for group in pd.unique(comparisons["group"]):
        numbers = finding_of.get(str(group), (8,))
        lines += [f"## {group}", ""]
        headers = [
            "setting",
            "kind",
            "I_D vs R8: A12",
            "mean F diff",
            "p (Holm)",
            "I_D vs best R",
            "A12",
            "mean F diff",
            "p (Holm)",
            *(f"finding {n}" for n in numbers),
        ]
        body = []
        here = comparisons[comparisons["group"] == group]
        for setting, kind in settings[["setting", "kind"]].itertuples(index=False):
            cells = [str(setting), str(kind)]
            for comparison in ("id_vs_r8", "id_vs_best"):
                rows = here[(here["setting"] == setting) & (here["comparison"] == comparison)]
                named = comparison == "id_vs_best"
                if rows.empty:
                    cells += ["-"] * (4 if named else 3)
                    continue
                r = rows.iloc[0]
                cells += [str(r["other"])] if named else []
                cells += [
                    interval(r["a12"], r["a12_low"], r["a12_high"], 2),
                    interval(r["difference"], r["difference_low"], r["difference_high"], 1),
                    f"{p_value(r['p_holm'])} ({r['outcome']})",
                ]
            cells += [_finding_cell(findings, setting, n, str(group)) for n in numbers]
            body.append(cells)
        lines += [md_table(headers, body), ""]
    flipped = findings[findings["flipped"]]
    lines += ["## Flips", ""]
    if flipped.empty:
        lines += ["No setting changes the verdict of finding 1, 5 or 8 on any world.", ""]
    else:
        rows = [
            [str(r.setting), str(r.finding), str(r.world), str(r.baseline_verdict), str(r.verdict)]
            for r in flipped.itertuples(index=False)
        ]
        lines += [
            md_table(["setting", "finding", "world", "baseline verdict", "verdict"], rows),
            "",
        ]
    lines += ["## Settings", ""]
    lines += [
        md_table(
            ["setting", "kind", "overrides", "why"],
            [
                [str(v) for v in r]
                for r in settings[["setting", "kind", "overrides", "why"]].itertuples(index=False)
            ],
        ),
        "",
    ]
    for group, path in pictures:
        lines += [f"![{group}]({Path(path).name})", ""]
    lines += [
        f"Runs: {meta['runs']} ({', '.join(meta['systems'])}; paratopes "
        f"{', '.join(meta['paratopes'])}; seed salt {meta['seed_salt']}); model version "
        f"{meta['model_version']}, key version {meta['key_version']}.",
    ]
    return lines
