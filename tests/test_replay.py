"""Replays from logs alone: reading the logs back (and refusing bad ones), the native queries
at logged poses against the simulator's own sensors, the frames, the GIF / MP4 files and the
page's embedded data."""

from __future__ import annotations

import base64
import hashlib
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
from idiorust.errors import ConfigError, IdiorustError, StoreError
from idiorust.runs.logfile import write_log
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


def _open_maze() -> idiorust.Maze:
    """M1's outline without its inner walls and doors: an open world named "open"."""
    text = """
format = "idiorust-maze"
version = 1
name = "open"
[bounds]
min = [0.0, 0.0]
max = [14.0, 10.0]
[start]
x = 1.5
y = 1.2
heading = 1.5707963267948966
"""
    for a, b in (((0, 0), (14, 0)), ((14, 0), (14, 10)), ((14, 10), (0, 10)), ((0, 10), (0, 0))):
        text += f"[[walls]]\nfrom = [{a[0]}.0, {a[1]}.0]\nto = [{b[0]}.0, {b[1]}.0]\n"
        text += "thickness = 0.1\n"
    return idiorust.Maze.from_string(text, name="open.toml")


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
    with pytest.raises(ConfigError, match=r"passes \d doors but the maze open has 0"):
        replay.load_replay(path, maze=_open_maze())
    with pytest.raises(ConfigError, match="not a geometry dict"):
        replay.load_replay(path, maze=idiorust.Maze.load(M1).geometry())  # type: ignore[arg-type]
    r = replay.load_replay(path, maze=M1)
    with pytest.raises(ConfigError, match=r"unsupported output 'r\.png'"):
        replay.write_replay(r, tmp_path / "r.png")
    with pytest.raises(ConfigError, match=r"speed must be a number in \[0\.01, 100000\]"):
        replay.write_replay(r, tmp_path / "r.gif", speed=0.0)
    with pytest.raises(ConfigError, match="row 99999 is outside"):
        replay.render_frame(r, 99999)
    for width in (10**9, 0, 63, 640.0, True):
        with pytest.raises(ConfigError, match=r"width must be an integer in \[64, 4096\]"):
            replay.write_animation(r, tmp_path / "r.gif", width=width)  # type: ignore[arg-type]
        with pytest.raises(ConfigError, match=r"width must be an integer in \[64, 4096\]"):
            replay.write_page(r, tmp_path / "r.html", width=width)  # type: ignore[arg-type]
    assert not (tmp_path / "r.gif").exists() and not (tmp_path / "r.html").exists()


def _flip_byte(path: Path, needle: bytes) -> None:
    data = bytearray(path.read_bytes())
    at = data.index(needle)
    data[at] ^= 0xFF
    path.write_bytes(bytes(data))


