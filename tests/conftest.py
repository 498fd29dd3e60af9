"""Shared test setup: a non-interactive matplotlib backend, and the synthetic-run helpers of
the experiment layer's tests."""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")
