"""Experiment plans as data: parameters, run requests, worlds, plans, seeds and loaders.

The paper's protocol (Section 4) is :func:`paper_protocol`; any other experiment is a
:class:`Plan` built the same way (by hand, or with :func:`plan_from_dict` from a TOML / JSON
document). A plan is a tuple of :class:`World` cells; each world runs a set of systems on one
maze, a fixed number of runs per system split over the world's paratopes.

Seeds and common random numbers
-------------------------------
Replicate ``k`` of paratope ``p`` in world ``w`` uses the seed :func:`crn_seed` ``(w, p, k)``
for *every* system of that world, so all systems meet the same start poses and sensor noise
(common random numbers). The seed does not depend on the system, the number of runs or the
position of the world in the plan, so a reduced protocol (``--runs K``) is a prefix of the
full one and shares its stored runs.

Parameters
----------
The run parameters are listed once, in Rust (``idio_sim::RUN_PARAMETERS``, here
:data:`RUN_PARAMETERS`): name, kind, default, unit, range and a one-line doc. :class:`Params`
holds their names and types in that order (``tests/test_parameters.py`` checks each field
against the list); every range rule lives once, in Rust, and is applied through
``_core.check_params`` when a :class:`Params` is made and, with each system, when a
:class:`Plan` is validated, so a bad value fails before any work is sent. The runner is
:mod:`idiorust.runs.runner`.
"""

from __future__ import annotations

import json
import zlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Final

from idiorust import _core
from idiorust._utils.files import MAX_PLAN_BYTES, read_text_capped
from idiorust.controllers import is_controller_name, resolve
from idiorust.errors import ConfigError
from idiorust.paper import WORLD_MAZES
from idiorust.systems import BASELINE_SYSTEMS, PARATOPES, PROBABILISTIC_SYSTEMS, SYSTEMS

__all__ = [
    "MAX_REPLICATES",
    "PAPER_RUNS",
    "RUN_PARAMETERS",
    "VARIANT_CHOICES",
    "Params",
    "Plan",
    "PlanError",
    "RunRequest",
    "World",
    "crn_seed",
    "load_plan",
    "paper_protocol",
    "parameter_help",
    "plan_from_dict",
    "split_runs",
]

#: Number of runs per system in each of the paper's worlds.
PAPER_RUNS: Final = 12
#: Largest replicate index the seed function encodes.
MAX_REPLICATES: Final = 1 << 20


class PlanError(ConfigError):
    """An invalid plan or parameter (a :class:`~idiorust.errors.ConfigError`, so also a
    ``ValueError``); the message names the plan, world and field."""


def crn_seed(world: str, paratope: str, replicate: int, salt: int = 0) -> int:
    """The seed of replicate ``replicate`` of paratope ``paratope`` in world ``world``.

    ``seed = crc32(f"{salt}:{world}:{paratope}") * 2**20 + replicate`` (crc32 of the UTF-8
    text, as :func:`zlib.crc32` computes it), so seeds are stable across Python versions and
    machines, distinct across (world, paratope) cells and below 2**52 (exact in JSON and
    float64). It does not depend on the system: that is the common-random-numbers rule.
    """
    if isinstance(replicate, bool) or not isinstance(replicate, int):
        raise PlanError(f"replicate must be an int, got {replicate!r}")
    if not 0 <= replicate < MAX_REPLICATES:
        raise PlanError(f"replicate must be in [0, {MAX_REPLICATES}), got {replicate}")
    cell = zlib.crc32(f"{salt}:{world}:{paratope}".encode())
    return cell * MAX_REPLICATES + replicate


def split_runs(runs: int, parts: int) -> tuple[int, ...]:
    """Split ``runs`` per system over ``parts`` paratopes as evenly as possible; the earlier
    paratopes take the remainder (12 over 2 -> (6, 6); 5 over 2 -> (3, 2))."""
    base, extra = divmod(runs, parts)
    return tuple(base + (1 if i < extra else 0) for i in range(parts))


