"""The documentation's Python examples run as written: every ```python block of README.md
and docs/*.md, each file's blocks in order in one namespace, in a fresh directory. A block
that needs a machine the tests do not have (a SLURM cluster) is fenced ```python notest; the
only such blocks are listed here."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^( *)```python( notest)?\n(.*?)^\1```", re.MULTILINE | re.DOTALL)
#: (file, a line of the block) of every block that is not run.
NOT_RUN = {("sweeps.md", "from dask_jobqueue import SLURMCluster")}
#: Files whose examples start Dask clusters (several seconds each).
SLOW = {"sweeps.md"}
#: Notebooks written as Markdown: tests/test_tutorial.py executes them as notebooks.
NOTEBOOKS = {"tutorial.md"}


def blocks(path: Path) -> list[tuple[str, bool]]:
    """(code, run it?) of every python block, dedented to the fence's indentation."""
    out = []
    for indent, notest, body in FENCE.findall(path.read_text(encoding="utf-8")):
        lines = [line.removeprefix(indent) for line in body.splitlines()]
        out.append(("\n".join(lines) + "\n", not notest))
    return out


def test_every_skipped_block_is_listed() -> None:
    skipped = {
        (path.name, line)
        for path in DOCS
        for code, run in blocks(path)
        if not run
        for line in code.splitlines()
        if (path.name, line) in NOT_RUN
    }
    assert skipped == NOT_RUN
    assert sum(not run for path in DOCS for _, run in blocks(path)) == len(NOT_RUN)


@pytest.mark.parametrize(
    "path",
    [
        pytest.param(p, id=p.name, marks=[pytest.mark.slow] if p.name in SLOW else [])
        for p in DOCS
        if any(run for _, run in blocks(p)) and p.name not in NOTEBOOKS
    ],
)
def test_examples_run_as_written(
    path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": f"docs_{path.stem}"}
    for i, (code, run) in enumerate(blocks(path)):
        if run:
            exec(compile(code, f"{path.name} block {i + 1}", "exec"), namespace)


def test_the_readme_links_every_page_of_the_docs() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    linked = set(re.findall(r"\]\(docs/([\w-]+\.md)\)", readme))
    on_disk = {p.name for p in (ROOT / "docs").glob("*.md")}
    assert linked == on_disk


def test_the_moved_paths_table_names_real_modules() -> None:
    import importlib

    text = (ROOT / "docs" / "layout.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| `(idiorust\.[\w.]+)` \| `(idiorust\.[\w.]+)` \|$", text, re.M)
    assert len(rows) >= 20
    for old, new in rows:
        module = importlib.import_module(new)  # where it is now imports
        if new.startswith(old + "."):  # the old path is the subpackage, which re-exports it
            face = importlib.import_module(old)
            assert all(getattr(face, name) is getattr(module, name) for name in module.__all__)
        else:  # nothing is left at the old path
            with pytest.raises(ModuleNotFoundError):
                importlib.import_module(old)


def resolve(dotted: str) -> object:
    """The object a dotted name of the package names: the longest importable module prefix,
    then attributes."""
    import importlib

    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError:
            continue
        for attr in parts[cut:]:
            obj = getattr(obj, attr)
        return obj
    raise ModuleNotFoundError(dotted)


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_every_dotted_name_the_docs_give_exists(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    text = text.split("## Paths that moved")[0]  # layout.md's old paths are gone on purpose
    names = set(re.findall(r"`(idiorust(?:\.\w+)+)(?:\(\))?`", text))
    missing = []
    for name in sorted(names):
        try:
            resolve(name)
        except (ModuleNotFoundError, AttributeError):
            missing.append(name)
    assert missing == []
