"""The Gymnasium environments (idiorust.gym) on the real simulator: Gymnasium's own checker,
seeding, the spaces' exact bounds, termination and truncation, the rewards, the vector
environment against single ones, and the errors."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from idiorust import _core
from idiorust.errors import ConfigError, MazeError, SimulationError
from optional import require

gymnasium = require("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.vector import AutoresetMode  # noqa: E402

from idiorust import gym as igym  # noqa: E402


def _generated_maze_file(tmp_path: Path) -> Path:
    text, _ = _core.Maze.generate("ring", 4, 3)
    path = tmp_path / "ring4.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("maze", "kwargs"),
    [
        ("m1", {}),
        ("m2", {"action": "command", "reward": "progress", "pose": True}),
        ("file", {"blob_slots": 2, "render_mode": "rgb_array"}),
    ],
    ids=["m1", "m2-command-progress-pose", "generated-file-rgb"],
)
def test_check_env_passes(maze: str, kwargs: dict[str, Any], tmp_path: Path) -> None:
    name: str | Path = _generated_maze_file(tmp_path) if maze == "file" else maze
    env = gymnasium.make(igym.ENV_ID, maze=name, **kwargs)
    if kwargs.get("action") == "command":
        # The command box is in the robot's units (m/s, rad/s), not normalised: Gymnasium's
        # recommendation, and nothing else, is expected.
        with pytest.warns(UserWarning, match="symmetric and normalized") as record:
            check_env(env.unwrapped)
        assert len(record) == 1
    else:
        check_env(env.unwrapped)
    env.close()


def test_the_id_is_registered_and_make_vec_uses_the_native_vector() -> None:
    assert igym.ENV_ID in gymnasium.registry
    env = gymnasium.make("idiorust/Maze-v0")
    assert isinstance(env.unwrapped, igym.MazeEnv)
    envs = gymnasium.make_vec(igym.ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(envs, gymnasium.vector.VectorEnv)
    assert isinstance(envs, igym.MazeVectorEnv)
    # Gymnasium's default autoreset mode, and the one implemented.
    assert gymnasium.vector.SyncVectorEnv([lambda: env]).metadata["autoreset_mode"] == (
        AutoresetMode.NEXT_STEP
    )
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = envs.reset(seed=0)
    assert obs["laser"].shape == (3, 361)
    assert info["iterations"].tolist() == [0, 0, 0]


def _episode(env: Any, seed: int, steps: int, actions_seed: int = 5) -> list[Any]:
    rng = np.random.default_rng(actions_seed)
    obs, info = env.reset(seed=seed)
    trace: list[Any] = [obs, info["run_seed"]]
    for _ in range(steps):
        if env.unwrapped._action == "antibody":
            action: Any = int(rng.integers(16))
        else:
            action = env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((obs, reward, terminated, truncated))
        if terminated or truncated:
            break
    return trace


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray | np.generic):
        return bool(a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes())
    return bool(a == b)


def test_a_seeded_episode_is_bit_identical_and_the_seed_moves_the_start() -> None:
    env = igym.MazeEnv("m1")
    first = _episode(env, 7, 120)
    again = _episode(env, 7, 120)
    assert _same(first, again)
    other = _episode(env, 8, 120)
    assert first[1] != other[1]
    # The start jitter comes from the seed: the first scans differ.
    assert first[0]["laser"].tobytes() != other[0]["laser"].tobytes()
    # A fresh environment gives the same episode for the same seed.
    assert _same(first, _episode(igym.MazeEnv("m1"), 7, 120))


def test_every_observation_lies_in_its_space_with_exact_dtypes() -> None:
    env = igym.MazeEnv("m2", pose=True, blob_slots=3)
    space = env.observation_space
    assert space["laser"].dtype == np.float32 and space["laser"].shape == (361,)
    assert float(space["laser"].high.max()) == 8.0 and float(space["laser"].low.min()) == 0.0
    assert float(space["sonar"].high.max()) == 5.0 and space["sonar"].shape == (8,)
    half = np.float32(math.radians(30))
    assert space["blobs"].shape == (3, 4)
    assert space["blobs"].high[0].tolist() == [1.0, half, np.float32(math.radians(60)), 8.0]
    assert space["blobs"].low[0].tolist() == [0.0, -half, 0.0, 0.0]
    assert isinstance(space["antigens"], gymnasium.spaces.MultiBinary)
    assert space["antigens"].n == 8
    assert space["stall"] == gymnasium.spaces.Discrete(2)
    geometry = env.maze.geometry()
    assert space["pose"].low.tolist()[:2] == [np.float32(v) for v in geometry["bounds"][:2]]
    obs, _ = env.reset(seed=3)
    seen = False
    stalled = False
    rng = np.random.default_rng(0)
    for t in range(400):
        assert space.contains(obs), t
        assert obs["antigens"][3] + obs["antigens"][4] == 1  # exactly one of open / crowded
        seen |= bool(obs["blobs"][0, 0] == 1.0)
        stalled |= bool(obs["stall"] == 1)
        if obs["stall"] == 1:
            assert obs["antigens"][5] == 1
        obs, _, terminated, truncated, _ = env.step(int(rng.integers(16)))
        if terminated or truncated:
            break
    assert stalled and seen  # both flags' states occurred, so both were checked in the space


def test_the_pose_and_the_verdicts_follow_a_controllers_run() -> None:
    """An episode of I_D's own choices (run seed 3) is I_D's run: the same poses, the same
    presenting antigens."""
    maze = _core.Maze.load("m1")
    result = _core.run(_core.RunSpec(maze, "ID", "D1", seed=3, t_max=40.0, log=True))
    log = result.log
    env = igym.MazeEnv(maze, pose=True, t_max=40.0)
    obs, info = env.reset(options={"run_seed": 3})
    assert info["run_seed"] == 3
    n = len(log["x"])
    for t in range(n):
        expected = np.array([log["x"][t], log["y"][t], log["theta"][t]], dtype=np.float32)
        assert obs["pose"].tobytes() == expected.tobytes(), t
        bits = sum(int(b) << k for k, b in enumerate(obs["antigens"]))
        assert bits == int(log["presenting"][t]), t
        obs, reward, terminated, truncated, info = env.step(int(log["executed"][t]))
        assert reward in (1.0, -1.0)
    assert truncated and not terminated
    assert info["iterations"] == n == 80
    assert info["T"] == 40.0


def _completing_run(maze: Any) -> tuple[int, Any]:
    for seed in range(1, 13):
        result = _core.run(_core.RunSpec(maze, "ID", "D1", seed=seed, log=True))
        if result.summary["completed"]:
            return seed, result
    pytest.fail("no I_D run of seeds 1-12 completed M1")


def test_passing_the_last_door_terminates_and_the_progress_reward_pays_each_door() -> None:
    maze = _core.Maze.load("m1")
    seed, result = _completing_run(maze)
    env = igym.MazeEnv(maze, reward="progress", door_bonus=5.0)
    env.reset(options={"run_seed": seed})
    executed = result.log["executed"]
    doors = 0
    total = 0.0
    for t, k in enumerate(executed):
        _, reward, terminated, truncated, info = env.step(int(k))
        total += float(reward)
        closed = info["doors_passed"] - doors
        doors = info["doors_passed"]
        # Progress over one interval is at most M x interval (1 m) either way.
        assert abs(float(reward) - 5.0 * closed) <= 1.0 + 1e-9, t
        assert terminated == (t == len(executed) - 1)
        assert not truncated
    assert terminated and info["completed"] and doors == 3
    assert info["T"] == result.summary["T"]
    assert info["episode_return"] == pytest.approx(total)
    assert info["sigma"] == result.summary["sigma"]
    assert info["distance"] == result.summary["distance"]
    with pytest.raises(SimulationError, match="reset"):
        env.step(3)


def test_truncation_at_t_max_and_the_info_so_far() -> None:
    env = igym.MazeEnv("m1", t_max=2.0)
    _, info = env.reset(seed=1)
    assert info["iterations"] == 0 and math.isnan(info["rl_success"])
    for t in range(1, 5):
        _, reward, terminated, truncated, info = env.step(3)
        assert info["iterations"] == t and info["T"] == 0.5 * t
        assert info["verdict"] == reward
        assert truncated == (t == 4) and not terminated
    assert 0.0 <= info["rl_success"] <= 1.0


def _single_traces(n: int, seed: int, steps: int, actions: np.ndarray, **kw: Any) -> list[Any]:
    traces = []
    for i in range(n):
        env = igym.MazeEnv("m1", **kw)
        obs, _ = env.reset(seed=seed + i)
        trace = [obs]
        over = False
        for t in range(steps):
            if over:
                obs, _ = env.reset()
                trace.append((obs, 0.0, False, False))
                over = False
                continue
            obs, reward, terminated, truncated, _ = env.step(actions[t, i])
            over = terminated or truncated
            trace.append((obs, reward, terminated, truncated))
        traces.append(trace)
    return traces


@pytest.mark.parametrize("threads", [1, 2, 3])
@pytest.mark.parametrize("copy", [True, False])
def test_the_vector_runs_the_episodes_of_single_environments(threads: int, copy: bool) -> None:
    n, steps, seed = 4, 30, 10
    rng = np.random.default_rng(1)
    actions = rng.integers(0, 16, size=(steps, n))
    expected = _single_traces(n, seed, steps, actions, t_max=4.0, reward="progress")
    envs = gymnasium.make_vec(
        igym.ENV_ID,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        t_max=4.0,
        reward="progress",
        threads=threads,
        copy=copy,
    )
    assert envs.threads == threads
    obs, _ = envs.reset(seed=seed)
    for i in range(n):
        assert _same(
            {k: v[i] for k, v in obs.items() if k != "stall"},
            {k: v for k, v in expected[i][0].items() if k != "stall"},
        )
    resets = 0
    for t in range(steps):
        obs, reward, terminated, truncated, info = envs.step(actions[t])
        for i in range(n):
            e_obs, e_reward, e_term, e_trunc = expected[i][t + 1]
            got = {k: v[i] for k, v in obs.items()}
            assert int(got.pop("stall")) == int(e_obs["stall"])
            assert _same(got, {k: v for k, v in e_obs.items() if k != "stall"}), (t, i)
            assert (float(reward[i]), bool(terminated[i]), bool(truncated[i])) == (
                e_reward,
                e_term,
                e_trunc,
            ), (t, i)
            resets += int(e_reward == 0.0 and not e_term and info["iterations"][i] == 0)
        assert info["_iterations"].all()
    # 4 s episodes of 8 steps: every robot was autoreset at least twice.
    assert resets >= 2 * n


def test_the_action_boxes_and_their_float32_bounds() -> None:
    env = igym.MazeEnv("m1", action="command")
    box = env.action_space
    assert box.dtype == np.float32
    assert box.low.tolist() == [np.float32(-0.15), np.float32(-math.pi / 2)]
    assert box.high.tolist() == [2.0, np.float32(math.pi / 2)]
    env.reset(seed=0)
    # The float32 bounds round the limits outward or inward: both ends are accepted.
    for action in (box.low, box.high):
        env.step(action.copy())
    with pytest.raises(ConfigError, match="outside the action space"):
        env.step(np.array([2.5, 0.0], dtype=np.float32))
    assert igym.MazeEnv("m1").action_space == gymnasium.spaces.Discrete(16)


def test_rgb_frames_show_the_robot_moving() -> None:
    env = igym.MazeEnv("m1", render_mode="rgb_array", render_width=320)
    env.reset(seed=0)
    first = env.render()
    assert first is not None and first.dtype == np.uint8 and first.ndim == 3
    assert first.shape[1] == 320 and first.shape[2] == 3
    for _ in range(6):
        env.step(3)
    later = env.render()
    assert later is not None and later.shape == first.shape
    assert not np.array_equal(first, later)
    vector = igym.MazeVectorEnv(2, render_mode="rgb_array", render_width=200)
    vector.reset(seed=0)
    frames = vector.render()
    assert frames is not None and len(frames) == 2 and frames[0].shape[1] == 200


def test_bad_input_is_refused_with_its_name(monkeypatch: pytest.MonkeyPatch) -> None:
    env = igym.MazeEnv("m1")
    with pytest.raises(SimulationError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    for bad, words in ((16, "out of range"), (-1, "out of range"), (1.5, "antibody index")):
        with pytest.raises(ConfigError, match=words):
            env.step(bad)
    with pytest.raises(ConfigError, match="run_seed"):
        env.reset(options={"run_seed": -1})
    with pytest.raises(ConfigError, match="unknown option"):
        env.reset(options={"pose": (1, 1, 0)})
    with pytest.raises(MazeError):
        igym.MazeEnv("no-such-maze")
    with pytest.raises(ConfigError, match="unknown parameter `b`"):
        igym.MazeEnv("m1", b=80)
    with pytest.raises(ConfigError, match="reward"):
        igym.MazeEnv("m1", reward="distance")
    with pytest.raises(ConfigError, match="door_bonus"):
        igym.MazeEnv("m1", door_bonus=2.0)
    with pytest.raises(ConfigError, match="blob_slots"):
        igym.MazeEnv("m1", blob_slots=0)
    with pytest.raises(ConfigError, match="t_max"):
        igym.MazeEnv("m1", t_max=-1.0)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(igym.sys, "platform", "linux")
    with pytest.raises(ConfigError, match="needs a display"):
        igym.MazeEnv("m1", render_mode="human")
    envs = igym.MazeVectorEnv(3)
    with pytest.raises(SimulationError, match="reset"):
        envs.step(np.zeros(3, dtype=np.int64))
    envs.reset(seed=1)
    with pytest.raises(ConfigError, match=r"actions\[1\] = 99"):
        envs.step(np.array([0, 99, 0]))
    # int64 indices are checked natively, other integer types here: the same error.
    with pytest.raises(ConfigError, match=r"actions\[2\] = -1: an antibody index must be 0-15"):
        envs.step(np.array([0, 0, -1], dtype=np.int64))
    with pytest.raises(ConfigError, match=r"actions\[0\] = 16: an antibody index must be 0-15"):
        envs.step(np.array([16, 0, 0], dtype=np.int32))
    with pytest.raises(ConfigError, match="shape"):
        envs.step(np.zeros(3, dtype=np.float64))
    _, _, _, _, infos = envs.step(np.array([1, 2, 3], dtype=np.uint8))
    assert infos["iterations"].tolist() == [1, 1, 1]
    # A robot the next step resets ignores its action, but a bad one is still refused.
    short = igym.MazeVectorEnv(2, t_max=0.5)
    short.reset(seed=0)
    _, _, _, truncated, _ = short.step(np.zeros(2, dtype=np.int64))
    assert truncated.all()
    with pytest.raises(ConfigError, match=r"actions\[0\] = 99"):
        short.step(np.array([99, 0]))
    with pytest.raises(ConfigError, match="shape"):
        envs.step(np.zeros(2, dtype=np.int64))
    with pytest.raises(ConfigError, match="3 seeds"):
        envs.reset(seed=[1, 2])
    with pytest.raises(ConfigError, match="num_envs"):
        igym.MazeVectorEnv(0)
