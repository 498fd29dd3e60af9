"""Type stubs of the native module idiorust._core (checked against the build by the tests)."""

from collections.abc import Iterable, Sequence
from os import PathLike
from typing import Any, Literal, NotRequired, TypedDict, final, type_check_only

import numpy as np
import numpy.typing as npt

__version__: str
#: The canonical system names: the paper's in its order (RL-only last), then the
#: extensions (RM).
SYSTEMS: tuple[str, ...]
#: The paper's systems in its order (I_D, R1-R9, RL-only last): those its protocol and
#: tables cover.
PAPER_SYSTEMS: tuple[str, ...]
#: The probabilistic systems R1-R9 (those with a row in Table 4).
PROBABILISTIC_SYSTEMS: tuple[str, ...]
#: The RL-only baseline, reported beside the paper's tables.
BASELINE_SYSTEMS: tuple[str, ...]
#: The systems beyond the paper (RM): in none of its tables or its protocol.
EXTENSION_SYSTEMS: tuple[str, ...]
#: The built-in paratope names.
PARATOPES: tuple[str, ...]
#: The largest seed: seeds are integers in [0, 2**63).
MAX_SEED: int
#: The most worker threads a batch may ask for.
MAX_THREADS: int
#: The most poses one ``query_*`` call takes.
MAX_QUERY_POSES: int

@final
class RunParameter:
    """One run parameter (``idio_sim::RUN_PARAMETERS``, the one list): a keyword of
    ``RunSpec``, ``check_params`` and, by ``reads``, of ``Controller``, ``network_step`` and
    ``Simulation``. The range is stated for people; ``check_params`` applies the rules."""

    @property
    def name(self) -> str: ...
    @property
    def kind(self) -> Literal["number", "flag", "choice"]: ...
    @property
    def default(self) -> float | bool | str | None:
        """The value when it is not given; None when no one value is (``depends`` says why)."""
        ...
    @property
    def depends(self) -> str: ...
    @property
    def unit(self) -> str:
        """A number's unit ("" for none)."""
        ...
    @property
    def range(self) -> str:
        """The range in words: "[0, 1]", "(0, inf)", "an integer in [1, 64]", "one of a, b"."""
        ...
    @property
    def low(self) -> float | None:
        """A number's lower end (None for a flag or a choice); ``low_open``: excluded."""
        ...
    @property
    def low_open(self) -> bool: ...
    @property
    def high(self) -> float | None: ...
    @property
    def high_open(self) -> bool: ...
    @property
    def integer(self) -> bool: ...
    @property
    def choices(self) -> tuple[str, ...]:
        """A choice's accepted names, the default first (empty for the other kinds)."""
        ...
    @property
    def reads(self) -> Literal["network", "controller", "both", "simulator"]:
        """Which part of a run reads it: "network" (and so the controller), "controller",
        "both" (the controller and the simulator) or "simulator"."""
        ...
    @property
    def systems(self) -> tuple[str, ...]:
        """The systems that take it (any other refuses it); empty: every system."""
        ...
    @property
    def doc(self) -> str:
        """What it sets, in one line."""
        ...

#: Every run parameter, in the order ``RunSpec`` takes them.
RUN_PARAMETERS: tuple[RunParameter, ...]
__all__ = [
    "BASELINE_SYSTEMS",
    "EXTENSION_SYSTEMS",
    "KEY_VERSION",
    "MAX_QUERY_POSES",
    "MAX_SEED",
    "MAX_THREADS",
    "MODEL_VERSION",
    "PAPER_SYSTEMS",
    "PARATOPES",
    "PROBABILISTIC_SYSTEMS",
    "RUN_PARAMETERS",
    "SUMMARY_FIELDS",
    "SYSTEMS",
    "Controller",
    "Maze",
    "RunParameter",
    "RunResult",
    "RunSpec",
    "RunStream",
    "RunSummary",
    "Simulation",
    "VectorEnv",
    "__version__",
    "ablations",
    "antibodies",
    "antigens",
    "build_info",
    "builtin_mazes",
    "check_params",
    "defaults",
    "key_versions",
    "load_paratope",
    "network_step",
    "query_camera",
    "query_doors_closed",
    "query_footprints",
    "query_laser",
    "query_laser_fan",
    "query_sonar",
    "run",
    "run_batch",
    "run_stream",
    "sensor_models",
    "system_name",
    "systems",
    "table4",
    "variants",
]

