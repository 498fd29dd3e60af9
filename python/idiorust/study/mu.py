"""The stall mu study behind ``idiorust study mu``: where is R7-R9's optimal stall mu rate?

R7, R8 and R9 draw an alternative to alpha at the stall mu rate when stalled (antigen 5 or 6
now or at the previous iteration) and at the free mu rate otherwise (Table 4, percent). The
paper's discussion asks for "the optimal value" of the stall mu rate. :func:`mu_optimum_study`
sweeps ``mu_stall`` for each system (:class:`~idiorust.plan.sweep.SweepSpec`, run by
:func:`~idiorust.runs.sweep_runner.run_sweep` into ``OUT/results.sqlite``, so a rerun resumes),
with the free mu rate either

* ``"fixed"``: the system's own Table 4 rate (the native default), or
* ``"tied"``: chosen per cell so that the overall mu rate stays at the paper's target
  (:data:`~idiorust.paper.TARGET_MU`, 20 %) given the stall share measured from the system's
  runs at its default rates (:func:`stall_regime_share`, :func:`tied_mu_free`),

computes F with one phi over all the study's swept runs of the world (so F is comparable
across cells and systems), and locates the optimum with :func:`idiorust.stats.optimum.optimum`
(bootstrap interval of the argmin, the cells not distinguishable from it). It writes
``OUT/study/mu/``: ``cells.csv``, ``optimum.csv``, ``runs.csv``, ``meta.json``,
``report.md`` and ``mu-optimum.png``. Definitions: ``docs/optimum.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np
import pandas as pd

from idiorust._utils.files import output_dir, output_path
from idiorust._utils.markdown import cell, interval, md_table
from idiorust._utils.progress import Progress
from idiorust.engines.backend import Backend
from idiorust.engines.local import Engine
from idiorust.errors import ConfigError
from idiorust.paper import TARGET_MU
from idiorust.plan.plans import Params, RunRequest, crn_seed, split_runs
from idiorust.plan.sweep import SweepSpec, parse_values
from idiorust.runs.runner import execute_requests
from idiorust.runs.store import ResultStore
from idiorust.runs.sweep_runner import run_sweep
from idiorust.stats import tables as stats
from idiorust.stats.common import check_count
from idiorust.stats.optimum import cell_means, optimum
from idiorust.study.options import DEFAULT_OPTIONS, MAX_RUNS, StudyOptions, study_options
from idiorust.study.sections import SectionWriter, StudyResult, section_meta, section_path
from idiorust.summary import SUMMARY_FIELDS, Summary
from idiorust.systems import STALL_MU_THEORETICAL, STALL_SYSTEMS
from idiorust.viz import plots

__all__ = [
    "DEFAULT_MU_STALL",
    "FREE_MODES",
    "MU_RUNS",
    "MU_SECTION",
    "MU_SYSTEMS",
    "RM_FORMS",
    "RM_MU_STALL",
    "RM_SECTION",
    "RM_WEIGHTS",
    "RM_WEIGHT_VALUES",
    "mu_optimum_study",
    "mu_section_path",
    "rm_optimum_study",
    "stall_regime_share",
    "tied_mu_free",
]

#: The section's name: its files go to ``OUT/study/mu``.
MU_SECTION: Final = "mu"
#: The systems that have a stall mu rate.
MU_SYSTEMS: Final = STALL_SYSTEMS
#: The swept stall mu rates by default: 0, 5, ..., 100 percent.
DEFAULT_MU_STALL: Final = tuple(float(v) for v in range(0, 101, 5))
#: The section of RM's optimum: its files go to ``OUT/study/rm``.
RM_SECTION: Final = "rm"
#: RM's forms whose stall mu optimum is compared: as built (every weight at its default), and
#: without memory and similarity (their weights 0: the alternative drawn by S1 alone, as R7-R9
#: draw it but with RM's weighting of S1), so the optimum's move is what those two add.
RM_FORMS: Final[tuple[tuple[str, Mapping[str, float]], ...]] = (
    ("RM", {}),
    ("RM without memory and similarity", {"memory_weight": 0.0, "similarity_weight": 0.0}),
)
#: RM's stall mu rates swept by default: 0, 10, ..., 100 percent.
RM_MU_STALL: Final = tuple(float(v) for v in range(0, 101, 10))
#: RM's weights swept one at a time (the others at their defaults).
RM_WEIGHTS: Final = ("memory_weight", "match_weight", "similarity_weight")
#: The weights' values by default (the default, 1, among them).
RM_WEIGHT_VALUES: Final = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0)
#: Runs per cell by default (split over the paratopes).
MU_RUNS: Final = 48
#: How the free mu rate is set in each cell.
FREE_MODES: Final = ("fixed", "tied")
#: The tied free mu rate is rounded to this many decimals (percent), so cell labels and store
#: keys stay readable.
TIED_DECIMALS: Final = 2


def mu_section_path(out: str | Path) -> Path:
    """``OUT/study/mu`` (not created)."""
    return section_path(out, MU_SECTION)


def stall_regime_share(runs: pd.DataFrame) -> float:
    """The share of iterations in R7-R9's stall condition (stalled now or at the previous
    iteration), as a fraction: the mean over runs of
    ``(stalled_iterations + sigma) / iterations``. Each stall episode (``sigma`` counts them)
    is followed by one free iteration that still counts as stalled, except an episode that
    lasts to the run's last iteration, so a run's share is exact, or one iteration too many
    when it ends stalled. The mean over runs, as the cells' mu rate is averaged."""
    missing = [c for c in ("stalled_iterations", "sigma", "iterations") if c not in runs.columns]
    if missing:
        raise ConfigError(f"stall_regime_share: missing column(s) {', '.join(missing)}")
    if runs.empty:
        raise ConfigError("stall_regime_share: no runs")
    iterations = runs["iterations"].to_numpy(dtype=float)
    if (iterations <= 0).any():
        raise ConfigError("stall_regime_share: a run with no iterations")
    recent = runs["stalled_iterations"].to_numpy(dtype=float) + runs["sigma"].to_numpy(float)
    return float(np.mean(np.minimum(recent, iterations) / iterations))


