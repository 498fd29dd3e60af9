"""The package's import layers: every module imports only from layers below its own.

``LAYERS`` lists the package's units from the bottom up: a unit is a top-level module or a
subpackage, and a subpackage lists its own modules' layers, bottom first, with its
``__init__`` (the face that re-exports its public names) above them all. A module may import
a unit of a lower layer (its face or any of its modules) and the modules of a lower layer of
its own subpackage, never its own subpackage's face, nor anything of its own layer or above;
so the import graph has no cycle and each concept has one home below everything that uses
it. Every import counts: at module level, inside functions (lazy imports) and under ``if
TYPE_CHECKING:`` (a type-only import of a higher layer is still a dependency on it, and the
first step of a cycle). Lazy imports of third-party packages (matplotlib, dask) are not the
package's and are not checked.

The README's layering paragraph is rendered from ``LAYERS`` (:func:`layers_markdown`), and a
test compares the two, so neither can drift from the other.
"""

from __future__ import annotations

import ast
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import pytest

from helpers import write_files

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIR = ROOT / "python" / "idiorust"

#: A unit: its name, what it holds, and (a subpackage) its modules' layers, bottom first.
Unit = tuple[str, str, tuple[tuple[str, ...], ...]]

#: The layers of units, bottom first (``__init__`` is the package itself).
LAYERS: tuple[tuple[Unit, ...], ...] = (
    (
        ("_core", "the native module", ()),
        ("errors", "the exceptions, one base class", ()),
        ("paper", "the paper's published numbers", ()),
    ),
    (
        ("_utils", "files, progress, Markdown", (("closing", "markdown", "progress", "files"),)),
        ("build", "what made a result: version, commit, model and key versions", ()),
    ),
    (
        ("__init__", "the package's face", ()),
        ("systems", "system names from the native module", ()),
        ("summary", "the run summary's one schema", ()),
        ("controllers", "controllers written in Python", ()),
    ),
    (
        (
            "stats",
            "metrics and tables, inference, analyses, optima, the distance to a table",
            (("common",), ("labels", "tables", "inference", "analysis", "optimum"), ("distance",)),
        ),
        (
            "plan",
            "parameters, runs, worlds, plans, seeds; sweeps; presets",
            (("plans",), ("sweep", "presets")),
        ),
    ),
    (
        (
            "engines",
            "the native backend, the local and Dask engines",
            (("backend",), ("local",), ("dask_worker",), ("dask_client",)),
        ),
    ),
    (
        (
            "runs",
            "the results store, log files (MCAP too) and datasets, the runners",
            (
                ("store", "ros2msg"),
                ("mcaplog",),
                ("logfile", "logstore"),
                ("runner",),
                ("sweep_runner",),
            ),
        ),
    ),
    (("viz", "the maze's outlines, figures and replays", (("maze",), ("plots",), ("replay",))),),
    (
        ("gym", "the Gymnasium environments", ()),
        (
            "report",
            "the reproduction report and its findings; sweeps",
            (("reproduction", "sweep"),),
        ),
    ),
    (
        (
            "study",
            "run options, robustness, mechanisms, mazes, mu, sensitivity, screening and "
            "calibration; the sections' registry",
            (
                ("options",),
                ("factors",),
                ("robustness",),
                ("sections",),
                ("points", "mu"),
                ("sensitivity", "screen"),
                ("fit",),
                ("registry",),
            ),
        ),
    ),
    (
        ("sweep", "sweeps in one import", ()),
        ("experiments", "experiments in one import", ()),
    ),
    (
        (
            "cli",
            "the command line, a module per command",
            (
                ("common",),
                ("experiment", "mazes", "replay", "run", "study", "sweep", "variants"),
                ("reproduce",),
                ("main",),
            ),
        ),
    ),
    (("__main__", "`python -m idiorust`", ()),),
)


