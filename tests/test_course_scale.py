"""The course scale of the project's decisions ("Mazes") on the protocol's own seeds: over
the 12 runs the paper's protocol gives a system in M1 (6 from D1, 6 from D2), I_D's median T
lies in 150..600 s and I_D and R8 each complete at least 11 of 12; M2 is harder than M1.
(The simulator's Rust tests check the same criteria over 48 seeds.)"""

from __future__ import annotations

import statistics

import idiorust
from idiorust.engines.backend import NativeBackend
from idiorust.experiments import paper_protocol


def protocol_runs(world_name: str, system: str) -> list[dict[str, float]]:
    plan = paper_protocol()
    world = plan.world(world_name)
    backend = NativeBackend()
    specs = [backend.spec(r) for r in plan.requests(world, systems=[system])]
    assert len(specs) == 12
    return [r.summary for r in idiorust.run_batch(specs, threads=2)]


def test_m1_is_paper_scale_on_the_protocol_seeds() -> None:
    id_runs = protocol_runs("M1", "ID")
    r8_runs = protocol_runs("M1", "R8")
    median_t = statistics.median(r["T"] for r in id_runs)
    assert 150.0 <= median_t <= 600.0, median_t
    assert sum(r["completed"] for r in id_runs) >= 11
    assert sum(r["completed"] for r in r8_runs) >= 11
    m2 = protocol_runs("M2", "ID")
    assert statistics.median(r["T"] for r in m2) > median_t
