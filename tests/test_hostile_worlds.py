"""Hostile worlds through the Python API and the CLI: includes and bitmaps outside the world's
folder (refused by name unless `--allow-outside` / `allow_outside=True`), files whose text must
never be echoed, worlds that would cost far more than their size, a line break in a file name,
a PNG far from the origin, a plan file that is not a plan. Each ends in a one-line
`MazeError` / `PlanError` (exit 1 on the CLI) naming what and where, or in the right result."""

from __future__ import annotations

import json
import os
import struct
import zlib
from pathlib import Path

import pytest

from helpers import run_cli
from idiorust import _core
from idiorust.errors import MazeError
from idiorust.experiments import PlanError, load_plan

#: Text that must never appear in an error.
SECRET = "SECRETTOKEN12345"

#: A closed 4 m x 4 m room around the origin with the robot in it (Stage 3-4).
ROOM = "model ( size [4 4 1] noblocks 1 boundary 1 )\nposition ( pose [-1 -1 0 0] )\n"


def _png(path: Path, width: int, height: int) -> Path:
    """A grey 8-bit PNG: a black border, white inside."""
    rows = []
    for y in range(height):
        row = bytes(0 if y in (0, height - 1) or x in (0, width - 1) else 255 for x in range(width))
        rows.append(b"\0" + row)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(b"".join(rows), 9))
        + chunk(b"IEND", b"")
    )
    return path


@pytest.fixture
def evil(tmp_path: Path) -> tuple[Path, Path]:
    """A secret outside a world's folder and a world that includes it: (world, secret)."""
    secret = tmp_path / "credentials"
    secret.write_text(f"[default]\napi_key = {SECRET}\n")
    folder = tmp_path / "world"
    folder.mkdir()
    world = folder / "evil.world"
    world.write_text(f'{ROOM}include "{secret}"\n')
    return world, secret


def _one_line(text: str) -> str:
    assert text.count("\n") == 1 and "Traceback" not in text, text
    return text


