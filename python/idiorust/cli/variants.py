"""``idiorust variants``: the model's variants and ablations, from the native list."""

from __future__ import annotations

import argparse
from typing import IO, Any

from idiorust import _core
from idiorust.engines.backend import Backend

__all__ = ["add_parser", "command"]


def add_parser(sub: Any) -> None:
    """``idiorust variants``."""
    sub.add_parser(
        "variants",
        help="list the model's variants and ablations",
        description="List every model variant (name, accepted values, default, what it changes, "
        "why each alternative is plausible) and the network ablations. Select one with "
        "--variant NAME=VALUE (run, reproduce, experiment, sweep), a number with --NAME X "
        "(run) or --param / --set (sweep), or in a plan's [params] table. See docs/model.md.",
    )


def command(args: argparse.Namespace, backend: Backend, err: IO[str]) -> int:
    """The native list of variants (one home, ``_core.variants()``) and the ablations."""
    for v in _core.variants():
        values = ", ".join(v["values"]) if v["values"] else "a number"
        print(f"{v['name']}: {values} (default {v['default']})")
        print(f"    changes: {v['changes']}")
        for alternative, why in v["alternatives"]:
            print(f"    {alternative}: {why}")
    print("ablations:")
    for name, setting, what in _core.ablations():
        print(f"    {name}: {setting} ({what})")
    return 0