def _canonical_system(name: object) -> object:
    """The canonical spelling of a system name (any case, the alias I_D), as the native
    module accepts it, or of a controller written in Python (a ``module:Class`` name or a
    class); anything else unchanged, for :meth:`World.validate` to report."""
    try:
        if is_controller_name(name):
            return resolve(name).name  # type: ignore[arg-type]
        return _core.system_name(name)  # type: ignore[arg-type]
    except (ConfigError, TypeError):
        return name


#: The run parameters, from the native list (``_core.RUN_PARAMETERS``, the one home), in the
#: order of :class:`Params`' fields.
RUN_PARAMETERS: Final = _core.RUN_PARAMETERS

# The defaults live once, in the Rust crates (the paper's values and the project's).
_NATIVE: Final[dict[str, float]] = _core.defaults()


def parameter_help(p: _core.RunParameter) -> str:
    """One line on a run parameter for people: what it sets, its unit, range and default
    (``"the control interval ...; s, (0, inf); default 0.5"``)."""
    default = p.depends or (f"{p.default:g}" if p.kind == "number" else str(p.default).lower())
    unit = f"{p.unit}, " if p.unit else ""
    return f"{p.doc}; {unit}{p.range}; default {default}"


#: The categorical model variants (name -> accepted values, the default first), from the
#: native list (``_core.variants()``, the one home): string-valued fields of :class:`Params`.
VARIANT_CHOICES: Final[dict[str, tuple[str, ...]]] = {
    v["name"]: tuple(v["values"]) for v in _core.variants() if v["values"]
}


