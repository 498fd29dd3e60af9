"""What made a result (python/idiorust/build.py, crates/idio-py/build.rs): the version, the
commit, the model and run-key versions, in ``--version``, every report and every study's
``meta.json``."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import idiorust
from helpers import subprocess_env
from idiorust import _core
from idiorust.build import build_line
from idiorust.study.sections import SectionWriter, section_meta

ROOT = Path(__file__).resolve().parents[1]


def test_the_build_names_its_versions() -> None:
    info = idiorust.build_info()
    assert set(info) == {"version", "commit", "model_version", "key_version"}
    assert info["version"] == _core.__version__
    assert (info["model_version"], info["key_version"]) == (_core.MODEL_VERSION, _core.KEY_VERSION)


@pytest.mark.skipif(not (ROOT / ".git").exists(), reason="not a git checkout")
def test_a_build_from_a_checkout_names_its_commit() -> None:
    git = shutil.which("git")
    assert git is not None
    head = subprocess.run(
        [git, "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert idiorust.build_info()["commit"] == head


def test_the_line_shortens_the_commit_and_keeps_unknown() -> None:
    info: _core.BuildInfo = {
        "version": "9.8.7",
        "commit": "0123456789abcdef0123456789abcdef01234567",
        "model_version": 5,
        "key_version": 4,
    }
    assert build_line(info) == (
        "idiorust 9.8.7 (commit 0123456789ab, model version 5, run-key version 4)"
    )
    assert "(commit unknown," in build_line(info | {"commit": "unknown"})


def test_version_prints_the_build() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "idiorust", "--version"],
        capture_output=True,
        text=True,
        env=subprocess_env(),
        check=True,
    ).stdout
    assert out.strip() == build_line()
    assert f"commit {idiorust.build_info()['commit'][:12]}" in out


def test_every_section_report_and_meta_carry_the_build(tmp_path: Path) -> None:
    write = SectionWriter(tmp_path)
    write.json("meta", section_meta("demo", None))
    write.report(["# Demo", "", "text"])
    assert section_meta("demo", None)["build"] == dict(idiorust.build_info())
    report = (tmp_path / "report.md").read_text()
    assert report.endswith(f"\n\nMade by {build_line()}.\n") and report.startswith("# Demo\n")
