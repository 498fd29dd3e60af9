"""A griffe extension for the documentation site (mkdocs.yml): the package's docstrings are
prose in reStructuredText's inline style, which the site renders as Markdown. Two reST forms
would show literally there, so they are rewritten when a docstring is loaded:

* a role, ``:func:`name``` (``:class:``, ``:mod:``, ``:meth:``, ``:data:``, ``:attr:``), becomes
  the code span ```name```; ``~a.b.name`` (reST's "show the last part") becomes ```name```;
* a paragraph ending in ``::`` (reST's "a literal block follows") ends in ``:``; the indented
  block after it is a code block in Markdown too.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:func|class|mod|meth|data|attr|exc|obj):`(~?)([^`]+)`")
LITERAL_MARKER = re.compile(r"::$", re.MULTILINE)


def rewrite(text: str) -> str:
    """``text`` with its reST roles as code spans and its ``::`` markers as colons."""

    def span(match: re.Match[str]) -> str:
        tilde, name = match.groups()
        return f"`{name.rsplit('.', 1)[-1] if tilde else name}`"

    return LITERAL_MARKER.sub(":", ROLE.sub(span, text))


class RestInline(griffe.Extension):
    """Rewrites every loaded docstring with :func:`rewrite`."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = rewrite(obj.docstring.value)
