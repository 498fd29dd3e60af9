"""Speed of the Gymnasium environments (idiorust.gym) from Python.

Measures, on this machine, on M1 with the defaults (noise on, every sensor each step):
- (a) one environment: steps per second of ``MazeEnv.step`` (target: at least 20,000 on one
  core), of the same through ``gymnasium.make`` (its wrappers), and where the time of a step
  goes: the native step alone (the simulation, the sensors, the reward, the buffers written),
  then the observation's copies, then the info dict, the rest being the Python method;
- (b) the vector environment: ``--envs`` robots (default 64), ``copy=False``, on 1 thread and on
  ``--threads`` (default 2): env-steps per second (target: at least 100,000 on 2 threads) and
  the ratio (target: at least 1.8x); beside them the undisturbed figures (each step's fastest
  repeat, the same work each time, summed: what the machine gives without other load), the
  native step alone and the wrapper's share of a step, both undisturbed.

Every figure is the best of ``--repeats``; the load average (1 min) is printed beside each,
since the machine may be shared. Steps cycle through the 16 antibodies; episodes are reset
when they end.

    python benchmarks/gym_speed.py [--threads 2] [--steps 20000] [--envs 64] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable

import gymnasium
import numpy as np

from idiorust import gym as igym


def best(repeats: int, f: Callable[[], float]) -> float:
    return min(f() for _ in range(repeats))


def load() -> float:
    return round(os.getloadavg()[0], 2)


def single(steps: int, repeats: int) -> dict[str, object]:
    env = igym.MazeEnv("m1")
    made = gymnasium.make(igym.ENV_ID, maze="m1")
    actions = [k % 16 for k in range(steps)]

    def loop(e: gymnasium.Env[dict[str, object], object]) -> Callable[[], float]:
        def run() -> float:
            e.reset(seed=0)
            t = time.perf_counter()
            for a in actions:
                _, _, terminated, truncated, _ = e.step(a)
                if terminated or truncated:
                    e.reset()
            return time.perf_counter() - t

        return run

    native = env._native
    ints = np.zeros(1, dtype=np.int64)
    seeds = np.zeros(1, dtype=np.uint64)

    def native_only() -> float:
        env.reset(seed=0)
        t = time.perf_counter()
        for a in actions:
            ints[0] = a
            native.step(ints, seeds)  # autoresets natively when an episode ends
        return time.perf_counter() - t

    def with_copies() -> float:
        env.reset(seed=0)
        t = time.perf_counter()
        for a in actions:
            ints[0] = a
            native.step(ints, seeds)
            env._observation()
        return time.perf_counter() - t

    def with_info() -> float:
        env.reset(seed=0)
        t = time.perf_counter()
        for a in actions:
            ints[0] = a
            native.step(ints, seeds)
            env._observation()
            env._info()
        return time.perf_counter() - t

    out: dict[str, object] = {}
    for name, f in (
        ("native_step", native_only),
        ("plus_observation_copies", with_copies),
        ("plus_info", with_info),
        ("MazeEnv.step", loop(env)),
        ("gymnasium.make(...).step", loop(made)),
    ):
        before = load()
        wall = best(repeats, f)
        out[name] = {
            "steps_per_s": round(steps / wall),
            "us_per_step": round(1e6 * wall / steps, 2),
            "load_before": before,
            "load_after": load(),
        }
    return out


def vector(n: int, steps: int, threads: int, repeats: int) -> dict[str, object]:
    out: dict[str, object] = {}
    actions = [np.full(n, k % 16, dtype=np.int64) for k in range(steps)]
    for t in sorted({1, threads}):
        envs = igym.MazeVectorEnv(n, maze="m1", threads=t, copy=False)
        native = envs._native
        # Step k of every repeat is the same work (the same seeds and actions): its fastest
        # time over the repeats is the step undisturbed by other work on the machine.
        fastest = {"step": np.full(steps, np.inf), "native": np.full(steps, np.inf)}

        def run(envs: igym.MazeVectorEnv = envs, times: np.ndarray = fastest["step"]) -> float:
            envs.reset(seed=0)
            clock = time.perf_counter
            start = last = clock()
            for k, a in enumerate(actions):
                envs.step(a)
                now = clock()
                times[k] = min(times[k], now - last)
                last = now
            return last - start

        def native_only(
            envs: igym.MazeVectorEnv = envs,
            native: object = native,
            times: np.ndarray = fastest["native"],
        ) -> float:
            envs.reset(seed=0)
            seeds = np.zeros(n, dtype=np.uint64)
            clock = time.perf_counter
            start = last = clock()
            for k, a in enumerate(actions):
                native.step(a, seeds)  # type: ignore[attr-defined]
                now = clock()
                times[k] = min(times[k], now - last)
                last = now
            return last - start

        before = load()
        # Interleaved, so a change of the machine's load shows in both.
        wall = min(w for w, _ in ((run(), native_only()) for _ in range(repeats)))
        undisturbed = float(fastest["step"].sum())
        out[f"threads_{t}"] = {
            "env_steps_per_s": round(n * steps / wall),
            "us_per_step": round(1e6 * wall / steps, 1),
            "undisturbed_env_steps_per_s": round(n * steps / undisturbed),
            "native_step_us": round(1e6 * float(fastest["native"].sum()) / steps, 1),
            "wrapper_us": round(1e6 * (undisturbed - float(fastest["native"].sum())) / steps, 1),
            "load_before": before,
            "load_after": load(),
        }
    if threads > 1:
        for key, name in (
            ("env_steps_per_s", "speedup"),
            ("undisturbed_env_steps_per_s", "speedup_undisturbed"),
        ):
            one = out["threads_1"][key]  # type: ignore[index]
            many = out[f"threads_{threads}"][key]  # type: ignore[index]
            out[name] = round(many / one, 2)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--steps", type=int, default=20000, help="single-environment steps")
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--vector-steps", type=int, default=300)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--only", choices=("single", "vector"), help="measure one part (default: both)")
    args = p.parse_args()
    report: dict[str, object] = {"cpus": os.cpu_count()}
    if args.only != "vector":
        report["single"] = single(args.steps, args.repeats)
    if args.only != "single":
        report["vector"] = vector(args.envs, args.vector_steps, args.threads, args.repeats)
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
