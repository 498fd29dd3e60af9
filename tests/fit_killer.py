"""Runs the ``idiorust`` CLI and SIGKILLs itself at the Nth ``Study.tell`` of Optuna, before
that trial is told: a fit killed with trials asked, some told, some mid-evaluation.

    python fit_killer.py N ARGS...
"""

from __future__ import annotations

import os
import signal
import sys

import optuna

from idiorust.cli import main

if __name__ == "__main__":
    limit = int(sys.argv[1])
    calls = 0
    tell = optuna.study.Study.tell

    def killing_tell(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        global calls
        calls += 1
        if calls >= limit:
            os.kill(os.getpid(), signal.SIGKILL)
        return tell(self, *args, **kwargs)

    optuna.study.Study.tell = killing_tell  # type: ignore[method-assign]
    sys.exit(main(sys.argv[2:]))
