"""``idiorust study fit``: calibrate the reconstruction's open choices to a published table
with Optuna, then confirm the best points on held-out seeds (``docs/fit.md``).

Three fits search the factor space (:data:`~idiorust.study.factors.FACTORS`) for the points
closest to the target (:func:`~idiorust.stats.distance.distance`):

* ``shared``: the shared factors against the R1-R9 rows;
* ``own``: I_D's own factors against I_D's rows, the shared factors fixed at ``shared``'s best;
* ``joint``: every factor against every row.

Each fit is an Optuna study (TPE, or CMA-ES, seeded) in ``OUT/fit.sqlite`` beside the runs'
store, driven by ask-and-tell from this one process: a batch of trials is asked, their points
run together (:func:`~idiorust.study.points.protocol_frames`: one native batch) on
:data:`RUNGS`\\ [0] seed blocks, and the successive-halving pruner stops the worse half before
each next rung of more blocks. A killed fit resumes: the trials it had asked are finished from
their last reported rung (their runs come back from the store), none is asked again.

The best point of each fit is then run on :data:`CONFIRM_BLOCKS` held-out seed blocks (salts
from :data:`HELD_OUT_SALT`, which no trial sees) and the paper's findings 1-8 and the claims
(the earlier paper's among them) are labelled there as the robustness study labels them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import pandas as pd

from idiorust._utils.files import output_path
from idiorust._utils.markdown import md_table
from idiorust.engines.backend import Backend
from idiorust.errors import ConfigError
from idiorust.runs.store import ResultStore
from idiorust.stats import tables as stats
from idiorust.stats.common import check_count
from idiorust.stats.distance import distance, paper_target, read_target
from idiorust.study.factors import (
    FACTOR_COLUMNS,
    FACTORS,
    OWN,
    SHARED,
    Factor,
    Point,
    factor_table,
    select_factors,
)
from idiorust.study.options import DEFAULT_OPTIONS, StudyOptions, study_options
from idiorust.study.points import Protocol, documented_scale, protocol_frames
from idiorust.study.robustness import block_verdicts, protocol_frame, robustness
from idiorust.study.screen import fit_extra, target_extra
from idiorust.study.sections import (
    SectionWriter,
    StudyResult,
    claim_effects,
    claim_labels,
    section_dir,
    section_meta,
)
from idiorust.systems import PROBABILISTIC_SYSTEMS
from idiorust.viz import plots

__all__ = [
    "CONFIRM_BLOCKS",
    "FITS",
    "FIT_TRIALS",
    "HELD_OUT_SALT",
    "RUNGS",
    "FitSpec",
    "fit_study",
    "run_fit",
]

#: The fits, in the order they run: (name, scope of the free factors, systems of the target
#: rows compared; None: every row).
FITS: Final[tuple[tuple[str, str | None, tuple[str, ...] | None], ...]] = (
    ("shared", SHARED, PROBABILISTIC_SYSTEMS),
    ("own", OWN, ("ID",)),
    ("joint", None, None),
)
#: The fits' names.
FIT_NAMES: Final = tuple(f[0] for f in FITS)
#: Trials per fit by default.
FIT_TRIALS: Final = 96
#: Trials asked at once (their runs make one batch).
FIT_BATCH: Final = 16
#: The successive-halving rungs: seed blocks a trial has run at each (blocks 0 .. n-1).
RUNGS: Final = (1, 2, 4)
#: The first seed salt of the held-out blocks (the trials use salts 0 .. RUNGS[-1] - 1).
HELD_OUT_SALT: Final = 1000
#: Held-out seed blocks of the confirmation (the robustness study's count).
CONFIRM_BLOCKS: Final = 20
#: Samplers by name.
SAMPLERS: Final = ("tpe", "cmaes")
#: How many of each fit's best trials the report lists.
TOP: Final = 10


@dataclass(frozen=True)
class FitSpec:
    """One fit: its name, the factors it searches, the point giving every other factor's
    value, and the target rows' systems it compares (``None``: every row)."""

    name: str
    factors: tuple[Factor, ...]
    fixed: Point
    systems: tuple[str, ...] | None


