"""MCAP logs (docs/mcap.md): a run's MCAP file read back by two independent readers (rosbags'
AnyReader with the definitions registered from the file's schemas, and the mcap package with
mcap_ros2's decoder) holds every value of the native log; CDR is byte for byte what rosbags
writes; replays read it back; a bad file is a one-line error."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import idiorust
from helpers import run_cli
from idiorust import _core
from idiorust.errors import ConfigError
from idiorust.runs import logfile, ros2msg
from idiorust.viz import replay
from optional import require

require("mcap")
require("mcap_ros2")
require("rosbags")

from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402

from idiorust.runs import mcaplog  # noqa: E402

SONARS = _core.sensor_models()["sonar"]["count"]
#: topic -> [(log time ns, publish time ns, message)]
Messages = dict[str, list[tuple[int, int, Any]]]


@pytest.fixture(scope="module")
def maze() -> idiorust.Maze:
    return idiorust.Maze.load("m1")


@pytest.fixture(scope="module")
def native(maze: idiorust.Maze) -> dict[str, np.ndarray]:
    """I_D's full log of 60 s on M1 (doors passed, the command varied)."""
    result = idiorust.run(idiorust.RunSpec(maze, "ID", "D1", 1, t_max=60.0, log="full"))
    assert result.log is not None
    return {k: v for k, v in dict(result.log).items() if v is not None}


@pytest.fixture(scope="module")
def written(
    tmp_path_factory: pytest.TempPathFactory, native: dict[str, np.ndarray], maze: idiorust.Maze
) -> Path:
    path = tmp_path_factory.mktemp("mcap") / "run.mcap"
    identity = {"maze": "m1", "system": "ID", "paratope": "D1", "seed": 1}
    logfile.write_log(native, path, maze=maze, identity=identity)
    return path


def rosbags_messages(path: Path) -> Messages:
    out: Messages = defaultdict(list)
    with AnyReader([path]) as reader:
        for connection, stamp, raw in reader.messages():
            message = reader.deserialize(raw, connection.msgtype)
            out[connection.topic].append((stamp, stamp, message))
            # An independent CDR writer gives the same bytes.
            again = reader.typestore.serialize_cdr(message, connection.msgtype)
            assert bytes(again) == bytes(raw), connection.topic
        types = {c.topic: c.msgtype for c in reader.connections}
    assert types == mcaplog.mcap_topics(SONARS)
    return out


def mcap_messages(path: Path) -> Messages:
    out: Messages = defaultdict(list)
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema is not None and schema.encoding == "ros2msg"
            assert channel.message_encoding == "cdr"
            assert schema.name == mcaplog.mcap_topics(SONARS)[channel.topic]
            out[channel.topic].append((message.log_time, message.publish_time, decoded))
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    assert metadata[mcaplog.METADATA]["maze"] == "m1"
    assert metadata[mcaplog.METADATA]["rows"] == str(len(out["/odom"]))
    return out


def f32(values: Any) -> np.ndarray:
    return np.asarray(values, dtype=np.float32)


def check_stamp(header: Any, ns: int, frame: str) -> None:
    assert (header.stamp.sec, header.stamp.nanosec) == divmod(ns, 10**9)
    assert header.frame_id == frame


def check_yaw(q: Any, theta: float) -> None:
    assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, math.sin(theta / 2), math.cos(theta / 2))


