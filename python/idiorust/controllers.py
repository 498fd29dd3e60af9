"""Controllers written in Python: the protocol, the observation, and naming by import path.

A controller written in Python chooses the antibody to execute at each control iteration;
everything else of the iteration (the sensors, the stall rule, antigen presentation, S1 and
the ranking, the RL judgement of the previous action and its update of the paratope, the
run summary and the log) is the native episode loop's, the same as for the built-in systems.
Such a controller runs wherever a system name does (``RunSpec``, plans, sweeps, the studies,
the command line), named by its import path ``package.module:ClassName``, optionally with
constructor parameters: ``package.module:ClassName(epsilon=0.1, table="x")``. Its name, its
parameters and its ``version`` (a class attribute, if it has one) are part of the run key.

A fresh instance is built for every run with the parameters, and ``reset(seed)`` is called
with the run's seed before the first iteration; then, at every iteration, ``learn(verdict)``
(when the class has it, from the second iteration on) and ``select(observation, info)``; and
``learn`` once more at the end, for the last action. ``docs/controllers.md`` is the guide.
"""

from __future__ import annotations

import ast
import copy
import importlib
import inspect
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Final, Protocol, TypedDict, runtime_checkable

import numpy as np
import numpy.typing as npt

from idiorust import _core
from idiorust.errors import ConfigError

__all__ = [
    "ControllerProtocol",
    "Info",
    "Observation",
    "Resolved",
    "Sensors",
    "is_controller_name",
    "named",
    "resolve",
    "system_name",
]

#: The values a controller's parameter may take (and lists of them): what a name can spell.
Param = bool | int | float | str | None | list[Any]

#: Classes given as objects, by import path: found here before any import, so a class
#: defined in a script or a notebook runs in this process (other processes import it).
_REGISTERED: Final[dict[str, type]] = {}


class Sensors(TypedDict):
    """The sensor summary the antigens are detected from (the built-in systems' input)."""

    #: The laser's nearest range (m) and its bearing (rad, left positive).
    z_min: float
    z_min_bearing: float
    #: The mean of the laser's ranges (m).
    z_av: float
    #: The largest range (m) and the bearing of the centre of the widest run of it (rad).
    z_max: float
    z_max_bearing: float
    #: The mean of the eight rear sonars' ranges (m).
    e_av: float
    #: Displacement of the centre of rotation over the last interval (m), and its part
    #: along the heading at the interval's start.
    distance_travelled: float
    forward_displacement: float
    #: The camera's markers, one row (bearing rad, width rad, range m) per marker.
    markers: npt.NDArray[np.float64]
    #: Doors passed so far.
    doors_passed: int
    #: The centre of rotation in the maze's frame (m).
    position: tuple[float, float]


class Observation(TypedDict):
    """What ``select`` is shown: everything the built-in systems decide from, and the raw
    scans the sensor summary was made from. Fresh objects at every iteration (keep them)."""

    #: The presenting antigens (Table 1), ascending.
    presenting: tuple[int, ...]
    #: The dominant antigen: the presenting one of highest priority.
    dominant: int
    #: The antibody that matches the dominant antigen best (Eq. 6's argmax; RL's choice).
    alpha: int
    #: uint8 (16,): the antibodies by S1, best first (``ranking[0] == alpha``).
    ranking: npt.NDArray[np.uint8]
    #: float64 (16,): Eq. (6)'s S1 of every antibody.
    s1: npt.NDArray[np.float64]
    #: float64 (16, 8): the paratope as learnt so far (RL, Eq. 14, on the executed antibody).
    paratope: npt.NDArray[np.float64]
    #: Antigen 5 presents now ("distance travelled = 0" while commanded to move).
    stalled: bool
    #: Stalled now or at the previous iteration (R7-R9's condition).
    stall_condition: bool
    #: The RL rule judged the previous action a success (R6's condition; True at the first
    #: iteration).
    previous_success: bool
    sensors: Sensors
    #: float64 (361,): the laser's ranges (m), at ``laser_bearings`` (rad, right to left).
    laser_ranges: npt.NDArray[np.float64]
    laser_bearings: npt.NDArray[np.float64]
    #: float64 (8,): the rear sonars' ranges (m).
    sonar_ranges: npt.NDArray[np.float64]


