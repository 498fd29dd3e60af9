"""The native module: shapes and dtypes, the error tree, garbage in, determinism."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import warnings
from collections.abc import Callable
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
    assert _core.systems() == ["ID", *[f"R{k}" for k in range(1, 10)], "RL", "RM"]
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


def require_optional() -> bool:
    """Whether optional test dependencies (and the native test hooks) are required."""
    return bool(os.environ.get("IDIORUST_REQUIRE_OPTIONAL"))


def test_a_rust_panic_arrives_as_internal_error() -> None:
    hook = getattr(_core, "_panic_for_tests", None)
    if hook is None:
        if require_optional():
            pytest.fail(
                "_core._panic_for_tests is missing: build with `make build FEATURES=test-hooks`"
            )
        pytest.skip("the native module was built without the test-hooks feature")
    with pytest.raises(idiorust.InternalError, match="deliberate panic"):
        hook()


def test_unknown_names_are_config_errors(open20: idiorust.Maze) -> None:
    with pytest.raises(idiorust.ConfigError, match="R10"):
        idiorust.RunSpec(open20, "R10")
    with pytest.raises(idiorust.ConfigError, match="D9"):
        idiorust.RunSpec(open20, "ID", "D9")
    with pytest.raises(idiorust.ConfigError, match="R7, R8, R9 and RM only"):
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
    other = p.copy()
    other[0, 0] = 0.6 if other[0, 0] != 0.6 else 0.7
    assert spec.key() != idiorust.RunSpec(open20, "ID", other, seed=1, t_max=5.0).key()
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
    try:
        import mypy  # noqa: F401
    except ImportError:
        if require_optional():
            pytest.fail("mypy is required for the stub check (IDIORUST_REQUIRE_OPTIONAL is set)")
        pytest.skip("mypy is not installed")
    proc = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "idiorust._core"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert _core.__version__ == idiorust.__version__


# --- Argument conversion and the one parameter check --------------------------------------

#: (call, argument) for every bad input named in the contract: each raises ConfigError
#: naming the argument.
BAD_ARGUMENTS: list[tuple[str, Callable[[idiorust.Maze], object], str]] = [
    ("seed=-1", lambda m: idiorust.RunSpec(m, "ID", seed=-1), "seed"),
    ("seed=2**64", lambda m: idiorust.RunSpec(m, "ID", seed=2**64), "seed"),
    ("seed=2**63", lambda m: idiorust.RunSpec(m, "ID", seed=2**63), "seed"),
    ("seed=1.5", lambda m: idiorust.RunSpec(m, "ID", seed=1.5), "seed"),
    ("seed=True", lambda m: idiorust.RunSpec(m, "ID", seed=True), "seed"),
    ("Simulation seed", lambda m: idiorust.Simulation(m, seed=-1), "seed"),
    ("reset seed", lambda m: idiorust.Simulation(m).reset(seed=2**64), "seed"),
    ("Controller seed", lambda m: idiorust.Controller("ID", seed=2**64), "seed"),
    ("threads=-1", lambda m: idiorust.run_batch([], threads=-1), "threads"),
    ("threads=0", lambda m: idiorust.run_batch([], threads=0), "threads"),
    ("threads=2**64", lambda m: idiorust.run_batch([], threads=2**64), "threads"),
    ("threads='2'", lambda m: idiorust.run_batch([], threads="2"), "threads"),
    ("antibody=2**64", lambda m: idiorust.Simulation(m).step(antibody=2**64), "antibody"),
    ("antibody=-1", lambda m: idiorust.Simulation(m).step(antibody=-1), "antibody"),
    ("antibody=16", lambda m: idiorust.Simulation(m).step(antibody=16), "antibody"),
    ("antibody=1.0", lambda m: idiorust.Simulation(m).step(antibody=1.0), "antibody"),
    ("command", lambda m: idiorust.Simulation(m).step(command=(1.0,)), "command"),
    ("command str", lambda m: idiorust.Simulation(m).step(command=("a", 0.0)), "command"),
    ("pose", lambda m: idiorust.Simulation(m, pose=(1.0, 2.0)), "pose"),
    ("reset pose", lambda m: idiorust.Simulation(m).reset(0, "xyz"), "pose"),
    ('b="80"', lambda m: idiorust.RunSpec(m, "ID", b="80"), "b"),
    ("b=True", lambda m: idiorust.RunSpec(m, "ID", b=True), "b"),
    ("b=10**400", lambda m: idiorust.RunSpec(m, "ID", b=10**400), "b"),
    ("b=-1", lambda m: idiorust.RunSpec(m, "ID", b=-1.0), "b"),
    ("k1=-1", lambda m: idiorust.RunSpec(m, "ID", k1=-1.0), "k1"),
    ("k2=1.01", lambda m: idiorust.RunSpec(m, "ID", k2=1.01), "k2"),
    ("eta=1.5", lambda m: idiorust.RunSpec(m, "ID", eta=1.5), "eta"),
    ("eta=-0.1", lambda m: idiorust.Controller("ID", eta=-0.1), "eta"),
    ("eta=[]", lambda m: idiorust.Controller("ID", eta=[]), "eta"),
    ("mu_stall R1", lambda m: idiorust.RunSpec(m, "R1", mu_stall=40.0), "mu_stall"),
    ("mu_free ID", lambda m: idiorust.Controller("ID", mu_free=10.0), "mu_free"),
    ("mu_stall=101", lambda m: idiorust.RunSpec(m, "R8", mu_stall=101.0), "mu"),
    ("t_max=-1", lambda m: idiorust.RunSpec(m, "ID", t_max=-1.0), "t_max"),
    ("interval=0", lambda m: idiorust.Simulation(m, interval=0.0), "interval"),
    ("stall_epsilon=-1", lambda m: idiorust.Simulation(m, stall_epsilon=-1.0), "stall_epsilon"),
    ("exact=1", lambda m: idiorust.RunSpec(m, "ID", exact=1), "exact"),
    ("exact + noise", lambda m: idiorust.Simulation(m, exact=True, laser_noise=0.1), "laser_noise"),
    ("log='yes'", lambda m: idiorust.RunSpec(m, "ID", log="yes"), "log"),
    ("system=3", lambda m: idiorust.RunSpec(m, 3), "system"),
    ("network b", lambda m: idiorust.network_step("D1", np.ones(16), [0], b="x"), "b"),
    (
        "network 1e308",
        lambda m: idiorust.network_step("D1", np.full(16, 1e308), [0]),
        "concentrations",
    ),
]


@pytest.mark.parametrize(
    ("label", "call", "argument"), BAD_ARGUMENTS, ids=[b[0] for b in BAD_ARGUMENTS]
)
def test_bad_arguments_are_config_errors_naming_the_argument(
    open20: idiorust.Maze, label: str, call: Callable[[idiorust.Maze], object], argument: str
) -> None:
    with pytest.raises(idiorust.ConfigError) as info:
        call(open20)
    assert isinstance(info.value, idiorust.IdiorustError) and isinstance(info.value, ValueError)
    assert argument in str(info.value), f"{label}: {info.value}"


def test_objects_of_the_wrong_class_are_config_errors_naming_the_argument(
    open20: idiorust.Maze,
) -> None:
    spec = idiorust.RunSpec(open20, "ID", "D1", 0, t_max=1.0)
    calls: list[tuple[Callable[[], object], str]] = [
        (lambda: _core.run_batch([1]), "argument `specs[0]`: expected a RunSpec, got 1 (int)"),
        (lambda: _core.run_batch([spec, "x"]), "argument `specs[1]`: expected a RunSpec"),
        (lambda: _core.run_batch("m1"), "argument `specs`: expected an iterable of RunSpec"),
        (lambda: _core.run_stream(None), "argument `specs`: expected an iterable of RunSpec"),
        (lambda: _core.run(open20), "argument `spec`: expected a RunSpec"),
        (lambda: idiorust.RunSpec("m1", "ID"), "argument `maze`: expected a Maze, got 'm1'"),
        (lambda: idiorust.Simulation(spec), "argument `maze`: expected a Maze"),
    ]
    for call, message in calls:
        with pytest.raises(idiorust.ConfigError) as info:
            call()
        assert isinstance(info.value, idiorust.IdiorustError)
        assert message in str(info.value), str(info.value)
    (result,) = _core.run_batch((s for s in [spec]), threads=1)  # any iterable of specs
    assert result.summary["T"] == 1.0


def test_check_params_applies_the_rules_of_runspec(open20: idiorust.Maze) -> None:
    assert _core.check_params() is None
    _core.check_params("r8", mu_stall=40, mu_free=None, seed=2**63 - 1, threads=2, paratope="D2")
    _core.check_params(eta=0.0, b=0.0, k1=0.0, k2=1.0, exact=True, log=True)
    bad = [
        ({"eta": 1.5}, "eta"),
        ({"eta": "x"}, "eta"),
        ({"b": -1e-9}, "b"),
        ({"k1": -1.0}, "k1"),
        ({"seed": 2**63}, "seed"),
        ({"seed": -1}, "seed"),
        ({"threads": 0}, "threads"),
        ({"paratope": "D9"}, "D9"),
        ({"mu_stall": 100.5}, "mu"),
        ({"t_max": 0.0}, "t_max"),
        ({"interval": 1e-9, "t_max": 1.0}, "interval"),
        ({"exact": True, "pose_jitter_xy": 0.05}, "pose_jitter_xy"),
        ({"colour": 3}, "colour"),
    ]
    for kwargs, argument in bad:
        with pytest.raises(idiorust.ConfigError, match=argument):
            _core.check_params("R8", **kwargs)
        # The same inputs fail RunSpec the same way (one rule, one message).
        if "threads" not in kwargs and "colour" not in kwargs:
            with pytest.raises(idiorust.ConfigError) as spec_error:
                idiorust.RunSpec(open20, "R8", **kwargs)  # type: ignore[arg-type]
            with pytest.raises(idiorust.ConfigError) as check_error:
                _core.check_params("R8", **kwargs)
            assert str(spec_error.value) == str(check_error.value)
    with pytest.raises(idiorust.ConfigError, match="mu_stall applies to R7, R8, R9 and RM only"):
        _core.check_params("R1", mu_stall=40.0)
    with pytest.raises(idiorust.ConfigError, match="R10"):
        _core.check_params("R10")
    # Without a system, the mu rates get their ranges only: whether the system takes them is
    # decided once it is known.
    _core.check_params(mu_stall=40.0, mu_free=10.0)
    with pytest.raises(idiorust.ConfigError, match="mu_stall"):
        _core.check_params(mu_stall=100.5)
    with pytest.raises(idiorust.ConfigError, match="mu_stall applies to R7, R8, R9 and RM only"):
        _core.check_params("ID", mu_stall=40.0)


def test_eta_zero_switches_learning_off() -> None:
    c = idiorust.Controller("ID", "D1", eta=0.0)
    before = c.paratope.copy()
    c.step(free_summary())
    rec = c.step(free_summary(distance_travelled=0.0))
    assert rec["rl"] is not None and rec["rl"]["tau"] == 0.0
    np.testing.assert_array_equal(c.paratope, before)


def test_names_come_from_the_native_module(open20: idiorust.Maze) -> None:
    assert tuple(_core.systems()) == _core.SYSTEMS
    assert _core.SYSTEMS[0] == "ID" and _core.SYSTEMS[10] == "RL" and len(_core.SYSTEMS) == 12
    assert _core.SYSTEMS[11:] == _core.EXTENSION_SYSTEMS == ("RM",)
    assert _core.PARATOPES == ("D1", "D2", "D3")
    assert _core.MAX_SEED == 2**63 - 1
    # System names are case-insensitive and normalised; I_D is an alias of ID.
    for given, canonical in [("r8", "R8"), ("i_d", "ID"), ("Rl", "RL"), (" id ", "ID")]:
        assert idiorust.system_name(given) == canonical
        assert idiorust.RunSpec(open20, given).system == canonical
    assert idiorust.RunSpec(open20, "ID", seed=_core.MAX_SEED).seed == _core.MAX_SEED


def test_exact_is_simparams_exact(open20: idiorust.Maze) -> None:
    zeros = {
        "laser_noise": 0.0,
        "sonar_noise": 0.0,
        "pose_jitter_xy": 0.0,
        "pose_jitter_theta": 0.0,
    }
    a = idiorust.RunSpec(open20, "R8", seed=4, t_max=10.0, exact=True)
    b = idiorust.RunSpec(open20, "R8", seed=4, t_max=10.0, **zeros)
    assert a.key() == b.key()
    assert repr(idiorust.run(a).summary) == repr(idiorust.run(b).summary)  # NaN-safe
    noisy = idiorust.RunSpec(open20, "R8", seed=4, t_max=10.0)
    assert noisy.key() != a.key()
    # No noise: the same pose reads the same ranges whatever the seed.
    one = idiorust.Simulation(open20, seed=1, exact=True).sense()["laser_ranges"]
    two = idiorust.Simulation(open20, seed=2, exact=True).sense()["laser_ranges"]
    np.testing.assert_array_equal(one, two)
    three = idiorust.Simulation(open20, seed=1).sense()["laser_ranges"]
    assert not np.array_equal(one, three)


def test_simulation_refuses_to_step_past_t_max(open20: idiorust.Maze) -> None:
    sim = idiorust.Simulation(open20, t_max=1.2, exact=True)
    for _ in range(3):  # 1.2 s at 0.5 s: three intervals, the last ending at 1.5 s
        assert not sim.done
        sim.step(command=(0.1, 0.0))
    assert sim.done and sim.iterations == 3 and sim.time == pytest.approx(1.5)
    with pytest.raises(idiorust.SimulationError, match="done") as info:
        sim.step(command=(0.1, 0.0))
    assert isinstance(info.value, idiorust.IdiorustError)
    assert "t_max" in str(info.value)
    sim.reset(seed=0)
    assert not sim.done and sim.iterations == 0
    sim.step(antibody=3)


def test_stall_epsilon_is_read_by_the_simulation(open20: idiorust.Maze) -> None:
    """A 0.01 m/s creep covers 0.005 m in an interval: a stall below the default 0.01 m,
    not below 0.001 m."""
    default = idiorust.Simulation(open20, exact=True).step(command=(0.01, 0.0))
    assert default["stalled"] and 0.0 < default["distance"] < 0.01
    fine = idiorust.Simulation(open20, exact=True, stall_epsilon=0.001).step(command=(0.01, 0.0))
    assert not fine["stalled"] and fine["distance"] == default["distance"]
    # Standing still is never a stall.
    assert not idiorust.Simulation(open20, exact=True).step(command=(0.0, 0.0))["stalled"]


def test_too_many_iterations_names_the_real_constraint(open20: idiorust.Maze) -> None:
    with pytest.raises(idiorust.ConfigError) as info:
        idiorust.RunSpec(open20, "ID", interval=1e-9, t_max=1.0)
    text = str(info.value)
    assert "control iterations" in text and "interval" in text and "t_max" in text
    with pytest.raises(idiorust.ConfigError, match="sub-steps"):
        idiorust.Simulation(open20, substep=1e-9)


def test_maze_error_attributes(tmp_path: Path) -> None:
    text = (ROOT / "mazes" / "bench-open20.toml").read_text()
    with pytest.raises(idiorust.MazeError) as info:
        idiorust.Maze.from_string(text + "\ncolour = 3\n", name="extra.toml")
    e = info.value
    assert e.kind == "unknown_field" and e.file == "extra.toml"
    assert e.field is not None and e.field.endswith("colour")
    assert isinstance(e.line, int) and e.line > 1
    with pytest.raises(idiorust.MazeError) as info:
        idiorust.Maze.load(tmp_path / "missing.toml")
    assert info.value.kind == "io" and info.value.line is None and info.value.field is None
    assert str(tmp_path / "missing.toml") in str(info.value.file)
    # Raised from Python, the attributes exist and are None.
    plain = idiorust.MazeError("by hand")
    assert (plain.kind, plain.file, plain.line, plain.field) == (None, None, None, None)


def test_controller_takes_the_variants_and_refuses_simulator_parameters() -> None:
    def chosen(**params: object) -> list[int]:
        c = idiorust.Controller("ID", seed=3, **params)  # type: ignore[arg-type]
        return [int(c.step(free_summary())["executed"]) for _ in range(40)]

    default = chosen()
    assert chosen() == default  # a pure function of its parameters and seed
    # I_D exploring half the time executes other antibodies than the network's beta
    assert chosen(epsilon=0.5) != default
    assert chosen(ties="lowest") == default  # the default reading, named
    with pytest.raises(idiorust.ConfigError, match="takes no parameter `t_max`"):
        idiorust.Controller("ID", t_max=10.0)
    with pytest.raises(idiorust.ConfigError, match="takes no parameter `colour`"):
        idiorust.Controller("ID", colour=1.0)
    with pytest.raises(idiorust.ConfigError, match="ties"):
        idiorust.Controller("ID", ties="sometimes")


def test_network_step_takes_the_network_variants() -> None:
    p = idiorust.load_paratope("D1")
    c = np.linspace(0.2, 3.0, 16)
    default = idiorust.network_step(p, c, [3])
    forgetful = idiorust.network_step(p, c, [3], memory="off")
    # without memory every concentration restarts at 1, so beta is the argmax of Sg alone
    assert forgetful["beta"] == int(np.argmax(forgetful["Sg"]))
    np.testing.assert_array_equal(forgetful["S1"], default["S1"])
    assert not np.array_equal(forgetful["concentrations"], default["concentrations"])
    no_s3 = idiorust.network_step(p, c, [3], stimulation="off")
    assert np.all(no_s3["S3"] == 0.0) and np.any(default["S3"] != 0.0)
    with pytest.raises(idiorust.ConfigError, match="network_step takes no parameter `eta`"):
        idiorust.network_step(p, c, [3], eta=0.2)


def test_controller_accepts_every_controller_parameter_by_name() -> None:
    from dataclasses import fields

    from idiorust.plan.plans import Params

    simulator = {"substep", "t_max", "laser_noise", "sonar_noise", "pose_jitter_xy"}
    simulator |= {"pose_jitter_theta", "exact", "stall_count"}
    names = [f.name for f in fields(Params) if f.name not in simulator]
    assert "ties" in names and "memory_weight" in names
    idiorust.Controller("RM", **dict.fromkeys(names))  # None: each default
    for name in simulator:
        with pytest.raises(idiorust.ConfigError, match=f"takes no parameter `{name}`"):
            idiorust.Controller("ID", **{name: None})