def check_messages(messages: Messages, log: Mapping[str, np.ndarray], maze: idiorust.Maze) -> None:
    """Every message against the native log: float64 fields exactly, float32 fields as the
    native values cast to float32, the stamps the simulated time in ns."""
    n = len(log["t"])
    stamps = [round(float(t) * 1e9) for t in log["t"]]
    assert set(messages) == set(mcaplog.mcap_topics(SONARS))
    for topic, rows in messages.items():
        expected = [stamps[0]] if topic == "/tf_static" else stamps
        assert [r[0] for r in rows] == expected, topic
        assert [r[1] for r in rows] == expected, topic
    x, y, theta = log["x"], log["y"], log["theta"]
    models = _core.sensor_models()
    laser, sonar = models["laser"], models["sonar"]
    closed = log["doors_passed"]
    scans = _core.query_laser(maze, x, y, theta, closed)
    ranges = _core.query_sonar(maze, x, y, theta, closed)
    for i in range(n):
        ns = stamps[i]
        (_, _, odom) = messages["/odom"][i]
        check_stamp(odom.header, ns, "odom")
        assert odom.child_frame_id == "base_link"
        p = odom.pose.pose
        assert (p.position.x, p.position.y, p.position.z) == (x[i], y[i], 0.0)
        check_yaw(p.orientation, float(theta[i]))
        assert not np.any(np.asarray(odom.pose.covariance))
        for twist in (odom.twist.twist, messages["/cmd_vel"][i][2]):
            assert (twist.linear.x, twist.linear.y, twist.linear.z) == (log["linear"][i], 0, 0)
            assert (twist.angular.x, twist.angular.y) == (0.0, 0.0)
            assert twist.angular.z == log["angular"][i]
        (_, _, scan) = messages["/scan"][i]
        check_stamp(scan.header, ns, "laser")
        for name in ("angle_min", "angle_max", "angle_increment", "range_min", "range_max"):
            assert f32(getattr(scan, name)) == f32(laser[name]), name
        assert (scan.time_increment, scan.scan_time) == (0.0, 0.0)
        np.testing.assert_array_equal(f32(scan.ranges), scans[i])
        assert len(scan.intensities) == 0
        for k in range(SONARS):
            (_, _, r) = messages[f"/sonar/{k}"][i]
            check_stamp(r.header, ns, f"sonar_{k}")
            assert r.radiation_type == 0
            assert f32(r.range) == f32(ranges[i, k])
            assert f32(r.min_range) == f32(sonar["range_min"])
            assert f32(r.max_range) == f32(sonar["range_max"])
            assert f32(r.field_of_view) == f32(sonar["field_of_view"])
        (_, _, state) = messages["/network_state"][i]
        check_stamp(state.header, ns, "base_link")
        bits = [bool(int(log["presenting"][i]) >> k & 1) for k in range(8)]
        assert [bool(b) for b in state.presenting] == bits
        for name in ("dominant", "alpha", "executed", "rl_verdict", "doors_passed"):
            assert getattr(state, name) == log[name][i], name
        np.testing.assert_array_equal(state.tau, log["tau"][i])  # NaN at the first row
        np.testing.assert_array_equal(np.asarray(state.concentrations), log["concentrations"][i])
        (_, _, tf) = messages["/tf"][i]
        (t,) = tf.transforms
        check_stamp(t.header, ns, "odom")
        assert t.child_frame_id == "base_link"
        assert (t.transform.translation.x, t.transform.translation.y) == (x[i], y[i])
        check_yaw(t.transform.rotation, float(theta[i]))
    ((_, _, static),) = messages["/tf_static"]
    mounts = {t.child_frame_id: t.transform for t in static.transforms}
    assert set(mounts) == {"laser", *(f"sonar_{k}" for k in range(SONARS))}
    assert {t.header.frame_id for t in static.transforms} == {"base_link"}
    assert mounts["laser"].translation.x == laser["mount_x"]
    for k, (mx, my, heading) in enumerate(sonar["mounts"]):
        m = mounts[f"sonar_{k}"]
        assert (m.translation.x, m.translation.y) == (mx, my)
        check_yaw(m.rotation, heading)


def test_the_run_exercises_what_is_compared(native: dict[str, np.ndarray]) -> None:
    """The run passes a door, turns both ways, presents several antigens and has sonar and
    laser hits: a wrong field shows."""
    assert native["doors_passed"].max() >= 1
    assert native["angular"].min() < 0 < native["angular"].max()
    assert len(np.unique(native["presenting"])) > 2
    assert np.isnan(native["tau"][0]) and np.isfinite(native["tau"][1:]).all()
    assert (native["t"] * 2 == np.arange(len(native["t"]))).all()


@pytest.mark.parametrize("reader", [rosbags_messages, mcap_messages], ids=["rosbags", "mcap"])
def test_readers_see_every_value_of_the_log(
    written: Path,
    native: dict[str, np.ndarray],
    maze: idiorust.Maze,
    reader: Callable[[Path], Messages],
) -> None:
    check_messages(reader(written), native, maze)