def module_name(path: Path, package_dir: Path, package: str) -> str:
    rel = path.relative_to(package_dir).with_suffix("")
    parts = [package, *rel.parts]
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def internal_imports(path: Path, package_dir: Path, package: str) -> list[tuple[str, int]]:
    """Every import of a module of ``package`` in the file (anywhere in it), as (module,
    line). ``from package import name`` is the submodule ``package.name`` when there is one."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    here = module_name(path, package_dir, package)
    is_package = path.name == "__init__.py"
    modules = {
        module_name(p, package_dir, package)
        for p in [*package_dir.rglob("*.py"), *package_dir.rglob("*.pyi")]
    }
    out: list[tuple[str, int]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == package or alias.name.startswith(package + "."):
                    out.append((alias.name, node.lineno))
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against this module's package
                base = here.split(".")
                base = base if is_package else base[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join([*base, *([node.module] if node.module else [])])
            else:
                target = node.module or ""
            if target != package and not target.startswith(package + "."):
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                out.append((sub if sub in modules else target, node.lineno))
    return out


def levels(package: str, layers: Sequence[Sequence[Unit]]) -> dict[str, tuple[str, int, float]]:
    """Each declared module's (unit, unit layer, layer within the unit): a subpackage's face
    stands above its own modules."""
    level: dict[str, tuple[str, int, float]] = {}
    for i, units in enumerate(layers):
        for name, _, sublayers in units:
            full = package if name == "__init__" else f"{package}.{name}"
            level[full] = (full, i, math.inf if sublayers else 0)
            for j, modules in enumerate(sublayers):
                for module in modules:
                    level[f"{full}.{module}"] = (full, i, j)
    return level


def layer_problems(package_dir: Path, package: str, layers: Sequence[Sequence[Unit]]) -> list[str]:
    """Every upward or same-layer import, undeclared module and import cycle."""
    level = levels(package, layers)
    problems: list[str] = []
    graph: dict[str, set[str]] = {}
    for path in sorted(package_dir.rglob("*.py")):
        here = module_name(path, package_dir, package)
        if here not in level:
            problems.append(f"{here}: not in any layer")
            continue
        graph[here] = set()
        unit, at, sub = level[here]
        for target, line in internal_imports(path, package_dir, package):
            if target == here:
                continue
            graph[here].add(target)
            if target not in level:
                problems.append(f"{here}:{line}: imports {target}, which is in no layer")
                continue
            t_unit, t_at, t_sub = level[target]
            if t_unit == unit and t_unit != here and t_sub == math.inf:
                problems.append(f"{here}:{line}: imports {target}, its own subpackage's face")
            elif (t_unit == unit and t_sub >= sub) or (t_unit != unit and t_at >= at):
                where = (
                    "its own layer"
                    if (t_at, t_sub) == (at, sub) or (t_unit != unit and t_at == at)
                    else "a higher layer"
                )
                problems.append(f"{here}:{line}: imports {target} from {where}")
    problems += [f"import cycle: {' -> '.join(c)}" for c in cycles(graph)]
    return problems


def cycles(graph: Mapping[str, set[str]]) -> list[list[str]]:
    """One cycle per strongly connected component that has one (depth-first search)."""
    found: list[list[str]] = []
    state: dict[str, int] = {}  # 1: on the stack, 2: done
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                found.append([*stack[stack.index(nxt) :], nxt])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)
    return found


def layers_markdown(layers: Sequence[Sequence[Unit]]) -> str:
    """The README's layering list: one line a layer, bottom first."""
    lines = []
    for i, units in enumerate(layers):
        parts = []
        for name, what, sublayers in units:
            label = "`idiorust`" if name == "__init__" else f"`{name}`"
            if sublayers:
                inner = " < ".join(", ".join(f"`{m}`" for m in modules) for modules in sublayers)
                parts.append(f"{label}/ ({what}: {inner})")
            else:
                parts.append(f"{label} ({what})")
        lines.append(f"{i + 1}. " + "; ".join(parts))
    return "\n".join(lines)


def test_the_package_is_layered() -> None:
    problems = layer_problems(PACKAGE_DIR, "idiorust", LAYERS)
    assert problems == []


def test_every_layer_names_a_module() -> None:
    declared = [*levels("idiorust", LAYERS)]
    on_disk = {module_name(p, PACKAGE_DIR, "idiorust") for p in PACKAGE_DIR.rglob("*.py")}
    assert set(declared) == on_disk | {"idiorust._core"}
    assert (
        len(declared)
        == len(set(declared))
        == sum(1 + sum(len(m) for m in sub) for units in LAYERS for _, _, sub in units)
    )  # none listed twice


def test_the_readme_lists_the_layers() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    found = re.search(r"<!-- layers -->\n(.*?)\n<!-- /layers -->", text, re.S)
    assert found is not None, "README.md has no <!-- layers --> block"
    assert found.group(1) == layers_markdown(LAYERS), (
        "README.md's layering list differs from tests/test_layers.py's LAYERS; it should read:\n"
        + layers_markdown(LAYERS)
    )


def _package(tmp_path: Path, files: Mapping[str, str]) -> Path:
    return write_files(tmp_path / "pkg", files)


def _flat(*layers: tuple[str, ...]) -> tuple[tuple[Unit, ...], ...]:
    return tuple(tuple((name, "", ()) for name in names) for names in layers)


