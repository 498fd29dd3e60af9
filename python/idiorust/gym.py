"""Gymnasium environments over idiorust's mazes (docs/gym.md).

``MazeEnv`` is one Pioneer 3 in one maze (a builtin name, a maze file or a ``Maze``), stepped
one control interval at a time by an agent's action: an antibody of Table 2 (``Discrete(16)``,
the paper's action space) or a motor command (a ``Box`` of (linear, angular) within Table 2's
span). ``MazeVectorEnv`` steps many robots in one native call (the GIL released, the robots
on a rayon pool), with Gymnasium's next-step autoreset. Both are registered as
``idiorust/Maze-v0`` when this module is imported::

    import gymnasium
    import idiorust.gym

    env = gymnasium.make("idiorust/Maze-v0", maze="m1")
    envs = gymnasium.make_vec(
        "idiorust/Maze-v0", num_envs=64, vectorization_mode="vector_entry_point"
    )

The simulation, the sensors, the RL rule's verdict and the shaped reward are the native
module's (``idio_sim::vector``); this module builds the spaces, the seeding and the
pictures.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, SupportsFloat

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.utils import seeding
    from gymnasium.vector import AutoresetMode, VectorEnv
    from gymnasium.vector.utils import batch_space
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "idiorust.gym needs Gymnasium: pip install 'idiorust[gym]' (gymnasium>=1.1)"
    ) from exc

from idiorust import _core
from idiorust.errors import ConfigError, SimulationError
from idiorust.viz.replay import MazeCanvas

if TYPE_CHECKING:
    from PIL import Image as PILImage

__all__ = [
    "ACTIONS",
    "ENV_ID",
    "REWARDS",
    "MazeEnv",
    "MazeVectorEnv",
    "observation_space",
    "register_envs",
]

#: The id both environments are registered under.
ENV_ID = "idiorust/Maze-v0"
#: The action spaces: an antibody index (Discrete(16)) or a (linear, angular) command (Box).
ACTIONS = ("antibody", "command")
#: The rewards: the RL rule's verdict (+1 / -1), or progress toward the next door plus a
#: bonus per door passed.
REWARDS = ("verdict", "progress")
#: Frames per second of the "human" window: the control interval's 2 Hz, in real time.
RENDER_FPS = 2
_ANTIBODIES = 16
_ANTIGENS = 8

_MazeLike = str | os.PathLike[str] | _core.Maze


def _load(maze: _MazeLike) -> _core.Maze:
    if isinstance(maze, _core.Maze):
        return maze
    if not isinstance(maze, str | os.PathLike):
        raise ConfigError(f"argument `maze`: expected a maze name, a path or a Maze, got {maze!r}")
    return _core.Maze.load(os.fspath(maze))


def _choice(value: object, name: str, accepted: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in accepted:
        names = ", ".join(f'"{a}"' for a in accepted)
        raise ConfigError(f"argument `{name}`: expected one of {names}, got {value!r}")
    return value


def _f32(value: float) -> np.float32:
    """A bound as float32, rounded to nearest as the native module rounds the readings, so a
    reading within the f64 bound stays within the float32 one."""
    return np.float32(value)


def observation_space(limits: Mapping[str, Any]) -> spaces.Dict:
    """The observation space of an environment with these ``limits`` (``_core.VectorEnv``'s):
    ``laser`` (361 ranges, m), ``sonar`` (8 rear ranges, m), ``blobs`` (slots x (visible,
    bearing rad, width rad, range m), the widest first), ``antigens`` (MultiBinary(8)),
    ``stall`` (Discrete(2)) and, when asked for, ``pose`` (x m, y m, heading rad)."""
    k, columns = int(limits["blob_slots"]), int(limits["blob_columns"])
    half = float(limits["camera_fov"]) / 2
    low = np.tile(np.array([0, -half, 0, 0], dtype=np.float64), (k, 1))
    high = np.tile(
        np.array([1, half, float(limits["camera_fov"]), float(limits["camera_range"])]), (k, 1)
    )
    assert low.shape == (k, columns)
    parts: dict[str, spaces.Space[Any]] = {
        "laser": spaces.Box(
            np.float32(0),
            _f32(limits["laser_range"]),
            shape=(int(limits["laser_samples"]),),
            dtype=np.float32,
        ),
        "sonar": spaces.Box(
            np.float32(0), _f32(limits["sonar_range"]), shape=(8,), dtype=np.float32
        ),
        "blobs": spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32),
        "antigens": spaces.MultiBinary(_ANTIGENS),
        "stall": spaces.Discrete(2),
    }
    if limits["pose"]:
        xmin, ymin, xmax, ymax = (float(v) for v in limits["bounds"])
        parts["pose"] = spaces.Box(
            np.array([xmin, ymin, -math.pi], dtype=np.float32),
            np.array([xmax, ymax, math.pi], dtype=np.float32),
            dtype=np.float32,
        )
    return spaces.Dict(parts)


def _action_space(limits: Mapping[str, Any], action: str) -> spaces.Space[Any]:
    if action == "antibody":
        return spaces.Discrete(_ANTIBODIES)
    return spaces.Box(
        np.array(limits["command_low"], dtype=np.float32),
        np.array(limits["command_high"], dtype=np.float32),
        dtype=np.float32,
    )


def _views(native: _core.VectorEnv) -> dict[str, np.ndarray]:
    """The observation arrays as views of the native buffers, one row per robot."""
    floats = native.floats
    n = native.num_envs
    out: dict[str, np.ndarray] = {}
    start = 0
    limits = native.limits
    for name, length in native.layout:
        if length == 0:
            continue
        view = floats[:, start : start + length]
        if name == "blobs":
            view = view.reshape(n, int(limits["blob_slots"]), int(limits["blob_columns"]))
        out[name] = view
        start += length
    out["antigens"] = native.antigens
    out["stall"] = native.stall
    return out


def _run_seed(rng: np.random.Generator) -> int:
    """The seed of a run's streams (start jitter, sensor noise), drawn from ``rng``."""
    return int(rng.integers(0, _core.MAX_SEED))


def _check_run_seed(options: Mapping[str, Any] | None) -> int | None:
    if options is None:
        return None
    if not isinstance(options, Mapping):
        raise ConfigError(f"reset: options must be a dict, got {options!r}")
    unknown = sorted(set(options) - {"run_seed"})
    if unknown:
        raise ConfigError(f"reset: unknown option(s) {unknown}; the only option is run_seed")
    seed = options.get("run_seed")
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ConfigError(f"reset: option run_seed must be an integer, got {seed!r}")
    if not 0 <= int(seed) < _core.MAX_SEED:
        raise ConfigError(f"reset: option run_seed must be in [0, 2**63), got {seed}")
    return int(seed)


def _has_display() -> bool:
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class _Renderer:
    """Draws one robot in its maze with Pillow: the maze once, then per frame the laser fan
    (the readings as sensed), the doors (closed ones filled), the markers and the robot."""

    def __init__(self, maze: _core.Maze, width: int) -> None:

        if isinstance(width, bool) or not isinstance(width, int) or not 64 <= width <= 4096:
            raise ConfigError(
                f"argument `render_width`: expected an integer in [64, 4096], got {width!r}"
            )
        self.canvas = MazeCanvas(dict(maze.geometry()), width)
        self.width, self.height = width, self.canvas.height

    def frame(
        self,
        pose: tuple[float, float, float],
        doors_closed: int,
        laser: np.ndarray,
    ) -> np.ndarray:
        from PIL import ImageDraw

        x, y, th = pose
        c = self.canvas
        im: PILImage.Image = c.base.copy()
        draw = ImageDraw.Draw(im)
        xs, ys, ths = np.array([x]), np.array([y]), np.array([th])
        origins, ends = _core.query_laser_fan(xs, ys, ths, np.asarray(laser)[None, :])
        c.draw_fan(draw, origins[0], ends[0])
        c.draw_doors(draw, doors_closed)
        c.draw_robot(draw, _core.query_footprints(xs, ys, ths)[0], x, y, th)
        return np.asarray(im.convert("RGB"))


class _Window:
    """The "human" mode's window: a matplotlib figure showing the frames."""

    def __init__(self) -> None:
        import matplotlib.pyplot as plt

        self.plt = plt
        self.figure: Any = None
        self.image: Any = None

    def show(self, frame: np.ndarray) -> None:
        if self.figure is None:
            self.plt.ion()
            self.figure, ax = self.plt.subplots()
            ax.set_axis_off()
            self.image = ax.imshow(frame)
        else:
            self.image.set_data(frame)
        self.plt.pause(1 / RENDER_FPS)

    def close(self) -> None:
        if self.figure is not None:
            self.plt.close(self.figure)
            self.figure = None


def _check_render_mode(render_mode: str | None, modes: Sequence[str]) -> None:
    if render_mode == "human" and not _has_display():
        raise ConfigError(
            'render_mode="human" needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); '
            'use render_mode="rgb_array" and show the frames yourself'
        )
    if render_mode is not None and render_mode not in modes:
        raise ConfigError(
            f"argument `render_mode`: expected None or one of {list(modes)}, got {render_mode!r}"
        )


class MazeEnv(gymnasium.Env[dict[str, Any], Any]):
    """One robot in one maze, stepped one control interval per action (docs/gym.md).

    ``action="antibody"`` (default): ``Discrete(16)``, antibody k of Table 2 executed on the
    current sensors. ``action="command"``: a float32 ``Box`` of (linear m/s, angular rad/s)
    spanning Table 2's commands. ``reward="verdict"`` (default): the RL rule's verdict on the
    action, +1 success, -1 failure; ``reward="progress"``: metres gained toward the midpoint
    of the next door's opening, plus ``door_bonus`` (default 1) per door passed. The episode
    terminates when the last door is passed and is truncated at ``t_max``. ``blob_slots`` is the
    number of camera blob slots, ``pose=True`` adds the pose to the observation. The other
    keywords are the simulator's (``t_max``, ``interval``, ``laser_noise``, ``exact``...)."""

    # "human" is offered only where a display exists (check_env makes every listed mode).
    # Gymnasium's own attribute, a class-level dict in its base classes.
    metadata: dict[str, Any] = {  # noqa: RUF012
        "render_modes": ["rgb_array", "human"] if _has_display() else ["rgb_array"],
        "render_fps": RENDER_FPS,
    }

    def __init__(
        self,
        maze: _MazeLike = "m1",
        *,
        action: str = "antibody",
        reward: str = "verdict",
        door_bonus: float | None = None,
        blob_slots: int | None = None,
        pose: bool = False,
        render_mode: str | None = None,
        render_width: int = 480,
        **params: Any,
    ) -> None:
        self.maze = _load(maze)
        self._action = _choice(action, "action", ACTIONS)
        _choice(reward, "reward", REWARDS)
        _check_render_mode(render_mode, self.metadata["render_modes"])
        self._native = _core.VectorEnv(
            self.maze,
            [0],
            action=self._action,
            reward=reward,
            door_bonus=door_bonus,
            blob_slots=blob_slots,
            pose=pose,
            threads=1,
            **params,
        )
        self.limits = dict(self._native.limits)
        self.observation_space = observation_space(self.limits)
        self.action_space = _action_space(self.limits, self._action)
        self.render_mode = render_mode
        views = _views(self._native)
        self._rows = {k: v[0] for k, v in views.items() if k != "stall"}
        self._stall = views["stall"]
        self._reward = self._native.reward
        self._terminated = self._native.terminated
        self._truncated = self._native.truncated
        self._actions: np.ndarray = (
            np.zeros((1, 2), dtype=np.float32)
            if self._action == "command"
            else np.zeros(1, dtype=np.int64)
        )
        self._low, self._high = self.limits["command_low"], self.limits["command_high"]
        self._seeds = np.zeros(1, dtype=np.uint64)
        self._over = True
        self.run_seed: int | None = None
        self._renderer: _Renderer | None = None
        self._render_width = render_width
        if render_mode is not None:
            self._renderer = _Renderer(self.maze, render_width)
        self._window: _Window | None = None

    def _observation(self) -> dict[str, Any]:
        obs: dict[str, Any] = {k: v.copy() for k, v in self._rows.items()}
        obs["stall"] = np.int64(self._stall[0])
        return obs

    def _info(self) -> dict[str, Any]:
        info = self._native.info_dict(0)
        info["run_seed"] = self.run_seed
        return info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """A new episode. ``seed`` seeds ``np_random``, from which the run's seed (its start
        jitter and sensor noise) is drawn; ``options={"run_seed": k}`` uses run seed k
        directly (the streams of ``idiorust run --seed k``)."""
        super().reset(seed=seed)
        run_seed = _check_run_seed(options)
        self.run_seed = _run_seed(self.np_random) if run_seed is None else run_seed
        self._native.reset([self.run_seed])
        self._over = False
        if self.render_mode == "human":
            self.render()
        return self._observation(), self._info()

    def _set_action(self, action: Any) -> None:
        if self._action == "antibody":
            if (
                isinstance(action, bool | np.bool_)
                or not isinstance(action, int | np.integer | np.ndarray)
                or (
                    isinstance(action, np.ndarray)
                    and (action.shape != () or action.dtype.kind not in "iu")
                )
            ):
                raise ConfigError(
                    f"step: the action must be an antibody index 0-15, got {action!r}"
                )
            k = int(action)
            if not 0 <= k < _ANTIBODIES:
                raise ConfigError(f"step: antibody {k} is out of range (0-15)")
            self._actions[0] = k
            return
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise ConfigError(f"step: the action must be a (linear, angular) pair, got {action!r}")
        if not self.action_space.contains(a):
            raise ConfigError(
                f"step: the command {a.tolist()} lies outside the action space "
                f"[{self._low}, {self._high}] (wrap the env in gymnasium.wrappers.ClipAction)"
            )
        self._actions[0] = a

    def step(self, action: Any) -> tuple[dict[str, Any], SupportsFloat, bool, bool, dict[str, Any]]:
        if self._over:
            raise SimulationError("step: the episode is over (or never began): call reset() first")
        self._set_action(action)
        self._native.step(self._actions, self._seeds)
        terminated, truncated = bool(self._terminated[0]), bool(self._truncated[0])
        self._over = terminated or truncated
        if self.render_mode == "human":
            self.render()
        return self._observation(), float(self._reward[0]), terminated, truncated, self._info()

    def render(self) -> np.ndarray | None:
        """The maze, the robot, its laser fan and the markers as an RGB array (``rgb_array``),
        or shown in a window (``human``)."""
        if self._renderer is None:
            gymnasium.logger.warn("render() called without a render_mode: nothing to draw")
            return None
        x, y, th, closed = self._native.state(0)
        frame = self._renderer.frame((x, y, th), closed, self._rows["laser"])
        if self.render_mode == "human":
            if self._window is None:
                self._window = _Window()
            self._window.show(frame)
            return None
        return frame

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None
        super().close()


class MazeVectorEnv(VectorEnv[dict[str, Any], np.ndarray, np.ndarray]):
    """``num_envs`` robots in one maze stepped by one native call (docs/gym.md): the same
    keywords as ``MazeEnv`` (no "human" mode) plus ``threads`` (the step's threads, default
    1) and ``copy`` (default True: fresh arrays each step; False: the observations and infos
    are the environment's own buffers, overwritten by the next step).

    Autoreset is Gymnasium's next-step mode: the step after a robot's episode ends resets
    that robot (its action is ignored) and returns its first observation with reward 0.
    Robot i is the single environment seeded ``seed + i``: the same episodes, bit for bit."""

    # Gymnasium's own attribute, a class-level dict in its base classes.
    metadata: dict[str, Any] = {  # noqa: RUF012
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": ["rgb_array"],
        "render_fps": RENDER_FPS,
    }

    def __init__(
        self,
        num_envs: int = 1,
        maze: _MazeLike = "m1",
        *,
        action: str = "antibody",
        reward: str = "verdict",
        door_bonus: float | None = None,
        blob_slots: int | None = None,
        pose: bool = False,
        threads: int = 1,
        copy: bool = True,
        render_mode: str | None = None,
        render_width: int = 480,
        **params: Any,
    ) -> None:
        if (
            isinstance(num_envs, bool)
            or not isinstance(num_envs, int)
            or not 1 <= num_envs <= 1 << 20
        ):
            raise ConfigError(
                f"argument `num_envs`: expected an integer in [1, 2**20], got {num_envs!r}"
            )
        if not isinstance(copy, bool):
            raise ConfigError(f"argument `copy`: expected True or False, got {copy!r}")
        self.maze = _load(maze)
        self._action = _choice(action, "action", ACTIONS)
        _choice(reward, "reward", REWARDS)
        _check_render_mode(render_mode, self.metadata["render_modes"])
        self._native = _core.VectorEnv(
            self.maze,
            [0] * num_envs,
            action=self._action,
            reward=reward,
            door_bonus=door_bonus,
            blob_slots=blob_slots,
            pose=pose,
            threads=threads,
            **params,
        )
        self.num_envs = num_envs
        self.limits = dict(self._native.limits)
        self.single_observation_space = observation_space(self.limits)
        self.single_action_space = _action_space(self.limits, self._action)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.render_mode = render_mode
        self.copy = copy
        self._views = _views(self._native)
        self._reward = self._native.reward
        self._terminated = self._native.terminated
        self._truncated = self._native.truncated
        info = self._native.info
        self._info_views = {
            name: info[:, j] for j, (name, _) in enumerate(self._native.info_fields)
        }
        self._mask = np.ones(num_envs, dtype=bool)
        # copy=False returns these views each step, in a fresh dict (a caller may edit it).
        self._info_template: dict[str, Any] = {}
        for name, view in self._info_views.items():
            self._info_template[name] = view
            self._info_template[f"_{name}"] = self._mask
        self._shape = (num_envs,)
        self._rngs: list[np.random.Generator | None] = [None] * num_envs
        self._next_seeds = np.zeros(num_envs, dtype=np.uint64)
        self.run_seeds = np.zeros(num_envs, dtype=np.uint64)
        self._started = False
        # The robots the next step resets (their episodes ended at the last one), or None.
        self._pending: np.ndarray | None = None
        self._renderer = _Renderer(self.maze, render_width) if render_mode is not None else None

    @property
    def threads(self) -> int:
        return self._native.threads

    def _outputs(self) -> tuple[dict[str, Any], dict[str, Any]]:
        if not self.copy:
            return dict(self._views), dict(self._info_template)
        obs: dict[str, Any] = {k: v.copy() for k, v in self._views.items()}
        infos: dict[str, Any] = {}
        for name, view in self._info_views.items():
            infos[name] = view.copy()
            infos[f"_{name}"] = self._mask
        return obs, infos

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Resets every robot. ``seed`` an int seeds robot i with ``seed + i``, a list seeds
        each robot (None: fresh entropy); without a seed each robot draws its next run from
        its own generator."""
        if options:
            raise ConfigError(f"reset: the vector environment takes no options, got {options!r}")
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        elif isinstance(seed, Sequence) and not isinstance(seed, str):
            seeds = list(seed)
            if len(seeds) != n:
                raise ConfigError(
                    f"reset: expected {n} seeds (one per environment), got {len(seeds)}"
                )
        else:
            raise ConfigError(f"reset: seed must be an int, a list of seeds or None, got {seed!r}")
        if seed is not None:
            super().reset(seed=seeds[0])
        for i, s in enumerate(seeds):
            rng = self._rngs[i]
            if s is not None or rng is None:
                rng, _ = seeding.np_random(s)
                self._rngs[i] = rng
            self.run_seeds[i] = _run_seed(rng)
        self._native.reset(self.run_seeds.tolist())
        self._pending = None
        self._started = True
        return self._outputs()

    def _antibodies(self, actions: Any) -> np.ndarray:
        a = np.asarray(actions)
        if a.shape != self._shape or a.dtype.kind not in "iu":
            n = self.num_envs
            raise ConfigError(
                f"step: expected {n} antibody indices (an integer array of shape ({n},)), "
                f"got {a.dtype} of shape {a.shape}"
            )
        if a.dtype == np.int64:
            # The native step checks each index's range itself, with the error below: after a
            # step has churned the caches, every numpy call here costs microseconds.
            return a
        bad = np.flatnonzero((a < 0) | (a >= _ANTIBODIES))
        if bad.size:
            i = int(bad[0])
            raise ConfigError(f"step: actions[{i}] = {a[i]}: an antibody index must be 0-15")
        return a.astype(np.int64)

    def _commands(self, actions: Any) -> np.ndarray:
        n = self.num_envs
        a = np.ascontiguousarray(actions, dtype=np.float32)
        if a.shape != (n, 2):
            raise ConfigError(f"step: expected {n} (linear, angular) rows, got shape {a.shape}")
        low, high = self.single_action_space.low, self.single_action_space.high  # type: ignore[attr-defined]
        bad = np.flatnonzero(
            ~(np.isfinite(a).all(axis=1) & (a >= low).all(axis=1) & (a <= high).all(axis=1))
        )
        if bad.size:
            i = int(bad[0])
            raise ConfigError(
                f"step: actions[{i}] = {a[i].tolist()} lies outside the action space "
                f"[{low.tolist()}, {high.tolist()}]"
            )
        return a

    def step(
        self, actions: np.ndarray
    ) -> tuple[dict[str, Any], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._started:
            raise SimulationError("step: call reset() before the first step")
        a = self._antibodies(actions) if self._action == "antibody" else self._commands(actions)
        ended = self._native.step(a, self._next_seeds)
        pending = self._pending
        if pending is not None:
            self.run_seeds[pending] = self._next_seeds[pending]
            self._pending = None
        if ended:
            self._pending = np.flatnonzero(self._terminated | self._truncated)
            for i in self._pending.tolist():
                rng = self._rngs[i]
                assert rng is not None
                # The next step resets this robot: its next run's seed, from its own generator.
                self._next_seeds[i] = _run_seed(rng)
        obs, infos = self._outputs()
        if not self.copy:
            return obs, self._reward, self._terminated, self._truncated, infos
        return obs, self._reward.copy(), self._terminated.copy(), self._truncated.copy(), infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One RGB frame per robot (``rgb_array``)."""
        if self._renderer is None:
            gymnasium.logger.warn("render() called without a render_mode: nothing to draw")
            return None
        laser = self._views["laser"]
        frames = []
        for i in range(self.num_envs):
            x, y, th, closed = self._native.state(i)
            frames.append(self._renderer.frame((x, y, th), closed, laser[i]))
        return tuple(frames)


def register_envs() -> None:
    """Registers ``idiorust/Maze-v0`` with Gymnasium (done on import; idempotent).
    Gymnasium 1.x discovers no plugins by entry point, so importing this module (or the id
    ``"idiorust.gym:idiorust/Maze-v0"``, which imports it) is what makes the id known."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point="idiorust.gym:MazeEnv",
            vector_entry_point="idiorust.gym:MazeVectorEnv",
        )


register_envs()
