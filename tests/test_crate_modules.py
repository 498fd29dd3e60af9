"""The Rust crates' module graphs: no cycle, and no submodule leaning on its ancestors' faces.

Each crate's ``src/**/*.rs`` is read as modules named by their files (``fan/cells.rs`` is
``fan::cells``, ``fan/mod.rs`` is ``fan``, ``lib.rs`` the crate itself). A module depends on
every module whose items it names: ``use crate::a::...``, a ``crate::a::`` path in code,
``super::`` and ``self::`` paths (each resolved to the deepest module it names, so
``super::cells::CellGrid`` is an edge to the sibling ``cells``), and on each child it
declares (``mod b;``). Comments, strings and test code (``#[cfg(test)]`` items and any
``mod tests { ... }``) are not read: a unit test may reach anything.

Two rules, the second a sharper message for the commonest way to break the first:

- no cycle in the graph, so each concept has one home below everything that uses it;
- a submodule never imports an ancestor's face (``fan::cells`` naming ``crate::fan::Boxes``,
  or ``super::Boxes``): the face declares the submodule, so that is a cycle at once. A
  submodule imports its siblings directly (``super::boxes::Boxes``) and the face re-exports.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from helpers import write_files

ROOT = Path(__file__).resolve().parents[1]
CRATES = ("idio-core", "idio-sim", "idio-py")
#: The crate itself (``lib.rs``), as a node of its graph.
CRATE = "crate"

_IDENT = r"[A-Za-z_][A-Za-z0-9_]*"
_RAW_STRING = re.compile(r'b?r(#*)"')
_CHAR = re.compile(r"'(?:\\(?:u\{[0-9A-Fa-f]+\}|x[0-9A-Fa-f]{2}|.)|[^\\'\n])'")
_ATTRIBUTE = re.compile(r"\s*#\s*\[")


def _blank(text: str, start: int, end: int) -> str:
    """``text`` with ``[start, end)`` turned into spaces, its newlines kept (lines stay put)."""
    return text[:start] + re.sub(r"[^\n]", " ", text[start:end]) + text[end:]


def strip_comments_and_strings(text: str) -> str:
    """The source with every comment, string and character literal blanked out (lifetimes
    and everything else kept), at the same offsets."""
    out = list(text)
    i, n = 0, len(text)

    def blank(a: int, b: int) -> None:
        for k in range(a, min(b, n)):
            if out[k] != "\n":
                out[k] = " "

    while i < n:
        c = text[i]
        if text.startswith("//", i):
            end = text.find("\n", i)
            end = n if end < 0 else end
            blank(i, end)
            i = end
        elif text.startswith("/*", i):
            depth, k = 1, i + 2
            while k < n and depth:
                if text.startswith("/*", k):
                    depth, k = depth + 1, k + 2
                elif text.startswith("*/", k):
                    depth, k = depth - 1, k + 2
                else:
                    k += 1
            blank(i, k)
            i = k
        elif (raw := _RAW_STRING.match(text, i)) and not (
            i and (text[i - 1].isalnum() or text[i - 1] == "_")
        ):
            close = '"' + raw.group(1)
            end = text.find(close, raw.end())
            end = n if end < 0 else end + len(close)
            blank(i, end)
            i = end
        elif c == '"':
            k = i + 1
            while k < n and text[k] != '"':
                k += 2 if text[k] == "\\" else 1
            blank(i, k + 1)
            i = k + 1
        elif c == "'":
            # A character literal ('x', '\n', '\u{..}') or a lifetime ('a), which stays.
            if lit := _CHAR.match(text, i):
                blank(i, lit.end())
                i = lit.end()
            else:
                i += 1
        else:
            i += 1
    return "".join(out)


def _matching(text: str, open_at: int) -> int:
    """The offset just past the bracket closing the one at ``open_at``."""
    pairs = {"{": "}", "(": ")", "[": "]"}
    stack = [pairs[text[open_at]]]
    k = open_at + 1
    while k < len(text) and stack:
        c = text[k]
        if c in pairs:
            stack.append(pairs[c])
        elif c == stack[-1]:
            stack.pop()
        k += 1
    return k


def _item_end(text: str, start: int) -> int:
    """The end of the item starting at ``start`` (after its attributes): its closing brace,
    or its semicolon."""
    k = start
    while True:
        m = _ATTRIBUTE.match(text, k)
        if not m:
            break
        k = _matching(text, m.end() - 1)
    depth = 0
    while k < len(text):
        c = text[k]
        if c in "([":
            depth += 1
        elif c in ")]":
            depth -= 1
        elif depth == 0 and c == ";":
            return k + 1
        elif depth == 0 and c == "{":
            return _matching(text, k)
        k += 1
    return k


def strip_tests(text: str) -> str:
    """The (comment-free) source without its test code: every ``#[cfg(test)]`` item and
    every ``mod tests { ... }``."""
    cfg_test = re.compile(r"#\s*\[\s*cfg\s*\(\s*test\s*\)\s*\]")
    while m := cfg_test.search(text):
        text = _blank(text, m.start(), _item_end(text, m.end()))
    mod_tests = re.compile(r"\bmod\s+tests\s*\{")
    while m := mod_tests.search(text):
        text = _blank(text, m.start(), _matching(text, m.end() - 1))
    return text


def module_of(path: Path, src: Path) -> str:
    """The module a file holds: ``fan/cells.rs`` is ``fan::cells``, ``fan/mod.rs`` is
    ``fan``, ``lib.rs`` (and ``main.rs``) the crate."""
    parts = list(path.relative_to(src).with_suffix("").parts)
    if parts[-1] == "mod" or (len(parts) == 1 and parts[0] in ("lib", "main")):
        parts.pop()
    return "::".join(parts) or CRATE


def _parent(module: str) -> str | None:
    if module == CRATE:
        return None
    return module.rsplit("::", 1)[0] if "::" in module else CRATE


def ancestors(module: str) -> list[str]:
    """The modules above ``module``, nearest first, the crate last."""
    out = []
    while (p := _parent(module)) is not None:
        out.append(p)
        module = p
    return out


def _use_paths(tree: str) -> Iterable[str]:
    """The paths a use tree names: ``a::{b, c::{self, D}}`` gives ``a::b``, ``a::c``,
    ``a::c::D`` (``self`` is the prefix; ``as`` renames and globs are dropped)."""
    tree = re.sub(r"\s+", "", re.sub(r"\bas\s+" + _IDENT, "", tree))

    def expand(prefix: str, t: str) -> Iterable[str]:
        if "{" not in t:
            for part in _split(t):
                part = part.removesuffix("::*").removesuffix("*")
                if part == "self":
                    yield prefix
                elif part:
                    yield f"{prefix}::{part}" if prefix else part
            return
        for part in _split(t):
            if "{" in part:
                head, _, rest = part.partition("{")
                head = head.removesuffix("::")
                yield from expand(
                    f"{prefix}::{head}" if prefix and head else prefix or head, rest[:-1]
                )
            else:
                yield from expand(prefix, part)

    yield from expand("", tree)


def _split(t: str) -> list[str]:
    """``t`` split at its top-level commas."""
    parts, depth, cur = [], 0, ""
    for c in t:
        if c == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += (c == "{") - (c == "}")
        cur += c
    parts.append(cur)
    return [p for p in parts if p]


@dataclass
class Reference:
    """A module's reference to another: the path as written and its line."""

    path: str
    line: int