def tied_mu_free(mu_stall: float, share: float, target: float = TARGET_MU) -> tuple[float, bool]:
    """The free mu rate (percent) that makes the overall rate ``share * mu_stall + (1 -
    share) * mu_free`` equal ``target``: ``(target - share * mu_stall) / (1 - share)``,
    clipped to [0, 100] and rounded to :data:`TIED_DECIMALS`; the flag says whether the
    target is met (False when clipped). ``share`` is :func:`stall_regime_share`'s."""
    if not 0.0 <= share < 1.0 or not math.isfinite(share):
        raise ConfigError(
            f"tied mu_free: the stall share must be in [0, 1), got {share!r} (a system always "
            "stalled has no free iterations to tie)"
        )
    raw = (target - share * mu_stall) / (1.0 - share)
    value = round(min(100.0, max(0.0, raw)), TIED_DECIMALS)
    return value, 0.0 <= raw <= 100.0


class _SharedProgress(Progress):
    """One bar over several sweeps: the sweeps' closes are ignored until :meth:`finish`."""

    def close(self) -> None:
        pass

    def finish(self) -> None:
        super().close()


def _mu_values(mu_stall: Sequence[float] | str) -> tuple[float, ...]:
    if isinstance(mu_stall, str):
        values = parse_values(mu_stall, "mu_stall")
    else:
        try:
            values = tuple(float(v) for v in mu_stall)
        except (TypeError, ValueError):
            raise ConfigError(f"mu_stall: not a sequence of numbers: {mu_stall!r}") from None
    if len(values) < 2:
        raise ConfigError(f"mu_stall: an optimum needs at least two values, got {list(values)}")
    if len(set(values)) != len(values):
        raise ConfigError(f"mu_stall: duplicate values in {list(values)}")
    return tuple(sorted(values))


def _check(
    systems: Sequence[str], free: str, runs: int, params: Params | None
) -> tuple[tuple[str, ...], Params]:
    if isinstance(systems, str):
        systems = tuple(s.strip() for s in systems.split(",") if s.strip())
    chosen = tuple(systems)
    if not chosen:
        raise ConfigError("systems: give at least one of R7, R8, R9")
    other = [s for s in chosen if s not in MU_SYSTEMS]
    if other:
        raise ConfigError(
            f"systems: {', '.join(map(repr, other))} have no stall mu rate (only "
            f"{', '.join(MU_SYSTEMS)})"
        )
    if len(set(chosen)) != len(chosen):
        raise ConfigError(f"systems: a system named twice in {list(chosen)}")
    if free not in FREE_MODES:
        raise ConfigError(f"free: must be one of {', '.join(FREE_MODES)}, got {free!r}")
    check_count("runs (per cell)", runs, MAX_RUNS)
    base = params if params is not None else Params()
    if not isinstance(base, Params):
        raise ConfigError("params must be a Params")
    for name in ("mu_stall", "mu_free"):
        if getattr(base, name) is not None:
            raise ConfigError(
                f"params.{name} = {getattr(base, name):g}: the study sets it (mu_stall is "
                "swept; mu_free follows free='fixed' or 'tied')"
            )
    return chosen, base


