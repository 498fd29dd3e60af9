"""Replays from logs alone: reading the logs back, the geometric sensors against the
simulator's, the frames, the GIF / MP4 files and the page's embedded data."""

from __future__ import annotations

import base64
import json
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

import idiorust
from idiorust import _core
from idiorust.cli.main import write_log
from idiorust.errors import ConfigError, StoreError
from idiorust.runs.logstore import LogDataset
from idiorust.viz import replay

M1 = "m1"


def _run(system: str, seed: int, t_max: float, level: str = "full") -> dict[str, Any]:
    maze = idiorust.Maze.load(M1)
    result = idiorust.run(idiorust.RunSpec(maze, system, "D1", seed=seed, log=level, t_max=t_max))
    assert result.log is not None
    return dict(result.log)


@pytest.fixture(scope="module")
def id_log() -> dict[str, Any]:
    """I_D on M1, seed 1: the course completed in about 76 s (two doors closed in its log)."""
    log = _run("ID", 1, 120.0)
    assert int(log["doors_passed"][-1]) >= 2
    return log


@pytest.fixture(scope="module")
def r8_log() -> dict[str, Any]:
    """R8, a basic log: no doors_passed, no concentrations."""
    log = _run("R8", 2, 120.0, "basic")
    assert log["concentrations"] is None and "doors_passed" not in log
    return log


def _present(log: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in log.items() if v is not None}


# -- reading the logs back ---------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".npz", ".csv", ".parquet"])
def test_log_files_read_back(tmp_path: Path, id_log: dict[str, Any], suffix: str) -> None:
    path = tmp_path / f"run{suffix}"
    write_log(_present(id_log), path)
    columns, identity = replay.load_log(path)
    assert identity == {}
    assert set(columns) == set(_present(id_log))
    for name, values in _present(id_log).items():
        back = np.asarray(columns[name])
        assert back.shape == np.asarray(values).shape, name
        np.testing.assert_array_equal(back.astype(float), np.asarray(values, dtype=float), name)


def test_dataset_run_with_its_maze(tmp_path: Path, id_log: dict[str, Any]) -> None:
    dataset = LogDataset(tmp_path / "logs")
    identity = {
        "key": "k1",
        "world": "M1",
        "maze": M1,
        "system": "ID",
        "paratope": "D1",
        "replicate": 0,
        "seed": 1,
    }
    dataset.write([(identity, id_log), ({**identity, "key": "k2", "seed": 2}, id_log)])
    with pytest.raises(ConfigError, match="holds 2 runs: name one with key="):
        replay.load_replay(tmp_path / "logs")
    with pytest.raises(StoreError, match="no run with key 'nope'"):
        replay.load_replay(tmp_path / "logs", key="nope")
    r = replay.load_replay(tmp_path / "logs", key="k2")  # the maze from the identity
    assert r.title == "m1 ID D1 seed 2"
    np.testing.assert_array_equal(r.columns["x"], id_log["x"])
    np.testing.assert_array_equal(r.doors_closed, id_log["doors_passed"])
    assert r.doors_source == "log"


