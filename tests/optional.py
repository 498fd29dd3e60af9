"""Optional dependencies of the tests: skipped on a user's machine, required in CI."""

from __future__ import annotations

import importlib
import os
from types import ModuleType

import pytest


def require(module: str) -> ModuleType:
    """Import ``module``; without it, skip, unless IDIORUST_REQUIRE_OPTIONAL is set (as
    ``make test`` does), so a missing install cannot hide the tests in CI."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        if os.environ.get("IDIORUST_REQUIRE_OPTIONAL"):
            pytest.fail(f"{module} is required for these tests ({exc}); install idiorust[dask]")
        pytest.skip(f"{module} is not installed")