_ParatopeLike = str | PathLike[str] | npt.ArrayLike

#: The layout of run keys (`RunSpec.key()`); see `key_versions`.
KEY_VERSION: int
#: The model's behaviour: bumped by every change that changes what a spec produces.
MODEL_VERSION: int
#: The summary's fields in the Rust struct's order: (name, kind), kind "bool", "int" or "float".
SUMMARY_FIELDS: tuple[tuple[str, str], ...]

class RunSummary(TypedDict):
    """A run's summary (made at import from the Rust ``RunSummary``, as ``SUMMARY_FIELDS``).

    Rates are shares in [0, 1], NaN when they have no sample. "Stalled" means antigen 5 or 6
    presents at the iteration; "recent" means stalled now or at the previous iteration (R7-R9's
    condition); "free" is every iteration not stalled now."""

    completed: bool
    #: Seconds to complete the course; t_max when incomplete.
    T: float
    #: Stall episodes: maximal runs of consecutive stalled iterations.
    sigma: int
    stalled_iterations: int
    longest_stall: int
    #: Contact onsets: maximal runs of consecutive intervals in which a sub-step was blocked
    #: (the robot touched a wall).
    contacts: int
    iterations: int
    #: Share of iterations whose executed antibody is not alpha (I_D: the idiotypic
    #: difference rate).
    mu_rate: float
    mu_rate_stall: float
    mu_rate_stall_recent: float
    mu_rate_free: float
    #: stalled_iterations / iterations.
    stall_share: float
    #: RL success rate of the executed antibody when it was alpha.
    rl_success_alpha: float
    #: RL success rate of the executed antibody when it was not alpha.
    rl_success_alt: float
    rl_success_alt_stall: float
    rl_success_alt_free: float
    rl_success_alpha_stall: float
    rl_success_alpha_free: float
    #: Path length of the centre of rotation, metres.
    distance: float
    doors_passed: int
    doors_total: int
    #: Share of iterations at which the camera saw a marker.
    marker_visible_share: float

