"""The documentation site (mkdocs.yml): every page of docs/ is in the navigation, and the
navigation names only pages that exist, so a page added without a nav entry fails here, not
only under `mkdocs build --strict` (which `make lint` runs)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from optional import require

yaml = require("yaml")

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def nav_pages(entries: Any) -> list[str]:
    """The page paths of a mkdocs nav: strings, ``{title: page}`` and ``{title: [entries]}``."""
    if isinstance(entries, str):
        return [entries]
    if isinstance(entries, dict):
        return [page for value in entries.values() for page in nav_pages(value)]
    return [page for entry in entries for page in nav_pages(entry)]


def config() -> dict[str, Any]:
    loaded: dict[str, Any] = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    return loaded


def test_nav_pages_reads_every_form() -> None:
    assert nav_pages(["a.md", {"T": "b.md"}, {"S": ["c.md", {"U": "d/e.md"}]}]) == [
        "a.md",
        "b.md",
        "c.md",
        "d/e.md",
    ]


def test_every_page_is_in_the_nav_once() -> None:
    pages = nav_pages(config()["nav"])
    on_disk = sorted(p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md"))
    assert sorted(pages) == on_disk
    assert len(pages) == len(set(pages))


def test_the_site_is_strict_and_built_from_docs() -> None:
    cfg = config()
    assert cfg["strict"] is True
    assert cfg["docs_dir"] == "docs"
    assert set(cfg["validation"].values()) == {"warn"}  # strict turns each warning into a failure