@dataclass(frozen=True)
class Params:
    """Controller and simulator parameters of a run: the keyword arguments of the native
    ``RunSpec`` (the defaults are the paper's and the project's). ``b``, ``k1`` and ``k2``
    only affect I_D. ``rl_magnitude`` switches from the bounded RL score (default) to a
    fixed-magnitude one; ``mu_stall`` / ``mu_free`` override R7-R9's and RM's mu rates
    (percent, as in Table 4: R8 is 50 / 13). ``memory_decay``, ``memory_weight``,
    ``match_weight`` and ``similarity_weight`` are RM's (``docs/model.md``, "RM"). Optional
    parameters left at ``None`` take the native default.
    ``exact`` switches every source of noise off (the native ``SimParams::exact()``).

    The model variants (``docs/model.md``; :data:`VARIANT_CHOICES`, ``idiorust variants``)
    are strings (``ties="random"``) and numbers (``epsilon``, ``steer_gain``, ``progress_k``,
    ``turn_limit``); ``None``
    is the documented model's reading. ``rl_scheme`` names the RL score ("bounded", or
    "fixed" with ``rl_magnitude``).

    Python keeps the names and types; the native ``check_params`` applies every range rule
    and every variant's accepted values on construction (a
    :class:`~idiorust.errors.ConfigError` naming the parameter). Numbers are stored as
    floats."""

    b: float = _NATIVE["b"]
    k1: float = _NATIVE["k1"]
    k2: float = _NATIVE["k2"]
    eta: float = _NATIVE["eta"]
    rl_magnitude: float | None = None
    mu_stall: float | None = None
    mu_free: float | None = None
    memory_decay: float | None = None
    memory_weight: float | None = None
    match_weight: float | None = None
    similarity_weight: float | None = None
    interval: float = _NATIVE["interval"]
    substep: float | None = None
    t_max: float = _NATIVE["t_max"]
    laser_noise: float = _NATIVE["laser_noise"]
    sonar_noise: float = _NATIVE["sonar_noise"]
    pose_jitter_xy: float = _NATIVE["pose_jitter_xy"]
    pose_jitter_theta: float | None = None
    stall_epsilon: float = _NATIVE["stall_epsilon"]
    exact: bool = False
    rl_scheme: str | None = None
    idiotypic_sums: str | None = None
    concentration_total: str | None = None
    competitors: str | None = None
    stimulation: str | None = None
    memory: str | None = None
    ties: str | None = None
    epsilon: float | None = None
    steering: str | None = None
    steer_gain: float | None = None
    away: str | None = None
    open_space: str | None = None
    progress_k: float | None = None
    turn_limit: float | None = None
    stall_count: str | None = None

    def __post_init__(self) -> None:
        # Every rule that does not need the system (the mu rates' ranges included); whether
        # the system takes mu rates (R7-R9 only) is checked with it, by :meth:`check`.
        _core.check_params(**self.as_dict())
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name != "exact" and isinstance(value, int) and not isinstance(value, bool):
                object.__setattr__(self, f.name, float(value))

    def as_dict(self) -> dict[str, float | bool | str]:
        """The parameters as keyword arguments of the native ``RunSpec``: ``None`` and
        ``exact=False`` omitted (so the stored parameters of a noisy run stay as they were);
        with ``exact=True`` the parameters left at their defaults are omitted too (the noise
        levels are then the native ``exact()``'s; one set explicitly contradicts it)."""
        out: dict[str, float | bool | str] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None or (f.name == "exact" and value is False):
                continue
            if self.exact and f.name in _NATIVE and value == _NATIVE[f.name]:
                continue  # left at its default: the native exact() decides it
            out[f.name] = value
        return out

    def check(self, system: str) -> None:
        """The native rules that depend on the system (e.g. ``mu_stall`` applies to R7-R9
        and RM only, ``memory_weight`` to RM only): a :class:`~idiorust.errors.ConfigError`
        naming the parameter."""
        _core.check_params(system, **self.as_dict())

    def with_overrides(self, overrides: Mapping[str, object], where: str = "params") -> Params:
        """A copy with ``overrides`` applied; unknown names raise :class:`PlanError`."""
        known = {f.name for f in fields(self)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise PlanError(
                f"{where}: unknown parameter(s) {', '.join(map(repr, unknown))} "
                f"(known: {', '.join(sorted(known))})"
            )
        try:
            return replace(self, **overrides)  # type: ignore[arg-type]
        except ConfigError as exc:
            raise type(exc)(f"{where}: {exc}") from None


# help(Params) lists every parameter as the native list states it.
Params.__doc__ = (
    (Params.__doc__ or "")
    + "\n\n    Parameters (``_core.RUN_PARAMETERS``):\n\n"
    + "\n".join(f"    - ``{p.name}``: {parameter_help(p)}" for p in RUN_PARAMETERS)
)


@dataclass(frozen=True)
class RunRequest:
    """One run of a plan: the spec (maze, system, paratope, seed, params) and its place in the
    plan (world, replicate, whether it is a baseline reported beside the tables)."""

    world: str
    maze: str
    system: str
    paratope: str
    replicate: int
    seed: int
    params: Params = field(default_factory=Params)
    baseline: bool = False
    #: The start pose (x, y, heading in radians) instead of the maze's (``run --start``).
    start: tuple[float, float, float] | None = None

    def spec_dict(self) -> dict[str, object]:
        """The run's spec without its place in the plan (what the store key is made of)."""
        start: dict[str, object] = {} if self.start is None else {"start": list(self.start)}
        return {
            "maze": self.maze,
            "system": self.system,
            "paratope": self.paratope,
            "seed": self.seed,
            **start,
            **self.params.as_dict(),
        }


@dataclass(frozen=True)
class World:
    """One world (maze) of a plan.

    ``systems`` are the table systems: phi and the good/bad thresholds are computed over their
    runs. ``baselines`` run the same way but are reported beside the tables. ``runs`` is the
    number of runs per system, split over ``paratopes`` by :func:`split_runs`. ``best_of``
    names an earlier world: the best probabilistic system of that world by mean F (chosen from
    its results) joins this world's systems if it is not already one of them. ``seeds``, when
    given, replaces :func:`crn_seed`: replicate ``k`` of every paratope uses ``seeds[k]``.
    """

    name: str
    maze: str
    systems: tuple[str, ...]
    paratopes: tuple[str, ...]
    runs: int = PAPER_RUNS
    baselines: tuple[str, ...] = ()
    best_of: str | None = None
    seeds: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        for name in ("systems", "paratopes", "baselines"):
            value = getattr(self, name)
            if isinstance(value, str) or not isinstance(value, Iterable):
                raise PlanError(f"world {self.name!r}: {name} must be a sequence of names")
            names = tuple(value)
            if name != "paratopes":  # the API's spelling rules: any case, the alias I_D
                names = tuple(_canonical_system(n) for n in names)
            object.__setattr__(self, name, names)
        if self.seeds is not None:
            object.__setattr__(self, "seeds", tuple(self.seeds))

    def runs_per_paratope(self) -> tuple[int, ...]:
        """Runs per system for each paratope, in the order of :attr:`paratopes`."""
        return split_runs(self.runs, len(self.paratopes))

    def seed(self, paratope: str, replicate: int, salt: int = 0) -> int:
        """The seed of replicate ``replicate`` of ``paratope`` (the same for every system)."""
        if self.seeds is not None:
            return self.seeds[replicate]
        return crn_seed(self.name, paratope, replicate, salt)

    def validate(self, where: str) -> None:
        here = f"{where}, world {self.name!r}"
        if not isinstance(self.name, str) or not self.name.strip():
            raise PlanError(f"{where}: every world needs a non-empty name")
        if not isinstance(self.maze, str) or not self.maze.strip():
            raise PlanError(f"{here}: 'maze' must be a maze name or a path")
        if not self.systems:
            raise PlanError(f"{here}: 'systems' is empty")
        for role in ("systems", "baselines"):
            names: tuple[str, ...] = getattr(self, role)
            for s in names:
                if is_controller_name(s):
                    try:
                        resolve(s)
                    except ConfigError as exc:
                        raise PlanError(f"{here}: {role}: {exc}") from None
                elif s not in SYSTEMS:
                    raise PlanError(
                        f"{here}: unknown system {s!r} in {role} (known: {', '.join(SYSTEMS)})"
                    )
            dup = sorted({s for s in names if names.count(s) > 1})
            if dup:
                raise PlanError(f"{here}: duplicate system(s) in {role}: {', '.join(dup)}")
        both = sorted(set(self.systems) & set(self.baselines))
        if both:
            raise PlanError(f"{here}: {', '.join(both)} listed as both system and baseline")
        if not self.paratopes:
            raise PlanError(f"{here}: 'paratopes' is empty")
        for p in self.paratopes:
            if not isinstance(p, str) or not p:
                raise PlanError(f"{here}: bad paratope {p!r}")
            if p not in PARATOPES and not Path(p).is_file():
                raise PlanError(
                    f"{here}: unknown paratope {p!r} (known: {', '.join(PARATOPES)}, "
                    "or the path of a paratope file)"
                )
        if len(set(self.paratopes)) != len(self.paratopes):
            raise PlanError(f"{here}: duplicate paratopes {self.paratopes}")
        if isinstance(self.runs, bool) or not isinstance(self.runs, int) or self.runs < 1:
            raise PlanError(f"{here}: 'runs' (per system) must be an int >= 1, got {self.runs!r}")
        if max(self.runs_per_paratope()) > MAX_REPLICATES:
            raise PlanError(f"{here}: at most {MAX_REPLICATES} runs per paratope")
        if self.seeds is not None:
            need = max(self.runs_per_paratope())
            if len(self.seeds) < need:
                raise PlanError(
                    f"{here}: 'seeds' has {len(self.seeds)} entries, {need} needed "
                    "(one per replicate)"
                )
            for seed in self.seeds:
                try:
                    _core.check_params(seed=seed)
                except ConfigError as exc:
                    raise PlanError(f"{here}: seeds: {exc}") from None


@dataclass(frozen=True)
class Plan:
    """A whole experiment: worlds run in order (a world's ``best_of`` must come earlier)."""

    name: str
    worlds: tuple[World, ...]
    params: Params = field(default_factory=Params)
    seed_salt: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.worlds, World) or not isinstance(self.worlds, Iterable):
            raise PlanError(f"plan {self.name!r}: 'worlds' must be a sequence of World")
        object.__setattr__(self, "worlds", tuple(self.worlds))
        self.validate()

    def validate(self) -> None:
        where = f"plan {self.name!r}"
        if not isinstance(self.name, str) or not self.name.strip():
            raise PlanError("a plan needs a non-empty name")
        if not self.worlds:
            raise PlanError(f"{where}: no worlds")
        if not isinstance(self.params, Params):
            raise PlanError(f"{where}: 'params' must be a Params")
        if isinstance(self.seed_salt, bool) or not isinstance(self.seed_salt, int):
            raise PlanError(f"{where}: 'seed_salt' must be an int")
        seen: list[str] = []
        for w in self.worlds:
            if not isinstance(w, World):
                raise PlanError(f"{where}: worlds must be World objects, got {w!r}")
            w.validate(where)
            for system in (*w.systems, *w.baselines):
                try:
                    self.params.check(system)
                except ConfigError as exc:
                    raise PlanError(f"{where}, world {w.name!r}, {system}: {exc}") from None
            if w.name in seen:
                raise PlanError(f"{where}: duplicate world name {w.name!r}")
            if w.best_of is not None and w.best_of not in seen:
                raise PlanError(
                    f"{where}, world {w.name!r}: best_of={w.best_of!r} must name an earlier world"
                )
            seen.append(w.name)

    def world(self, name: str) -> World:
        for w in self.worlds:
            if w.name == name:
                return w
        raise KeyError(name)

    def with_runs(self, runs: int) -> Plan:
        """The same plan with ``runs`` runs per system in every world."""
        name = self.name if all(w.runs == runs for w in self.worlds) else f"{self.name}-{runs}runs"
        return replace(self, name=name, worlds=tuple(replace(w, runs=runs) for w in self.worlds))

    def requests(self, world: World, systems: Sequence[str] | None = None) -> list[RunRequest]:
        """The world's run requests, system-major, then paratope, then replicate. ``systems``
        defaults to the world's table systems and baselines."""
        roles: list[tuple[str, bool]]
        if systems is None:
            roles = [(s, False) for s in world.systems] + [(s, True) for s in world.baselines]
        else:
            roles = [(s, s in world.baselines) for s in systems]
        out: list[RunRequest] = []
        for system, baseline in roles:
            for paratope, n in zip(world.paratopes, world.runs_per_paratope(), strict=True):
                for k in range(n):
                    out.append(
                        RunRequest(
                            world=world.name,
                            maze=world.maze,
                            system=system,
                            paratope=paratope,
                            replicate=k,
                            seed=world.seed(paratope, k, self.seed_salt),
                            params=self.params,
                            baseline=baseline,
                        )
                    )
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able description, the inverse of :func:`plan_from_dict`."""
        worlds = []
        for w in self.worlds:
            d: dict[str, Any] = {
                "name": w.name,
                "maze": w.maze,
                "systems": list(w.systems),
                "paratopes": list(w.paratopes),
                "runs": w.runs,
            }
            if w.baselines:
                d["baselines"] = list(w.baselines)
            if w.best_of is not None:
                d["best_of"] = w.best_of
            if w.seeds is not None:
                d["seeds"] = list(w.seeds)
            worlds.append(d)
        return {
            "name": self.name,
            "seed_salt": self.seed_salt,
            "params": self.params.as_dict(),
            "worlds": worlds,
        }


def paper_protocol(runs: int = PAPER_RUNS, params: Params | None = None) -> Plan:
    """The paper's Section 4 protocol.

    M1 (maze ``m1``): I_D and R1-R9, ``runs`` each (6 from D1 and 6 from D2 at the paper's 12),
    plus the RL-only baseline's ``runs`` beside them. M2 (maze ``m2``): I_D and R8, and the best
    probabilistic system of M1 by mean F if that is another one, ``runs`` each from D1 and D3.
    """
    plan = Plan(
        name="paper",
        params=params if params is not None else Params(),
        worlds=(
            World(
                name="M1",
                maze=WORLD_MAZES["M1"],
                systems=("ID", *PROBABILISTIC_SYSTEMS),
                paratopes=("D1", "D2"),
                baselines=BASELINE_SYSTEMS,
                runs=PAPER_RUNS,
            ),
            World(
                name="M2",
                maze=WORLD_MAZES["M2"],
                systems=("ID", "R8"),
                paratopes=("D1", "D3"),
                runs=PAPER_RUNS,
                best_of="M1",
            ),
        ),
    )
    return plan if runs == PAPER_RUNS else plan.with_runs(runs)


def plan_from_dict(data: Mapping[str, Any], where: str = "plan", *, trust: bool = False) -> Plan:
    """Build a plan from a mapping (a parsed TOML / JSON document)::

    name = "my-study"
    seed_salt = 0                       # optional
    [params]                            # optional overrides of Params
    eta = 0.2
    [[worlds]]
    name = "M1"
    maze = "m1"                         # builtin name or path of a maze file
    systems = ["ID", "R8"]
    paratopes = ["D1", "D2"]
    runs = 12                           # per system, split over the paratopes
    baselines = ["RL"]                  # optional
    best_of = "..."                     # optional, an earlier world
    seeds = [1, 2, 3]                   # optional, replaces the CRN seed function

    A system may be a controller written in Python (``"package.module:Class(...)"``), which is
    code that runs on this machine, imported from wherever Python finds it: a plan names one
    only with ``trust=True`` (``--allow-python`` on the command line), and without it the plan
    is refused before anything is imported.
    """
    if not isinstance(data, Mapping):
        raise PlanError(f"{where}: expected a table / object")
    known = {"name", "seed_salt", "params", "worlds"}
    if not known & set(data):
        # Some other file's: its keys and values are not shown (it may hold anything).
        raise PlanError(f"{where}: not a plan: it has none of the keys {', '.join(sorted(known))}")
    unknown = sorted(set(data) - known)
    if unknown:
        raise PlanError(f"{where}: unknown key(s) {', '.join(unknown)}")
    name = data.get("name", "plan")
    params_data = data.get("params", {})
    if not isinstance(params_data, Mapping):
        raise PlanError(f"{where}: 'params' must be a table")
    params = Params().with_overrides(params_data, f"{where}, params")
    worlds_data = data.get("worlds")
    if not isinstance(worlds_data, list) or not worlds_data:
        raise PlanError(f"{where}: 'worlds' must be a non-empty list of tables")
    world_keys = {f.name for f in fields(World)}
    worlds = []
    for i, wd in enumerate(worlds_data):
        if not isinstance(wd, Mapping):
            raise PlanError(f"{where}: worlds[{i}] must be a table")
        bad = sorted(set(wd) - world_keys)
        if bad:
            raise PlanError(f"{where}: worlds[{i}]: unknown key(s) {', '.join(bad)}")
        for required in ("name", "maze", "systems", "paratopes"):
            if required not in wd:
                raise PlanError(f"{where}: worlds[{i}] lacks {required!r}")
        if not trust:
            _refuse_python(wd, f"{where}: worlds[{i}]")
        worlds.append(World(**wd))
    return Plan(name=name, worlds=tuple(worlds), params=params, seed_salt=data.get("seed_salt", 0))


def _refuse_python(world: Mapping[str, Any], where: str) -> None:
    """Refuse a world that names a controller written in Python, before it is imported."""
    for role in ("systems", "baselines"):
        names = world.get(role, ())
        for name in names if isinstance(names, list | tuple) else ():
            if is_controller_name(name):
                raise PlanError(
                    f"{where}: {role} names the Python controller {name!r}: importing it runs "
                    "its code on this machine; run the plan with --allow-python (trust=True "
                    "in the API) if you trust it"
                )


def load_plan(path: str | Path, *, trust: bool = False) -> Plan:
    """Read a plan from a ``.toml`` or ``.json`` file (see :func:`plan_from_dict`; ``trust``:
    a plan may name controllers written in Python)."""
    p = Path(path)
    text = read_text_capped(p, MAX_PLAN_BYTES, "plan file", PlanError)
    try:
        if p.suffix.lower() == ".json":
            data = json.loads(text)
        else:
            import tomllib

            data = tomllib.loads(text)
    except ValueError as exc:  # JSONDecodeError and TOMLDecodeError are ValueErrors
        raise PlanError(f"{p}: not a valid plan file: {exc}") from exc
    return plan_from_dict(data, where=str(p), trust=trust)
