"""Helpers shared by the tests: the CLI in-process, and a read-only look at a results store
that another process is writing."""

from __future__ import annotations

import os
import sqlite3
import sys
from pathlib import Path

import pytest

from idiorust.cli import main


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """Run the CLI in-process: (exit code, stdout, stderr)."""
    try:
        code = main(args)
    except SystemExit as exc:  # argparse: --help, usage errors
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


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


def fake_cli_env(exec_log: Path, delay: float = 0.05) -> dict[str, str]:
    """The environment of a CLI subprocess on the fake backend: each run takes ``delay``
    seconds and appends its key to ``exec_log``; the subprocess imports what this one does."""
    return {
        **os.environ,
        "IDIORUST_FAKE_DELAY": str(delay),
        "IDIORUST_FAKE_EXEC_LOG": str(exec_log),
        "PYTHONPATH": os.pathsep.join(sys.path),
    }
