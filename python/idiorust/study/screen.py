"""``idiorust study screen``: Morris elementary effects over the whole factor space
(``docs/fit.md``, "Screening").

SALib draws ``trajectories`` Morris trajectories on a ``levels``-level grid of the unit cube,
one coordinate per factor (:data:`~idiorust.study.factors.FACTORS`; a coordinate maps to a
level or a number by :meth:`~idiorust.study.factors.Factor.from_unit`). Each point runs the
paper's protocol in ``blocks`` disjoint seed blocks (:func:`~idiorust.study.points.
protocol_frames`) and gives, per block, the outputs of :data:`OUTPUTS`. mu* and sigma of each
factor's elementary effects, with SALib's bootstrap interval of mu*, are computed on the mean
over the blocks. The noise floor is the mu* an inert factor would show from the blocks'
spread alone: a factor is *influential* only when the lower end of its mu* interval is above it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np
import pandas as pd

from idiorust._utils.files import output_path
from idiorust._utils.markdown import md_table
from idiorust.engines.backend import Backend
from idiorust.errors import ConfigError
from idiorust.runs.store import ResultStore
from idiorust.stats import inference
from idiorust.stats.common import check_count
from idiorust.stats.distance import distance, paper_target, read_target
from idiorust.stats.tables import add_fitness, world_fitness
from idiorust.study.factors import FACTOR_COLUMNS, FACTORS, Factor, Point, factor_table
from idiorust.study.options import DEFAULT_OPTIONS, StudyOptions, study_options
from idiorust.study.points import Protocol, documented_scale, protocol_frames
from idiorust.study.sections import SectionWriter, StudyResult, section_dir, section_meta
from idiorust.viz import plots

__all__ = [
    "OUTPUTS",
    "fit_extra",
    "morris_points",
    "morris_table",
    "point_outputs",
    "screen_study",
    "target_extra",
]

#: The screened outputs: (name, what it is).
OUTPUTS: Final = (
    ("distance", "the distance to the target (docs/fit.md)"),
    ("a12_M1", "A12 of F, I_D against R8, in M1 (below 0.5: I_D better)"),
    ("a12_M2", "A12 of F, I_D against R8, in M2"),
    ("ID_T", "I_D's mean T in M1, s"),
    ("phi", "phi of M1"),
)
#: The screen's defaults: Morris trajectories, grid levels, seed blocks per point.
SCREEN_TRAJECTORIES: Final = 20
SCREEN_LEVELS: Final = 4
SCREEN_BLOCKS: Final = 2
#: The most trajectories a screen runs.
MAX_TRAJECTORIES: Final = 1_000
#: Points run in one batch (a few trajectories: the store keeps what is done).
_CHUNK: Final = 96


def fit_extra() -> Any:
    """SALib and Optuna (the ``fit`` extra), or a :class:`~idiorust.errors.ConfigError`
    saying how to install them."""
    try:
        import optuna
        import SALib  # type: ignore[import-untyped]  # noqa: F401
    except ImportError as exc:
        raise ConfigError(
            f"study screen and study fit need the fit extra ({exc.name} is missing): "
            "pip install 'idiorust[fit]'"
        ) from None
    return optuna


def _problem(factors: Sequence[Factor]) -> dict[str, Any]:
    return {
        "num_vars": len(factors),
        "names": [f.name for f in factors],
        "bounds": [[0.0, 1.0]] * len(factors),
    }


def morris_points(
    factors: Sequence[Factor], trajectories: int, levels: int, seed: int
) -> np.ndarray:
    """SALib's Morris sample of the unit cube: ``trajectories * (len(factors) + 1)`` rows."""
    fit_extra()
    from SALib.sample import morris as morris_sample  # type: ignore[import-untyped]

    check_count("trajectories", trajectories, MAX_TRAJECTORIES)
    if isinstance(levels, bool) or not isinstance(levels, int) or not 2 <= levels <= 64:
        raise ConfigError(f"levels: must be an int in [2, 64], got {levels!r}")
    x: np.ndarray = morris_sample.sample(
        _problem(factors), trajectories, num_levels=levels, seed=seed
    )
    return x


