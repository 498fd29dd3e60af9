"""Stage worlds and PNG floorplans in: `idiorust mazes import`, `Maze.load("x.world")`,
`mazes validate` and `run --maze` on Stage's own `cave.world`, doors added to an exported maze,
and one-line errors naming the file and line for malformed worlds."""

from __future__ import annotations

import itertools
import json
import math
import shutil
import struct
import zlib
from pathlib import Path

import pytest

from helpers import run_cli
from idiorust import _core
from idiorust.errors import MazeError

CAVE = Path(__file__).resolve().parent.parent / "crates/idio-sim/tests/data/stage_cave"

#: Two rooms of 4 m x 4 m side by side, a 1 m gap in the wall between them, one robot
#: (Stage 3-4 syntax, lengths in metres, angles in degrees).
TWO_ROOMS = """\
# two rooms, one gap
define wall model ( color "black" )
wall ( pose [4 0.05 0 0] size [8 0.1 1] )
wall ( pose [4 3.95 0 0] size [8 0.1 1] )
wall ( pose [0.05 2 0 0] size [0.1 4 1] )
wall ( pose [7.95 2 0 0] size [0.1 4 1] )
wall ( pose [4 0.75 0 0] size [0.1 1.5 1] )
wall ( pose [4 3.25 0 0] size [0.1 1.5 1] )
position ( name "r0" pose [2 2 0 0] )
position ( name "r1" pose [6 2 0 90] )
"""

DOOR = """
[[doors]]
opening = [[4.0, 1.5], [4.0, 2.5]]
marker = { centre = [4.0, 2.0], size = 0.3 }
"""


def _png(path: Path, width: int, height: int, value: int = 255) -> Path:
    """A grey 8-bit PNG of one value (zlib and struct only)."""
    raw = b"".join(b"\0" + bytes([value]) * width for _ in range(height))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(raw, 9))
        + chunk(b"IEND", b"")
    )
    return path


