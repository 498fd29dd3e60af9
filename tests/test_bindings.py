"""The native module: shapes and dtypes, the error tree, garbage in, determinism."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import idiorust
from idiorust import _core

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def open20() -> idiorust.Maze:
    return idiorust.Maze.load("bench-open20")


def free_summary(**overrides: object) -> dict[str, object]:
    s: dict[str, object] = {
        "z_min": 2.0,
        "z_min_bearing": 0.0,
        "z_av": 2.0,
        "z_max": 8.0,
        "z_max_bearing": 0.0,
        "e_av": 1.0,
        "distance_travelled": 0.5,
        "markers": [],
        "doors_passed": 0,
    }
    s.update(overrides)
    return s


def test_fixed_rl_score_warns(open20: idiorust.Maze) -> None:
    with pytest.warns(UserWarning, match="no upper bound"):
        idiorust.RunSpec(open20, "ID", rl_magnitude=0.1)
    with pytest.raises(idiorust.ConfigError, match="at most 1000"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        idiorust.Controller("ID", rl_magnitude=1e308)


def test_defaults_come_from_rust() -> None:
    d = idiorust.defaults()
    assert (d["b"], d["k1"], d["k2"]) == (80.0, 0.65, 0.05)
    assert d["interval"] == 0.5 and d["t_max"] == 1200.0
    assert math.isclose(d["pose_jitter_theta"], math.radians(3.0))


def test_tables_and_names() -> None:
    assert idiorust.systems() == ["ID", *[f"R{k}" for k in range(1, 10)], "RL"]
    assert idiorust.system_name("I_D") == "ID"
    assert [a["priority"] for a in idiorust.antigens()] == [2, 2, 2, 0, 3, 4, 5, 1]
    abs_ = idiorust.antibodies()
    assert len(abs_) == 16 and abs_[11]["angular_deg_s"] is None and abs_[11]["linear_m_s"] == 2.0
    p = idiorust.load_paratope("D1")
    assert p.shape == (16, 8) and p.dtype == np.float64
    assert ((p >= 0.5) & (p <= 0.75)).all()


def test_error_tree() -> None:
    for cls in (idiorust.ConfigError, idiorust.MazeError):
        assert issubclass(cls, idiorust.IdiorustError) and issubclass(cls, ValueError)
    assert issubclass(idiorust.SimulationError, idiorust.IdiorustError)
    assert issubclass(idiorust.InternalError, idiorust.IdiorustError)


def test_a_rust_panic_arrives_as_internal_error() -> None:
    with pytest.raises(idiorust.InternalError, match="deliberate panic"):
        _core._panic_for_tests()


def test_unknown_names_are_config_errors(open20: idiorust.Maze) -> None:
    with pytest.raises(idiorust.ConfigError, match="R10"):
        idiorust.RunSpec(open20, "R10")
    with pytest.raises(idiorust.ConfigError, match="D9"):
        idiorust.RunSpec(open20, "ID", "D9")
    with pytest.raises(idiorust.ConfigError, match="R7, R8 and R9 only"):
        idiorust.RunSpec(open20, "R1", mu_stall=40.0)
    with pytest.raises(idiorust.ConfigError, match="parameter b"):
        idiorust.RunSpec(open20, "ID", b=math.nan)
    with pytest.raises(idiorust.ConfigError, match="t_max"):
        idiorust.RunSpec(open20, "ID", t_max=-1.0)
    with pytest.raises(idiorust.ConfigError, match="threads"):
        idiorust.run_batch([], threads=0)


def test_maze_errors_name_file_line_and_field(tmp_path: Path) -> None:
    with pytest.raises(idiorust.MazeError):
        idiorust.Maze.from_string("", name="empty.toml")
    with pytest.raises(idiorust.MazeError, match=r"garbage\.toml"):
        idiorust.Maze.from_string("\x00\x01\x02 not a maze", name="garbage.toml")
    bad = tmp_path / "bad.toml"
    bad.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(idiorust.MazeError, match=r"bad\.toml"):
        idiorust.Maze.load(bad)
    with pytest.raises(idiorust.MazeError):
        idiorust.Maze.load(tmp_path / "missing.toml")
    text = (ROOT / "mazes" / "bench-open20.toml").read_text()
    with pytest.raises(idiorust.MazeError, match="colour"):
        idiorust.Maze.from_string(text + "\ncolour = 3\n", name="extra.toml")


def test_paratope_arrays(open20: idiorust.Maze) -> None:
    p = idiorust.load_paratope("D2")
    spec = idiorust.RunSpec(open20, "ID", p, seed=1, t_max=5.0)
    assert "paratope_hash" in spec.key()
    with pytest.raises(idiorust.ConfigError, match=r"expected shape \(16, 8\)"):
        idiorust.RunSpec(open20, "ID", np.ones((15, 8)) * 0.5)
    bad = p.copy()
    bad[3, 2] = -0.1
    with pytest.raises(idiorust.ConfigError, match=r"P\[3, 2\]"):
        idiorust.RunSpec(open20, "ID", bad)
    bad[3, 2] = np.nan
    with pytest.raises(idiorust.ConfigError, match="finite"):
        idiorust.Controller("ID", bad)
    with pytest.raises(idiorust.ConfigError):
        idiorust.Controller("ID", [["a"] * 8] * 16)


GARBAGE: list[object] = [
    None,
    "x",
    -1,
    math.nan,
    math.inf,
    [],
    [[]],
    {},
    object(),
    b"\xff",
    10**30,
    (1, 2),
]


def test_garbage_never_panics(open20: idiorust.Maze) -> None:
    """Every entry point with every kind of garbage raises a normal exception."""
    entry_points = [
        lambda g: idiorust.network_step(g, np.ones(16), [0]),
        lambda g: idiorust.network_step(idiorust.load_paratope("D1"), g, [0]),
        lambda g: idiorust.network_step(idiorust.load_paratope("D1"), np.ones(16), g),
        lambda g: idiorust.network_step(idiorust.load_paratope("D1"), np.ones(16), [3], b=g),
        lambda g: idiorust.Controller(g),
        lambda g: idiorust.Controller("ID", g),
        lambda g: idiorust.Controller("ID").step(g),
        lambda g: idiorust.Controller("ID").step(free_summary(z_min=g)),
        lambda g: idiorust.Controller("R2").step(free_summary(markers=g)),
        lambda g: idiorust.RunSpec(g, "ID"),
        lambda g: idiorust.RunSpec(open20, g),
        lambda g: idiorust.RunSpec(open20, "ID", seed=g),
        lambda g: idiorust.RunSpec(open20, "ID", k1=g),
        lambda g: idiorust.run(g),
        lambda g: idiorust.run_batch(g),
        lambda g: idiorust.Maze.load(g),
        lambda g: idiorust.Maze.from_string(g),
        lambda g: idiorust.load_paratope(g),
        lambda g: idiorust.Simulation(open20, seed=g),
        lambda g: idiorust.Simulation(open20).reset(0, g),
        lambda g: idiorust.Simulation(open20).step(antibody=g),
        lambda g: idiorust.Simulation(open20).step(command=g),
        lambda g: idiorust.Simulation(g),
        lambda g: idiorust.Simulation(open20, pose=g),
        lambda g: idiorust.system_name(g),
        lambda g: idiorust.run_batch([], threads=g),
        lambda g: idiorust.Maze.from_string("x", name=g),
        lambda g: idiorust.Controller("ID", eta=g),
        lambda g: idiorust.Controller("R8", mu_stall=g),
        lambda g: idiorust.Controller("ID", interval=g),
        lambda g: idiorust.Controller("ID", stall_epsilon=g),
        lambda g: idiorust.Controller("ID", seed=g),
    ]
    options = [
        "eta",
        "rl_magnitude",
        "mu_free",
        "interval",
        "substep",
        "t_max",
        "laser_noise",
        "sonar_noise",
        "pose_jitter_xy",
        "pose_jitter_theta",
        "stall_epsilon",
        "log",
    ]
    for name in options:
        system = "R7" if name == "mu_free" else "ID"
        entry_points.append(lambda g, n=name, s=system: idiorust.RunSpec(open20, s, **{n: g}))
    for name in ("interval", "substep", "t_max", "laser_noise", "pose_jitter_theta"):
        entry_points.append(lambda g, n=name: idiorust.Simulation(open20, **{n: g}))
    for k, call in enumerate(entry_points):
        for g in GARBAGE:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # rl_magnitude's warning is not the point here
                    call(g)
            except (idiorust.IdiorustError, TypeError, ValueError, OverflowError) as e:
                assert not isinstance(e, idiorust.InternalError), f"entry point {k} with {g!r}: {e}"
            except BaseException as e:  # a PanicException derives from BaseException
                pytest.fail(f"entry point {k} with {g!r} raised {type(e).__name__}: {e}")


def numpy_network_step(
    p: np.ndarray, c: np.ndarray, presenting: list[int], b: float, k1: float, k2: float
) -> dict[str, object]:
    """Eqs. (6)-(13) in numpy, independently of the Rust code."""
    idiotope = np.zeros((16, 8))
    for i, j in [(0, 0), (0, 2), (10, 0), (10, 2), (14, 0), (14, 2), (15, 0), (15, 2)]:
        idiotope[i, j] = 0.5
    for i, j in [(1, 2), (2, 0), (3, 1), (4, 0), (5, 2), (6, 2), (7, 0), (8, 0), (9, 2)]:
        idiotope[i, j] = 1.0
    for i in (11, 12, 13):
        idiotope[i, 5] = 1.0
    priority = [2, 2, 2, 0, 3, 4, 5, 1]
    d = min(presenting, key=lambda k: (-priority[k], k))
    g = np.zeros((16, 8))
    for j in presenting:
        g[:, j] = 0.25
    g[:, d] = np.where(p[:, d] > 0, 2.0, 0.0)
    s1 = (p * g).sum(axis=1)
    alpha = int(np.argmax(s1))
    h = (s1 > 0).astype(float)
    h[alpha] = 0.0
    s2 = (idiotope * p[alpha]).sum(axis=1) * h * c * c[alpha]
    s3 = ((1 - p) * idiotope[alpha]).sum(axis=1) * h * c * c[alpha]
    sg = s1 - k1 * s2 + s3
    nxt = np.maximum(c + b * sg - k2 * c, 0.0)
    nxt = np.ones(16) if nxt.sum() == 0 else nxt * 16 / nxt.sum()
    return {
        "alpha": alpha,
        "beta": int(np.argmax(nxt)),
        "S1": s1,
        "S2": s2,
        "S3": s3,
        "Sg": sg,
        "c": nxt,
    }


def test_network_step_against_numpy() -> None:
    rng = np.random.default_rng(5)
    for trial in range(300):
        p = rng.uniform(0, 1, (16, 8))
        if trial % 5 == 0:
            p[rng.integers(16), :] = 0.0
        c = rng.uniform(0, 3, 16)
        presenting = sorted(rng.choice(8, size=rng.integers(1, 9), replace=False).tolist())
        b, k1, k2 = rng.uniform(0, 160), rng.uniform(0, 2), rng.uniform(0, 0.5)
        got = idiorust.network_step(p, c, presenting, b=b, k1=k1, k2=k2)
        want = numpy_network_step(p, c, presenting, b, k1, k2)
        assert got["alpha"] == want["alpha"] and got["beta"] == want["beta"]
        for key, ours in [
            ("S1", "S1"),
            ("S2", "S2"),
            ("S3", "S3"),
            ("Sg", "Sg"),
            ("concentrations", "c"),
        ]:
            arr = got[key]
            assert arr.dtype == np.float64 and arr.shape == (16,)
            np.testing.assert_allclose(arr, want[ours], rtol=1e-12, atol=1e-12)


def test_controller_step_record() -> None:
    c = idiorust.Controller("ID", "D1", seed=3)
    rec = c.step(free_summary())
    assert rec["presenting"] == [3] and rec["dominant"] == 3
    assert sorted(rec["ranking"]) == list(range(16)) and rec["rl"] is None
    assert rec["concentrations"].shape == (16,)
    rec = c.step(free_summary(distance_travelled=0.0, e_av=0.2))
    assert rec["presenting"] == [3, 5, 6] and rec["stalled"]
    assert rec["rl"] is not None and set(rec["rl"]) >= {"success", "tau", "was_alpha"}
    v, w = rec["command"]
    assert math.isfinite(v) and math.isfinite(w)
    with pytest.raises(idiorust.ConfigError, match="unknown key"):
        c.step(free_summary(speed=1.0))
    with pytest.raises(idiorust.ConfigError, match="missing key"):
        c.step({"z_min": 1.0})
    ranges = np.full(361, 3.0)
    bearings = np.linspace(-math.pi / 2, math.pi / 2, 361)
    rec = c.step(
        {"laser_ranges": ranges, "laser_bearings": bearings, "e_av": 1.0, "distance_travelled": 0.4}
    )
    assert rec["dominant"] == 3


def test_run_summary_and_log(open20: idiorust.Maze) -> None:
    res = idiorust.run(idiorust.RunSpec(open20, "ID", "D1", seed=2, t_max=30.0, log=True))
    s = res.summary
    for key in (
        "completed",
        "T",
        "sigma",
        "mu_rate",
        "rl_success_alt",
        "doors_total",
        "iterations",
    ):
        assert key in s
    assert isinstance(s["sigma"], int) and isinstance(s["T"], float)
    log = res.log
    assert log is not None
    n = s["iterations"]
    assert log["x"].shape == (n,) and log["x"].dtype == np.float64
    assert log["executed"].dtype == np.uint8
    assert log["concentrations"].shape == (n, 16)
    np.testing.assert_allclose(log["concentrations"].sum(axis=1), 16.0)
    assert idiorust.run(idiorust.RunSpec(open20, "R8", "D1", seed=2, t_max=10.0)).log is None


def test_batch_is_deterministic_across_thread_counts(open20: idiorust.Maze) -> None:
    specs = [
        idiorust.RunSpec(open20, system, "D1", seed=seed, t_max=20.0)
        for system in ("ID", "R2", "R8", "RL")
        for seed in range(3)
    ]
    one = [r.summary for r in idiorust.run_batch(specs, threads=1)]
    two = [r.summary for r in idiorust.run_batch(specs, threads=2)]
    singles = [idiorust.run(s).summary for s in specs]
    assert repr(one) == repr(two) == repr(singles)


def test_simulation_stepwise(open20: idiorust.Maze) -> None:
    sim = idiorust.Simulation(open20, seed=0, laser_noise=0.0, sonar_noise=0.0)
    obs = sim.sense()
    assert obs["laser_ranges"].shape == (361,) and obs["sonar_ranges"].shape == (8,)
    assert obs["markers"].shape[1] == 3
    before = sim.pose
    again = sim.sense()
    np.testing.assert_array_equal(obs["laser_ranges"], again["laser_ranges"])
    out = sim.step(antibody=3)
    assert out["distance"] > 0 and sim.pose != before and sim.time == pytest.approx(0.5)
    sim.step(command=(0.0, 0.5))
    sim.reset(seed=0, pose=(2.0, 2.0, 0.5))
    assert sim.pose == (2.0, 2.0, 0.5)
    with pytest.raises(idiorust.ConfigError, match="exactly one"):
        sim.step()
    with pytest.raises(idiorust.ConfigError):
        sim.step(antibody=16)
    with pytest.raises(idiorust.SimulationError):
        sim.reset(seed=0, pose=(5.0, 3.0, 0.0))  # inside a box


def test_stub_matches_module() -> None:
    """The hand-written _core.pyi agrees with the built module (mypy's stubtest)."""
    pytest.importorskip("mypy")
    proc = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "idiorust._core"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert _core.__version__ == idiorust.__version__
