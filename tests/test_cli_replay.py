"""``idiorust replay`` and ``run --replay`` on the real simulator (short runs)."""

from __future__ import annotations

from pathlib import Path

import pytest

from idiorust.cli.main import main


def test_run_replay_and_replay_from_the_log(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log, gif, page = tmp_path / "run.npz", tmp_path / "run.gif", tmp_path / "run.html"
    argv = ["run", "--system", "R8", "--maze", "m1", "--seed", "1", "--t-max", "30"]
    assert main([*argv, "--log", str(log), "--replay", str(gif)]) == 0
    assert f"replay: {gif}" in capsys.readouterr().err
    assert gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    assert main(["replay", str(log), "--maze", "m1", "--out", str(page)]) == 0
    assert capsys.readouterr().out.strip() == str(page)
    text = page.read_text()
    assert text.lstrip().lower().startswith("<!doctype html") and 'id="timeline"' in text


def test_replay_refuses_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "run.npz"
    assert main(["run", "--system", "ID", "--maze", "m1", "--t-max", "5", "--log", str(log)]) == 0
    capsys.readouterr()
    assert main(["replay", str(log), "--maze", "m1", "--out", str(tmp_path / "x.png")]) == 2
    assert "unsupported format '.png'" in capsys.readouterr().err
    assert main(["replay", str(log), "--out", str(tmp_path / "x.gif")]) == 1
    assert "maze" in capsys.readouterr().err
    bad = ["run", "--system", "ID", "--maze", "m1", "--replay", str(tmp_path / "x.txt")]
    assert main(bad) == 2
    assert "--replay: unsupported format" in capsys.readouterr().err


def test_rates_are_checked_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A speed or frame rate out of range is a one-line error before the run (``run
    --replay-speed``) or before the log is read (``replay --speed / --fps``)."""
    from idiorust.engines import backend

    def no_run(*args: object, **kwargs: object) -> None:
        raise AssertionError("the run started")

    monkeypatch.setattr(backend.NativeBackend, "run_logged", no_run)
    gif = tmp_path / "x.gif"
    argv = ["run", "--system", "ID", "--maze", "m1", "--replay", str(gif)]
    assert main([*argv, "--replay-speed", "1e-9"]) == 1
    err = capsys.readouterr().err
    assert "speed must be a number in [0.01, 100000]" in err and "1e-09" in err, err
    assert len(err.strip().splitlines()) == 1
    log = tmp_path / "missing.npz"  # not read: the rates are refused first
    for option, value, message in (
        ("--fps", "1e-300", "fps must be a number in [0.1, 100], got 1e-300"),
        ("--speed", "1e-9", "speed must be a number in"),
    ):
        assert main(["replay", str(log), "--maze", "m1", "--out", str(gif), option, value]) == 1
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, err
    assert not gif.exists()
