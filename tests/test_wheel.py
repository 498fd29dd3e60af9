"""The package as a user installs it (``make wheel``): the abi3 wheel in a fresh virtualenv
with no Rust toolchain on the PATH, where the paper's reproduction, a Gymnasium check and a
replay run; and the sdist, which ``pip install`` builds from source.

Marked slow: each virtualenv installs the package's dependencies (from pip's cache when it
has them) and the sdist compiles the crates."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from idiorust.build import build_line

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow

#: The PATH of the user without Rust: the virtualenv's scripts and the system's own.
SYSTEM_PATH = "/usr/local/bin:/usr/bin:/bin"

GYM_CHECK = """
import gymnasium
from gymnasium.utils.env_checker import check_env
import idiorust.gym
env = gymnasium.make("idiorust/Maze-v0", maze="m1", t_max=30.0)
check_env(env.unwrapped, skip_render_check=True)
print("check_env passed")
"""


def _run(args: list[str], cwd: Path, path: str) -> str:
    """``args`` in ``cwd`` with only ``path`` on the PATH and nothing of this checkout on
    the Python path: its stdout (its stderr in the failure)."""
    env = {"HOME": os.environ.get("HOME", "/tmp"), "PATH": path, "LANG": "C.UTF-8"}
    if "PIP_CACHE_DIR" in os.environ:
        env["PIP_CACHE_DIR"] = os.environ["PIP_CACHE_DIR"]
    proc = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, f"{args}: {proc.stderr[-3000:]}"
    return proc.stdout


def _venv(where: Path) -> Path:
    """A fresh virtualenv of this Python's base interpreter: its bin folder."""
    base = Path(sysconfig.get_config_var("BINDIR")) / "python3"
    subprocess.run([str(base), "-m", "venv", str(where)], check=True)
    return where / "bin"


@pytest.fixture(scope="module")
def dist(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    make = shutil.which("make")
    assert make is not None
    subprocess.run(
        [make, "-C", str(ROOT), "wheel", f"DIST={out}", f"VENV={Path(sys.prefix)}"],
        check=True,
        capture_output=True,
    )
    return out


def test_the_wheel_is_abi3_and_manylinux(dist: Path) -> None:
    (wheel,) = dist.glob("*.whl")
    name, _version, python, abi, platform = wheel.stem.split("-")
    assert (name, python, abi) == ("idiorust", "cp311", "abi3")
    assert platform.startswith("manylinux_") and platform.endswith("_x86_64"), platform


def test_the_wheel_runs_without_rust(dist: Path, tmp_path: Path) -> None:
    (wheel,) = dist.glob("*.whl")
    bin_dir = _venv(tmp_path / "venv")
    path = f"{bin_dir}:{SYSTEM_PATH}"
    for tool in ("cargo", "rustc", "maturin"):
        assert shutil.which(tool, path=path) is None, f"{tool} on the PATH"
    work = tmp_path / "work"
    work.mkdir()
    _run([str(bin_dir / "pip"), "install", "--quiet", f"{wheel}[gym]"], work, path)
    where = _run(
        [str(bin_dir / "python"), "-c", "import idiorust; print(idiorust.__file__)"], work, path
    )
    assert Path(where.strip()).is_relative_to(tmp_path / "venv"), where
    assert _run(["idiorust", "--version"], work, path).strip() == build_line()

    _run(["idiorust", "reproduce", "--runs", "2", "--out", "rep", "--threads", "2"], work, path)
    report = (work / "rep" / "report.md").read_text()
    assert "Table 5" in report and f"- **Build**: {build_line()}" in report

    assert "check_env passed" in _run([str(bin_dir / "python"), "-c", GYM_CHECK], work, path)

    _run(["idiorust", "run", "--system", "ID", "--maze", "m1", "--seed", "3", "--t-max", "60",
          "--log", "run.npz"], work, path)  # fmt: skip
    _run(["idiorust", "replay", "run.npz", "--maze", "m1", "--out", "run.html"], work, path)
    page = (work / "run.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and len(page) > 10_000


def test_the_sdist_builds_and_names_its_commit(dist: Path, tmp_path: Path) -> None:
    (sdist,) = dist.glob("*.tar.gz")
    cargo = shutil.which("cargo")
    assert cargo is not None
    bin_dir = _venv(tmp_path / "venv")
    # Rust this time (the sdist compiles); the crates' dependencies come from this checkout's
    # build folder rather than being compiled again.
    path = f"{bin_dir}:{Path(cargo).parent}:{SYSTEM_PATH}"
    work = tmp_path / "work"
    work.mkdir()
    _run(["env", f"CARGO_TARGET_DIR={ROOT / 'target'}", str(bin_dir / "pip"), "install", "--quiet",
          str(sdist)], work, path)  # fmt: skip
    info = _run([str(bin_dir / "python"), "-c", "import idiorust; print(idiorust.build_line())"],
                work, path)  # fmt: skip
    assert info.strip() == build_line()
    out = _run(["idiorust", "run", "--system", "R8", "--maze", "m2", "--seed", "1", "--t-max",
                "30"], work, path)  # fmt: skip
    assert '"T":' in out and '"completed":' in out