class Info(TypedDict):
    """Where the run is: the iteration, the time and the verdict on the previous action."""

    #: Control iterations before this one (0 at the first).
    iteration: int
    #: Simulated time at which the sensors were read (s).
    t: float
    #: The RL rule's verdict on the previous action: +1 success, -1 failure, 0 at the
    #: first iteration (no previous action). ``learn`` hears the same verdict first.
    verdict: int


@runtime_checkable
class ControllerProtocol(Protocol):
    """What a controller written in Python implements. ``learn(verdict)`` is optional: a
    class that has it hears the RL rule's verdict on each action (+1 success, -1 failure)
    before the next ``select``, and once more at the end of the run."""

    def reset(self, seed: int) -> None:
        """Called once per run before the first iteration, with the run's seed: draw every
        random choice from a generator seeded by it, so that a run is a function of its key."""
        ...

    def select(self, observation: Observation, info: Info) -> int:
        """The antibody (an int in 0..15, Table 2) to execute for the next control interval."""
        ...


@dataclass(frozen=True)
class Resolved:
    """A controller found: its canonical name (the system name its runs are stored under),
    its import path, its parameters, its class and its declared version."""

    name: str
    path: str
    params: Mapping[str, Param]
    cls: type
    version: str | None

    def make(self, seed: int) -> Any:
        """A fresh instance for one run, reset with the run's seed."""
        instance = self.cls(**copy.deepcopy(dict(self.params)))
        instance.reset(seed)
        return instance

    def params_json(self) -> str:
        return json.dumps(dict(self.params), sort_keys=True, allow_nan=False)


def is_controller_name(name: object) -> bool:
    """Whether ``name`` names a controller written in Python (``module:Class...``) or is a
    class, rather than a built-in system."""
    return isinstance(name, type) or (isinstance(name, str) and ":" in name)


def _literal(value: Param) -> str:
    """A parameter's value as the canonical name spells it (Python syntax, floats in their
    shortest round-trip form, so every bit shows)."""
    if isinstance(value, list):
        return "[" + ", ".join(_literal(v) for v in value) + "]"
    return repr(value)