@type_check_only
class RunLog(TypedDict):
    """A run's per-iteration log: one row per control iteration, every array of length
    ``iterations``. ``log=True`` (or ``"basic"``) gives the columns from ``t`` to
    ``concentrations``; ``log="full"`` adds the rest (marked *full*), which summary-only and
    basic runs never build. Ranks are 1-based positions in the S1 ranking (Eq. 6, best first,
    ties to the lowest index, as the controller ranks): rank 1 is alpha."""

    #: float64: simulated time at which the iteration read its sensors, seconds (0, 0.5, ...).
    t: npt.NDArray[np.float64]
    #: float64: the pose (centre of rotation, metres; heading, radians) at that time.
    x: npt.NDArray[np.float64]
    y: npt.NDArray[np.float64]
    theta: npt.NDArray[np.float64]
    #: uint8 bitmask of the presenting antigens: bit k set when antigen k (0-7) presents
    #: (bits 5 and 6, 0b0110_0000: the stall antigens).
    presenting: npt.NDArray[np.uint8]
    #: uint8: the dominant antigen (0-7).
    dominant: npt.NDArray[np.uint8]
    #: uint8: alpha, the antibody (0-15) that matches the dominant antigen best (RL's choice).
    alpha: npt.NDArray[np.uint8]
    #: uint8: the antibody (0-15) executed (I_D: beta; R1-R9: alpha or the alternative drawn).
    executed: npt.NDArray[np.uint8]
    #: float64: the RL score applied at this iteration to the previous action's paratope
    #: entry (positive: success); NaN at the first iteration, which has no previous action.
    tau: npt.NDArray[np.float64]
    #: float64 (iterations, 16): I_D's concentrations after the iteration; None for other systems.
    concentrations: npt.NDArray[np.float64] | None
    #: full, uint8 (iterations, 16): the antibodies by S1, best first (row[0] is alpha).
    ranking: NotRequired[npt.NDArray[np.uint8]]
    #: full, uint8: the S1 rank (1-16) of the executed antibody; 1 exactly when it is alpha.
    rank_executed: NotRequired[npt.NDArray[np.uint8]]
    #: full, uint8: the S1 rank (1-16) of I_D's beta (Eq. 12), which I_D executes (so equal
    #: to rank_executed); 0 for systems without a network (R1-R9, RL).
    rank_beta: NotRequired[npt.NDArray[np.uint8]]
    #: full, float64 (iterations, 16): S1 per antibody (Eq. 6), every system.
    s1: NotRequired[npt.NDArray[np.float64]]
    #: full, float64 (iterations, 16): I_D's suppression S2 (Eq. 7, times C_i C_alpha) per
    #: antibody, 0 for alpha and antibodies with S1 <= 0; NaN for systems without a network.
    s2: NotRequired[npt.NDArray[np.float64]]
    #: full, float64 (iterations, 16): I_D's stimulation S3 (Eq. 8, times C_i C_alpha); as s2.
    s3: NotRequired[npt.NDArray[np.float64]]
    #: full, float64 (iterations, 16): I_D's Sg = S1 - k1 S2 + S3 (Eq. 9); NaN without a network.
    sg: NotRequired[npt.NDArray[np.float64]]
    #: full, float64 (iterations, 16): the dominant antigen's paratope column P[:, dominant]
    #: at selection time (after this iteration's RL update of the previous action).
    paratope_dominant: NotRequired[npt.NDArray[np.float64]]
    #: full, int8: the RL verdict applied at this iteration to the previous action: 1 success,
    #: 0 failure, -1 unscored (the first iteration; tau is NaN exactly there).
    rl_verdict: NotRequired[npt.NDArray[np.int8]]
    #: full, bool: stalled now (antigen 5 presents, bit 5 of ``presenting``).
    stalled: NotRequired[npt.NDArray[np.bool_]]
    #: full, bool: stalled at the previous iteration (False at the first); ``stalled |
    #: stalled_previous`` is R7-R9's stall condition.
    stalled_previous: NotRequired[npt.NDArray[np.bool_]]
    #: full, uint16: the doors passed when the iteration read its sensors (0 in the start
    #: room, k after the k-th door in course order): the course segment the robot is in.
    doors_passed: NotRequired[npt.NDArray[np.uint16]]
    #: full, float64: the motor command the iteration drove, linear speed (m/s) ...
    linear: NotRequired[npt.NDArray[np.float64]]
    #: ... and turn rate (rad/s, positive to the left).
    angular: NotRequired[npt.NDArray[np.float64]]

# A real number; None takes the native default (`defaults()`).
_Num = float | None

@final
class Controller:
    def __new__(
        cls,
        system: str,
        paratope: _ParatopeLike | None = None,
        seed: int = ...,
        **params: _Num | str,
    ) -> Controller:
        """A controller on its own (no simulator): ``params`` are the controller's run
        parameters and variants (``b``, ``k1``, ``k2``, ``eta``, ..., ``ties``,
        ``open_space``, ...); a simulator parameter (``t_max``, the noise levels) or an
        unknown name raises ``ConfigError``."""
    def step(self, summary: dict[str, Any]) -> dict[str, Any]: ...
    @property
    def system(self) -> str: ...
    @property
    def paratope(self) -> npt.NDArray[np.float64]: ...
    @property
    def concentrations(self) -> npt.NDArray[np.float64]: ...

