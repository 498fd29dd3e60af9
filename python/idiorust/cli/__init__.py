"""The command line, ``idiorust``: :mod:`.main` builds the parser and runs a command; one
module per command (:mod:`.run`, :mod:`.reproduce`, :mod:`.experiment`, :mod:`.sweep`,
:mod:`.study`, :mod:`.replay`, :mod:`.variants`, :mod:`.mazes`) and what they share
(:mod:`.common`)."""

from __future__ import annotations

from idiorust.cli.main import build_parser, main

__all__ = [
    "build_parser",
    "main",
]