def _default_runs(
    backend: Backend,
    store: ResultStore,
    *,
    system: str,
    maze: str,
    world: str,
    runs: int,
    paratopes: Sequence[str],
    params: Params,
    seed_salt: int,
    engine: Engine | None,
    threads: int | None,
) -> tuple[pd.DataFrame, int, int]:
    """The system at its default (Table 4) rates with the cells' seeds: the runs whose stall
    share ties the free mu rate."""
    requests = [
        RunRequest(
            world=world,
            maze=maze,
            system=system,
            paratope=p,
            replicate=k,
            seed=crn_seed(world, p, k, seed_salt),
            params=params,
        )
        for p, n in zip(paratopes, split_runs(runs, len(paratopes)), strict=True)
        for k in range(n)
    ]
    rows: dict[RunRequest, Summary] = {}

    def done(request: RunRequest, key: str, summary: Summary) -> None:
        rows[request] = summary

    executed, reused = execute_requests(
        requests,
        backend,
        store,
        plan=f"study-mu-{system}-{Path(maze).stem}-default",
        engine=engine,
        threads=threads,
        on_done=done,
    )
    frame = pd.DataFrame.from_records(
        [
            {
                "system": r.system,
                "paratope": r.paratope,
                "replicate": r.replicate,
                "seed": r.seed,
                **{name: rows[r].get(name) for name in SUMMARY_FIELDS},
            }
            for r in requests
        ]
    )
    return frame, executed, reused


def _specs(
    system: str,
    values: tuple[float, ...],
    *,
    free: str,
    share: float | None,
    maze: str,
    world: str,
    runs: int,
    paratopes: Sequence[str],
    params: Params,
    seed_salt: int,
) -> list[tuple[SweepSpec, float, bool]]:
    """The sweeps of one system: one over every value (fixed), or one per cell (tied: each
    cell has its own free mu rate, which is not a grid), with each cell's free mu rate
    (NaN: the system's Table 4 rate) and whether the target rate is met."""
    stem = Path(maze).stem
    common: dict[str, Any] = {
        "maze": maze,
        "world": world,
        "runs": runs,
        "paratopes": tuple(paratopes),
        "params": params,
        "seed_salt": seed_salt,
    }
    if free == "fixed":
        spec = SweepSpec(
            system, (("mu_stall", values),), name=f"study-mu-{system}-{stem}-fixed", **common
        )
        return [(spec, math.nan, True)]
    assert share is not None
    out = []
    for v in values:
        mu_free, met = tied_mu_free(v, share)
        spec = SweepSpec(
            system,
            (("mu_stall", (v,)), ("mu_free", (mu_free,))),
            name=f"study-mu-{system}-{stem}-tied-{v:g}",
            **common,
        )
        out.append((spec, mu_free, met))
    return out


_CELL_EXTRAS: Final = (
    ("completed", "completed_pct", 100.0),
    ("T", "T_mean", 1.0),
    ("sigma", "sigma_mean", 1.0),
    ("mu_rate", "mu_pct", 100.0),
    ("mu_rate_stall_recent", "mu_stall_recent_pct", 100.0),
    ("mu_rate_free", "mu_free_pct", 100.0),
    ("stall_regime", "stall_regime_pct", 100.0),
)


def _cell_extras(runs: pd.DataFrame) -> pd.DataFrame:
    frame = runs.assign(
        completed=runs["completed"].astype(float),
        stall_regime=np.minimum(runs["stalled_iterations"] + runs["sigma"], runs["iterations"])
        / runs["iterations"],
    )
    grouped = frame.groupby(["system", "mu_stall"], sort=True)
    out = pd.DataFrame(
        {name: grouped[column].mean() * scale for column, name, scale in _CELL_EXTRAS}
    )
    out["mu_free_set"] = grouped["mu_free_set"].first()
    out["target_met"] = grouped["target_met"].all()
    return out.reset_index().rename(columns={"mu_stall": "value"})


