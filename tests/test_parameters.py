"""The run parameters' one list (``_core.RUN_PARAMETERS``, made from ``idio_sim::RUN_PARAMETERS``)
and what follows it: ``Params``, the stub, the keywords of ``Simulation``, the command line's
run options and the docs' table each fail a test here when they drift from the list; and the
list's defaults, ranges and systems are checked against what the native rules and runs do."""

from __future__ import annotations

import ast
import dataclasses
import math
import re
from pathlib import Path
from typing import Any

import pytest

import idiorust
from idiorust import _core
from idiorust.cli.main import build_parser
from idiorust.errors import ConfigError
from idiorust.plan import RUN_PARAMETERS, Params, parameter_help

ROOT = Path(__file__).resolve().parents[1]
NUMBERS = [p for p in RUN_PARAMETERS if p.kind == "number"]
SIMULATOR = [p for p in RUN_PARAMETERS if p.reads in ("both", "simulator")]


def ids(p: _core.RunParameter) -> str:
    return p.name


def test_the_list_is_whole() -> None:
    names = [p.name for p in RUN_PARAMETERS]
    assert len(set(names)) == len(names) and {"b", "t_max", "exact", "ties"} <= set(names)
    assert {p.kind for p in RUN_PARAMETERS} == {"number", "flag", "choice"}
    for p in RUN_PARAMETERS:
        assert p.doc and "\n" not in p.doc, p.name
        assert (p.default is None) == bool(p.depends), p.name
        assert bool(p.choices) == (p.kind == "choice"), p.name
    assert idiorust.defaults() == {
        p.name: p.default for p in NUMBERS if p.default is not None and not p.systems
    }


def test_params_fields_follow_the_list() -> None:
    """Params is written out (so type checkers see it): its fields are the list's names in
    its order, of its kinds, each default the native one or None (the native default, left
    out of the stored parameters)."""
    fields = dataclasses.fields(Params)
    assert [f.name for f in fields] == [p.name for p in RUN_PARAMETERS]
    for f, p in zip(fields, RUN_PARAMETERS, strict=True):
        kind = {"number": "float", "flag": "bool", "choice": "str"}[p.kind]
        if f.default is None:
            assert f.type == f"{kind} | None", f.name
        else:
            assert (f.type, f.default) == (kind, p.default), f.name
    assert all(p.name in (Params.__doc__ or "") for p in RUN_PARAMETERS)


def _stub_keywords(cls: str) -> dict[str, str]:
    tree = ast.parse((ROOT / "python" / "idiorust" / "_core.pyi").read_text(encoding="utf-8"))
    node = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == cls)
    new = next(n for n in node.body if isinstance(n, ast.FunctionDef) and n.name == "__new__")
    return {a.arg: ast.unparse(a.annotation) for a in new.args.kwonlyargs if a.annotation}


def _stub_type(p: _core.RunParameter) -> str:
    if p.kind == "number":
        return "_Num"
    if p.kind == "flag":
        return "bool | None"
    return f"Literal[{', '.join(map(repr, p.choices))}] | None"


@pytest.mark.parametrize(
    ("cls", "own", "params"),
    [("RunSpec", ("log",), RUN_PARAMETERS), ("Simulation", ("pose",), SIMULATOR)],
)
def test_stub_keywords_follow_the_list(
    cls: str, own: tuple[str, ...], params: list[_core.RunParameter]
) -> None:
    """The stub spells each keyword out (stubtest cannot see through ``**params``): the list's
    names in its order, typed by kind, a choice by its accepted names."""
    keywords = {k: v for k, v in _stub_keywords(cls).items() if k not in own}
    assert list(keywords) == [p.name for p in params]
    assert keywords == {p.name: _stub_type(p) for p in params}


def test_simulation_takes_the_simulators_parameters() -> None:
    maze = idiorust.Maze.load("m1")
    defaults = {p.name: p.default for p in SIMULATOR}
    assert idiorust.Simulation(maze, **defaults).pose == idiorust.Simulation(maze).pose
    assert idiorust.Simulation(maze, t_max=5.0).done is False
    for other in ("b", "ties", "colour"):
        with pytest.raises(ConfigError, match=f"a Simulation takes no parameter `{other}`"):
            idiorust.Simulation(maze, **{other: None})