def storage_url(path: Path) -> str:
    """The SQLite URL of the trials' storage ``path`` (characters a URL would read otherwise
    are refused)."""
    text = str(path.resolve())
    if any(c in text for c in "?#%"):
        raise ConfigError(f"fit storage {text!r}: the path must not contain ?, # or %")
    return f"sqlite:///{text}"


def _suggest(trial: Any, factors: Sequence[Factor]) -> dict[str, float | str]:
    """The trial's values of ``factors`` (define-by-run: a factor whose condition fails is
    not suggested, so the sampler does not spend itself on an inert dimension)."""
    values: dict[str, float | str] = {}
    for f in factors:
        if f.applies is not None:
            name, level = f.applies
            current = values.get(name)
            needed = ("progress", "progress_turn") if level == "progress" else (level,)
            if current is not None and current not in needed:
                continue
        if f.categorical:
            values[f.name] = trial.suggest_categorical(f.name, list(f.levels))
        elif f.integer:
            values[f.name] = float(trial.suggest_int(f.name, int(f.low), int(f.high)))
        else:
            values[f.name] = trial.suggest_float(f.name, f.low, f.high, log=f.log)
    return values


def _point(spec: FitSpec, params: Mapping[str, Any]) -> Point:
    return spec.fixed.with_values({k: v for k, v in params.items()})