def _check_value(name: str, key: str, value: object) -> Param:
    if isinstance(value, tuple | list):
        return [_check_value(name, key, v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"controller {name!r}: parameter {key} = {value!r} must be finite")
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise ConfigError(
        f"controller {name!r}: parameter {key} = {value!r} ({type(value).__name__}) is not a "
        "bool, int, float, str, None or a list of them"
    )


def _canonical(path: str, params: Mapping[str, Param]) -> str:
    if not params:
        return path
    return f"{path}({', '.join(f'{k}={_literal(params[k])}' for k in sorted(params))})"


def _parse(text: str) -> tuple[str, str, dict[str, Param]]:
    """(module, qualified class name, parameters) of ``module:Class(key=value, ...)``."""
    module, _, rest = text.strip().partition(":")
    usage = (
        f"controller {text!r}: expected an import path 'package.module:ClassName', optionally "
        "with parameters 'package.module:ClassName(key=value, ...)'"
    )
    if not module or not all(part.isidentifier() for part in module.split(".")):
        raise ConfigError(usage)
    try:
        tree = ast.parse(rest.strip(), mode="eval").body
    except SyntaxError:
        raise ConfigError(usage) from None
    params: dict[str, Param] = {}
    if isinstance(tree, ast.Call):
        if tree.args or any(k.arg is None for k in tree.keywords):
            raise ConfigError(f"{usage}: parameters are given by keyword only")
        for keyword in tree.keywords:
            assert keyword.arg is not None
            try:
                value = ast.literal_eval(keyword.value)
            except ValueError:
                raise ConfigError(
                    f"controller {text!r}: parameter {keyword.arg} is not a literal value"
                ) from None
            params[keyword.arg] = _check_value(text, keyword.arg, value)
        tree = tree.func
    parts: list[str] = []
    while isinstance(tree, ast.Attribute):
        parts.append(tree.attr)
        tree = tree.value
    if not isinstance(tree, ast.Name):
        raise ConfigError(usage)
    parts.append(tree.id)
    return module, ".".join(reversed(parts)), params


def _import(text: str, module: str, qualname: str) -> object:
    path = f"{module}:{qualname}"
    if path in _REGISTERED:
        return _REGISTERED[path]
    try:
        found: object = importlib.import_module(module)
    except Exception as exc:
        raise ConfigError(
            f"controller {text!r}: cannot import module {module!r} ({type(exc).__name__}: "
            f"{exc}); a controller must be importable wherever it runs (installed, or on "
            "PYTHONPATH; the command line also looks in the current directory)"
        ) from exc
    for attr in qualname.split("."):
        try:
            found = getattr(found, attr)
        except AttributeError:
            raise ConfigError(
                f"controller {text!r}: module {module!r} has no {qualname!r}"
            ) from None
    return found


def _check_protocol(text: str, cls: object, params: Mapping[str, Param]) -> type:
    if not isinstance(cls, type):
        raise ConfigError(f"controller {text!r}: {cls!r} is not a class")
    missing = [m for m in ("select", "reset") if not callable(getattr(cls, m, None))]
    if missing:
        raise ConfigError(
            f"controller {text!r}: class {cls.__qualname__} lacks {' and '.join(missing)}: a "
            "controller has select(observation, info) -> antibody and reset(seed) (and "
            "optionally learn(verdict)); see idiorust.controllers.ControllerProtocol"
        )
    learn = getattr(cls, "learn", None)
    if learn is not None and not callable(learn):
        raise ConfigError(f"controller {text!r}: its learn is not a method")
    try:
        signature = inspect.signature(cls)
    except (TypeError, ValueError):  # a class whose signature cannot be read: built as is
        return cls
    try:
        signature.bind(**params)
    except TypeError as exc:
        raise ConfigError(
            f"controller {text!r}: its parameters do not fit {cls.__qualname__}{signature}: {exc}"
        ) from None
    return cls


def _version(text: str, cls: type) -> str | None:
    version = getattr(cls, "version", None)
    if version is None:
        return None
    if isinstance(version, bool) or not isinstance(version, str | int):
        raise ConfigError(f"controller {text!r}: its version must be a str or an int")
    return str(version)


def _register(cls: type) -> str:
    if "<" in cls.__qualname__ or cls.__module__ == "builtins":
        raise ConfigError(
            f"controller {cls.__qualname__!r}: a controller class must be defined at the top "
            "level of a module (its import path names it)"
        )
    path = f"{cls.__module__}:{cls.__qualname__}"
    _REGISTERED[path] = cls
    return path


def resolve(target: str | type, **params: Param) -> Resolved:
    """Find a controller by name (``module:Class``, with parameters) or by class (plus
    ``params``): imported, its class checked against the protocol and its parameters
    against its constructor. A class given as an object is remembered by its import path for
    this process. Errors are :class:`~idiorust.errors.ConfigError` naming the controller."""
    if isinstance(target, type):
        text = _register(target)
    elif isinstance(target, str):
        text = target
    else:
        raise ConfigError(f"controller {target!r}: expected a name 'module:Class' or a class")
    module, qualname, given = _parse(text)
    for key, value in params.items():
        given[key] = _check_value(text, key, value)
    cls = _check_protocol(text, _import(text, module, qualname), given)
    path = f"{module}:{qualname}"
    return Resolved(_canonical(path, given), path, given, cls, _version(text, cls))


def named(target: str | type, **params: Param) -> str:
    """The canonical name of a controller with ``params``: what plans, sweeps and the store
    call it (``named(QLearner, epsilon=0.1)`` -> ``"mymodule:QLearner(epsilon=0.1)"``)."""
    return resolve(target, **params).name


def system_name(target: str | type) -> str:
    """The canonical name of a built-in system (any case, the alias I_D) or of a controller
    written in Python (a name or a class, resolved)."""
    if isinstance(target, type) or ":" in target:
        return resolve(target).name
    return _core.system_name(target)


def _for_native(target: str | type) -> tuple[str, str, str | None, Callable[[int], Any]]:
    """What the native ``RunSpec`` needs of a controller: its canonical name, its parameters
    as JSON, its version and the maker of one run's instance."""
    found = resolve(target)
    return found.name, found.params_json(), found.version, found.make