@pytest.mark.parametrize("system", _core.SYSTEMS)
def test_each_default_is_what_a_run_uses(system: str) -> None:
    """Every default of the list, given explicitly, is the same run as none given."""
    maze = idiorust.Maze.load("m1")
    given = {
        p.name: p.default
        for p in RUN_PARAMETERS
        if p.default is not None and (not p.systems or system in p.systems)
    }
    assert idiorust.RunSpec(maze, system, **given).key() == idiorust.RunSpec(maze, system).key()


def _refused(name: str, value: float) -> None:
    with pytest.raises(ConfigError):
        _core.check_params(**{name: value})


@pytest.mark.parametrize("p", NUMBERS, ids=ids)
def test_each_range_is_the_rule(p: _core.RunParameter) -> None:
    """The range the list states is the one check_params applies, at both ends."""
    name, low, high = p.name, p.low, p.high
    assert low is not None and high is not None
    for end, open_, outward in ((low, p.low_open, -math.inf), (high, p.high_open, math.inf)):
        if math.isinf(end):
            assert open_, name
            _refused(name, end)
            continue
        if open_:
            _refused(name, end)
        else:
            _core.check_params(**{name: end})
            _refused(name, math.nextafter(end, outward))
    _refused(name, math.nan)
    if p.integer:
        _refused(name, low + 0.5)
    if p.default is not None:
        _core.check_params(**{name: p.default})


def _inside(p: _core.RunParameter) -> object:
    if p.default is not None:
        return p.default
    return p.low


@pytest.mark.parametrize("p", RUN_PARAMETERS, ids=ids)
def test_each_parameter_is_taken_by_its_systems(p: _core.RunParameter) -> None:
    for system in _core.SYSTEMS:
        given = {p.name: _inside(p)}
        if not p.systems or system in p.systems:
            _core.check_params(system, **given)
        else:
            with pytest.raises(ConfigError, match=p.name):
                _core.check_params(system, **given)


def _subparser(*path: str) -> Any:
    parser: Any = build_parser()
    for name in path:
        action = next(a for a in parser._actions if a.dest in ("command", "study_section"))
        parser = action.choices[name]
    return parser


def test_run_options_follow_the_list() -> None:
    """``run`` takes ``--NAME X`` for every number of the list and nothing else as a parameter,
    its help the list's doc, unit, range and default; ``--exact``'s help is the list's."""
    actions = {a.dest: a for a in _subparser("run")._actions}
    options = {dest.removeprefix("param_"): a for dest, a in actions.items() if "param_" in dest}
    assert list(options) == [p.name for p in NUMBERS]
    for p in NUMBERS:
        action = options[p.name]
        assert action.option_strings == [f"--{p.name.replace('_', '-')}"]
        assert action.help.replace("%%", "%") == parameter_help(p)
        assert action.default is None  # Params' default applies
    assert actions["exact"].help == next(p for p in RUN_PARAMETERS if p.name == "exact").doc
    assert "; s, (0, inf); default 1200" in options["t_max"].help
    args = build_parser().parse_args(["run", "--system", "ID", "--maze", "m1", "--substep", "0.01"])
    assert args.param_substep == 0.01


def _default_text(p: _core.RunParameter) -> str:
    if p.depends:
        return p.depends
    if p.kind == "number":
        return f"{p.default:g}"
    return f"`{str(p.default).lower()}`"


def parameters_markdown() -> str:
    """The docs' table of the run parameters, rendered from the list."""
    rows = [
        "| parameter | default | unit | range | read by | what it sets |",
        "|---|---|---|---|---|---|",
    ]
    for p in RUN_PARAMETERS:
        doc = p.doc + (f" ({', '.join(p.systems)} only)" if p.systems else "")
        rows.append(
            f"| `{p.name}` | {_default_text(p)} | {p.unit} | {p.range} | {p.reads} | {doc} |"
        )
    return "\n".join(rows)


def test_the_docs_table_is_the_list() -> None:
    text = (ROOT / "docs" / "experiments.md").read_text(encoding="utf-8")
    found = re.search(r"<!-- run-parameters -->\n(.*?)\n<!-- /run-parameters -->", text, re.S)
    expected = parameters_markdown()
    assert found is not None, "docs/experiments.md lacks the run-parameters block"
    assert found.group(1) == expected, (
        "docs/experiments.md's table, as it should read:\n" + expected
    )
