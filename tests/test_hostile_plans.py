"""A plan runs only the code you meant: one that names a controller written in Python is
refused before anything is imported, unless trusted; trusted, the command line finds the
controller where it says it looks."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from idiorust.experiments import load_plan, plan_from_dict
from idiorust.plan.plans import PlanError

#: A module whose import leaves a mark: what running someone else's code would do.
EVIL = "from pathlib import Path\nPath('imported.txt').write_text('ran')\nclass Ctl:\n    pass\n"


def plan_text(system: str) -> str:
    return (
        "name = 'p'\n[params]\nt_max = 5.0\n[[worlds]]\nname = 'M1'\nmaze = 'm1'\n"
        f"systems = ['ID', {system!r}]\nparatopes = ['D1']\nruns = 1\n"
    )


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    (tmp_path / "beside.py").write_text(EVIL, encoding="utf-8")
    (tmp_path / "plan.toml").write_text(plan_text("beside:Ctl"), encoding="utf-8")
    return tmp_path


def cli(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    here = os.environ.get("PYTHONPATH")
    if here:  # a source checkout's path, made absolute for the other directory
        env["PYTHONPATH"] = os.pathsep.join(os.path.abspath(p) for p in here.split(os.pathsep))
    return subprocess.run(
        [sys.executable, "-m", "idiorust", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def test_a_plan_naming_python_code_is_refused_before_any_import(folder: Path) -> None:
    # `python -m` puts the current directory first on the path: the module is importable
    done = cli(["experiment", "plan.toml", "--out", "out", "--quiet", "--no-plots"], folder)
    assert done.returncode == 1
    assert "names the Python controller 'beside:Ctl'" in done.stderr
    assert "--allow-python" in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert not (folder / "imported.txt").exists()  # nothing of it ran
    assert not (folder / "out").exists()


@pytest.mark.parametrize("name", ["this:Zen", "antigravity:Fly", "os:system"])
def test_the_standard_library_is_not_imported_either(
    name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(PlanError, match=f"names the Python controller '{name}'"):
        plan_from_dict(
            {"worlds": [{"name": "W", "maze": "m1", "systems": [name], "paratopes": ["D1"]}]}
        )
    assert "Beautiful is better than ugly" not in capsys.readouterr().out
    assert name.split(":")[0] != "this" or "this" not in sys.modules


def test_a_baseline_naming_python_code_is_refused_too(tmp_path: Path) -> None:
    data = {
        "worlds": [
            {
                "name": "W",
                "maze": "m1",
                "systems": ["ID"],
                "paratopes": ["D1"],
                "baselines": ["beside:Ctl"],
            }
        ]
    }
    with pytest.raises(PlanError, match=r"worlds\[0\]: baselines names the Python controller"):
        plan_from_dict(data)


def test_trusted_the_console_looks_in_the_current_directory(folder: Path) -> None:
    args = ["experiment", "plan.toml", "--out", "out", "--quiet", "--no-plots", "--allow-python"]
    done = cli(args, folder)
    # the controller is found and imported (it then fails the protocol: it has no select)
    assert (folder / "imported.txt").read_text() == "ran"
    assert done.returncode == 1 and "lacks select and reset" in done.stderr


def test_trust_in_the_api(folder: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(folder)
    with pytest.raises(PlanError, match="trust=True"):
        load_plan(folder / "plan.toml")
    assert not (folder / "imported.txt").exists()
