"""The tutorial (docs/tutorial.md, a notebook in jupytext's Markdown format) runs as a notebook:
jupytext converts it, nbclient executes it cell by cell in a fresh kernel, in an empty folder,
with the real package and the native simulator."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from optional import require

jupytext = require("jupytext")
nbclient = require("nbclient")
require("ipykernel")
require("gymnasium")

PAGE = Path(__file__).resolve().parents[1] / "docs" / "tutorial.md"
#: The Python blocks of the page, as the docs' own test reads them.
PYTHON_BLOCK = re.compile(r"^```python\n", re.MULTILINE)


def test_every_python_block_is_a_code_cell() -> None:
    notebook = jupytext.read(PAGE)
    code = [c for c in notebook.cells if c.cell_type == "code"]
    assert len(code) == len(PYTHON_BLOCK.findall(PAGE.read_text(encoding="utf-8")))
    # No other block becomes a cell (jupytext runs a ```sh block as a %%sh cell).
    assert all(not c.source.lstrip().startswith("%%") for c in code)
    assert notebook.metadata["kernelspec"]["name"] == "python3"


def test_the_tutorial_runs_as_a_notebook(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    notebook = jupytext.read(PAGE)
    client = nbclient.NotebookClient(
        notebook,
        timeout=600,
        kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}},
    )
    client.execute()  # a failing cell raises CellExecutionError, with the cell and traceback
    outputs = "".join(
        str(o.get("text", "")) + str(o.get("data", {}).get("text/plain", ""))
        for c in notebook.cells
        if c.cell_type == "code"
        for o in c.outputs
    )
    # The protocol's runs, the findings, the controller's runs and the gym episode all ran.
    assert "28 runs: 28 executed, 0 reused" in outputs
    assert "finding 8 (M1):" in outputs
    assert "StallShuffle(width=2)" in outputs
    assert "60 iterations, total reward" in outputs
    assert {p.name for p in tmp_path.glob("*.png")} == {"trajectories.png", "concentrations.png"}
    assert (tmp_path / "results.sqlite").is_file()