def test_an_include_outside_the_folder_is_refused_by_name(
    evil: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    world, secret = evil
    with pytest.raises(MazeError) as info:
        _core.Maze.load(world)
    exc = info.value
    assert (exc.kind, exc.file, exc.line) == ("outside_folder", str(world), 3)
    assert f'`include "{secret}"` is an absolute path' in str(exc)
    assert "--allow-outside" in str(exc) and SECRET not in str(exc)
    with pytest.raises(MazeError, match="is an absolute path") as info:
        _core.Maze.import_world(world)
    assert info.value.kind == "outside_folder"
    for args in (
        ["mazes", "validate", str(world)],
        ["mazes", "import", str(world)],
        ["run", "--system", "ID", "--maze", str(world), "--t-max", "10"],
    ):
        code, out, err = run_cli(args, capsys)
        assert code == 1, args
        line = _one_line(out + err)
        assert "is an absolute path" in line and SECRET not in line, line
    # `..` out of the folder, from a nested include, through a symbolic link.
    world.write_text('include "sub/a.inc"\n')
    (world.parent / "sub").mkdir()
    (world.parent / "sub" / "a.inc").write_text('include "../../credentials"\n')
    code, out, _ = run_cli(["mazes", "validate", str(world)], capsys)
    assert code == 1 and "the `include` at column 1 climbs out of the world's folder" in out, out
    assert "credentials" not in out.split("stay inside")[0], "an included file's text is not quoted"
    if hasattr(os, "symlink"):
        (world.parent / "link.inc").symlink_to(secret)
        world.write_text('include "link.inc"\n')
        code, out, _ = run_cli(["mazes", "validate", str(world)], capsys)
        assert code == 1 and "through a symbolic link" in _one_line(out), out


def test_allowed_outside_a_file_that_is_no_world_is_never_echoed(
    evil: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    world, secret = evil
    with pytest.raises(MazeError) as info:
        _core.Maze.load(world, allow_outside=True)
    exc = info.value
    assert (exc.kind, exc.file, exc.line) == ("syntax", str(secret), 2)
    assert "unexpected character at column 9" in str(exc)
    assert SECRET not in str(exc) and "api_key" not in str(exc)
    with pytest.raises(MazeError, match="column 9"):
        _core.Maze.import_world(world, allow_outside=True)
    for action in ("validate", "import"):
        code, out, err = run_cli(["mazes", action, "--allow-outside", str(world)], capsys)
        assert code == 1
        line = _one_line(out + err)
        assert f"{secret}:2: syntax error" in line and SECRET not in line, line


def test_an_allowed_include_outside_the_folder_imports(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    shared = tmp_path / "shared.inc"
    shared.write_text('define wall model ( color "black" )\n')
    folder = tmp_path / "world"
    folder.mkdir()
    world = folder / "ok.world"
    world.write_text(f'include "../shared.inc"\n{ROOM}wall ( pose [1 1 0 0] size [0.5 0.5 1] )\n')
    code, out, _ = run_cli(["mazes", "validate", str(world)], capsys)
    assert code == 1 and "climbs out of the world's folder" in out
    code, out, err = run_cli(["mazes", "validate", "--allow-outside", str(world)], capsys)
    assert code == 0, out + err
    assert out.strip().endswith("ok (ok): an open world (no doors): a run lasts until t_max")
    code, out, err = run_cli(["mazes", "import", "--allow-outside", str(world)], capsys)
    assert code == 0, err
    assert _core.Maze.from_string(out).obstacles == 5


def test_a_world_that_is_no_world_is_not_quoted(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = tmp_path / "notes.world"
    world.write_text(f"api_key {SECRET}\n")
    code, out, _ = run_cli(["mazes", "validate", str(world)], capsys)
    assert code == 1
    assert _one_line(out).strip() == (
        f"{world}: invalid: {world}:1: syntax error: the name at column 1 must be followed by a "
        "value, a [tuple] or `(`, found a word at column 9"
    )
    maze = tmp_path / "notes.toml"
    maze.write_text(f'format = "{SECRET}"\n')
    code, out, _ = run_cli(["mazes", "validate", str(maze)], capsys)
    assert code == 1 and "found another string: not a maze file" in out and SECRET not in out


def test_a_macro_bomb_is_refused_within_the_budget(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 25,000,000 values from 40 KB of text: past the 20,000,000 steps the parser may take.
    world = tmp_path / "bomb.world"
    world.write_text("define m model ( big [" + "1 " * 5000 + "] )\n" + "m ( )\n" * 5000)
    code, _, err = run_cli(["mazes", "import", str(world)], capsys)
    assert code == 1
    assert "more than 20000000 steps" in _one_line(err)
    with pytest.raises(MazeError) as info:
        _core.Maze.load(world)
    assert info.value.kind == "too_complex"


def test_too_many_solids_are_refused_before_anything_is_built(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 50,001 coincident boxes in a closed room (55,000 crashed the validation).
    walls = "".join(
        f"[[walls]]\nfrom = {a}\nto = {b}\nthickness = 0.1\n"
        for a, b in (([0, 0], [10, 0]), ([10, 0], [10, 10]), ([10, 10], [0, 10]), ([0, 10], [0, 0]))
    )
    head = (
        'format = "idiorust-maze"\nversion = 1\n[bounds]\nmin = [0.0, 0.0]\nmax = [10.0, 10.0]\n'
        "[start]\nx = 5.0\ny = 5.0\nheading = 0.0\n" + walls
    )
    box = "[[boxes]]\ncentre = [2.0, 2.0]\nsize = [0.5, 0.5]\n"
    maze = tmp_path / "pile.toml"
    maze.write_text(head + box * 49_997)
    code, out, _ = run_cli(["mazes", "validate", str(maze)], capsys)
    assert code == 1 and "field `boxes[49996]`" in out and "a maze has at most 50000" in out, out
    maze.write_text(head + box * 49_996)
    code, out, err = run_cli(["mazes", "validate", str(maze)], capsys)
    assert code == 0, out + err


def test_a_line_break_in_a_world_name_writes_a_file_that_reloads(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = tmp_path / "two\nlines.world"
    world.write_text(f"{ROOM}model ( pose [1 1 0 0] size [0.5 0.5 1] )\ncamera ( )\n")
    out = tmp_path / "out.toml"
    code, _, err = run_cli(["mazes", "import", str(world), "--out", str(out)], capsys)
    assert code == 0, err
    reloaded = _core.Maze.load(out)
    assert reloaded.name == "two\nlines"
    assert reloaded.geometry() == _core.Maze.load(world).geometry()
    text = out.read_text()
    assert text.splitlines()[0].startswith('# Imported from "') and "two\\nlines.world" in text


def test_a_png_far_from_the_origin_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    png = _png(tmp_path / "room.png", 40, 40)
    args = ["mazes", "import", str(png), "--scale", "0.05", "--origin", "1e17", "0"]
    code, _, err = run_cli(args, capsys)
    assert code == 1
    line = _one_line(err)
    assert "the origin (1e17, 0) is beyond 1000 m from the origin" in line, line
    with pytest.raises(MazeError) as info:
        _core.Maze.import_png(png, 0.05, (0.0, 999.0))
    assert info.value.kind == "out_of_range" and "far corner" in str(info.value)
    maze, _, _ = _core.Maze.import_png(png, 0.05, (-1.0, -1.0))
    assert maze.geometry()["bounds"] == [-1.0, -1.0, 1.0, 1.0]


def test_a_plan_file_that_is_no_plan_is_not_quoted(tmp_path: Path) -> None:
    other = tmp_path / "secrets.toml"
    other.write_text(f'api_key = "{SECRET}"\n')
    with pytest.raises(PlanError) as info:
        load_plan(other)
    assert str(info.value) == (
        f"{other}: not a plan: it has none of the keys name, params, seed_salt, worlds"
    )
    other = tmp_path / "secrets.json"
    other.write_text(json.dumps({"token": SECRET}))
    with pytest.raises(PlanError, match="not a plan") as info:
        load_plan(other)
    assert SECRET not in str(info.value) and "token" not in str(info.value)
    # Not TOML at all: where, and what was expected.
    other.with_suffix(".toml").write_text(f"token: {SECRET}\n")
    with pytest.raises(PlanError, match=r"line 1, column 6") as info:
        load_plan(other.with_suffix(".toml"))
    assert SECRET not in str(info.value)