def test_the_check_finds_cycles_and_upward_imports(tmp_path: Path) -> None:
    root = _package(
        tmp_path,
        {
            "__init__.py": "",
            "low.py": "def f():\n    from pkg import high\n    return high\n",
            "high.py": "from pkg.low import f\n",
        },
    )
    problems = layer_problems(root, "pkg", _flat(("__init__",), ("low",), ("high",)))
    assert "pkg.low:2: imports pkg.high from a higher layer" in problems
    assert "import cycle: pkg.high -> pkg.low -> pkg.high" in problems
    assert len(problems) == 2


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        (
            "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.b import X\n",
            "pkg.a:3: imports pkg.b from its own layer",
        ),
        ("from . import c\n", "pkg.a:1: imports pkg.c from a higher layer"),
        ("import pkg.c as c\n", "pkg.a:1: imports pkg.c from a higher layer"),
        ("import pkg.d\n", "pkg.a:1: imports pkg.d, which is in no layer"),
    ],
)
def test_the_check_sees_every_kind_of_import(tmp_path: Path, text: str, problem: str) -> None:
    root = _package(
        tmp_path,
        {"__init__.py": "", "a.py": text, "b.py": "", "c.py": "", "d.py": ""},
    )
    problems = layer_problems(root, "pkg", _flat(("__init__",), ("a", "b"), ("c",)))
    assert problem in problems
    assert "pkg.d: not in any layer" in problems


def test_third_party_and_downward_imports_pass(tmp_path: Path) -> None:
    root = _package(
        tmp_path,
        {
            "__init__.py": "",
            "a.py": "import math\n",
            "b.py": "def f():\n    import matplotlib\n    from pkg import a\n    return a\n",
        },
    )
    assert layer_problems(root, "pkg", _flat(("__init__",), ("a",), ("b",))) == []


def test_a_subpackage_imports_down_within_and_never_its_own_face(tmp_path: Path) -> None:
    root = _package(
        tmp_path,
        {
            "__init__.py": "",
            "base.py": "",
            "sub/__init__.py": "from pkg.sub.top import g\nfrom pkg.sub.low import f\n",
            "sub/low.py": "from pkg import base\nfrom pkg.sub.top import g\n",
            "sub/top.py": "from pkg.sub import low\nfrom pkg.sub import f\n",
            "user.py": "from pkg.sub import f\nfrom pkg.sub.low import f as g\n",
        },
    )
    layers: tuple[tuple[Unit, ...], ...] = (
        (("__init__", "", ()), ("base", "", ())),
        (("sub", "", (("low",), ("top",))),),
        (("user", "", ()),),
    )
    problems = layer_problems(root, "pkg", layers)
    assert "pkg.sub.low:2: imports pkg.sub.top from a higher layer" in problems
    assert "pkg.sub.top:2: imports pkg.sub, its own subpackage's face" in problems
    assert "import cycle: pkg.sub.low -> pkg.sub.top -> pkg.sub.low" in problems
    assert "import cycle: pkg.sub -> pkg.sub.low -> pkg.sub.top -> pkg.sub" in problems
    assert len(problems) == 4  # the face importing its modules, and user importing both, pass
    moved = ((("__init__", "", ()), ("base", "", ()), ("user", "", ())), layers[1])
    assert "pkg.base" not in " ".join(layer_problems(root, "pkg", moved))
    assert "pkg.user:1: imports pkg.sub from a higher layer" in layer_problems(root, "pkg", moved)


def private_imports(package_dir: Path, package: str) -> list[str]:
    """Every private name (``_x``) a module imports from another module of the package: a
    name another module needs is public, in one home."""
    modules = {
        module_name(p, package_dir, package)
        for p in [*package_dir.rglob("*.py"), *package_dir.rglob("*.pyi")]
    }
    problems = []
    for path in sorted(package_dir.rglob("*.py")):
        here = module_name(path, package_dir, package)
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        bound: dict[str, str] = {}  # local name -> the package's module it is bound to
        for node in ast.walk(tree):
            if not isinstance(node, ast.ImportFrom) or node.level or not node.module:
                continue
            if not node.module.startswith(package):
                continue
            for alias in node.names:
                full = f"{node.module}.{alias.name}"
                if full in modules:
                    bound[alias.asname or alias.name] = full
                elif _private(alias.name):
                    problems.append(f"{here}:{node.lineno}: imports {full}")
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in bound
                and _private(node.attr)
            ):
                problems.append(f"{here}:{node.lineno}: uses {bound[node.value.id]}.{node.attr}")
    return problems


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def test_no_module_imports_another_modules_private_name() -> None:
    assert private_imports(PACKAGE_DIR, "idiorust") == []


def test_the_private_name_check_finds_one(tmp_path: Path) -> None:
    root = _package(
        tmp_path,
        {
            "__init__.py": "",
            "a.py": "_x = 1\n",
            "b.py": "from pkg.a import _x\nfrom pkg import a\nprint(a._x, a.__name__)\n",
        },
    )
    assert private_imports(root, "pkg") == ["pkg.b:1: imports pkg.a._x", "pkg.b:3: uses pkg.a._x"]
