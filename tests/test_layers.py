"""The package's import layers: every module imports only from layers below its own.

``LAYERS`` lists the modules of ``idiorust`` from the bottom up. A module may import a module
of a lower layer, never one of its own layer or above, so the import graph has no cycle and
each concept has one home below everything that uses it. Every import counts: at module
level, inside functions (lazy imports) and under ``if TYPE_CHECKING:`` (a type-only import
of a higher layer is still a dependency on it, and the first step of a cycle). Lazy imports
of third-party packages (matplotlib, dask) are not the package's and are not checked.
"""

from __future__ import annotations

import ast
from collections.abc import Mapping, Sequence
from pathlib import Path

import pytest

PACKAGE_DIR = Path(__file__).resolve().parents[1] / "python" / "idiorust"

#: The layers, bottom first (short module names; ``__init__`` is the package itself).
LAYERS: tuple[tuple[str, ...], ...] = (
    # the native module, the errors, the paper's numbers, stdlib-only helpers
    ("_core", "errors", "paper", "_closing", "_markdown", "progress"),
    # the package's face, file helpers, the names derived from the native module, the summary,
    # controllers written in Python (the protocol, loading by import path)
    ("__init__", "_files", "systems", "summary", "controllers"),
    # the statistics; plan data (Params, RunRequest, World, Plan, seeds, loaders)
    ("stats", "inference", "analysis", "optimum", "plan"),
    # the sweep specification
    ("sweep_spec",),
    # the native backend, the results store, the Parquet log datasets
    ("backend", "store", "logstore"),
    # engines: the protocol and the local engine, then the Dask worker and client sides
    ("engine",),
    ("dask_worker",),
    ("dask_engine",),
    ("engines",),
    # the runners
    ("runner",),
    ("sweep_runner",),
    # drawing, then the reports (the findings live in report)
    ("plots",),
    # replays of logged runs (animations, the interactive page)
    ("replay",),
    # the Gymnasium environments (single and vector; drawing through replay)
    ("gym",),
    ("report", "sweep_report"),
    # the robustness of the findings (blocks of the protocol, pooled)
    ("robustness",),
    # the studies (robustness, mechanisms, maze families: runs, tables, pictures, report)
    ("study",),
    # the stall mu optimum study (sweeps of the stall mu rate, the optimum's interval)
    ("study_mu",),
    # the sensitivity table (variants and ablations against the paper's findings)
    ("study_sensitivity",),
    # one-call facades for users
    ("sweep", "experiments"),
    # the command line
    ("cli",),
    ("__main__",),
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


def layer_problems(package_dir: Path, package: str, layers: Sequence[Sequence[str]]) -> list[str]:
    """Every upward or same-layer import, undeclared module and import cycle."""
    level: dict[str, int] = {}
    for i, names in enumerate(layers):
        for name in names:
            full = package if name == "__init__" else f"{package}.{name}"
            level[full] = i
    problems: list[str] = []
    graph: dict[str, set[str]] = {}
    for path in sorted(package_dir.rglob("*.py")):
        here = module_name(path, package_dir, package)
        if here not in level:
            problems.append(f"{here}: not in any layer")
            continue
        graph[here] = set()
        for target, line in internal_imports(path, package_dir, package):
            if target == here:
                continue
            graph[here].add(target)
            if target not in level:
                problems.append(f"{here}:{line}: imports {target}, which is in no layer")
            elif level[target] >= level[here]:
                where = "its own layer" if level[target] == level[here] else "a higher layer"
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


def test_the_package_is_layered() -> None:
    problems = layer_problems(PACKAGE_DIR, "idiorust", LAYERS)
    assert problems == []


def test_every_layer_names_a_module() -> None:
    names = {n for layer in LAYERS for n in layer}
    on_disk = {p.stem for p in PACKAGE_DIR.glob("*.py")} | {"_core"}
    assert names == on_disk
    assert len(names) == sum(len(layer) for layer in LAYERS)  # none listed twice


def _package(tmp_path: Path, files: Mapping[str, str]) -> Path:
    root = tmp_path / "pkg"
    root.mkdir()
    for name, text in files.items():
        (root / name).write_text(text, encoding="utf-8")
    return root


def test_the_check_finds_cycles_and_upward_imports(tmp_path: Path) -> None:
    root = _package(
        tmp_path,
        {
            "__init__.py": "",
            "low.py": "def f():\n    from pkg import high\n    return high\n",
            "high.py": "from pkg.low import f\n",
        },
    )
    problems = layer_problems(root, "pkg", (("__init__",), ("low",), ("high",)))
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
    problems = layer_problems(root, "pkg", (("__init__",), ("a", "b"), ("c",)))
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
    assert layer_problems(root, "pkg", (("__init__",), ("a",), ("b",))) == []
