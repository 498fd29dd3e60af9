"""Measure I_D's idiotypic difference rates in and out of R7-R9's stall condition.

RM's default mu rates are these measurements (``docs/model.md``, "RM"). The runs are those
of a plan world on M1 with I_D alone, ``--runs`` runs split over D1 and D2 with the
protocol's common-random-number seeds (the first 12 are the protocol's own I_D runs). Each
run's log gives, per iteration, whether the executed antibody (beta) differs from alpha and
whether antigen 5 or 6 presents now or presented at the previous iteration (R7-R9's stall
condition); the rates are the mean over runs of each run's share, as the tables report mu,
with the pooled share (every iteration of every run) beside it:

    .venv/bin/python scripts/id_difference_rates.py --runs 48 --threads 2
"""

from __future__ import annotations

import argparse

import numpy as np

import idiorust
from idiorust.plan.plans import Plan, World

#: Bits 5 and 6 of the log's ``presenting`` mask: the stall antigens.
STALL_BITS = 0b0110_0000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=48, help="I_D runs on M1 (48)")
    parser.add_argument("--threads", type=int, default=None, help="worker threads (all cores)")
    args = parser.parse_args()
    world = World(name="M1", maze="m1", systems=("ID",), paratopes=("D1", "D2"), runs=args.runs)
    plan = Plan(name="id-difference-rates", worlds=(world,))
    maze = idiorust.Maze.load("m1")
    specs = [
        idiorust.RunSpec(maze, r.system, r.paratope, seed=r.seed, log=True)
        for r in plan.requests(world)
    ]
    per_run: dict[str, list[float]] = {"stall": [], "free": []}
    pooled = {"stall": [0, 0], "free": [0, 0]}
    for result in idiorust.run_batch(specs, threads=args.threads):
        log = result.log
        assert log is not None
        stalled = (np.asarray(log["presenting"]) & STALL_BITS) != 0
        condition = stalled | np.concatenate(([False], stalled[:-1]))
        differs = np.asarray(log["executed"]) != np.asarray(log["alpha"])
        for name, mask in (("stall", condition), ("free", ~condition)):
            if mask.any():
                per_run[name].append(float(differs[mask].mean()))
            pooled[name][0] += int(differs[mask].sum())
            pooled[name][1] += int(mask.sum())
    print(f"I_D on M1, {len(specs)} runs (D1 and D2), R7-R9's stall condition:")
    for name in ("stall", "free"):
        values = np.array(per_run[name])
        share = pooled[name][0] / pooled[name][1]
        print(
            f"  mu_{name}: mean over {values.size} runs {100 * values.mean():.2f}% "
            f"(sd {100 * values.std(ddof=1):.2f}), pooled {100 * share:.2f}% "
            f"of {pooled[name][1]} iterations"
        )


if __name__ == "__main__":
    main()