def _figure(
    cells: pd.DataFrame, best: pd.DataFrame, *, title: str, xlabel: str = "stall mu rate (%)"
) -> Any:
    systems = list(pd.unique(cells["system"]))
    fig = plots.new_figure(3.6 * len(systems) + 0.6, 3.4)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.15, top=0.78, wspace=0.08)
    first = None
    for i, system in enumerate(systems):
        ax = fig.add_subplot(1, len(systems), i + 1, sharey=first)
        first = first or ax
        rows = cells[cells["system"] == system]
        row = best[best["system"] == system].iloc[0]
        x = rows["value"].to_numpy(float)
        # the interval is a set of cells: shade each cell's half-gap on both sides, so an
        # interval of one cell still shows
        half = float(np.min(np.diff(x))) / 2.0
        ax.axvspan(row["low"] - half, row["high"] + half, color="tab:orange", alpha=0.18, lw=0)
        y = rows["mean"].to_numpy(float)
        err = np.vstack([y - rows["low"].to_numpy(float), rows["high"].to_numpy(float) - y])
        ax.errorbar(x, y, yerr=err, fmt="-", color="tab:blue", lw=1, capsize=2, zorder=2)
        close = rows["indistinguishable"].to_numpy(bool)
        ax.plot(x[close], y[close], "o", color="tab:blue", ms=4, zorder=3)
        ax.plot(x[~close], y[~close], "o", mfc="white", color="tab:blue", ms=4, zorder=3)
        ax.plot([row["best"]], [row["best_mean"]], "*", color="tab:red", ms=11, zorder=4)
        table4 = STALL_MU_THEORETICAL.get(str(system))
        if table4 is not None:
            ax.axvline(table4, color="grey", ls="--", lw=0.8)
        ax.set_title(
            f"{system}: optimum {row['best']:g} [{row['low']:g}, {row['high']:g}]", fontsize=9
        )
        ax.set_xlim(x.min() - half, x.max() + half)
        ax.set_xlabel(xlabel)
        if i == 0:
            ax.set_ylabel("mean F (95% interval)")
        else:
            ax.tick_params(labelleft=False)
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    return fig


def _changed(params: Mapping[str, Any]) -> str:
    defaults = Params().as_dict()
    changed = {k: v for k, v in params.items() if defaults.get(k) != v}
    if not changed:
        return "the defaults"
    return ", ".join(f"{k} = {v}" for k, v in sorted(changed.items())) + ", the rest default"


