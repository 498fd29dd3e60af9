"""Speed of sensing: the fan kernel beside parry's tree walk per ray, in the same process.

Builds and runs the ``sensing`` example of ``idio-sim`` (release), which times, on one core,
with each caster (``RayCaster::Fan``, the default, and ``RayCaster::Parry``, its oracle):
- the full sensor update (361 laser rays, 8 rear sonars, the camera, noise on) in M1,
  ``bench-open20`` and ``bench-open240`` (targets: <= 6 us in M1; open240 <= 1.5 x open20);
- the ``bench-open20`` scenario's steps per second (target >= 300,000);
- a paper run (I_D, M1, D1) as a multiple of real time (target >= 50,000 x).
Each figure is the best of REPEATS short timings, the two casters alternating, so a shared
machine's load shows less and falls on both alike: their ratio holds on any machine.

    python benchmarks/sensing_speed.py [--repeats 40]
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--repeats", type=int, default=40)
    args = parser.parse_args()
    cmd = ["cargo", "run", "--quiet", "--release", "-p", "idio-sim", "--example", "sensing"]
    done = subprocess.run(
        [*cmd, "--", str(args.repeats)], cwd=ROOT, check=True, capture_output=True, text=True
    )
    figures = json.loads(done.stdout.strip().splitlines()[-1])
    fan, parry = figures["fan"], figures["parry"]
    rows = [
        ("sensor update, M1 (us)", "sense_m1_us"),
        ("sensor update, bench-open20 (us)", "sense_open20_us"),
        ("sensor update, bench-open240 (us)", "sense_open240_us"),
        ("bench-open20 scenario (steps/s)", "open20_steps_per_s"),
        ("paper run I_D, M1, D1 (ms)", "paper_run_ms"),
        ("paper run (x real time)", "paper_x_real_time"),
    ]
    print(f"{'':36} {'fan':>12} {'parry':>12} {'ratio':>7}")
    for label, key in rows:
        ratio = fan[key] / parry[key]
        print(f"{label:36} {fan[key]:12.2f} {parry[key]:12.2f} {ratio:7.2f}")
    for name, c in (("fan", fan), ("parry", parry)):
        print(f"{name}: open240 / open20 = {c['sense_open240_us'] / c['sense_open20_us']:.2f}")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