def test_bad_log_files_are_one_line_errors_naming_them(
    tmp_path: Path, id_log: dict[str, Any]
) -> None:
    """Every kind of damaged log file is a one-line ConfigError naming it (no BadZipFile,
    EOFError, TypeError or pandas / Arrow exception reaches the caller)."""
    log = _present(id_log)
    good = tmp_path / "good.npz"
    write_log(log, good)
    cases: dict[str, str] = {}
    # Truncated: the archive's directory is gone.
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    cases["truncated.npz"] = r"truncated\.npz is not a readable \.npz log"
    (tmp_path / "empty.npz").write_bytes(b"")
    cases["empty.npz"] = r"empty\.npz is empty"
    (tmp_path / "text.npz").write_text("t,x\n0,1\n", encoding="utf-8")
    cases["text.npz"] = r"text\.npz is not a readable \.npz log"
    # A bad CRC: one byte of an (uncompressed) array changed.
    crc = tmp_path / "crc.npz"
    np.savez(crc, **{k: np.asarray(v) for k, v in log.items()})
    _flip_byte(crc, np.asarray(log["x"], dtype=np.float64)[5].tobytes())
    cases["crc.npz"] = r"crc\.npz is not a readable \.npz log \(Bad CRC-32"
    # A scalar t, a text column, pickled objects, too many rows.
    np.savez(tmp_path / "scalar.npz", **{**log, "t": np.float64(1.0)})
    cases["scalar.npz"] = r"scalar\.npz: column 't' is a single value"
    np.savez(tmp_path / "strings.npz", **{**log, "x": np.asarray(log["x"]).astype(str)})
    cases["strings.npz"] = r"strings\.npz: column 'x' is not a numeric column"
    objects = np.empty(len(log["t"]), dtype=object)
    objects[:] = [[1]] * len(log["t"])
    np.savez(tmp_path / "objects.npz", **{**log, "x": objects})
    cases["objects.npz"] = r"objects\.npz is not a readable \.npz log .*Python objects"
    np.savez(tmp_path / "long.npz", t=np.zeros(replay.MAX_ROWS + 1))
    cases["long.npz"] = r"long\.npz is not a readable \.npz log .*shape \(100001,\)"
    nan_x = tmp_path / "nan.npz"
    np.savez(nan_x, **{**log, "x": np.where(np.arange(len(log["x"])) == 3, np.nan, log["x"])})
    cases["nan.npz"] = r"nan\.npz: column x must be one finite number per row"
    back = tmp_path / "back.npz"
    np.savez(back, **{**log, "t": np.asarray(log["t"])[::-1]})
    cases["back.npz"] = r"back\.npz: t goes back in time at row 1"
    big_ab = tmp_path / "antibody.npz"
    np.savez(big_ab, **{**log, "executed": np.full(len(log["t"]), 16, dtype=np.uint8)})
    cases["antibody.npz"] = r"antibody\.npz: column executed holds 16, beyond its 15"
    # Tables: empty, binary, text where numbers belong, a truncated Parquet file.
    (tmp_path / "empty.csv").write_bytes(b"\n")
    cases["empty.csv"] = r"empty\.csv is not a readable \.csv log"
    (tmp_path / "binary.csv").write_bytes(bytes(range(256)) * 8)
    cases["binary.csv"] = r"binary\.csv is not a readable \.csv log"
    words = tmp_path / "words.csv"
    write_log(log, words)
    lines = words.read_text(encoding="utf-8").splitlines()
    header = lines[0].split(",")
    row = lines[1].split(",")
    row[header.index("x")] = "left"
    words.write_text("\n".join([lines[0], ",".join(row), *lines[2:]]) + "\n", encoding="utf-8")
    cases["words.csv"] = r"words\.csv: column 'x' is not a numeric column"
    parquet = tmp_path / "cut.parquet"
    write_log(log, parquet)
    parquet.write_bytes(parquet.read_bytes()[:-100])
    cases["cut.parquet"] = r"cut\.parquet is not a readable \.parquet log"
    # A log dataset whose part is cut short: the dataset's reader names the part.
    dataset = LogDataset(tmp_path / "logs")
    identity = {"key": "k", "world": "M1", "maze": M1, "system": "ID", "paratope": "D1"}
    dataset.write([({**identity, "replicate": 0, "seed": 1}, log)])
    (part,) = dataset.part_files()
    part.write_bytes(part.read_bytes()[:-64])
    with pytest.raises(IdiorustError, match=re.escape(part.name)) as failed:
        replay.load_replay(tmp_path / "logs")
    assert "\n" not in str(failed.value)
    for name, match in cases.items():
        with pytest.raises(ConfigError, match=match) as info:
            replay.load_replay(tmp_path / name, maze=M1)
        text = str(info.value)
        assert "\n" not in text and name in text, text


# -- the native queries at logged poses against the simulator ---------------------------------


def test_laser_and_camera_are_the_simulators(id_log: dict[str, Any]) -> None:
    """At logged poses (the doors as logged), the replay's laser is the noise-free
    simulator's scan, bit for bit, and the camera sees a marker exactly when the
    simulator's does."""
    maze = idiorust.Maze.load(M1)
    sim = idiorust.Simulation(maze, seed=0, exact=True)
    r = replay.load_replay(id_log, maze=maze)
    rows = np.flatnonzero(np.asarray(id_log["doors_passed"]) == 0)[::7]
    assert rows.size >= 10
    x, y, th = r.pose()
    for i in rows:
        sim.reset(seed=0, pose=(float(x[i]), float(y[i]), float(th[i])))
        sensed = sim.sense()
        np.testing.assert_array_equal(r.laser[i], np.asarray(sensed["laser_ranges"], np.float32))
        assert (len(sensed["markers"]) > 0) == bool(r.seen[i].any()), i
    assert 0 < int(r.seen[rows].any(axis=1).sum()) < rows.size  # both cases were compared