@dataclass
class CrateGraph:
    """A crate's modules, each one's children (``mod x;``) and its references by target."""

    modules: set[str] = field(default_factory=set)
    children: dict[str, set[str]] = field(default_factory=dict)
    refs: dict[str, dict[str, Reference]] = field(default_factory=dict)

    def edges(self) -> dict[str, set[str]]:
        return {m: self.children.get(m, set()) | set(self.refs.get(m, {})) for m in self.modules}


def _resolve(segments: list[str], module: str, inline_depth: int, modules: set[str]) -> str | None:
    """The deepest known module a path names from ``module`` (inside ``inline_depth``
    inline modules of its file), or None for a path outside the crate."""
    if segments[0] == CRATE:
        base, rest = CRATE, segments[1:]
    elif segments[0] in ("self", "super"):
        base, depth = module, inline_depth
        rest = segments[1:] if segments[0] == "self" else segments
        while rest and rest[0] == "super":
            rest = rest[1:]
            if depth:
                depth -= 1  # out of an inline module: still this file's module
            elif (up := _parent(base)) is None:
                return None
            else:
                base = up
    else:
        # A relative path: a child module of this one, or another crate.
        base = segments[0] if module == CRATE else f"{module}::{segments[0]}"
        if base not in modules:
            return None
        rest = segments[1:]
    target = base
    for seg in rest:
        deeper = seg if target == CRATE else f"{target}::{seg}"
        if deeper not in modules:
            break
        target = deeper
    return target