@final
class Maze:
    @staticmethod
    def load(
        name_or_path: str | PathLike[str],
        *,
        allow_outside: bool = False,
        start: tuple[float, float, float] | Sequence[float] | None = None,
    ) -> Maze:
        """A builtin maze by name, a maze file, or a Stage world (``.world``, imported as
        ``import_world`` does, ``allow_outside`` with it). A ``.png`` needs a scale:
        ``import_png``. ``start`` (x, y, heading in radians) replaces the maze's start pose,
        validated as the file's is (``MazeError`` otherwise); a Stage world without a start
        pose of its own needs it."""
        ...
    @staticmethod
    def import_world(
        path: str | PathLike[str],
        *,
        allow_outside: bool = False,
        start: tuple[float, float, float] | Sequence[float] | None = None,
    ) -> tuple[Maze | None, str, list[str]]:
        """Import a Stage world (2.x or 3-4; includes and bitmaps read relative to it): the
        validated maze, the equivalent maze file's TOML text (it reloads to the same maze) and
        one warning line per model not imported. A malformed world raises ``MazeError`` naming
        the file and line. Includes and bitmaps must lie inside the world's folder (an
        absolute path, a ``..`` out of it or a symbolic link out of it raises ``MazeError``
        of kind ``outside_folder``) unless ``allow_outside``. A world whose robot's pose
        overlaps the geometry (or lies outside it) has no start pose: a warning says so and
        the maze is ``None`` unless ``start`` (x, y, heading in radians) is given."""
        ...
    @staticmethod
    def import_png(
        path: str | PathLike[str],
        scale: float,
        origin: tuple[float, float] | Sequence[float] | None = None,
    ) -> tuple[Maze, str, list[str]]:
        """Import a PNG floorplan: ``scale`` metres per pixel, ``origin`` the (x, y) of the
        image's bottom-left corner (default (0, 0)). Pixels whose first sample is at most 127 are
        walls (Stage's rule), the image's edge is closed by thin strips and the start is the free
        point farthest from any wall (a warning says where). Returns (maze, toml_text,
        warnings)."""
        ...
    @staticmethod
    def from_string(text: str, name: str = "<string>") -> Maze: ...
    @staticmethod
    def generate(
        layout: str,
        rooms: int,
        seed: int,
        *,
        rows: int | None = None,
        room_size: tuple[float, float] | Sequence[float] | None = None,
        door_width: float | None = None,
        obstacles: int | None = None,
        free_fraction: float | None = None,
        kinds: Sequence[str] | None = None,
        name: str | None = None,
    ) -> tuple[str, Maze]:
        """A seeded generated maze: rooms in a ``layout`` ("chain", "ring" or "grid"; a grid of
        ``rows`` x ``rooms / rows``), a doorway with a cyan marker in each wall the course
        crosses, ``obstacles`` (default two per room) or a target ``free_fraction``, ``kinds``
        among "boxes", "discs", "polygons" (each entry weighs 1). Returns the TOML text and the
        maze it loads to, which passes ``check_course``. Bad arguments raise ``ConfigError``
        naming the argument; a spec no draw satisfies raises ``MazeError``."""
        ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def doors(self) -> int: ...
    @property
    def obstacles(self) -> int: ...
    def check_course(self) -> dict[str, Any]:
        """Prove the course completable (a path for the robot through every door in order, each
        passed door closed); raises ``MazeError`` naming the door that cannot be reached or passed
        (and the obstacle in the way). A maze without doors is an open world and passes. Keys:
        ``doors`` (int), ``open_world`` (bool), ``free_area_fraction`` (float),
        ``summary`` (str)."""
        ...
    def geometry(self) -> dict[str, Any]:
        """Plot geometry. Keys: ``bounds`` [xmin, ymin, xmax, ymax]; ``start`` [x, y, heading];
        ``walls`` [[x0, y0, x1, y1, thickness], ...] (centre lines); ``wall_corners`` (index-aligned
        with ``walls``) the four [x, y] corners of each wall's rectangle as the simulator builds it,
        square ends reaching thickness/2 past the end points; ``obstacles`` dicts with ``kind``
        "box" (``centre``, ``size``, ``heading``, ``corners``), "polygon" (``points``) or "disc"
        (``centre``, ``radius``); ``doors`` dicts with ``opening`` [x0, y0, x1, y1], ``marker``
        [x, y, size], ``marker_corners`` (the marker's square as the camera sees it, sides along
        and across the opening), ``closing`` [x0, y0, x1, y1, thickness] and ``closing_corners``.
        Numbers are rounded to 1e-9."""
        ...