def mu_optimum_study(
    backend: Backend,
    out: str | Path,
    *,
    systems: Sequence[str] = MU_SYSTEMS,
    maze: str = "m1",
    world: str = "M1",
    mu_stall: Sequence[float] | str = DEFAULT_MU_STALL,
    free: str = "fixed",
    runs: int = MU_RUNS,
    options: StudyOptions = DEFAULT_OPTIONS,
) -> StudyResult:
    """Sweep the stall mu rate of each of ``systems`` over ``mu_stall`` (values, or a value
    list such as ``"0:100:5"``) on ``maze``, ``runs`` runs per cell split over the
    ``options``' paratopes with the seeds ``crn_seed(world, paratope, k, seed_salt)`` in every
    cell, the free mu rate ``free`` (``"fixed"``: Table 4's; ``"tied"``: :func:`tied_mu_free`
    of the stall share at the default rates), every other parameter from the options' params;
    runs into ``OUT/results.sqlite`` (resuming). F has one phi over all the swept runs; the
    optimum per system and every cell's mean with its interval come from the options'
    ``n_resamples`` bootstrap resamples seeded by their ``seed``. Writes ``OUT/study/mu``:
    ``cells.csv``, ``optimum.csv``, ``runs.csv``, ``meta.json``, ``report.md`` and (the
    options' ``make_plots``) ``mu-optimum.png``."""
    o = study_options(options, MU_SECTION)
    paratopes, seed_salt, engine, threads = o.paratopes, o.seed_salt, o.engine, o.threads
    n_resamples, seed = o.n_resamples, o.seed
    chosen, base = _check(systems, free, runs, o.params)
    values = _mu_values(mu_stall)
    world = str(world)
    backend.load_maze(maze)  # a bad maze fails before anything runs
    for system in chosen:  # every stall rate, paratope and parameter, before anything runs
        _specs(
            system,
            values,
            free="fixed",
            share=None,
            maze=maze,
            world=world,
            runs=runs,
            paratopes=paratopes,
            params=base,
            seed_salt=seed_salt,
        )
    directory = output_dir(mu_section_path(out))
    bar = _SharedProgress(0, enabled=o.progress, unit="cells")
    frames: list[pd.DataFrame] = []
    shares: dict[str, float] = {}
    default_runs = 0
    executed = reused = 0
    try:
        with ResultStore(output_path(out, "results.sqlite")) as store:
            for system in chosen:
                share = None
                if free == "tied":
                    pilot, e, r = _default_runs(
                        backend,
                        store,
                        system=system,
                        maze=maze,
                        world=world,
                        runs=runs,
                        paratopes=paratopes,
                        params=base,
                        seed_salt=seed_salt,
                        engine=engine,
                        threads=threads,
                    )
                    executed, reused, default_runs = executed + e, reused + r, default_runs + e + r
                    share = stall_regime_share(pilot)
                    shares[system] = share
                for spec, mu_free, met in _specs(
                    system,
                    values,
                    free=free,
                    share=share,
                    maze=maze,
                    world=world,
                    runs=runs,
                    paratopes=paratopes,
                    params=base,
                    seed_salt=seed_salt,
                ):
                    frame, e, r = run_sweep(
                        spec, backend, store, engine=engine, threads=threads, progress=bar
                    )
                    executed, reused = executed + e, reused + r
                    frames.append(frame.assign(mu_free_set=mu_free, target_met=met))
    finally:
        bar.finish()
    swept = pd.concat(frames, ignore_index=True)
    swept.insert(0, "world", world)
    swept = swept.drop(columns=["cell"]).assign(free=free)
    fitted = stats.add_fitness(swept)
    phi = float(fitted["phi"].iloc[0])
    boot = {"n_resamples": n_resamples, "seed": seed}
    cells = cell_means(fitted, "mu_stall", "F", by=["system"], **boot)
    cells = cells.merge(_cell_extras(fitted), on=["system", "value"], how="left")
    best = optimum(fitted, parameter="mu_stall", metric="F", by=["system"], **boot)
    table4 = best["system"].map(lambda s: STALL_MU_THEORETICAL.get(str(s), math.nan))
    best["table4_mu_stall"] = table4.astype(float)
    best["table4_in_interval"] = (best["low"] <= table4) & (table4 <= best["high"])
    write = SectionWriter(directory)
    for name, frame in (("cells", cells), ("optimum", best), ("runs", fitted)):
        write.csv(name, frame)
    meta = section_meta(
        MU_SECTION,
        base,
        systems=list(chosen),
        maze=maze,
        world=world,
        mu_stall=list(values),
        free=free,
        target_mu=TARGET_MU,
        stall_share=shares,
        runs_per_cell=runs,
        paratopes=list(paratopes),
        seed_salt=seed_salt,
        phi=phi,
        swept_runs=len(fitted),
        default_runs=default_runs,
        executed=executed,
        reused=reused,
        n_resamples=n_resamples,
        confidence=0.95,
        seed=seed,
    )
    write.json("meta", meta)
    picture = None
    if o.make_plots:
        picture = write.figure("mu-optimum", _figure(cells, best, title=_figure_title(maze, free)))
    write.report(_report(cells, best, meta, picture))
    return StudyResult(MU_SECTION, directory, write.tables, write.files, executed, reused, meta)


def _figure_title(maze: str, free: str) -> str:
    how = "free mu rate of Table 4" if free == "fixed" else f"free mu rate tied to {TARGET_MU:g}%"
    return (
        f"{Path(maze).stem}: mean F against the stall mu rate ({how})\nshaded: the optimum's "
        "95% interval; star: the best cell; open: distinguishable from it; dashed: Table 4"
    )