def crate_graph(src: Path) -> CrateGraph:
    """The module graph of the crate whose sources are in ``src``."""
    files = sorted(src.rglob("*.rs"))
    graph = CrateGraph(modules={module_of(p, src) for p in files})
    path_re = re.compile(r"(?<![\w$:])(crate|super|self)((?:\s*::\s*(?:" + _IDENT + r"))+)")
    use_re = re.compile(r"\buse\s+([^;]*);")
    mod_re = re.compile(r"\bmod\s+(" + _IDENT + r")\s*;")
    inline_re = re.compile(r"\bmod\s+" + _IDENT + r"\s*\{")
    for path in files:
        here = module_of(path, src)
        text = strip_tests(strip_comments_and_strings(path.read_text(encoding="utf-8")))
        # `pub(in crate::a)` says who may see an item, not what it uses.
        text = re.sub(r"\bpub\s*\(\s*in\s+[^)]*\)", lambda m: " " * len(m.group()), text)
        inline = [(m.start(), _matching(text, m.end() - 1)) for m in inline_re.finditer(text)]
        refs = graph.refs.setdefault(here, {})
        kids = graph.children.setdefault(here, set())

        def line_of(at: int, text: str = text) -> int:
            return text.count("\n", 0, at) + 1

        def add(
            written: str,
            at: int,
            here: str = here,
            refs: dict[str, Reference] = refs,
            inline: list[tuple[int, int]] = inline,
        ) -> None:
            depth = sum(a <= at < b for a, b in inline)
            target = _resolve(written.split("::"), here, depth, graph.modules)
            if target is not None and target != here and target not in refs:
                refs[target] = Reference(written, line_of(at))

        for m in mod_re.finditer(text):
            kids.add(m.group(1) if here == CRATE else f"{here}::{m.group(1)}")
        for m in use_re.finditer(text):
            for p in _use_paths(m.group(1)):
                add(p, m.start())
            text = _blank(text, m.start(), m.end())
        for m in path_re.finditer(text):
            add(m.group(1) + re.sub(r"\s+", "", m.group(2)), m.start())
    return graph


