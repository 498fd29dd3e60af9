"""The command line on the fake backend, for the tests' subprocesses (a SIGKILL mid-run):

    python tests/fake_cli.py DELAY EXEC_LOG COMMAND [OPTIONS...]

Every run sleeps DELAY seconds and appends its key to EXEC_LOG; the fake favours R8 (so the
paper's protocol adds no system to M2). See ``fakes.FakeBackend``.
"""

from __future__ import annotations

import sys

from fakes import FakeBackend
from idiorust.cli.main import main

if __name__ == "__main__":
    delay, exec_log, *argv = sys.argv[1:]
    raise SystemExit(main(argv, backend=FakeBackend(float(delay), exec_log, favour=("R8",))))
