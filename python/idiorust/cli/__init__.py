"""The command line, ``idiorust`` (:mod:`.main`)."""

from __future__ import annotations

from idiorust.cli.main import (
    build_parser,
    main,
)

__all__ = [
    "build_parser",
    "main",
]