def test_doors_from_poses_match_doors_passed() -> None:
    """The simulator's door rule on the logged poses gives the full log's doors_passed, row
    for row, on runs that close doors; a basic log's replay uses it."""
    maze = idiorust.Maze.load(M1)
    closed_any = 0
    for system, seed in (("ID", 1), ("ID", 2), ("R8", 1), ("ID", 4)):
        log = _run(system, seed, 200.0)
        x, y, th = (np.asarray(log[c], dtype=float) for c in ("x", "y", "theta"))
        inferred = _core.query_doors_closed(maze, x, y, th)
        mismatched = np.flatnonzero(inferred != np.asarray(log["doors_passed"]))
        assert mismatched.size == 0, (system, seed, mismatched[:5])
        closed_any += int(inferred[-1])
        basic = {k: v for k, v in log.items() if k in replay.ROW_COLUMNS}
        r = replay.load_replay(basic, maze=maze)
        assert r.doors_source == "poses"
        np.testing.assert_array_equal(r.doors_closed, log["doors_passed"])
    assert closed_any >= 4


def test_footprints_and_fans_are_the_simulators(id_log: dict[str, Any]) -> None:
    """The footprint is the simulator's rectangle (0.44 x 0.33 m, centre 0.04 m behind the
    centre of rotation) and the fan's rays end at the ranges from the laser's mount."""
    r = replay.load_replay(id_log, maze=M1)
    x, y, th = r.pose()
    corners = r.footprints
    assert corners.shape == (r.n, 4, 2)
    centre = corners.mean(axis=1)
    np.testing.assert_allclose(centre[:, 0], x - 0.04 * np.cos(th), atol=1e-12)
    np.testing.assert_allclose(centre[:, 1], y - 0.04 * np.sin(th), atol=1e-12)
    sides = np.linalg.norm(np.diff(corners, axis=1, append=corners[:, :1]), axis=2)
    np.testing.assert_allclose(sides, np.tile([0.44, 0.33, 0.44, 0.33], (r.n, 1)), atol=1e-12)
    origins, ends = r.fan(np.arange(r.n))
    np.testing.assert_allclose(origins[:, 0], x + 0.13 * np.cos(th), atol=1e-12)
    lengths = np.linalg.norm(ends - origins[:, None, :], axis=2)
    np.testing.assert_allclose(lengths, r.laser, rtol=1e-6)
    # Ray 0 looks to the robot's right (heading - 90 deg), ray 360 to its left.
    for ray, side in ((0, -1.0), (360, 1.0)):
        unit = (ends[:, ray] - origins) / r.laser[:, ray, None]
        np.testing.assert_allclose(unit[:, 0], -side * np.sin(th), atol=1e-9)
        np.testing.assert_allclose(unit[:, 1], side * np.cos(th), atol=1e-9)


def test_native_queries_refuse_bad_input() -> None:
    maze = idiorust.Maze.load(M1)
    one = np.array([1.5])
    with pytest.raises(ConfigError, match="differ in length: x has 1, y 2"):
        _core.query_footprints(one, np.zeros(2), one)
    with pytest.raises(ConfigError, match="x: element 0 is NaN"):
        _core.query_laser(maze, [np.nan], one, one, [0])
    with pytest.raises(ConfigError, match=r"outside the maze \"m1\"'s bounds"):
        _core.query_camera(maze, [100.0], one, one, [0])
    with pytest.raises(ConfigError, match=r"doors_closed\[0\] = 4 but the maze \"m1\" has 3"):
        _core.query_laser(maze, one, one, one, [4])
    with pytest.raises(ConfigError, match=r"doors_closed\[0\] = 0\.5 is not a count"):
        _core.query_camera(maze, one, one, one, [0.5])
    with pytest.raises(ConfigError, match=r"outside the maze \"m1\"'s bounds"):
        _core.query_sonar(maze, [100.0], one, one, [0])
    with pytest.raises(ConfigError, match=r"doors_closed has 2 values for 1 poses"):
        _core.query_sonar(maze, one, one, one, [0, 0])
    with pytest.raises(ConfigError, match=r"expected shape \(1, 361\)"):
        _core.query_laser_fan(one, one, one, np.ones((1, 3)))
    with pytest.raises(ConfigError, match=r"every.*an integer in \[1, 361\]"):
        _core.query_laser_fan(one, one, one, np.ones((1, 361)), 0)
    with pytest.raises(ConfigError, match=r"ranges\[0, 2\] = -1"):
        _core.query_laser_fan(one, one, one, np.r_[1.0, 1.0, -1.0, np.ones(358)][None, :])
    with pytest.raises(ConfigError, match="expected shape"):
        _core.query_footprints(np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)))
    big = np.zeros(_core.MAX_QUERY_POSES + 1)
    with pytest.raises(ConfigError, match="more than the 100000 a query takes"):
        _core.query_doors_closed(maze, big, big, big)
    with pytest.raises(ConfigError, match="maze"):
        _core.query_laser("m1", one, one, one, [0])  # type: ignore[arg-type]


