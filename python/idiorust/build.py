"""What made a result: the package version, the git commit of the build, the model version
and the run-key version (:func:`idiorust.build_info`, from the native module), as the one
line that ``idiorust --version``, every report and every study's ``meta.json`` carry."""

from __future__ import annotations

from idiorust import _core


def build_info() -> _core.BuildInfo:
    """The build's identity: ``version``, ``commit`` ("unknown" when the build saw no git
    checkout and no ``COMMIT`` file), ``model_version`` and ``key_version``."""
    return _core.build_info()


def build_line(info: _core.BuildInfo | None = None) -> str:
    """``idiorust 0.1.0 (commit 0123456789ab, model version 2, run-key version 3)``."""
    info = info or build_info()
    commit = info["commit"] if info["commit"] == "unknown" else info["commit"][:12]
    return (
        f"idiorust {info['version']} (commit {commit}, model version "
        f"{info['model_version']}, run-key version {info['key_version']})"
    )