@final
class RunSpec:
    """Everything one run is a function of. ``system`` is a built-in system's name, or a
    controller written in Python: ``"module:Class"`` (with parameters,
    ``"module:Class(key=value)"``) or the class itself (``idiorust.controllers``)."""

    def __new__(
        cls,
        maze: Maze,
        system: str | type,
        paratope: _ParatopeLike | None = None,
        seed: int = ...,
        *,
        b: _Num = None,
        k1: _Num = None,
        k2: _Num = None,
        eta: _Num = None,
        rl_magnitude: _Num = None,
        mu_stall: _Num = None,
        mu_free: _Num = None,
        memory_decay: _Num = None,
        memory_weight: _Num = None,
        match_weight: _Num = None,
        similarity_weight: _Num = None,
        interval: _Num = None,
        substep: _Num = None,
        t_max: _Num = None,
        laser_noise: _Num = None,
        sonar_noise: _Num = None,
        pose_jitter_xy: _Num = None,
        pose_jitter_theta: _Num = None,
        stall_epsilon: _Num = None,
        exact: bool | None = None,
        rl_scheme: Literal["bounded", "fixed"] | None = None,
        idiotypic_sums: Literal["all", "presenting"] | None = None,
        concentration_total: Literal["n", "one"] | None = None,
        competitors: Literal["positive", "matching"] | None = None,
        stimulation: Literal["on", "off"] | None = None,
        memory: Literal["on", "off"] | None = None,
        ties: Literal["lowest", "random"] | None = None,
        epsilon: _Num = None,
        steering: Literal["interval", "proportional", "cap"] | None = None,
        steer_gain: _Num = None,
        away: Literal["behind", "abeam"] | None = None,
        open_space: Literal["forward", "progress", "progress_turn"] | None = None,
        progress_k: _Num = None,
        turn_limit: _Num = None,
        stall_count: Literal["episodes", "iterations", "contacts"] | None = None,
        log: bool | Literal["off", "basic", "full"] | None = None,
    ) -> RunSpec: ...
    def key(self) -> str:
        """The run's identity: one-line JSON with sorted keys (key_version, maze,
        model_version, paratope, seed, spec_sha256, system); spec_sha256 is the SHA-256 of
        ``spec_json()``."""
        ...
    def spec_json(self) -> str:
        """The canonical JSON of the whole spec (maze content, paratope values, every
        parameter; not the log flag)."""
        ...
    @property
    def seed(self) -> int: ...
    @property
    def system(self) -> str: ...

@final
class RunResult:
    @property
    def summary(self) -> RunSummary: ...
    @property
    def log(self) -> RunLog | None: ...

@final
class RunStream:
    """Runs in flight on the native pool, yielded as ``(index in specs, result)`` as each
    finishes; a failed run raises its error from ``__next__``. Dropping it cancels the runs
    not started."""

    def __iter__(self) -> RunStream: ...
    def __next__(self) -> tuple[int, RunResult]: ...
    def __len__(self) -> int: ...