def cycles(graph: Mapping[str, set[str]]) -> list[tuple[list[str], list[str]]]:
    """Each strongly connected component that has a cycle, as (a shortest way round from its
    first module, every module of it): Tarjan's components, then a breadth-first search."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                components.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    out = []
    for comp in sorted(components):
        inside = set(comp)
        start = comp[0]
        # Breadth-first from the start back to itself, inside the component.
        came: dict[str, str] = {}
        frontier = [start]
        while frontier and start not in came:
            nxt = []
            for v in frontier:
                for w in sorted(graph.get(v, ())):
                    if w in inside and w not in came:
                        came[w] = v
                        nxt.append(w)
            frontier = nxt
        way = [start]
        v = came[start]
        while v != start:
            way.append(v)
            v = came[v]
        out.append(([start, *reversed(way[1:]), start], comp))
    return out


def module_problems(src: Path, name: str) -> list[str]:
    """Every cycle of the crate's module graph and every import of an ancestor's face."""
    graph = crate_graph(src)
    problems = []
    for module in sorted(graph.refs):
        for target, ref in sorted(graph.refs[module].items()):
            if target in ancestors(module):
                face = "the crate root" if target == CRATE else f"its ancestor {target}"
                problems.append(
                    f"{name}: {module} (line {ref.line}) imports {face}'s face ({ref.path}): "
                    "import the sibling that defines it"
                )
    for way, comp in cycles(graph.edges()):
        others = sorted(set(comp) - set(way))
        also = f" (also tied in: {', '.join(others)})" if others else ""
        problems.append(f"{name}: module cycle: {' -> '.join(way)}{also}")
    return problems


@pytest.mark.parametrize("crate", CRATES)
def test_the_crate_has_no_module_cycle(crate: str) -> None:
    problems = module_problems(ROOT / "crates" / crate / "src", crate)
    assert problems == [], "\n".join(problems)


def _crate(tmp_path: Path, files: Mapping[str, str]) -> Path:
    return write_files(tmp_path / "src", files)


def test_the_check_finds_a_cycle(tmp_path: Path) -> None:
    src = _crate(
        tmp_path,
        {
            "lib.rs": "pub mod a;\npub mod b;\npub mod c;\n",
            "a.rs": "use crate::b::B;\npub struct A;\n",
            "b.rs": "pub struct B(crate::c::C);\n",
            "c.rs": "pub fn f() -> crate::a::A { crate::a::A }\npub struct C;\n",
        },
    )
    assert module_problems(src, "toy") == ["toy: module cycle: a -> b -> c -> a"]


def test_the_check_finds_a_submodule_importing_its_face(tmp_path: Path) -> None:
    src = _crate(
        tmp_path,
        {
            "lib.rs": "mod fan;\nuse fan::Boxes;\n",
            "fan/mod.rs": "mod boxes;\nmod cells;\npub use boxes::Boxes;\npub use cells::Grid;\n",
            "fan/boxes.rs": "pub struct Boxes;\n",
            # Through the face (`super::Boxes`), though the sibling holds it.
            "fan/cells.rs": "use super::{Boxes, boxes};\npub struct Grid(Boxes, boxes::Boxes);\n",
        },
    )
    problems = module_problems(src, "toy")
    assert problems[0] == (
        "toy: fan::cells (line 1) imports its ancestor fan's face (super::Boxes): "
        "import the sibling that defines it"
    )
    assert problems[1:] == ["toy: module cycle: fan -> fan::cells -> fan"]


def test_siblings_tests_comments_and_strings_are_no_edges(tmp_path: Path) -> None:
    src = _crate(
        tmp_path,
        {
            "lib.rs": "pub mod a;\npub mod b;\npub use a::A;\n",
            "a.rs": (
                "//! Uses [`crate::b::B`] in its docs only.\n"
                "pub struct A;\n"
                'const S: &str = "crate::b::B";\n'
                'const R: &str = r#"super::b"#;\n'
                "fn f<'a>(x: &'a str) -> char { let _ = x; '{' }\n"
                "#[cfg(test)]\nmod check {\n    use crate::b::B;\n}\n"
                "#[cfg(test)]\nuse crate::b;\n"
                "mod tests {\n    use super::super::b::B;\n}\n"
            ),
            "b/mod.rs": "mod c;\nmod d;\npub use c::B;\n",
            "b/c.rs": "use super::d::D;\nuse crate::a::A;\npub struct B(D, A);\n",
            "b/d.rs": "pub struct D;\n",
        },
    )
    graph = crate_graph(src)
    assert graph.refs["a"] == {}
    assert set(graph.refs["b::c"]) == {"b::d", "a"}
    assert module_problems(src, "toy") == []


def test_use_trees_and_inline_modules_resolve(tmp_path: Path) -> None:
    src = _crate(
        tmp_path,
        {
            "lib.rs": (
                "mod x;\nmod y;\n"
                "mod face {\n    use super::x::{self as xx, X};\n}\n"
                "use crate::{x::X as Z, y::{self, Y}};\n"
            ),
            "x.rs": "pub struct X;\n",
            "y.rs": "pub struct Y;\n",
        },
    )
    graph = crate_graph(src)
    assert set(graph.refs[CRATE]) == {"x", "y"}
    assert graph.children[CRATE] == {"x", "y"}
    assert module_problems(src, "toy") == []