# -- frames, animations, the page ---------------------------------------------------------------


def test_frame_indices() -> None:
    t = np.arange(0, 1200, 0.5)
    rows = replay.frame_indices(t, 20.0, 10.0)
    assert rows[0] == 0 and rows[-1] == t.size - 1
    assert np.all(np.diff(rows)[:-1] == 4)  # 2 simulated seconds a frame
    assert rows.size == 601  # 0, 2, ..., 1198 s, then the last row
    assert replay.frame_indices(t[:1], 20.0, 10.0).tolist() == [0]
    with pytest.raises(ConfigError, match="fps must be a number in"):
        replay.frame_indices(t, 20.0, 0.0)


@pytest.mark.parametrize(
    ("speed", "fps", "match"),
    [
        (1e-9, 10.0, r"speed must be a number in \[0\.01, 100000\].*got 1e-09"),
        (float("nan"), 10.0, "speed must be a number in"),
        (float("inf"), 10.0, "speed must be a number in"),
        (1e6, 10.0, "speed must be a number in"),
        (20.0, 1e-300, r"fps must be a number in \[0\.1, 100\], got 1e-300"),
        (20.0, 101.0, "fps must be a number in"),
        (20.0, float("nan"), "fps must be a number in"),
        ("20", 10.0, "speed must be a number in"),
    ],
)
def test_rates_are_range_checked(speed: Any, fps: Any, match: str) -> None:
    """Speeds and frame rates outside their ranges are refused before anything is counted
    out (1e-9 once asked for 2.15 TiB of frame times; an fps of 1e-300 overflowed)."""
    with pytest.raises(ConfigError, match=match):
        replay.frame_indices(np.arange(0, 1200, 0.5), speed, fps)
    with pytest.raises(ConfigError, match=match):
        replay.check_rates(speed, fps)


def test_frame_count_is_bounded() -> None:
    """A speed in range that still makes more than MAX_FRAMES frames of the run is refused,
    naming the speed that fits; one frame fewer than the limit is made."""
    t = np.arange(0, 1200, 0.5)
    with pytest.raises(
        ConfigError, match=r"more than the 20000 an animation may have \(a speed of"
    ):
        replay.frame_indices(t, 0.5, 10.0)  # 23,981 frames
    fits = 1199.5 * 100.0 / (replay.MAX_FRAMES - 2)
    rows = replay.frame_indices(t, fits, 100.0)
    assert rows.size <= replay.MAX_FRAMES
    huge = np.array([0.0, 1e308])
    with pytest.raises(ConfigError, match="frames, more than"):
        replay.frame_indices(huge, 20.0, 10.0)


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
    # Self-contained: nothing fetched (no src / href attributes, no URL but the page's own).
    assert not re.search(r"\b(src|href)\s*=", html)
    assert "http://" not in html and "https://" not in html
    data = _page_data(out)
    assert data["title"] == "I_D <seed 1>"
    for name in ("t", "x", "y", "theta", "alpha", "executed", "presenting", "concentrations"):
        np.testing.assert_array_equal(
            _decode(data["columns"][name]).astype(float), np.asarray(id_log[name], float), name
        )
    derived = data["derived"]
    np.testing.assert_array_equal(_decode(derived["doors_closed"]), id_log["doors_passed"])
    np.testing.assert_array_equal(_decode(derived["seen"]) == 1, r.seen)
    np.testing.assert_allclose(_decode(derived["footprint"]), r.footprints, atol=1e-5)
    origins, ends = r.fan(np.arange(r.n), replay.PAGE_RAY_STEP)
    np.testing.assert_allclose(_decode(derived["fan_origin"]), origins, atol=1e-5)
    rays = _decode(derived["fan_mm"]) / 1000
    np.testing.assert_allclose(rays, ends - origins[:, None, :], atol=6e-4)
    # The maze as point lists, from the one reader.
    outlines = r.outlines
    assert len(data["maze"]["walls"]) == len(outlines.walls) > 0
    assert len(data["maze"]["obstacles"]) == len(outlines.polygons) + len(outlines.discs)
    for door, drawn in zip(outlines.doors, data["maze"]["doors"], strict=True):
        np.testing.assert_array_equal(np.asarray(drawn["marker"]), door.marker)
        np.testing.assert_array_equal(np.asarray(drawn["closing"]), door.closing)