def morris_table(
    names: Sequence[str],
    x: np.ndarray,
    y: np.ndarray,
    *,
    levels: int,
    n_resamples: int,
    seed: int,
) -> pd.DataFrame:
    """mu*, its bootstrap interval (SALib's, at 95%), mu and sigma of each factor's elementary
    effects of the output ``y`` (one row per point of ``x``, one column per seed block: the
    effects are of the blocks' mean), the noise floor and whether the factor is influential.

    The noise floor: with ``s^2`` the mean over points of the blocks' variance and ``B``
    blocks, an elementary effect of an inert factor is the difference of two independent
    means over ``B`` blocks divided by the step ``Delta`` of the grid, so its mu* is
    ``sqrt(2 / pi) * sqrt(2 s^2 / B) / Delta``."""
    fit_extra()
    from SALib.analyze import morris as morris_analyze  # type: ignore[import-untyped]

    y = np.asarray(y, dtype=float)
    if y.ndim != 2 or y.shape[0] != x.shape[0] or y.shape[1] < 2:
        raise ConfigError(f"y: must have one row per point and >= 2 blocks, got {y.shape}")
    mean = y.mean(axis=1)
    ok = np.isfinite(mean)
    if not ok.all():  # a point with an undefined output: its trajectory cannot be used
        mean = np.where(ok, mean, np.nanmean(mean[ok]) if ok.any() else 0.0)
    problem = {"num_vars": len(names), "names": list(names), "bounds": [[0.0, 1.0]] * len(names)}
    res = morris_analyze.analyze(
        problem,
        x,
        mean,
        num_resamples=n_resamples,
        conf_level=0.95,
        num_levels=levels,
        seed=seed,
    )
    delta = levels / (2.0 * (levels - 1))
    spread = np.nanvar(y[ok], axis=1, ddof=1) if ok.any() else np.array([math.nan])
    floor = math.sqrt(2.0 / math.pi) * math.sqrt(2.0 * float(np.nanmean(spread)) / y.shape[1])
    floor /= delta
    mu_star = np.asarray(res["mu_star"], dtype=float)
    conf = np.asarray(res["mu_star_conf"], dtype=float)
    return pd.DataFrame(
        {
            "factor": list(names),
            "mu_star": mu_star,
            "mu_star_low": mu_star - conf,
            "mu_star_high": mu_star + conf,
            "mu": np.asarray(res["mu"], dtype=float),
            "sigma": np.asarray(res["sigma"], dtype=float),
            "noise_floor": floor,
            "influential": (mu_star - conf) > floor,
            "undefined_points": int((~ok).sum()),
        }
    )


def target_extra(target: pd.DataFrame) -> dict[str, tuple[str, ...]]:
    """The systems per world a target publishes (the protocol runs them beside its own)."""
    return {
        str(w): tuple(str(s) for s in rows["system"])
        for w, rows in target.groupby("world", sort=False)
    }


def _f(frame: pd.DataFrame, world: str, system: str) -> np.ndarray:
    rows = frame[(frame["world"] == world) & (frame["system"] == system)]
    return rows["F"].to_numpy(dtype=float)


def point_outputs(
    frame: pd.DataFrame, target: pd.DataFrame, scale: Mapping[tuple[str, str], float]
) -> dict[str, float]:
    """The :data:`OUTPUTS` of one block's runs (the distance with the fixed ``scale``)."""
    runs = add_fitness(frame)
    out: dict[str, float] = {"distance": distance(frame, target, scale=scale).value}
    for world in ("M1", "M2"):
        x, y = _f(runs, world, "ID"), _f(runs, world, "R8")
        out[f"a12_{world}"] = inference.a12(x, y) if x.size and y.size else math.nan
    rows = runs[(runs["world"] == "M1") & (runs["system"] == "ID")]
    out["ID_T"] = float(rows["T"].mean()) if len(rows) else math.nan
    out["phi"] = world_fitness(frame)["M1"].phi
    return out