@final
class Simulation:
    def __new__(
        cls,
        maze: Maze,
        seed: int = ...,
        *,
        pose: tuple[float, float, float] | None = None,
        interval: _Num = None,
        substep: _Num = None,
        t_max: _Num = None,
        laser_noise: _Num = None,
        sonar_noise: _Num = None,
        pose_jitter_xy: _Num = None,
        pose_jitter_theta: _Num = None,
        stall_epsilon: _Num = None,
        exact: bool | None = None,
    ) -> Simulation: ...
    def reset(self, seed: int = ..., pose: tuple[float, float, float] | None = None) -> None: ...
    def sense(self) -> dict[str, Any]: ...
    def step(
        self, antibody: int | None = None, command: tuple[float, float] | None = None
    ) -> dict[str, Any]: ...
    @property
    def pose(self) -> tuple[float, float, float]: ...
    @property
    def time(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def doors_passed(self) -> int: ...
    @property
    def doors_total(self) -> int: ...
    @property
    def completed(self) -> bool: ...
    @property
    def done(self) -> bool: ...

@final
class VectorEnv:
    def __new__(
        cls,
        maze: Maze,
        seeds: Iterable[int],
        *,
        action: str = "antibody",
        reward: str = "verdict",
        door_bonus: _Num = None,
        blob_slots: int | None = None,
        pose: bool | None = None,
        threads: int | None = None,
        **params: Any,
    ) -> VectorEnv: ...
    def reset(self, seeds: Iterable[int]) -> None: ...
    def step(self, actions: npt.NDArray[Any], next_seeds: npt.NDArray[np.uint64]) -> int: ...
    def info_dict(self, i: int) -> dict[str, Any]: ...
    def state(self, i: int) -> tuple[float, float, float, int]: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def threads(self) -> int: ...
    @property
    def floats(self) -> npt.NDArray[np.float32]: ...
    @property
    def antigens(self) -> npt.NDArray[np.int8]: ...
    @property
    def stall(self) -> npt.NDArray[np.int64]: ...
    @property
    def reward(self) -> npt.NDArray[np.float64]: ...
    @property
    def terminated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def truncated(self) -> npt.NDArray[np.bool_]: ...
    @property
    def info(self) -> npt.NDArray[np.float64]: ...
    @property
    def info_fields(self) -> tuple[tuple[str, str], ...]: ...
    @property
    def layout(self) -> list[tuple[str, int]]: ...
    @property
    def limits(self) -> dict[str, Any]: ...

def network_step(
    paratope: _ParatopeLike,
    concentrations: npt.ArrayLike,
    presenting: Iterable[int],
    *,
    seed: int = ...,
    **params: _Num | str,
) -> dict[str, Any]: ...
def systems() -> list[str]: ...
def defaults() -> dict[str, float]:
    """The default of every number of ``RUN_PARAMETERS`` with one value for every system."""
    ...

@type_check_only
class VariantInfo(TypedDict):
    """One model variant (``docs/model.md``): ``values`` are the accepted names, the default
    first (empty for a number)."""

    name: str
    values: tuple[str, ...]
    default: str
    changes: str
    #: (alternative, why it is plausible)
    alternatives: list[tuple[str, str]]

def variants() -> list[VariantInfo]:
    """Every model variant, in one list (the native ``VARIANTS``)."""
    ...

def ablations() -> list[tuple[str, str, str]]:
    """The network ablations: (name, setting, what it removes)."""
    ...

def check_params(system: str | type | None = None, /, **params: object) -> None:
    """Every range rule of a run's parameters, without a maze: raises ConfigError naming the
    first bad one. Keywords: those of RunSpec (None: the default), plus paratope, seed, threads
    and log; an unknown keyword is an error."""
    ...

def system_name(name: str) -> str: ...
def table4() -> dict[str, Any]:
    """Table 4 (``idio_core::TABLE4``): per system R1-R9, its ``condition`` ("always",
    "previous_success" or "stall") and its ``regimes``, each with ``alpha`` (percent),
    ``alternative`` ("uniform", "rl_weighted" or "ranked") and ``ranked`` (the 2nd, 3rd and
    4th best's percent, or None)."""
    ...

def load_paratope(name_or_path: _ParatopeLike) -> npt.NDArray[np.float64]: ...
def antigens() -> list[dict[str, Any]]: ...
def antibodies() -> list[dict[str, Any]]: ...
def builtin_mazes() -> list[str]: ...
def run(spec: RunSpec) -> RunResult: ...
def run_batch(specs: Sequence[RunSpec], threads: int | None = None) -> list[RunResult]: ...
def run_stream(specs: Sequence[RunSpec], threads: int | None = None) -> RunStream: ...

# Queries at given poses (idio_sim::query): the simulator's own footprint, door rule, laser
# and camera, noise-free, one batch per call with the GIL released. The poses are three 1-D
# array-likes of equal length (at most MAX_QUERY_POSES, finite; the maze queries also want
# each centre of rotation inside the maze's bounds). Bad input is a ConfigError naming it.
def query_footprints(
    x: npt.ArrayLike, y: npt.ArrayLike, theta: npt.ArrayLike
) -> npt.NDArray[np.float64]:
    """(n, 4, 2): the footprint's corners at each pose (front left, rear left, rear right,
    front right)."""
    ...

def query_doors_closed(
    maze: Maze, x: npt.ArrayLike, y: npt.ArrayLike, theta: npt.ArrayLike
) -> npt.NDArray[np.int64]:
    """(n,): the doors closed at each pose of the sequence by the simulator's door rule
    applied to the moves from pose to pose (every door open at the first)."""
    ...

def query_laser(
    maze: Maze,
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    theta: npt.ArrayLike,
    doors_closed: npt.ArrayLike,
) -> npt.NDArray[np.float32]:
    """(n, 361): the laser's noise-free ranges at each pose with the first
    ``doors_closed[i]`` doors closed (the maximum range where nothing is hit)."""
    ...

def query_sonar(
    maze: Maze,
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    theta: npt.ArrayLike,
    doors_closed: npt.ArrayLike,
) -> npt.NDArray[np.float64]:
    """(n, 8): the rear sonars' noise-free ranges at each pose with the first
    ``doors_closed[i]`` doors closed (the maximum range where nothing is hit)."""
    ...

def sensor_models() -> dict[str, dict[str, Any]]:
    """The sensors' geometry and limits as a run has them (metres, radians): ``laser``
    (samples, mount_x, fov, angle_min, angle_max, angle_increment, range_min, range_max) and
    ``sonar`` (count, mounts as [x, y, heading] each, field_of_view, range_min, range_max)."""
    ...

def query_camera(
    maze: Maze,
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    theta: npt.ArrayLike,
    doors_closed: npt.ArrayLike,
) -> npt.NDArray[np.bool_]:
    """(n, doors): whether the camera sees door k's marker at each pose, the first
    ``doors_closed[i]`` doors closed (their markers hidden)."""
    ...

def query_laser_fan(
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    theta: npt.ArrayLike,
    ranges: npt.ArrayLike,
    every: int | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The laser's fan from the readings ``ranges`` ((n, 361)): its origin at each pose
    ((n, 2)) and the end points of rays 0, every, 2 every, ... ((n, rays, 2));
    ``every`` None is 1."""
    ...

@type_check_only
class BuildInfo(TypedDict):
    """What made the native module (``build_info()``)."""

    version: str
    commit: str
    model_version: int
    key_version: int

def build_info() -> BuildInfo:
    """What made this module: the package version, the git commit it was built from
    ("unknown" when the build saw none), the model version and the run-key version."""
    ...

def key_versions(key: str) -> tuple[int, int]:
    """(key version, model version) of a stored run key; keys of layout 1 give model version
    0. ConfigError for text that is no run key."""
    ...
