"""Helpers shared by the tests: the CLI in-process, the CLI on the fake backend in a
subprocess, a read-only look at a results store that another process is writing, and small
trees of files written for a test."""

from __future__ import annotations

import os
import sqlite3
import sys
from collections.abc import Mapping
from pathlib import Path

import pytest

from idiorust.cli.main import main
from idiorust.engines.backend import Backend


def write_files(root: Path, files: Mapping[str, str]) -> Path:
    """Write ``files`` (relative path -> text) under ``root``, folders made as needed."""
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text, encoding="utf-8")
    return root


#: The script that runs the command line on the fake backend in a subprocess.
FAKE_CLI = Path(__file__).with_name("fake_cli.py")


def run_cli(
    args: list[str], capsys: pytest.CaptureFixture[str], backend: Backend | None = None
) -> tuple[int, str, str]:
    """Run the CLI in-process (on ``backend``, default native): (exit code, stdout, stderr)."""
    try:
        code = main(args, backend=backend)
    except SystemExit as exc:  # argparse: --help, usage errors
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def fake_cli_command(
    args: list[str], exec_log: Path, delay: float = 0.05, hold_after: int | None = None
) -> list[str]:
    """The command of a CLI subprocess on the fake backend (favouring R8): each run takes
    ``delay`` seconds and appends its key to ``exec_log``; once ``exec_log`` holds
    ``hold_after`` runs, the next waits to be killed."""
    hold = "-" if hold_after is None else str(hold_after)
    return [sys.executable, str(FAKE_CLI), str(delay), str(exec_log), hold, *args]


def subprocess_env() -> dict[str, str]:
    """The environment of a subprocess that imports what this process does."""
    return {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}


def count_runs(path: Path) -> int:
    """The runs committed to the store at ``path`` so far (0 before it exists)."""
    if not path.exists():
        return 0
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=5)
        try:
            (n,) = db.execute("SELECT COUNT(*) FROM runs").fetchone()
        finally:
            db.close()
        return int(n)
    except sqlite3.OperationalError:  # schema not created yet
        return 0