def _sampler(optuna: Any, kind: str, seed: int, trials: int) -> Any:
    if kind == "tpe":
        return optuna.samplers.TPESampler(seed=seed, n_startup_trials=max(4, min(16, trials // 4)))
    if kind == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    raise ConfigError(f"sampler: must be one of {', '.join(SAMPLERS)}, got {kind!r}")


def run_fit(
    spec: FitSpec,
    target: pd.DataFrame,
    backend: Backend,
    store: ResultStore,
    storage: str,
    *,
    trials: int = FIT_TRIALS,
    batch: int = FIT_BATCH,
    sampler: str = "tpe",
    seed: int = 0,
    protocol: Protocol | None = None,
    scale: Mapping[tuple[str, str], float] | None = None,
    rungs: Sequence[int] = RUNGS,
    engine: Any = None,
    threads: int | None = None,
    progress: bool = False,
    on_batch: Callable[[int], None] | None = None,
) -> Any:
    """Run (or resume) the fit ``spec`` to ``trials`` trials in the Optuna ``storage`` and
    return its study (module docstring); ``scale``: the distance's yardstick
    (:func:`~idiorust.stats.distance.reference_scale`; default: each trial's own runs)."""
    optuna = fit_extra()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    check_count("trials", trials, 100_000)
    check_count("batch", batch, 10_000)
    study = optuna.create_study(
        study_name=f"fit-{spec.name}",
        storage=storage,
        direction="minimize",
        sampler=_sampler(optuna, sampler, seed, trials),
        pruner=optuna.pruners.SuccessiveHalvingPruner(
            min_resource=rungs[0], reduction_factor=2, min_early_stopping_rate=0
        ),
        load_if_exists=True,
    )
    state = optuna.trial.TrialState

    def evaluate(batch_trials: list[Any]) -> None:
        if not batch_trials:
            return
        points = [_point(spec, t.params) for t in batch_trials]
        reached = {t.number: max(_steps(study, t.number), default=0) for t in batch_trials}
        alive = list(range(len(batch_trials)))
        last: dict[int, float] = {}
        for k, rung in enumerate(rungs):
            todo = [i for i in alive if reached[batch_trials[i].number] < rung]
            if todo:
                got = protocol_frames(
                    [points[i] for i in todo],
                    range(rung),
                    backend,
                    store,
                    protocol=protocol,
                    name=f"fit-{spec.name}",
                    engine=engine,
                    threads=threads,
                    progress=progress,
                )
                for j, i in enumerate(todo):
                    frame = pd.concat([got.frames[(j, b)] for b in range(rung)], ignore_index=True)
                    value = distance(frame, target, systems=spec.systems, scale=scale).value
                    batch_trials[i].report(value, rung)
                    last[i] = value
            for i in alive:
                if i not in last:
                    last[i] = _value_at(study, batch_trials[i].number, rung)
            if k + 1 < len(rungs):
                keep = []
                for i in alive:
                    if batch_trials[i].should_prune():
                        study.tell(batch_trials[i], state=state.PRUNED)
                    else:
                        keep.append(i)
                alive = keep
        for i in alive:
            study.tell(batch_trials[i], last[i])

    # Trials asked before a kill: finished, not asked again.
    running = [
        optuna.trial.Trial(study, t._trial_id)
        for t in study.get_trials(deepcopy=False, states=(state.RUNNING,))
    ]
    evaluate(running)
    while True:
        asked = len(study.get_trials(deepcopy=False))
        if asked >= trials:
            break
        new = []
        for _ in range(min(batch, trials - asked)):
            t = study.ask()
            _suggest(t, spec.factors)
            new.append(t)
        evaluate(new)
        if on_batch is not None:
            on_batch(len(study.get_trials(deepcopy=False)))
    return study


def _steps(study: Any, number: int) -> list[int]:
    return [int(s) for s in study.get_trials(deepcopy=False)[number].intermediate_values]


def _value_at(study: Any, number: int, step: int) -> float:
    return float(study.get_trials(deepcopy=False)[number].intermediate_values[step])


def _trials_frame(fit: str, study: Any, spec: FitSpec) -> pd.DataFrame:
    rows = []
    for t in study.get_trials(deepcopy=False):
        steps = sorted(t.intermediate_values)
        value = (
            t.value
            if t.value is not None
            else (t.intermediate_values[steps[-1]] if steps else math.nan)
        )
        point = _point(spec, t.params)
        rows.append(
            {
                "fit": fit,
                "number": t.number,
                "state": t.state.name,
                "value": float(value),
                "blocks": steps[-1] if steps else 0,
                **{f.name: point.values[f.name] for f in FACTORS},
            }
        )
    return pd.DataFrame(rows)


def _best(study: Any, spec: FitSpec) -> Point | None:
    done = [t for t in study.get_trials(deepcopy=False) if t.value is not None]
    if not done:
        return None
    best = min(done, key=lambda t: (t.value, t.number))
    return _point(spec, best.params)


def _confirm(
    point: Point,
    backend: Backend,
    store: ResultStore,
    protocol: Protocol,
    blocks: int,
    o: StudyOptions,
) -> tuple[pd.DataFrame, pd.DataFrame, list[pd.DataFrame]]:
    """Findings 1-8 and the claims at ``point`` on the held-out blocks."""
    salts = range(HELD_OUT_SALT, HELD_OUT_SALT + blocks)
    got = protocol_frames(
        [point],
        salts,
        backend,
        store,
        protocol=protocol,
        name="fit-confirm",
        engine=o.engine,
        threads=o.threads,
        progress=o.progress,
    )
    raw = [got.frames[(0, s)].assign(block=k) for k, s in enumerate(salts)]
    frames = [protocol_frame(f) for f in raw]
    findings = robustness(
        frames, verdicts=block_verdicts(frames), n_resamples=o.n_resamples, seed=o.seed
    )
    per_block = pd.concat([stats.add_fitness(f) for f in frames], ignore_index=True)
    pooled = stats.add_fitness(pd.concat(frames, ignore_index=True)).assign(block="pooled")
    kw = {"unit": "block", "n_resamples": o.n_resamples, "seed": o.seed}
    effects_blocks = claim_effects(per_block, **kw)  # type: ignore[arg-type]
    effects_pooled = claim_effects(pooled, **kw)  # type: ignore[arg-type]
    claims = claim_labels(effects_blocks, effects_pooled).rename(
        columns={
            "pooled_p_student": "p_student",
            "pooled_p_welch": "p_welch",
            "pooled_verdict_means": "verdict_means",
        }
    )
    return findings, claims, raw


def fit_study(
    backend: Backend,
    out: str | Path,
    *,
    fits: tuple[str, ...] = FIT_NAMES,
    trials: int = FIT_TRIALS,
    factors: tuple[str, ...] | None = None,
    target: str | None = None,
    sampler: str = "tpe",
    size: int = 12,
    confirm_blocks: int = CONFIRM_BLOCKS,
    options: StudyOptions = DEFAULT_OPTIONS,
) -> StudyResult:
    """Run the fits named in ``fits`` (:data:`FITS`) over ``factors`` (default: all), each to
    ``trials`` trials, confirm each best point on ``confirm_blocks`` held-out blocks and the
    documented model beside them, and write ``OUT/study/fit``: ``factors.csv``,
    ``trials.csv``, ``top.csv``, ``table5-FIT.csv`` (the best point's Table 5 beside the
    target, on its trial blocks), ``confirmation.csv`` (findings 1-8), ``claims.csv``,
    ``history.png``, ``parallel-FIT.png``, ``meta.json`` and ``report.md``."""
    o = study_options(options, "fit")
    fit_extra()
    known = [name for name, _, _ in FITS]
    bad = [f for f in fits if f not in known]
    if bad or not fits:
        raise ConfigError(
            f"fits: must be names among {', '.join(known)}, got {', '.join(bad) or 'none'}"
        )
    chosen = select_factors(factors, "factors") if factors is not None else FACTORS
    check_count("confirm_blocks", confirm_blocks, 1_000)
    check_count("trials", trials, 100_000)
    goal = paper_target() if target is None else read_target(target)
    protocol = Protocol(size=size, extra=target_extra(goal), base=o.params)
    directory = section_dir(out, "fit")
    storage = storage_url(output_path(out, "fit.sqlite"))
    write = SectionWriter(directory)
    trial_frames, top_frames, confirmations, claim_frames = [], [], [], []
    best: dict[str, Point] = {}
    summary: list[dict[str, Any]] = []
    with ResultStore(output_path(out, "results.sqlite")) as store:
        before = len(store)
        # The documented model on the held-out blocks: what every fitted point is held against.
        default_findings, default_claims, frames = _confirm(
            Point({}), backend, store, protocol, confirm_blocks, o
        )
        default_runs = pd.concat(frames, ignore_index=True)
        # The distance's yardstick: the documented model on the trials' blocks.
        scale, _ = documented_scale(
            range(RUNGS[-1]),
            backend,
            store,
            protocol=protocol,
            name="fit",
            engine=o.engine,
            threads=o.threads,
        )
        for name, scope, systems in FITS:
            if name not in fits:
                continue
            free = tuple(f for f in chosen if scope is None or f.scope == scope)
            fixed = best.get("shared", Point({})) if name == "own" else Point({})
            if not free:
                summary.append({"fit": name, "note": "no factor of its scope was chosen"})
                continue
            spec = FitSpec(name, free, fixed, systems)
            study = run_fit(
                spec,
                goal,
                backend,
                store,
                storage,
                trials=trials,
                sampler=sampler,
                seed=o.seed,
                protocol=protocol,
                scale=scale,
                engine=o.engine,
                threads=o.threads,
                progress=o.progress,
            )
            frame = _trials_frame(name, study, spec)
            trial_frames.append(frame)
            point = _best(study, spec)
            if point is None:
                summary.append({"fit": name, "note": "no trial completed"})
                continue
            best[name] = point
            done = frame[frame["state"] == "COMPLETE"].sort_values(["value", "number"])
            top_frames.append(done.head(TOP))
            blocks = range(RUNGS[-1])
            got = protocol_frames(
                [point],
                blocks,
                backend,
                store,
                protocol=protocol,
                name=f"fit-{name}",
                engine=o.engine,
                threads=o.threads,
            )
            runs = pd.concat([got.frames[(0, b)] for b in blocks], ignore_index=True)
            fitted = distance(runs, goal, systems=systems, scale=scale)
            write.csv(f"table5-{name}", _beside(stats.table5(runs), goal))
            findings, claims, raw = _confirm(point, backend, store, protocol, confirm_blocks, o)
            held = distance(pd.concat(raw, ignore_index=True), goal, systems=systems, scale=scale)
            confirmations.append(findings.assign(point=name))
            claim_frames.append(claims.assign(point=name))
            summary.append(
                {
                    "fit": name,
                    "trials": len(frame),
                    "complete": int((frame["state"] == "COMPLETE").sum()),
                    "distance": fitted.value,
                    "rms_z": fitted.rms_z,
                    "rank": fitted.rank,
                    "held_out_distance": held.value,
                    "held_out_distance_all": distance(
                        pd.concat(raw, ignore_index=True), goal, scale=scale
                    ).value,
                    "default_held_out_distance": distance(
                        default_runs, goal, systems=systems, scale=scale
                    ).value,
                    "point": point.text(free),
                    "overrides": point.overrides(),
                }
            )
        confirmations.append(default_findings.assign(point="defaults"))
        claim_frames.append(default_claims.assign(point="defaults"))
        executed = len(store) - before
    default_distance = distance(default_runs, goal, scale=scale)
    trials_all = pd.concat(trial_frames, ignore_index=True) if trial_frames else pd.DataFrame()
    write.csv(
        "factors",
        pd.DataFrame(factor_table(), columns=list(FACTOR_COLUMNS)),
    )
    write.csv("trials", trials_all)
    write.csv("top", pd.concat(top_frames, ignore_index=True) if top_frames else pd.DataFrame())
    confirmation = pd.concat(confirmations, ignore_index=True)
    write.csv("confirmation", confirmation)
    claims_all = pd.concat(claim_frames, ignore_index=True)
    write.csv("claims", claims_all)
    meta = section_meta(
        "fit",
        o.params,
        fits=list(fits),
        trials=trials,
        factors=[f.name for f in chosen],
        target="paper" if target is None else str(target),
        sampler=sampler,
        size=size,
        rungs=list(RUNGS),
        held_out_salt=HELD_OUT_SALT,
        confirm_blocks=confirm_blocks,
        seed=o.seed,
        summary=summary,
        default_distance=default_distance.value,
        runs_executed=executed,
    )
    write.json("meta", meta)
    if "joint" in best:
        write.json(
            "paper-fit",
            {"overrides": best["joint"].overrides(), "point": dict(best["joint"].values)},
        )
    pictures: list[str] = []
    if o.make_plots and len(trials_all):
        pictures.append(
            write.figure("history", plots.history_figure(trials_all, "distance per trial"))
        )
        for name in pd.unique(trials_all["fit"]):
            rows = trials_all[(trials_all["fit"] == name) & (trials_all["state"] == "COMPLETE")]
            spec_factors = [
                f for f in chosen if f.name in rows.columns and rows[f.name].nunique() > 1
            ]
            if len(rows) and spec_factors:
                axes: list[tuple[str, Any]] = [
                    (f.name, f.levels if f.categorical else (f.low, f.high, f.log))
                    for f in spec_factors
                ]
                pictures.append(write.figure(f"parallel-{name}", plots.parallel_figure(rows, axes)))
    write.report(
        _report(
            meta, summary, trials_all, confirmation, claims_all, default_distance.value, pictures
        )
    )
    return StudyResult("fit", directory, write.tables, write.files, executed, 0, meta)


def _beside(table: pd.DataFrame, target: pd.DataFrame) -> pd.DataFrame:
    """Our Table 5 with the target's values beside (``<metric>_target``)."""
    t = target.rename(
        columns={c: f"{c}_target" for c in target.columns if c not in ("world", "system")}
    )
    return table.merge(t, on=["world", "system"], how="left")


def _label(confirmation: pd.DataFrame, point: str, finding: int) -> str:
    rows = confirmation[(confirmation["point"] == point) & (confirmation["finding"] == finding)]
    return "; ".join(f"{r.world}: {r.label}" for r in rows.itertuples(index=False)) or "-"


def _report(
    meta: Mapping[str, Any],
    summary: Sequence[Mapping[str, Any]],
    trials: pd.DataFrame,
    confirmation: pd.DataFrame,
    claims: pd.DataFrame,
    default_distance: float,
    pictures: Sequence[str],
) -> list[str]:
    points = [s["fit"] for s in summary if "distance" in s] + ["defaults"]
    answer = _answer(confirmation, summary, default_distance)
    lines = [
        "# Calibration: could any reconstruction reproduce the paper?",
        "",
        f"**Answer.** {answer}",
        "",
        f"Target: {meta['target']}. Each fit ran {meta['trials']} trials ({meta['sampler']}, "
        f"seed {meta['seed']}) with successive halving over {', '.join(map(str, meta['rungs']))} "
        f"seed blocks of the paper's protocol ({meta['size']} runs per system and world); the "
        f"best point of each was then run on {meta['confirm_blocks']} held-out blocks (seed "
        f"salts from {meta['held_out_salt']}), where the findings are labelled as in the "
        "robustness study. Distance: docs/fit.md (about 1 is a redraw of the target).",
        "",
        "## The fits",
        "",
        md_table(
            [
                "fit",
                "trials (complete)",
                "distance",
                "rms z",
                "rank term",
                "held out",
                "documented model, held out",
                "best point",
            ],
            [
                [
                    str(s["fit"]),
                    f"{s['trials']} ({s['complete']})",
                    f"{s['distance']:.3g}",
                    f"{s['rms_z']:.3g}",
                    f"{s['rank']:.3g}",
                    f"{s['held_out_distance']:.3g}",
                    f"{s['default_held_out_distance']:.3g}",
                    str(s["point"]),
                ]
                if "distance" in s
                else [str(s["fit"]), "-", "-", "-", "-", "-", "-", str(s["note"])]
                for s in summary
            ],
        ),
        "",
        "*distance*: the best trial's, on its 4 trial blocks, over the fit's rows; *held out*: "
        "the same point on the held-out blocks, beside the documented model's there. "
        f"The documented model's distance over every row, held out: {default_distance:.3g}.",
        "",
        "## Held-out confirmation: findings 1-8",
        "",
        md_table(
            ["finding", *points],
            [[str(n), *(_label(confirmation, p, n) for p in points)] for n in range(1, 9)],
        ),
        "",
        "## Claims, on means and on ranks",
        "",
        "Each claim pooled over the held-out blocks: the rank verdict (one-tailed Mann-Whitney, "
        "with A12) and the means verdict (the paper's one-tailed Student's t; Welch's p "
        "beside), each at the paper's 99%. *Disagree* marks where they differ.",
        "",
    ]
    rows = []
    for r in claims.itertuples(index=False):
        disagree = str(r.pooled_verdict) != str(r.verdict_means)
        rows.append(
            [
                str(r.point),
                str(r.claim),
                str(r.world),
                f"{r.pooled_a12:.2f}",
                str(r.pooled_verdict),
                f"{r.p_student:.3g}",
                f"{r.p_welch:.3g}",
                str(r.verdict_means),
                str(r.label),
                "disagree" if disagree else "",
            ]
        )
    lines += [
        md_table(
            [
                "point",
                "claim",
                "world",
                "A12",
                "ranks",
                "Student p",
                "Welch p",
                "means",
                "label",
                "",
            ],
            rows,
        ),
        "",
    ]
    if len(trials):
        lines += ["## Top points", ""]
        for fit in pd.unique(trials["fit"]):
            rows_fit = trials[(trials["fit"] == fit) & (trials["state"] == "COMPLETE")]
            rows_fit = rows_fit.sort_values(["value", "number"]).head(TOP)
            names = [f.name for f in FACTORS if rows_fit[f.name].nunique() > 1 or fit != "own"]
            lines += [
                f"### {fit}",
                "",
                md_table(
                    ["trial", "distance", "settings"],
                    [
                        [
                            str(r["number"]),
                            f"{r['value']:.3g}",
                            ", ".join(f"{n}={_short(r[n])}" for n in names),
                        ]
                        for _, r in rows_fit.iterrows()
                    ],
                ),
                "",
            ]
    for picture in pictures:
        lines += [f"![{picture}]({picture})", ""]
    lines += [
        f"Runs executed: {meta['runs_executed']}; model version {meta['model_version']}, "
        f"key version {meta['key_version']}."
    ]
    return lines


def _short(value: object) -> str:
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def _answer(
    confirmation: pd.DataFrame, summary: Sequence[Mapping[str, Any]], default: float
) -> str:
    fitted = [s for s in summary if "distance" in s]
    holding = []
    for s in fitted:
        rows = confirmation[
            (confirmation["point"] == s["fit"]) & confirmation["finding"].isin([1, 5])
        ]
        if len(rows) and (rows["label"] == "robust").all():
            holding.append(str(s["fit"]))
    closest = min(fitted, key=lambda s: s["held_out_distance_all"]) if fitted else None
    if closest is None:
        near = "no fit completed"
    else:
        near = (
            f"the closest point to the whole table (the {closest['fit']} fit's) is at distance "
            f"{closest['held_out_distance_all']:.3g} on held-out seeds, the documented model at "
            f"{default:.3g}"
        )
    if holding:
        fits = ", ".join(holding)
        return f"Yes: findings 1 and 5 are robust at the {fits} fit's best point; {near}."
    return f"No point the fits found makes findings 1 and 5 hold on held-out seeds; {near}."