def _report(
    cells: pd.DataFrame,
    best: pd.DataFrame,
    meta: Mapping[str, Any],
    picture: str | None,
) -> list[str]:
    values = meta["mu_stall"]
    per = split_runs(int(meta["runs_per_cell"]), len(meta["paratopes"]))
    split = ", ".join(f"{n} on {p}" for p, n in zip(meta["paratopes"], per, strict=True))
    if meta["free"] == "fixed":
        free_text = (
            "The free mu rate is each system's own (Table 4's, the native default) in every cell."
        )
    else:
        share_text = ", ".join(f"{s} {100 * v:.1f}%" for s, v in meta["stall_share"].items())
        free_text = (
            f"The free mu rate is tied: in each cell mu_free = (target - s mu_stall) / (1 - s), "
            f"clipped to [0, 100] and rounded to {TIED_DECIMALS} decimals, with target = "
            f"{meta['target_mu']:g}% (the paper's overall rate) "
            f"and s the system's stall share (stalled now or at the previous iteration) "
            f"measured from its {meta['runs_per_cell']} runs at its default rates with the "
            f"same seeds: {share_text}. Cells where the clip applies miss the target "
            "(`target_met` in cells.csv); the realised overall rate is `mu_pct`."
        )
    lines = [
        "# The optimal stall mu rate",
        "",
        f"Systems {', '.join(meta['systems'])} on {meta['maze']} (world {meta['world']}), the "
        f"stall mu rate swept over {len(values)} values ({values[0]:g} to {values[-1]:g}%: "
        f"{', '.join(f'{v:g}' for v in values)}), {meta['runs_per_cell']} runs per cell "
        f"({split}). Seeds: replicate k of paratope p uses crn_seed({meta['world']}, p, k, "
        f"{meta['seed_salt']}) in every cell (common random numbers). {free_text} Other "
        f"parameters: {_changed(meta['params'])}. Runs: {meta['swept_runs']} swept"
        + (f" and {meta['default_runs']} at the default rates" if meta["default_runs"] else "")
        + f"; {meta['executed']} executed now, {meta['reused']} reused from the store.",
        "",
        f"F = (T + phi sigma) / 2 with one phi = {meta['phi']:.4g} (mean T / mean sigma over "
        "every swept run of the world, all systems and cells), so F is comparable across "
        "cells and systems; lower is better. The optimum is the cell with the lowest mean F "
        "(ties: the lowest rate). Its 95% interval is the percentile interval of the argmin's "
        f"location over {meta['n_resamples']} bootstrap resamples (seed {meta['seed']}; the "
        "runs of every cell resampled independently, ties in a resample splitting its vote); "
        "a cell is indistinguishable from the best when it is at least as good in at least "
        "2.5% of the resamples (no correction for the number of cells). Definitions: "
        "docs/optimum.md.",
        "",
        "## The optimum per system",
        "",
    ]
    rows = [
        [*row, f"{r['table4_mu_stall']:g} ({'inside' if r['table4_in_interval'] else 'outside'})"]
        for row, (_, r) in zip(_optimum_rows(best), best.iterrows(), strict=True)
    ]
    lines.append(
        md_table(
            [
                "system",
                "optimal stall mu (%)",
                "95% interval",
                "chosen in (% of resamples)",
                "mean F [95%]",
                "indistinguishable cells",
                "Table 4's rate",
            ],
            rows,
        )
    )
    lines.append("")
    if picture:
        lines += [f"![mean F against the stall mu rate]({picture})", ""]
    lines += ["## The cells", ""]
    head = [
        "system",
        "stall mu",
        "free mu",
        "runs",
        "mean F [95%]",
        "argmin share %",
        "indistinguishable",
        "completed %",
        "mu %",
        "stall mu %",
        "stall share %",
    ]
    body = []
    for _, c in cells.iterrows():
        body.append(
            [
                str(c["system"]),
                f"{c['value']:g}",
                "Table 4"
                if not math.isfinite(float(c["mu_free_set"]))
                else f"{c['mu_free_set']:g}",
                str(int(c["n"])),
                interval(c["mean"], c["low"], c["high"], 1),
                cell(100.0 * c["share"], 1),
                cell(bool(c["indistinguishable"]), 1),
                cell(c["completed_pct"], 1),
                cell(c["mu_pct"], 1),
                cell(c["mu_stall_recent_pct"], 1),
                cell(c["stall_regime_pct"], 1),
            ]
        )
    lines += [
        md_table(head, body),
        "",
        "`mu %`: the realised overall mu rate (mean over runs); `stall mu %`: the rate in "
        "stall (now or at the previous iteration, R7-R9's condition); `stall share %`: the "
        "share of iterations in that condition.",
        "",
        "Files: `optimum.csv` (one row per system), `cells.csv` (one row per system and "
        "stall mu rate), `runs.csv` (every swept run with its F), `meta.json`.",
    ]
    return lines


def _rm_values(values: Sequence[float] | str, name: str) -> tuple[float, ...]:
    out = parse_values(values, name) if isinstance(values, str) else tuple(values)
    try:
        floats = tuple(float(v) for v in out)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: must be numbers, got {list(out)!r}") from None
    if len(floats) < 2 or len(set(floats)) != len(floats):
        raise ConfigError(f"{name}: give at least two distinct values, got {list(floats)}")
    return tuple(sorted(floats))


