"""The command line on the fake backend, for the tests' subprocesses (a SIGKILL mid-run):

    python tests/fake_cli.py DELAY EXEC_LOG HOLD_AFTER COMMAND [OPTIONS...]

Every run sleeps DELAY seconds and appends its key to EXEC_LOG; once EXEC_LOG holds HOLD_AFTER
runs ("-": never), the next run waits to be killed. The fake favours R8 (so the paper's
protocol adds no system to M2). See ``fakes.FakeBackend``.
"""

from __future__ import annotations

import sys

from fakes import FakeBackend
from idiorust.cli.main import main

if __name__ == "__main__":
    delay, exec_log, hold, *argv = sys.argv[1:]
    hold_after = None if hold == "-" else int(hold)
    backend = FakeBackend(float(delay), exec_log, favour=("R8",), hold_after=hold_after)
    raise SystemExit(main(argv, backend=backend))