def screen_study(
    backend: Backend,
    out: str | Path,
    *,
    trajectories: int = SCREEN_TRAJECTORIES,
    levels: int = SCREEN_LEVELS,
    blocks: int = SCREEN_BLOCKS,
    size: int = 12,
    target: str | None = None,
    options: StudyOptions = DEFAULT_OPTIONS,
    on_chunk: Callable[[int, int], None] | None = None,
) -> StudyResult:
    """Screen every factor (module docstring) into ``OUT/study/screen``: ``factors.csv``,
    ``points.csv`` (each point's coordinates, values and per-block outputs), ``morris.csv``
    (:func:`morris_table` per output), ``mu-sigma.png``, ``meta.json`` and ``report.md``.
    The runs go to ``OUT/results.sqlite`` (a killed screen resumes from them). ``target``:
    a CSV in ``table5.csv``'s schema (default: the paper's Table 5)."""
    o = study_options(options, "screen")
    check_count("blocks", blocks, 100)
    if blocks < 2:
        raise ConfigError("blocks: the noise floor needs at least 2 seed blocks")
    goal = paper_target() if target is None else read_target(target)
    factors = FACTORS
    x = morris_points(factors, trajectories, levels, o.seed)
    points = [
        Point({f.name: f.from_unit(u) for f, u in zip(factors, row, strict=True)}) for row in x
    ]
    protocol = Protocol(size=size, extra=target_extra(goal), base=o.params)
    directory = section_dir(out, "screen")
    names = [name for name, _ in OUTPUTS]
    y = {name: np.full((len(points), blocks), np.nan) for name in names}
    with ResultStore(output_path(out, "results.sqlite")) as store:
        # The distance's yardstick: the documented model's runs on the same blocks.
        scale, reference = documented_scale(
            range(blocks),
            backend,
            store,
            protocol=protocol,
            name="screen",
            engine=o.engine,
            threads=o.threads,
        )
        executed, reused = reference.executed, reference.reused
        for start in range(0, len(points), _CHUNK):
            chunk = points[start : start + _CHUNK]
            got = protocol_frames(
                chunk,
                range(blocks),
                backend,
                store,
                protocol=protocol,
                name="screen",
                engine=o.engine,
                threads=o.threads,
                progress=o.progress,
            )
            executed, reused = executed + got.executed, reused + got.reused
            for (i, b), frame in got.frames.items():
                for name, value in point_outputs(frame, goal, scale).items():
                    y[name][start + i, b] = value
            if on_chunk is not None:
                on_chunk(start + len(chunk), len(points))
    tables = [
        morris_table(
            [f.name for f in factors], x, y[name], levels=levels, n_resamples=1000, seed=o.seed
        ).assign(output=name)
        for name in names
    ]
    morris = pd.concat(tables, ignore_index=True)
    morris = morris[["output", *[c for c in morris.columns if c != "output"]]]
    point_rows = pd.DataFrame(x, columns=[f"u_{f.name}" for f in factors])
    for f in factors:
        point_rows[f.name] = [p.values[f.name] for p in points]
    for name in names:
        for b in range(blocks):
            point_rows[f"{name}_b{b}"] = y[name][:, b]
    write = SectionWriter(directory)
    factor_frame = pd.DataFrame(factor_table(), columns=list(FACTOR_COLUMNS))
    write.csv("factors", factor_frame)
    write.csv("points", point_rows)
    write.csv("morris", morris)
    meta = section_meta(
        "screen",
        o.params,
        trajectories=trajectories,
        levels=levels,
        blocks=blocks,
        size=size,
        points=len(points),
        target="paper" if target is None else str(target),
        seed=o.seed,
        runs_executed=executed,
        runs_reused=reused,
    )
    write.json("meta", meta)
    picture = None
    if o.make_plots:
        picture = write.figure("mu-sigma", plots.mu_sigma_figure(morris, dict(OUTPUTS)))
    write.report(_report(morris, meta, picture))
    return StudyResult("screen", directory, write.tables, write.files, executed, reused, meta)


def _report(morris: pd.DataFrame, meta: Mapping[str, Any], picture: str | None) -> list[str]:
    lines = [
        "# Screening: which open choices move the paper's metrics",
        "",
        f"Morris elementary effects (SALib): {meta['trajectories']} trajectories on a "
        f"{meta['levels']}-level grid, {meta['points']} points of {len(FACTORS)} factors, each "
        f"the paper's protocol ({meta['size']} runs per system and world) in {meta['blocks']} "
        "disjoint seed blocks. mu* is the mean absolute elementary effect (per unit of the "
        "factor's range), with SALib's 95% bootstrap interval; sigma their spread "
        "(interactions or non-linearity). A factor is influential when the interval's lower "
        "end is above the noise floor: the mu* an inert factor shows from the seed blocks' "
        f"spread. Target: {meta['target']}. Definitions: docs/fit.md.",
        "",
    ]
    for name, what in OUTPUTS:
        rows = morris[morris["output"] == name].sort_values("mu_star", ascending=False)
        floor = float(rows["noise_floor"].iloc[0])
        influential = [str(f) for f in rows.loc[rows["influential"], "factor"]]
        lines += [
            f"## {name}: {what}",
            "",
            f"Noise floor {floor:.3g}. Influential: "
            f"{', '.join(influential) if influential else 'none'}.",
            "",
            md_table(
                ["factor", "mu*", "95% interval", "sigma", "influential"],
                [
                    [
                        str(r.factor),
                        f"{r.mu_star:.3g}",
                        f"[{r.mu_star_low:.3g}, {r.mu_star_high:.3g}]",
                        f"{r.sigma:.3g}",
                        "yes" if r.influential else "no",
                    ]
                    for r in rows.itertuples(index=False)
                ],
            ),
            "",
        ]
    if picture is not None:
        lines += [f"![mu* against sigma]({picture})", ""]
    lines += [
        f"Runs: {meta['runs_executed']} executed, {meta['runs_reused']} reused; model version "
        f"{meta['model_version']}, key version {meta['key_version']}.",
    ]
    return lines