def rm_optimum_study(
    backend: Backend,
    out: str | Path,
    *,
    maze: str = "m1",
    world: str = "M1",
    mu_stall: Sequence[float] | str = RM_MU_STALL,
    weights: Sequence[str] = RM_WEIGHTS,
    weight_values: Sequence[float] | str = RM_WEIGHT_VALUES,
    runs: int = MU_RUNS,
    options: StudyOptions = DEFAULT_OPTIONS,
) -> StudyResult:
    """RM's optimum (``docs/optimum.md``, "RM"): its stall mu rate swept over ``mu_stall`` in
    each of :data:`RM_FORMS` (so how the optimum moves once memory and similarity are in),
    and each of ``weights`` swept over ``weight_values`` with the others at their defaults;
    ``runs`` runs per cell over the ``options``' paratopes with the seeds of
    :func:`mu_optimum_study` (common random numbers), into ``OUT/results.sqlite``
    (resuming). One phi over all the section's runs; the optimum of each sweep with its
    bootstrap interval. Writes ``OUT/study/rm``: ``mu-cells.csv``, ``mu-optimum.csv``,
    ``weight-cells.csv``, ``weight-optimum.csv``, ``runs.csv``, ``meta.json``, ``report.md``
    and the pictures."""
    o = study_options(options, RM_SECTION)
    paratopes, seed_salt, engine, threads = o.paratopes, o.seed_salt, o.engine, o.threads
    n_resamples, seed = o.n_resamples, o.seed
    _, base = _check(("R8",), "fixed", runs, o.params)  # the shared argument rules
    for name in (*RM_WEIGHTS, "memory_decay"):
        if getattr(base, name) is not None:
            raise ConfigError(f"params.{name}: the RM study sets RM's weights itself")
    values = _rm_values(mu_stall, "mu_stall")
    wvalues = _rm_values(weight_values, "weight_values")
    chosen = tuple(weights)
    unknown = [w for w in chosen if w not in RM_WEIGHTS]
    if unknown or not chosen or len(set(chosen)) != len(chosen):
        raise ConfigError(
            f"weights: distinct names among {', '.join(RM_WEIGHTS)}, got {list(chosen)}"
        )
    backend.load_maze(maze)
    stem = Path(maze).stem
    common: dict[str, Any] = {
        "maze": maze,
        "world": str(world),
        "runs": runs,
        "paratopes": paratopes,
        "seed_salt": seed_salt,
    }
    specs: list[tuple[str, str, str, SweepSpec]] = []  # (part, label, parameter, spec)
    for label, overrides in RM_FORMS:
        spec = SweepSpec(
            "RM",
            (("mu_stall", values),),
            name=f"study-rm-{stem}-mu-{_safe_label(label)}",
            params=base.with_overrides(dict(overrides)),
            **common,
        )
        specs.append(("mu", label, "mu_stall", spec))
    for weight in chosen:
        spec = SweepSpec(
            "RM", ((weight, wvalues),), name=f"study-rm-{stem}-{weight}", params=base, **common
        )
        specs.append(("weight", weight, weight, spec))
    directory = output_dir(section_path(out, RM_SECTION))
    bar = _SharedProgress(0, enabled=o.progress, unit="cells")
    frames = []
    executed = reused = 0
    try:
        with ResultStore(output_path(out, "results.sqlite")) as store:
            for part, label, parameter, spec in specs:
                frame, e, r = run_sweep(
                    spec, backend, store, engine=engine, threads=threads, progress=bar
                )
                executed, reused = executed + e, reused + r
                frames.append(
                    frame.assign(
                        part=part, system=label, parameter=parameter, value=frame[parameter]
                    )
                )
    finally:
        bar.finish()
    swept = pd.concat(frames, ignore_index=True).drop(columns=["cell"])
    swept.insert(0, "world", str(world))
    fitted = stats.add_fitness(swept)
    phi = float(fitted["phi"].iloc[0])
    boot = {"n_resamples": n_resamples, "seed": seed}
    tables: dict[str, pd.DataFrame] = {}
    for part in ("mu", "weight"):
        rows = fitted[fitted["part"] == part]
        tables[f"{part}-cells"] = cell_means(rows, "value", "F", by=["system"], **boot)
        tables[f"{part}-optimum"] = optimum(
            rows, parameter="value", metric="F", by=["system"], **boot
        )
    write = SectionWriter(directory)
    for name, frame in tables.items():
        write.csv(name, frame)
    write.csv("runs", fitted)
    meta = section_meta(
        RM_SECTION,
        base,
        maze=maze,
        world=str(world),
        forms={label: dict(o) for label, o in RM_FORMS},
        mu_stall=list(values),
        weights=list(chosen),
        weight_values=list(wvalues),
        runs_per_cell=runs,
        paratopes=list(paratopes),
        seed_salt=seed_salt,
        phi=phi,
        swept_runs=len(fitted),
        executed=executed,
        reused=reused,
        n_resamples=n_resamples,
        confidence=0.95,
        seed=seed,
    )
    write.json("meta", meta)
    pictures: list[str] = []
    if o.make_plots:
        for part, xlabel in (("mu", "stall mu rate (%)"), ("weight", "weight")):
            fig = _figure(
                tables[f"{part}-cells"],
                tables[f"{part}-optimum"],
                title=f"{stem}: RM's mean F against its "
                + ("stall mu rate" if part == "mu" else "weights (the others at 1)"),
                xlabel=xlabel,
            )
            pictures.append(write.figure(f"rm-{part}", fig))
    write.report(_rm_report(tables, meta, pictures))
    return StudyResult(RM_SECTION, directory, write.tables, write.files, executed, reused, meta)


