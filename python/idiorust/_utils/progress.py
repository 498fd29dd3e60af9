"""A plain progress bar for the runner and the command line (standard library only)."""

from __future__ import annotations

import math
import sys
import time
from typing import IO

__all__ = ["Progress"]


class Progress:
    """A plain progress bar on a stream (stderr by default): a single redrawn line on a
    terminal, a line per tenth of the work otherwise."""

    def __init__(
        self,
        total: int,
        stream: IO[str] | None = None,
        enabled: bool = True,
        unit: str = "runs",
    ) -> None:
        self.total = total
        self.unit = unit
        self.done = 0
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self._start = time.monotonic()
        self._last_decile = -1
        self._last_line = ""
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def add_total(self, n: int) -> None:
        self.total += n

    def update(self, n: int = 1) -> None:
        if n:
            self.done += n
            self._draw()

    def _draw(self, final: bool = False) -> None:
        if not self.enabled:
            return
        total = max(self.total, 1)
        frac = min(self.done / total, 1.0)
        elapsed = time.monotonic() - self._start
        eta = elapsed / frac - elapsed if frac > 0 else float("nan")
        width = 30
        bar = "#" * int(frac * width) + "." * (width - int(frac * width))
        eta_text = f"ETA {eta:5.1f} s" if math.isfinite(eta) and not final else ""
        line = f"[{bar}] {self.done}/{self.total} {self.unit} {elapsed:6.1f} s {eta_text}"
        if self._tty:
            self.stream.write("\r" + line.ljust(78))
            if final:
                self.stream.write("\n")
        else:
            decile = int(frac * 10)
            status = f"{self.done}/{self.total}"
            if decile != self._last_decile or (final and status != self._last_line):
                self._last_decile = decile
                self._last_line = status
                self.stream.write(line.rstrip() + "\n")
        self.stream.flush()

    def close(self) -> None:
        self._draw(final=True)
