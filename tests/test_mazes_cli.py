"""`idiorust mazes validate` proves the course completable and names what stops it; `mazes show`
prints clean numbers; unknown names list the built-in mazes."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from helpers import run_cli
from idiorust import _core

MAZES = Path(__file__).resolve().parent.parent / "mazes"


def _m1_with(extra: str, tmp_path: Path, name: str = "blocked.toml") -> Path:
    path = tmp_path / name
    path.write_text((MAZES / "m1.toml").read_text() + "\n" + extra)
    return path


def test_a_blocked_door_fails_validate_with_the_door_named(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A box across the approach to door 1 in room A: the file is fine, the course is not.
    bad = _m1_with("[[boxes]]\ncentre = [6.4, 3.5]\nsize = [0.3, 1.6]\n", tmp_path)
    code, out, err = run_cli(["mazes", "validate", "m1", str(bad)], capsys)
    assert code == 1, out + err
    lines = out.splitlines()
    assert lines[0] == "m1: ok (m1): the course is completable through its 3 doors, in order"
    assert lines[1].startswith(f"{bad}: invalid: ")
    assert "door 1 of 3 cannot be reached from the start" in lines[1]
    assert "doors[0]" in lines[1] and "boxes[6] is in the way" in lines[1]
    assert "Traceback" not in out + err
    # The course check skipped, the same file passes: only the course is wrong.
    code, out, err = run_cli(["mazes", "validate", "--no-course-check", str(bad)], capsys)
    assert code == 0, out + err
    assert out.strip() == f"{bad}: ok (m1): course not checked"


def test_a_maze_without_doors_is_an_open_world(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run_cli(["mazes", "validate", "bench-open20"], capsys)
    assert code == 0, err
    assert out.strip() == (
        "bench-open20: ok (bench-open20): an open world (no doors): a run lasts until t_max"
    )


def test_the_python_api_raises_maze_error_with_the_door(tmp_path: Path) -> None:
    bad = _m1_with("[[boxes]]\ncentre = [6.4, 3.5]\nsize = [0.3, 1.6]\n", tmp_path)
    maze = _core.Maze.load(bad)
    with pytest.raises(ValueError, match=r"field `doors\[0\]`: the course cannot be completed"):
        maze.check_course()
    course = _core.Maze.load("m2").check_course()
    assert course["doors"] == 5 and course["open_world"] is False
    assert 0.0 < course["free_area_fraction"] < 1.0


def test_an_unknown_maze_lists_the_builtins(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(["mazes", "validate", "m9"], capsys)
    assert code == 1
    assert "not a built-in maze (m1, m2, bench-open20, bench-open240)" in out


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_is_refused_not_waited_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fifo = tmp_path / "maze.toml"
    os.mkfifo(fifo)
    code, out, _ = run_cli(["mazes", "validate", str(fifo)], capsys)
    assert code == 1 and "not a regular file" in out


def test_show_prints_clean_numbers_and_wall_outlines(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run_cli(["mazes", "show", "m1"], capsys)
    assert code == 0, err
    assert "e-1" not in out, "no round-off residue such as -3.06e-16"
    geometry = json.loads(out)
    # The first wall runs (0, 0) -> (14, 0), 0.1 m thick: its outline reaches 5 cm past both ends.
    assert geometry["wall_corners"][0] == [
        [-0.05, -0.05],
        [14.05, -0.05],
        [14.05, 0.05],
        [-0.05, 0.05],
    ]
    assert len(geometry["wall_corners"]) == len(geometry["walls"])
    assert all(len(d["closing_corners"]) == 4 for d in geometry["doors"])