def test_cave_imports_validates_and_reloads_identically(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "cave.toml"
    code, stdout, err = run_cli(
        ["mazes", "import", str(CAVE / "cave.world"), "--out", str(out)], capsys
    )
    assert code == 0, err
    assert stdout == ""
    assert err.strip().startswith("cave: imported ") and f"wrote {out}" in err
    assert "warning" not in err
    text = out.read_text()
    assert text.startswith(f"# Imported from {CAVE / 'cave.world'} by idiorust (Stage 3-4 world)")
    direct = _core.Maze.load(CAVE / "cave.world")
    exported = _core.Maze.load(out)
    assert exported.geometry() == direct.geometry()
    assert direct.doors == 0 and direct.obstacles > 100
    code, stdout, err = run_cli(["mazes", "validate", str(CAVE / "cave.world"), str(out)], capsys)
    assert code == 0, stdout + err
    for line in stdout.splitlines():
        assert line.endswith("ok (cave): an open world (no doors): a run lasts until t_max"), line


def test_a_doorless_cave_runs_to_t_max(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["run", "--system", "ID", "--maze", str(CAVE / "cave.world"), "--t-max", "60"]
    code, out, err = run_cli(args, capsys)
    assert code == 0, err
    summary = json.loads(out)
    assert summary["completed"] is False
    assert summary["T"] == 60.0
    assert summary["iterations"] == 120


def test_doors_added_to_an_exported_world_make_a_course(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = tmp_path / "rooms.world"
    world.write_text(TWO_ROOMS)
    out = tmp_path / "rooms.toml"
    code, _, err = run_cli(["mazes", "import", str(world), "--out", str(out)], capsys)
    assert code == 0, err
    # The second robot is listed, not dropped.
    assert f'warning: {world}:10: position "r1" not imported: a second robot' in err
    assert "# warning: " in out.read_text()
    out.write_text(out.read_text() + DOOR)
    code, stdout, err = run_cli(["mazes", "validate", str(out)], capsys)
    assert code == 0, stdout + err
    assert "1 door" in stdout
    code, stdout, err = run_cli(
        ["run", "--system", "ID", "--maze", str(out), "--seed", "1", "--t-max", "600"], capsys
    )
    assert code == 0, err
    summary = json.loads(stdout)
    assert summary["doors_total"] == 1  # the added door is the course's one door


def test_a_png_floorplan_imports_with_scale_and_origin(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "cave_png.toml"
    png = CAVE / "bitmaps" / "cave.png"
    args = ["mazes", "import", str(png), "--scale", "0.032", "--origin", "-8", "-8"]
    code, _, err = run_cli([*args, "--out", str(out)], capsys)
    assert code == 0, err
    assert "warning: a PNG floorplan has no robot: the start is placed at" in err
    maze = _core.Maze.load(out)
    assert maze.geometry()["bounds"] == [-8.0, -8.0, 8.0, 8.0]
    # The same walls as the world file's floorplan (which Stage centres on the origin).
    world_boxes = _core.Maze.load(CAVE / "cave.world").geometry()["obstacles"]
    png_boxes = maze.geometry()["obstacles"]
    assert [b["corners"] for b in png_boxes] == [b["corners"] for b in world_boxes]
    code, _, err = run_cli(["mazes", "import", str(png), "--out", str(out)], capsys)
    assert code == 2 and "needs --scale" in err
    with pytest.raises(MazeError, match="needs a scale"):
        _core.Maze.load(png)
    with pytest.raises(ValueError, match="argument `scale`"):
        _core.Maze.import_png(png, -1.0)


def _world(tmp_path: Path, text: str, name: str = "bad.world") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "line", "kind", "message"),
    [
        ("model (\n  pose [1 2 0 0]\n", 1, "syntax", "missing `)`"),
        ("model ( )\n)\n", 2, "syntax", "unbalanced brackets"),
        ("\n\nfloorplan ( size [16 16 1] )\n", 3, "unknown_model", "unknown model type or macro"),
        ("define a nothing ( )\na ( )\n", 1, "unknown_model", "unknown parent `nothing`"),
        ('model ( name "cave )\n', 1, "syntax", "unterminated string"),
        ("model (\n pose [1 2 0 0\n )\n", 2, "syntax", "bad tuple `pose`"),
        ("model ( size [1 0 1] )\n", 1, "non_positive", "`size` must be positive"),
        ('unit_length "furlong"\n', 1, "wrong_type", "`unit_length` must be one of"),
        ('\nmodel ( bitmap "missing.png" )\n', 2, "bad_bitmap", "cannot read the bitmap"),
        ('include "bad.world"\n', 1, "include_cycle", "include cycle"),
    ],
)
def test_malformed_worlds_get_one_line_errors_naming_file_and_line(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    text: str,
    line: int,
    kind: str,
    message: str,
) -> None:
    path = _world(tmp_path, text)
    with pytest.raises(MazeError) as info:
        _core.Maze.load(path)
    exc = info.value
    assert (exc.kind, exc.file, exc.line) == (kind, str(path), line), str(exc)
    assert str(exc).startswith(f"{path}:{line}: ") and message in str(exc)
    code, out, err = run_cli(["mazes", "validate", str(path)], capsys)
    assert code == 1
    assert out.count("\n") == 1 and out.startswith(f"{path}: invalid: {path}:{line}: ")
    assert "Traceback" not in out + err
    code, _, err = run_cli(["mazes", "import", str(path)], capsys)
    assert code == 1 and f"{path}:{line}: " in err and "Traceback" not in err


def test_unreadable_and_huge_bitmaps_are_refused(tmp_path: Path) -> None:
    (tmp_path / "junk.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    path = _world(tmp_path, 'model (\n  size [4 4 1]\n  bitmap "junk.png"\n)\n')
    with pytest.raises(MazeError, match=r"bad\.world:3: the bitmap \"junk\.png\".*cannot decode"):
        _core.Maze.load(path)
    _png(tmp_path / "huge.png", 5000, 4000)
    path = _world(tmp_path, 'model ( size [4 4 1] bitmap "huge.png" )\n', "huge.world")
    with pytest.raises(MazeError) as info:
        _core.Maze.load(path)
    assert info.value.kind == "too_large"
    assert "5000 x 4000 pixels is more than the 16777216 pixels" in str(info.value)


def test_a_geometry_error_names_the_stage_model(tmp_path: Path) -> None:
    # The robot stands inside a box: the error points at the robot's line in the world.
    path = _world(
        tmp_path,
        "model ( pose [0 0 0 0] size [10 10 1] boundary 1 )\n"
        "model ( pose [1 1 0 0] size [1 1 1] )\nposition ( pose [1 1 0 0] )\n",
    )
    with pytest.raises(MazeError) as info:
        _core.Maze.load(path)
    assert info.value.kind == "start_overlaps"
    assert info.value.line == 3, str(info.value)


def test_the_bundled_cave_is_stages(tmp_path: Path) -> None:
    # The world loads from any directory: includes and the bitmap are found relative to it.
    copy = tmp_path / "copy"
    shutil.copytree(CAVE, copy)
    geometry = _core.Maze.load(copy / "cave.world").geometry()
    assert geometry == _core.Maze.load(CAVE / "cave.world").geometry()
    # What Stage reads in cave.world, checked against the files, not the loader: the
    # floorplan's size [16 16] at pose [0 0], the robot's pose [-2.297782 -0.237976 _ 4.697268
    # deg], and a bitmap whose pixel is 16 m over the PNG's width (read from its header).
    assert geometry["bounds"] == [-8.0, -8.0, 8.0, 8.0]
    assert geometry["start"] == pytest.approx([-2.297782, -0.237976, math.radians(4.697268)])
    png = (CAVE / "bitmaps" / "cave.png").read_bytes()
    width, height = struct.unpack(">II", png[16:24])
    pixel = 16.0 / width
    assert (width, height) == (500, 500)
    boxes = geometry["obstacles"]
    assert len(boxes) > 100 and {b["kind"] for b in boxes} == {"box"}
    # map.inc's floorplan has `boundary 1`: Stage's four 0.01 m strips along the edges
    strips = [b for b in boxes if min(b["size"]) == pytest.approx(0.01)]
    centres = sorted((round(b["centre"][0], 6), round(b["centre"][1], 6)) for b in strips)
    assert centres == [(-7.995, 0.0), (0.0, -7.995), (0.0, 7.995), (7.995, 0.0)]
    for box in boxes:
        if box not in strips:  # the bitmap's: whole runs of pixels
            for side in box["size"]:
                assert side / pixel == pytest.approx(round(side / pixel), abs=1e-6)
        assert all(-8.0 <= c <= 8.0 for corner in box["corners"] for c in corner)


#: A 10 m room (its boundary strips only) with devices Stage worlds place on their own: each
#: is skipped with a warning naming its file and line.
DEVICES = """\
model ( size [10 10 1] boundary 1 noblocks 1 )
energy ( pose [1 1 0 0] )
blobfinder ( )
position ( name "r0" pose [-3 -3 0 0] )
"""

#: The robot stands on a 2 m box: the world imports without a start pose.
OVERLAPPING = """\
model ( size [10 10 1] boundary 1 noblocks 1 )
model ( pose [2 2 0 0] size [2 2 1] )
position ( name "r0" pose [2 2 0 0] )
"""


def test_devices_without_geometry_are_skipped_with_a_warning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = _world(tmp_path, DEVICES, "devices.world")
    maze, _, warnings = _core.Maze.import_world(world)
    assert maze is not None and maze.obstacles == 4
    assert any(w.startswith(f"{world}:2: energy not imported: ") for w in warnings), warnings
    assert any(w.startswith(f"{world}:3: blobfinder not imported: ") for w in warnings), warnings
    code, _, err = run_cli(
        ["mazes", "import", str(world), "--out", str(tmp_path / "d.toml")], capsys
    )
    assert code == 0, err
    assert f"warning: {world}:2: energy not imported: " in err
    assert f"warning: {world}:3: blobfinder not imported: " in err


def test_a_robot_on_the_geometry_imports_without_a_start(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = _world(tmp_path, OVERLAPPING, "tight.world")
    maze, text, warnings = _core.Maze.import_world(world)
    assert maze is None
    assert any(
        w.startswith(f"{world}:3: the pose (2, 2, heading 0.0000) of position") and "--start" in w
        for w in warnings
    ), warnings
    assert "# The world has no start pose" in text
    out = tmp_path / "tight.toml"
    code, _, err = run_cli(["mazes", "import", str(world), "--out", str(out)], capsys)
    assert code == 0, err
    assert "no start pose" in err and "pass --start X Y HEADING" in err
    # Used without a start: one line saying to pass one.
    with pytest.raises(MazeError) as info:
        _core.Maze.load(world)
    assert (info.value.kind, info.value.line) == ("start_overlaps", 3)
    assert "pass --start X Y HEADING" in str(info.value)
    args = ["run", "--system", "ID", "--maze", str(world), "--t-max", "5"]
    code, out_text, err = run_cli(args, capsys)
    assert code != 0 and out_text == ""
    assert err.count("\n") == 1 and "pass --start X Y HEADING" in err and "Traceback" not in err
    # With a start it runs.
    code, out_text, err = run_cli([*args, "--start", "-3", "-3", "0.5"], capsys)
    assert code == 0, err
    assert json.loads(out_text)["T"] == 5.0
    started = _core.Maze.load(world, start=(-3.0, -3.0, 0.5))
    assert started.geometry()["start"][:2] == [-3.0, -3.0]
    maze, text, _ = _core.Maze.import_world(world, start=(-3.0, -3.0, 0.5))
    assert maze is not None and "# The start is the one given on import" in text


@pytest.mark.parametrize(
    ("start", "message"),
    [
        (["nan", "0", "0"], "field `start.x`: must be a finite number, found NaN"),
        (["0", "0", "inf"], "field `start.heading`: must be a finite number"),
        (["40", "0", "0"], "is outside the bounds"),
        (["2", "2", "0"], "puts the robot's footprint inside boxes[4]"),
        (["4.9", "0", "0"], "puts the robot's footprint overlapping boxes[3]"),
    ],
)
def test_a_bad_start_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], start: list[str], message: str
) -> None:
    world = _world(tmp_path, OVERLAPPING, "tight.world")
    for args in (
        ["run", "--system", "ID", "--maze", str(world), "--t-max", "5", "--start", *start],
        ["mazes", "validate", str(world), "--start", *start],
    ):
        code, out, err = run_cli(args, capsys)
        assert code != 0, out + err
        shown = err if args[0] == "run" else out
        assert shown.count("\n") == 1 and message in shown, shown
        assert "(the start given)" in shown and "Traceback" not in out + err
    with pytest.raises(MazeError, match="the start given"):
        _core.Maze.load(world, start=tuple(float(v) for v in start))
    with pytest.raises(MazeError, match=r"m1\.toml: field `start`: .* outside the bounds"):
        _core.Maze.load("m1", start=(-5.0, 1.5, 0.0))
    # Not three numbers: too few, endless (refused, not drained), text or bytes.
    for bad in [(1.0, 2.0), itertools.count(), b"abc", "1 2 3", (1.0, 2.0, 3.0, 4.0)]:
        with pytest.raises(ValueError, match="argument `start`"):
            _core.Maze.load(world, start=bad)


def test_a_kilometre_world_imports_and_an_open_one_is_refused(tmp_path: Path) -> None:
    # 1000 m x 700 m with a few walls: the closed-world check costs what the walls cost.
    text = (
        "model ( size [1000 700 1] boundary 1 noblocks 1 )\n"
        "model ( pose [-200 0 0 0] size [0.2 300 1] )\n"
        "model ( pose [100 100 0 30] size [400 0.5 1] )\n"
        "position ( pose [-450 -300 0 0] )\n"
    )
    maze = _core.Maze.load(_world(tmp_path, text, "large.world"))
    assert maze.geometry()["bounds"] == [-500.0, -350.0, 500.0, 350.0]
    # The same hall with its east side open: the robot could leave.
    open_text = text.replace("boundary 1 noblocks 1", "noblocks 1") + (
        "model ( pose [0 349.9 0 0] size [1000 0.1 1] )\n"
        "model ( pose [0 -349.9 0 0] size [1000 0.1 1] )\n"
        "model ( pose [-499.9 0 0 0] size [0.1 700 1] )\n"
    )
    with pytest.raises(MazeError) as info:
        _core.Maze.load(_world(tmp_path, open_text, "open.world"))
    assert info.value.kind == "open_boundary" and "could leave" in str(info.value)


def test_the_stage_worlds_script_tabulates_a_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import importlib.util
    import sys

    script = Path(__file__).resolve().parent.parent / "scripts/stage_worlds.py"
    spec = importlib.util.spec_from_file_location("stage_worlds", script)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)  # its dataclass looks itself up there
    spec.loader.exec_module(module)
    (tmp_path / "sub").mkdir()
    _world(tmp_path, DEVICES, "devices.world")
    _world(tmp_path, OVERLAPPING, "sub/tight.world")
    _world(tmp_path, "florplan ( )\n", "typo.world")
    assert module.main([str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[:2] == ["| world | result | seconds |", "|---|---|---:|"]
    assert lines[2].startswith("| devices.world | ok (2 models not imported) | ")
    assert lines[3].startswith("| sub/tight.world | warning: sub/tight.world:3: the pose ")
    assert lines[4].startswith(
        "| typo.world | error: typo.world:1: unknown model type or macro `florplan`"
    )
    assert lines[-1] == "3 worlds: 1 ok, 1 imported without a start pose, 1 refused"