def _safe_label(label: str) -> str:
    """A label as a sweep-name fragment (lower case, words joined by ``-``)."""
    return "-".join(label.lower().split())


def _optimum_rows(best: pd.DataFrame) -> list[list[str]]:
    return [
        [
            str(r["system"]),
            f"{r['best']:g}",
            f"[{r['low']:g}, {r['high']:g}]",
            cell(100.0 * r["best_share"], 1),
            interval(r["best_mean"], r["best_mean_low"], r["best_mean_high"], 1),
            ", ".join(r["indistinguishable"].split(";")),
        ]
        for _, r in best.iterrows()
    ]


def _rm_report(
    tables: Mapping[str, pd.DataFrame], meta: Mapping[str, Any], pictures: Sequence[str]
) -> list[str]:
    per = split_runs(int(meta["runs_per_cell"]), len(meta["paratopes"]))
    split = ", ".join(f"{n} on {p}" for p, n in zip(meta["paratopes"], per, strict=True))
    head = [
        "sweep",
        "optimum",
        "95% interval",
        "chosen in (%)",
        "mean F [95%]",
        "indistinguishable",
    ]
    bounds = {
        str(r["system"]): (float(r["best"]), float(r["low"]), float(r["high"]))
        for _, r in tables["mu-optimum"].iterrows()
    }
    (full_best, full_low, full_high), (plain_best, plain_low, plain_high) = (
        bounds[label] for label, _ in RM_FORMS
    )
    moved = full_best - plain_best
    overlap = full_low <= plain_high and plain_low <= full_high
    lines = [
        "# RM's optimum: its stall mu rate with and without memory and similarity, its weights",
        "",
        f"RM on {meta['maze']} (world {meta['world']}), {meta['runs_per_cell']} runs per cell "
        f"({split}), the seeds of `study mu` (common random numbers, salt {meta['seed_salt']}). "
        f"Other parameters: {_changed(meta['params'])}. F = (T + phi sigma) / 2 with one phi = "
        f"{meta['phi']:.4g} over all {meta['swept_runs']} runs of this section; the optimum "
        "is the cell with the lowest mean F, its 95% interval the bootstrap interval of the "
        f"argmin's location ({meta['n_resamples']} resamples, seed {meta['seed']}; "
        "docs/optimum.md). Runs: "
        f"{meta['executed']} executed now, {meta['reused']} reused.",
        "",
        "## The stall mu rate, with and without memory and similarity",
        "",
        md_table(head, _optimum_rows(tables["mu-optimum"])),
        "",
        f"Adding memory and similarity moves the optimal stall mu rate by {moved:+g} points; "
        + (
            "the two intervals overlap, so the move is not resolved at this sample size."
            if overlap
            else "the two intervals do not overlap."
        ),
        "",
        "## The weights, one at a time (the others at their defaults)",
        "",
        md_table(head, _optimum_rows(tables["weight-optimum"])),
        "",
    ]
    for path in pictures:
        lines += [f"![{Path(path).stem}]({Path(path).name})", ""]
    lines += [
        "Files: `mu-optimum.csv`, `mu-cells.csv`, `weight-optimum.csv`, `weight-cells.csv`, "
        "`runs.csv`, `meta.json`.",
    ]
    return lines