def test_bad_inputs_are_named(tmp_path: Path, id_log: dict[str, Any]) -> None:
    path = tmp_path / "run.npz"
    write_log(_present(id_log), path)
    with pytest.raises(ConfigError, match="does not name its maze"):
        replay.load_replay(path)
    (tmp_path / "run.txt").write_text("t,x\n0,1\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"unsupported log format '\.txt'"):
        replay.load_replay(tmp_path / "run.txt", maze=M1)
    with pytest.raises(ConfigError, match="no log file or log dataset"):
        replay.load_replay(tmp_path / "missing.npz", maze=M1)
    with pytest.raises(ConfigError, match="key= selects a run of a log dataset"):
        replay.load_log(path, key="k")
    np.savez(tmp_path / "other.npz", t=np.arange(3.0))
    with pytest.raises(ConfigError, match="not a run log: no column x"):
        replay.load_replay(tmp_path / "other.npz", maze=M1)
    # A maze with fewer doors than the log passed: not the run's maze.
    open_world = {**idiorust.Maze.load(M1).geometry(), "doors": []}
    with pytest.raises(ConfigError, match=r"passes \d doors but the maze geometry has 0"):
        replay.load_replay(path, maze=open_world)
    r = replay.load_replay(path, maze=M1)
    with pytest.raises(ConfigError, match=r"unsupported output 'r\.png'"):
        replay.write_replay(r, tmp_path / "r.png")
    with pytest.raises(ConfigError, match="speed must be a positive number"):
        replay.write_replay(r, tmp_path / "r.gif", speed=0.0)
    with pytest.raises(ConfigError, match="row 99999 is outside"):
        replay.render_frame(r, 99999)
    assert not (tmp_path / "r.gif").exists()


# -- the geometric sensors and doors against the simulator ------------------------------------


def test_laser_and_camera_match_the_simulator(id_log: dict[str, Any]) -> None:
    """At logged poses in the start room, the noise-free simulator's laser and camera see
    what the geometric ray casts do."""
    maze = idiorust.Maze.load(M1)
    geometry = maze.geometry()
    sim = idiorust.Simulation(maze, seed=0, exact=True)
    rows = np.flatnonzero(np.asarray(id_log["doors_passed"]) == 0)[::7]
    assert rows.size >= 10
    x, y, th = (np.asarray(id_log[c], dtype=float)[rows] for c in ("x", "y", "theta"))
    closed = np.zeros(rows.size, dtype=np.int64)
    ranges = replay.laser_ranges(geometry, x, y, th, closed)
    seen = replay.camera_sees(geometry, x, y, th, closed)
    agree = 0
    for j in range(rows.size):
        sim.reset(seed=0, pose=(float(x[j]), float(y[j]), float(th[j])))
        sensed = sim.sense()
        np.testing.assert_allclose(ranges[j], sensed["laser_ranges"], atol=2e-3)
        agree += (len(sensed["markers"]) > 0) == bool(seen[j].any())
    assert agree == rows.size
    assert 0 < int(seen.any(axis=1).sum()) < rows.size  # both cases were compared


def test_doors_from_poses_match_doors_passed() -> None:
    """The door rule on the logged poses gives the full log's doors_passed, row for row,
    on runs that close doors."""
    geometry = idiorust.Maze.load(M1).geometry()
    closed_any = 0
    for system, seed in (("ID", 1), ("ID", 2), ("R8", 1), ("ID", 4)):
        log = _run(system, seed, 200.0)
        x, y, th = (np.asarray(log[c], dtype=float) for c in ("x", "y", "theta"))
        inferred = replay.doors_closed_from_poses(geometry, x, y, th)
        mismatched = np.flatnonzero(inferred != np.asarray(log["doors_passed"]))
        assert mismatched.size == 0, (system, seed, mismatched[:5])
        closed_any += int(inferred[-1])
    assert closed_any >= 4


# -- frames, animations, the page ---------------------------------------------------------------


def test_frame_indices() -> None:
    t = np.arange(0, 1200, 0.5)
    rows = replay.frame_indices(t, 20.0, 10.0)
    assert rows[0] == 0 and rows[-1] == t.size - 1
    assert np.all(np.diff(rows)[:-1] == 4)  # 2 simulated seconds a frame
    assert rows.size == 601  # 0, 2, ..., 1198 s, then the last row
    assert replay.frame_indices(t[:1], 20.0, 10.0).tolist() == [0]
    with pytest.raises(ConfigError, match="fps must be in"):
        replay.frame_indices(t, 20.0, 0.0)


def _robot_index(frame: Image.Image) -> int:
    assert frame.mode == "P"
    return list(replay._COLOURS).index("robot")


def test_frame_draws_the_log(id_log: dict[str, Any]) -> None:
    r = replay.load_replay(id_log, maze=M1)
    scale, xmin, ymax, _ = replay.canvas_transform(r.geometry, 640)
    for i in (0, r.n // 2, r.n - 1):
        frame = replay.render_frame(r, i)
        px = (float(id_log["x"][i]) - xmin) * scale
        py = (ymax - float(id_log["y"][i])) * scale
        assert frame.getpixel((int(px), int(py))) == _robot_index(frame)
        closed = int(id_log["doors_passed"][i])
        door = r.geometry["doors"][0]
        mx, my = door["opening"][0], (door["opening"][1] + door["opening"][3]) / 2
        colour = frame.getpixel((int((mx - xmin) * scale), int((ymax - my) * scale)))
        # The first doorway: its marker while open, its red wall once closed.
        expected = "closed" if closed >= 1 else ("seen" if r.seen[i, 0] else "marker")
        assert colour == list(replay._COLOURS).index(expected), (i, closed)


def test_gif_has_a_frame_per_step(tmp_path: Path, r8_log: dict[str, Any]) -> None:
    r = replay.load_replay(r8_log, maze=M1)
    assert r.doors_source == "poses" and r.columns["concentrations"] is None
    out = replay.write_replay(r, tmp_path / "r8.gif", speed=10.0, fps=5.0)
    rows = replay.frame_indices(r.t, 10.0, 5.0)
    with Image.open(out) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == rows.size
        assert gif.info["duration"] == 200
        gif.seek(rows.size - 1)
        last = gif.convert("RGB")
    expected = replay.render_frame(r, int(rows[-1])).convert("RGB")
    assert np.array_equal(np.asarray(last), np.asarray(expected))
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())


def _require_ffmpeg() -> Any:
    try:
        import imageio_ffmpeg
    except ImportError:
        if os.environ.get("IDIORUST_REQUIRE_OPTIONAL"):
            pytest.fail("imageio-ffmpeg is required for the MP4 test: install idiorust[video]")
        pytest.skip("imageio-ffmpeg is not installed (pip install idiorust[video])")
    return imageio_ffmpeg


def test_mp4(tmp_path: Path, id_log: dict[str, Any]) -> None:
    ffmpeg = _require_ffmpeg()
    r = replay.load_replay(id_log, maze=M1)
    out = replay.write_replay(r, tmp_path / "id.mp4", speed=20.0, fps=10.0)
    assert out.read_bytes()[4:8] == b"ftyp"
    frames, _ = ffmpeg.count_frames_and_secs(str(out))
    assert frames == replay.frame_indices(r.t, 20.0, 10.0).size


def _page_data(path: Path) -> dict[str, Any]:
    html = path.read_text(encoding="utf-8")
    found = re.search(
        r'<script type="application/json" id="replay-data">(.*?)</script>', html, re.S
    )
    assert found is not None
    data: dict[str, Any] = json.loads(found.group(1))
    return data


def _decode(column: dict[str, Any]) -> np.ndarray:
    raw = base64.b64decode(column["data"])
    return np.frombuffer(raw, dtype="<" + column["dtype"]).reshape(column["shape"])


def test_page_embeds_the_log(tmp_path: Path, id_log: dict[str, Any]) -> None:
    r = replay.load_replay(id_log, maze=M1, title="I_D <seed 1>")
    out = replay.write_replay(r, tmp_path / "id.html")
    html = out.read_text(encoding="utf-8")
    assert "<title>I_D &lt;seed 1&gt;</title>" in html
    # Self-contained: nothing fetched (no src / href attributes, no URL but the page's own).
    assert not re.search(r"\b(src|href)\s*=", html)
    assert "http://" not in html and "https://" not in html
    data = _page_data(out)
    for name in ("t", "x", "y", "theta", "alpha", "executed", "presenting", "concentrations"):
        np.testing.assert_array_equal(
            _decode(data["columns"][name]).astype(float), np.asarray(id_log[name], float), name
        )
    np.testing.assert_array_equal(_decode(data["derived"]["doors_closed"]), id_log["doors_passed"])
    laser = _decode(data["derived"]["laser_mm"]) / 1000
    np.testing.assert_allclose(laser, r.laser[:, :: replay.PAGE_RAY_STEP], atol=6e-4)
    seen = _decode(data["derived"]["seen"])
    assert np.array_equal(seen & 1 == 1, r.seen[:, 0])


# -- no simulation --------------------------------------------------------------------------------


def test_replays_run_no_simulation(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, id_log: dict[str, Any]
) -> None:
    """With every entry point of the simulator and the controllers replaced by one that
    fails, replays of a log file and of a dataset's run are still made."""
    log_file = tmp_path / "run.parquet"
    write_log(_present(id_log), log_file)
    identity = {
        "key": "k",
        "world": "M1",
        "maze": M1,
        "system": "ID",
        "paratope": "D1",
        "replicate": 0,
        "seed": 1,
    }
    LogDataset(tmp_path / "logs").write([(identity, id_log)])
    calls: list[str] = []

    def forbidden(name: str) -> Any:
        def call(*args: object, **kwargs: object) -> None:
            calls.append(name)
            raise AssertionError(f"a replay called _core.{name}")

        return call

    for name in ("run", "run_batch", "run_stream", "Simulation", "RunSpec", "Controller"):
        monkeypatch.setattr(_core, name, forbidden(name))
        monkeypatch.setattr(idiorust, name, forbidden(name), raising=False)
    outputs = [
        replay.cli_replay(log_file, tmp_path / "a.gif", maze=M1, speed=60.0),
        replay.cli_replay(tmp_path / "logs", tmp_path / "b.html"),
        replay.run_replay(id_log, M1, tmp_path / "c.gif", speed=60.0),
    ]
    assert calls == []
    assert all(p.stat().st_size > 0 for p in outputs)
