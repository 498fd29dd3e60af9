"""Names become file names safely, outputs stay under their directory, input files are capped
and must be regular files, and a paratope file's errors do not repeat its text."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from idiorust import _core
from idiorust._utils.files import (
    MAX_PLAN_BYTES,
    OutputPathError,
    output_path,
    read_text_capped,
    safe_name,
)
from idiorust.errors import ConfigError, IdiorustError
from idiorust.experiments import PlanError, load_plan

PLAN = """
name = "p"
[[worlds]]
name = "W"
maze = "m1"
systems = ["ID"]
paratopes = ["D1"]
runs = 1
"""


def cli(
    *args: str, cwd: Path | None = None, timeout: float = 120
) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    return subprocess.run(
        [sys.executable, "-m", "idiorust", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=timeout,
    )


def one_line(text: str) -> str:
    lines = text.strip().splitlines()
    assert len(lines) == 1, text
    assert "Traceback" not in text
    return lines[0]


# -- names -----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["M1", "m2", "bench-open240", "world_3.v2"])
def test_plain_names_are_kept(name: str) -> None:
    assert safe_name(name) == name


@pytest.mark.parametrize(
    "name",
    [
        "../../x",
        "/etc/passwd",
        "..",
        ".",
        "",
        "a/b",
        "a\\b",
        "a b",
        "nul\0",
        ".hidden",
        "é",
        "x" * 300,
    ],
)
def test_other_names_become_one_safe_component(name: str) -> None:
    safe = safe_name(name)
    assert safe and len(safe) <= 100
    assert Path(safe).name == safe and safe not in (".", "..") and not safe.startswith(".")
    assert all(c.isascii() and (c.isalnum() or c in "._-") for c in safe), safe
    assert safe_name(safe) == safe  # already safe: kept


def test_different_names_stay_different() -> None:
    names = ["a/b", "a_b", "a b", "a\\b", "../a_b", "a_b-"]
    assert len({safe_name(n) for n in names}) == len(names)


def test_output_path_refuses_to_escape(tmp_path: Path) -> None:
    assert output_path(tmp_path, "plots", "M1-maze") == tmp_path / "plots" / "M1-maze"
    for parts in (("..", "x"), ("/etc/x",), ("plots", "../../x"), (".",)):
        with pytest.raises(OutputPathError, match=r"outside|output directory itself") as info:
            output_path(tmp_path, *parts)
        assert isinstance(info.value, IdiorustError)


# -- input files -----------------------------------------------------------------------------


def test_read_text_capped(tmp_path: Path) -> None:
    path = tmp_path / "plan.toml"
    path.write_text("x = 1\n")
    assert read_text_capped(path, 6, "plan file") == "x = 1\n"
    with pytest.raises(ConfigError, match=r"plan file '.*plan.toml' has 6 bytes; the limit is 5"):
        read_text_capped(path, 5, "plan file")
    path.write_bytes(b"x = '\xff'\n")
    with pytest.raises(
        ConfigError, match=r"plan.toml' is not UTF-8 text \(invalid byte at offset 5\)"
    ):
        read_text_capped(path, 100, "plan file")
    with pytest.raises(ConfigError, match=r"cannot read plan file '.*missing': No such file"):
        read_text_capped(tmp_path / "missing", 100, "plan file")


def test_a_plan_that_is_not_a_regular_file_is_refused_at_once(tmp_path: Path) -> None:
    fifo = tmp_path / "plan.toml"
    os.mkfifo(fifo)
    for path, what in ((Path("/dev/zero"), "not a regular file"), (fifo, "not a regular file"),
                       (tmp_path, "a directory")):  # fmt: skip
        result: list[BaseException] = []
        # a FIFO would block in open() and /dev/zero fill memory without the check
        worker = threading.Thread(target=_load_into, args=(path, result), daemon=True)
        worker.start()
        worker.join(60)  # a hang guard: the refusal takes no time
        assert not worker.is_alive(), f"{path}: blocked"
        (error,) = result
        assert isinstance(error, PlanError) and isinstance(error, IdiorustError)
        assert str(error) == f"plan file {str(path)!r} is {what}"


def _load_into(path: Path, result: list[BaseException]) -> None:
    try:
        load_plan(path)
    except BaseException as exc:  # handed to the test
        result.append(exc)


def test_a_plan_file_over_the_limit_is_refused(tmp_path: Path) -> None:
    big = tmp_path / "big.toml"
    with big.open("wb") as f:
        f.truncate(MAX_PLAN_BYTES + 1)  # sparse: no disk used
    with pytest.raises(PlanError, match=rf"big.toml' has {MAX_PLAN_BYTES + 1} bytes; the limit"):
        load_plan(big)
    small = tmp_path / "ok.toml"
    small.write_text(PLAN)
    assert load_plan(small).worlds[0].name == "W"


@pytest.mark.parametrize("target", ["/dev/zero", "FIFO"])
def test_cli_plan_file_not_regular(tmp_path: Path, target: str) -> None:
    path = Path(target)
    if target == "FIFO":
        path = tmp_path / "plan.toml"
        os.mkfifo(path)
    result = cli("experiment", str(path), "--out", str(tmp_path / "out"), timeout=60)
    line = one_line(result.stderr)
    assert line == f"idiorust experiment: error: plan file {str(path)!r} is not a regular file"
    assert result.returncode == 1  # refused input (the command line's contract)
    assert not (tmp_path / "out").exists()


def test_cli_plan_whose_maze_is_not_a_file_opens_no_store(tmp_path: Path) -> None:
    plan = tmp_path / "plan.toml"
    plan.write_text(PLAN.replace('maze = "m1"', 'maze = "/dev/zero"'))
    out = tmp_path / "out"
    result = cli("experiment", str(plan), "--out", str(out), timeout=60)
    line = one_line(result.stderr)
    assert "world 'W'" in line and "/dev/zero" in line and "not a regular file" in line, line
    assert result.returncode == 1
    assert not out.exists()  # the maze is refused before the store (and its lock) is made


@pytest.mark.parametrize("target", ["afile", "/dev/null"])
def test_cli_out_that_is_not_a_directory(tmp_path: Path, target: str) -> None:
    out = tmp_path / target if target == "afile" else Path(target)
    if target == "afile":
        out.write_text("not a directory\n")
    result = cli("reproduce", "--runs", "1", "--out", str(out), "--no-plots", "--quiet")
    line = one_line(result.stderr)
    assert line == (
        f"idiorust reproduce: error: output directory {str(out)!r} exists and is not a directory"
    )
    assert result.returncode == 1


# -- paratope files --------------------------------------------------------------------------


PASSWD_LINE = "root:x:0:0:root:/root:/bin/bash"


def test_paratope_errors_name_line_and_column_without_the_text(tmp_path: Path) -> None:
    path = tmp_path / "passwd"
    path.write_text(f"{PASSWD_LINE}\ndaemon:x:1:1::/:/bin/sh\n")
    with pytest.raises(ConfigError) as info:
        _core.load_paratope(str(path))
    message = str(info.value)
    assert message == f"{path}, line 1: value 1 (column 1) is not a number"
    path.write_text("0.5 0.5 0.5 0.5 0.5 0.5 0.5 0.5\n  0.5, 0.5, secret\n")
    with pytest.raises(ConfigError, match=r", line 2: value 3 \(column 13\) is not a number$"):
        _core.load_paratope(str(path))


def test_paratope_files_that_are_not_regular_or_too_large(tmp_path: Path) -> None:
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for path in (Path("/dev/zero"), fifo):
        with pytest.raises(IdiorustError, match=r"not a regular file|unknown paratope"):
            _core.load_paratope(str(path))
    big = tmp_path / "big.txt"
    with big.open("wb") as f:
        f.truncate((1 << 20) + 1)
    with pytest.raises(ConfigError, match=r"big.txt.*too large for a 16 x 8 paratope"):
        _core.load_paratope(str(big))


def test_cli_paratope_passwd_is_not_echoed(tmp_path: Path) -> None:
    path = tmp_path / "passwd"
    path.write_text(f"{PASSWD_LINE}\n")
    result = cli("run", "--system", "ID", "--maze", "m1", "--paratope", str(path), "--seed", "1")
    line = one_line(result.stderr)
    assert PASSWD_LINE not in line and "root" not in line.replace(str(tmp_path), "")
    assert f"{path}, line 1: value 1 (column 1) is not a number" in line
    assert result.returncode == 1


# -- outputs under --out -------------------------------------------------------------------


def test_mazes_render_default_name_stays_in_the_directory(tmp_path: Path) -> None:
    maze = tmp_path / "evil.toml"
    text = Path(__file__).parents[1].joinpath("mazes", "m1.toml").read_text()
    lines = ['name = "../../escaped"' if line.startswith("name") else line
             for line in text.splitlines()]  # fmt: skip
    maze.write_text("\n".join(lines) + "\n")
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    result = cli("mazes", "render", str(maze), cwd=work)
    assert result.returncode == 0, result.stderr
    written = [Path(p) for p in result.stdout.split()]
    assert written and all(p.name.startswith("maze-escaped-") for p in written), written
    assert all((work / p).resolve().parent == work.resolve() for p in written)
    assert not list(tmp_path.glob("*.png")) and not list(tmp_path.glob("escaped*"))


# -- a reader that goes away -----------------------------------------------------------------


def test_a_closed_pipe_ends_quietly_with_141() -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "idiorust", "mazes", "show", "m2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader is gone before the first write
    err = proc.stderr.read()
    proc.stderr.close()
    assert proc.wait(timeout=60) == 141
    assert err == b""


def test_head_of_mazes_show_exits_quietly() -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    command = (
        f"{sys.executable} -m idiorust mazes show m2 | head -3 >/dev/null; "
        'echo "status ${PIPESTATUS[0]}" >&2'
    )
    for _ in range(5):  # it used to fail about one time in three
        result = subprocess.run(
            ["bash", "-c", command], capture_output=True, text=True, env=env, timeout=60
        )
        assert result.stderr in ("status 0\n", "status 141\n"), result.stderr