def test_replay_reads_the_log_back(written: Path, native: dict[str, np.ndarray]) -> None:
    columns, identity = logfile.read_log_identity(written)
    assert identity == {"maze": "m1", "system": "ID", "paratope": "D1", "seed": "1"}
    assert set(columns) == {*mcaplog.MCAP_COLUMNS, "concentrations"}
    for name, values in columns.items():
        assert values is not None
        assert values.dtype == native[name].dtype, name
        if name == "theta":
            # From the quaternion: within an ulp or two of the heading.
            np.testing.assert_allclose(values, native[name], rtol=0, atol=1e-15)
        else:
            np.testing.assert_array_equal(values, native[name], err_msg=name)
    loaded = replay.load_replay(written)  # the maze from the file's metadata
    direct = replay.load_replay(native, maze="m1")
    assert loaded.title == "m1 ID D1 seed 1"
    assert loaded.doors_source == "log"
    np.testing.assert_array_equal(loaded.laser, direct.laser)
    np.testing.assert_array_equal(loaded.seen, direct.seen)


def test_cdr_alignment_by_hand() -> None:
    """An Odometry's bytes: the 4-byte header, a string's count with its NUL, float64s aligned
    to 8 from the end of the header."""
    zero = {"x": 0.0, "y": 0.0, "z": 0.0}
    message = {
        "header": {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": "odom"},
        "child_frame_id": "base",
        "pose": {
            "pose": {"position": {**zero, "x": 1.5}, "orientation": {**zero, "w": 1.0}},
            "covariance": np.zeros(36),
        },
        "twist": {"twist": {"linear": zero, "angular": zero}, "covariance": np.zeros(36)},
    }
    data = ros2msg.encode("nav_msgs/msg/Odometry", message)
    head = (
        b"\x00\x01\x00\x00"
        + (1).to_bytes(4, "little")
        + (2).to_bytes(4, "little")
        + (5).to_bytes(4, "little")
        + b"odom\x00"
        + b"\x00\x00\x00"  # to 4: the next count
        + (5).to_bytes(4, "little")
        + b"base\x00"
        + b"\x00\x00\x00"  # to 8 (offset 32 after the header)
        + np.float64(1.5).tobytes()
    )
    assert data[: len(head)] == head
    assert len(data) == 4 + 32 + 7 * 8 + 36 * 8 + 6 * 8 + 36 * 8
    assert ros2msg.decode("nav_msgs/msg/Odometry", data)["pose"]["pose"]["position"]["x"] == 1.5


def test_definitions_carry_their_dependencies() -> None:
    text = ros2msg.definition("nav_msgs/msg/Odometry")
    assert text.startswith("std_msgs/Header header\nstring child_frame_id\n")
    blocks = text.split("=" * 80 + "\n")[1:]
    names = [b.split("\n", 1)[0] for b in blocks]
    assert names == [
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
        "MSG: geometry_msgs/PoseWithCovariance",
        "MSG: geometry_msgs/Pose",
        "MSG: geometry_msgs/Point",
        "MSG: geometry_msgs/Quaternion",
        "MSG: geometry_msgs/TwistWithCovariance",
        "MSG: geometry_msgs/Twist",
        "MSG: geometry_msgs/Vector3",
    ]
    assert "uint8 ULTRASOUND=0\n" in ros2msg.definition("sensor_msgs/msg/Range")


def test_cli_writes_and_replays_mcap(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log, npz, page = tmp_path / "run.mcap", tmp_path / "run.npz", tmp_path / "run.html"
    argv = ["run", "--system", "R8", "--maze", "m1", "--seed", "2", "--t-max", "20"]
    assert run_cli([*argv, "--log", str(log)], capsys)[0] == 0
    assert run_cli([*argv, "--log", str(npz), "--log-level", "full"], capsys)[0] == 0
    columns = logfile.read_log(log)
    full = logfile.read_log(npz)
    assert columns["concentrations"] is None  # R8 has no network
    for name in mcaplog.MCAP_COLUMNS:
        if name != "theta":
            np.testing.assert_array_equal(columns[name], full[name], err_msg=name)
    code, out, err = run_cli(["replay", str(log), "--out", str(page)], capsys)
    assert (code, out.strip()) == (0, str(page)), err
    assert "R8 D1 seed 2" in page.read_text()
    code, _, err = run_cli([*argv, "--log", str(log), "--log-level", "basic"], capsys)
    assert code == 2 and "needs the full log" in err
    code, _, err = run_cli([*argv, "--replay", str(tmp_path / "x.mcap")], capsys)
    assert code == 2 and "write it with --log run.mcap" in err


def test_a_run_from_a_start_given_logs_and_replays_from_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A Stage world whose robot overlaps the geometry has no start: the run's ``--start``
    goes into the MCAP's identity, and the replay (and an export of it) reads it back."""
    from test_stage_import import OVERLAPPING

    world = tmp_path / "tight.world"
    world.write_text(OVERLAPPING)
    log, page, again = tmp_path / "run.mcap", tmp_path / "run.html", tmp_path / "again.mcap"
    argv = ["run", "--system", "R8", "--maze", str(world), "--t-max", "5", "--start", "-3", "-3"]
    code, _, err = run_cli([*argv, "0.5", "--log", str(log)], capsys)
    assert code == 0, err
    _, identity = logfile.read_log_identity(log)
    assert identity["start"] == "-3.0 -3.0 0.5" and identity["maze"] == str(world)
    code, _, err = run_cli(["replay", str(log), "--out", str(page)], capsys)
    assert code == 0, err
    # Without the start a replay of that maze is refused in one line; --start gives one.
    npz = tmp_path / "run.npz"
    assert run_cli([*argv, "0.5", "--log", str(npz), "--log-level", "full"], capsys)[0] == 0
    bare = ["replay", str(npz), "--maze", str(world), "--out", str(again)]
    code, _, err = run_cli(bare, capsys)
    assert code == 1 and "pass --start X Y HEADING" in err and err.count("\n") == 1
    code, _, err = run_cli([*bare, "--start", "-3", "-3", "0.5"], capsys)
    assert code == 0, err
    # The export names the maze and the start it was drawn with, so it replays alone.
    _, exported = logfile.read_log_identity(again)
    assert (exported["maze"], exported["start"]) == (str(world), "-3.0 -3.0 0.5")
    assert run_cli(["replay", str(again), "--out", str(page)], capsys)[0] == 0


def test_an_export_names_the_maze_it_was_given(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    npz, out = tmp_path / "run.npz", tmp_path / "run.mcap"
    argv = ["run", "--system", "R8", "--maze", "m1", "--t-max", "10", "--log", str(npz)]
    assert run_cli([*argv, "--log-level", "full"], capsys)[0] == 0
    code, _, err = run_cli(["replay", str(npz), "--maze", "m1", "--out", str(out)], capsys)
    assert code == 0, err
    assert logfile.read_log_identity(out)[1]["maze"] == "m1"
    code, _, err = run_cli(["replay", str(out), "--out", str(tmp_path / "r.html")], capsys)
    assert code == 0, err


def test_sensor_models_match_the_queries(
    native: dict[str, np.ndarray], maze: idiorust.Maze
) -> None:
    """The constants the messages carry describe what the queries return."""
    models = _core.sensor_models()
    laser, sonar = models["laser"], models["sonar"]
    x, y, theta, closed = (native[c] for c in ("x", "y", "theta", "doors_passed"))
    scans = _core.query_laser(maze, x, y, theta, closed)
    ranges = _core.query_sonar(maze, x, y, theta, closed)
    assert scans.shape == (len(x), laser["samples"]) and ranges.shape == (len(x), sonar["count"])
    step = laser["angle_increment"] * (laser["samples"] - 1)
    assert math.isclose(laser["angle_min"] + step, laser["angle_max"], abs_tol=1e-12)
    assert math.isclose(laser["angle_max"] - laser["angle_min"], laser["fov"], abs_tol=1e-12)
    assert laser["range_min"] <= scans.min() < scans.max() == np.float32(laser["range_max"])
    assert sonar["range_min"] <= ranges.min() < ranges.max() <= sonar["range_max"]
    assert len(sonar["mounts"]) == sonar["count"]


def test_a_log_dataset_run_exports_to_mcap(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], native: dict[str, np.ndarray]
) -> None:
    """A study's logged run (a run of a log dataset) becomes an MCAP file through
    ``idiorust replay DATASET --key K --out run.mcap``."""
    from idiorust.runs.logstore import LogDataset

    dataset = LogDataset(tmp_path / "logs")
    identity = {
        "key": "k1",
        "world": "M1",
        "maze": "m1",
        "system": "ID",
        "paratope": "D1",
        "replicate": 0,
        "seed": 1,
    }
    dataset.write([(identity, native)])
    out = tmp_path / "k1.mcap"
    code, _, err = run_cli(["replay", str(tmp_path / "logs"), "--out", str(out)], capsys)
    assert code == 0, err
    columns, meta = logfile.read_log_identity(out)
    assert meta["key"] == "k1" and meta["system"] == "ID"
    np.testing.assert_array_equal(columns["x"], native["x"])
    np.testing.assert_array_equal(columns["concentrations"], native["concentrations"])


def test_a_basic_log_is_no_mcap_log(
    tmp_path: Path, native: dict[str, np.ndarray], maze: idiorust.Maze
) -> None:
    basic = {k: native[k] for k in ("t", "x", "y", "theta", "presenting", "dominant")}
    with pytest.raises(ConfigError, match="needs a full log with the command"):
        logfile.write_log(basic, tmp_path / "b.mcap", maze=maze)
    with pytest.raises(ConfigError, match="needs the run's maze"):
        logfile.write_log(native, tmp_path / "b.mcap")


def other_profile(path: Path) -> None:
    from mcap.writer import Writer

    with path.open("wb") as f:
        w = Writer(f)
        w.start(profile="", library="x")
        w.finish()


def bad_files(good: bytes) -> dict[str, tuple[Callable[[Path], object], str]]:
    """Each bad file: how it is made, and what its error says."""

    def flipped(path: Path) -> None:
        data = bytearray(good)
        data[len(data) // 3] ^= 0xFF
        path.write_bytes(bytes(data))

    def cut(size: int) -> Callable[[Path], object]:
        return lambda p: p.write_bytes(good[:size])

    def chunk_declared(size: int, corrupt: bool = False) -> Callable[[Path], object]:
        """The file with its first chunk's declared uncompressed size set to ``size`` (its
        zstd frame, which names its own size, then holds more than declared), or with the
        frame's header byte flipped (``corrupt``)."""

        def make(path: Path) -> None:
            data = bytearray(good)
            at = 8  # past the magic: records are opcode (1), length (8), body
            while data[at] != 0x06:  # the first Chunk record
                at += 9 + int.from_bytes(data[at + 1 : at + 9], "little")
            body = at + 9
            if corrupt:
                frame = data.index(b"\x28\xb5\x2f\xfd", body)
                data[frame + 4] ^= 0xFF
            else:
                data[body + 16 : body + 24] = size.to_bytes(8, "little")
            path.write_bytes(bytes(data))

        return make

    ends = "it ends early"
    return {
        "truncated": (cut(len(good) // 2), ends),
        "no footer": (cut(len(good) - 10), ends),
        "header only": (cut(40), ends),
        "three bytes": (cut(3), ends),
        "not mcap": (lambda p: p.write_text("stamp,x,y\n0,1,2\n"), "not an MCAP file"),
        "empty": (cut(0), "is empty"),
        "a directory": (lambda p: p.mkdir(), "is a directory"),
        "another profile": (other_profile, "not the 'ros2' profile"),
        "a chunk larger than it declares": (chunk_declared(10), "bytes it declares"),
        "a chunk that does not decompress": (chunk_declared(0, corrupt=True), "not decompress"),
        "a changed byte": (flipped, "crc validation failed"),
    }


@pytest.mark.parametrize("case", list(bad_files(b"")))
def test_bad_mcap_files_are_one_line_errors(
    case: str, written: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.mcap"
    make, message = bad_files(written.read_bytes())[case]
    make(path)
    code, out, err = run_cli(["replay", str(path), "--out", str(tmp_path / "r.html")], capsys)
    assert code == 1 and out == "", (code, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and message in lines[0], err
    assert "Traceback" not in err and "stamp,x,y" not in err
    assert not (tmp_path / "r.html").exists()