HOSTILE = (
    "<img src=x onerror=document.title='pwned'>",
    "__DATA__</script><script>document.title='pwned'</script>",
    "<!--<script>",
    "a\u2028b\u2029c & d",
)


def test_page_holds_user_text_as_inert_data(tmp_path: Path, r8_log: dict[str, Any]) -> None:
    """User text (the title, the column names) is in the page once, as JSON that cannot end
    its <script> element or open a comment, and reads back whole; the page's only code is
    its own script, allowed by hash, and its only style its own."""
    extra = {name: np.zeros(len(r8_log["t"])) for name in HOSTILE}
    r = replay.load_replay({**r8_log, **extra}, maze=M1, title=" | ".join(HOSTILE))
    html = replay.write_page(r, tmp_path / "p.html").read_text(encoding="utf-8")
    assert html.count("<script") == 2 and html.count("</script>") == 2
    found = re.search(r'<script type="application/json" id="replay-data">(.*?)</script>', html)
    assert found is not None
    raw = found.group(1)
    # Nowhere else: not in the title element, not in the markup.
    rest = html.replace(raw, "")
    assert "__DATA__" not in rest and "pwned" not in rest and "<img" not in rest
    for ch in "<>&\u2028\u2029":
        assert ch not in raw, repr(ch)
    data = json.loads(raw)
    assert data["title"] == " | ".join(HOSTILE)
    assert set(HOSTILE) <= set(data["columns"])
    # The CSP allows the inline script and style by their hashes and nothing else.
    csp = re.search(r'<meta http-equiv="Content-Security-Policy" content="([^"]*)">', html)
    assert csp is not None
    policy = dict(d.strip().split(" ", 1) for d in csp.group(1).split(";"))
    assert policy["default-src"] == "'none'"
    script = re.findall(r"<script>(.*?)</script>", html, re.S)
    style = re.findall(r"<style>(.*?)</style>", html, re.S)
    assert len(script) == 1 and len(style) == 1
    for directive, text in (("script-src", script[0]), ("style-src", style[0])):
        digest = base64.b64encode(hashlib.sha256(text.encode()).digest()).decode()
        assert policy[directive] == f"'sha256-{digest}'", directive
    markup = html.replace(raw, "").replace(script[0], "").replace(style[0], "")
    assert not re.search(r"\son\w+\s*=", markup)  # no inline event handler attributes


def test_page_files_are_package_data() -> None:
    """The page's template, script and style are files of the package (so in the wheel),
    and the script holds no constant of the robot or its sensors."""
    from importlib import resources

    page = resources.files("idiorust.viz").joinpath("page")
    names = {p.name for p in page.iterdir()}
    assert {"replay.html", "replay.js", "replay.css"} <= names
    script = page.joinpath("replay.js").read_text(encoding="utf-8")
    assert "innerHTML" not in script and "outerHTML" not in script
    assert "insertAdjacentHTML" not in script and "document.write" not in script
    for constant in ("0.13", "0.44", "0.33", "0.04", "361", "laser_mount", "offset"):
        assert constant not in script, constant


def test_no_python_module_copies_the_simulator() -> None:
    """No module of the package keeps a copy of a constant of the robot or its sensors, or
    of their rules: each lives once, in idio-sim, and is asked of the native module."""
    package = Path(idiorust.__file__).parent
    copied = re.compile(
        r"FOOTPRINT_(LENGTH|WIDTH|OFFSET)|BODY_OFFSET|LASER_(MOUNT|SAMPLES|RANGE)|CAMERA_"
        r"(FOV|RANGE|COLUMNS)|DOOR_CLEARANCE|doors_closed_from_poses|laser_ranges\(|"
        r"camera_sees|footprint_corners|\b0\.13\b|\b0\.44\b|\b0\.33\b|-0\.04\b"
    )
    found = [
        f"{path.relative_to(package)}:{n}: {line.strip()}"
        for path in sorted(package.rglob("*.py"))
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if copied.search(line)
    ]
    assert found == []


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
