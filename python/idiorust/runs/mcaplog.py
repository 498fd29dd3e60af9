"""A run's log as an MCAP file with ROS 2 messages (docs/mcap.md): what ``idiorust run --log
run.mcap`` writes (:func:`write_mcap`) and what a replay reads back (:func:`read_mcap`).

The container is the ``mcap`` package's (the ``mcap`` extra); the messages are CDR as rosbag2
writes them (:mod:`idiorust.runs.ros2msg`), stamped in simulated time. The log holds the pose,
the command and the network state of each iteration; the laser's and the sonars' readings are
not logged, so they are the native module's noise-free readings at the logged poses
(``_core.query_laser``, ``_core.query_sonar``: the simulator's own sensors, as the replay
draws them), their geometry and limits from ``_core.sensor_models()``.
"""

from __future__ import annotations

import dataclasses
import io
import math
import struct
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any, Final

import numpy as np

from idiorust import _core
from idiorust.errors import ConfigError
from idiorust.runs import ros2msg
from idiorust.runs.ros2msg import NETWORK_STATE

__all__ = [
    "FRAMES",
    "MCAP_COLUMNS",
    "METADATA",
    "TOPICS",
    "mcap_topics",
    "read_mcap",
    "require_mcap",
    "write_mcap",
]

#: The coordinate frames: the maze's (the world), the robot's (its centre of rotation) and
#: the laser's; the sonars' are ``sonar_0`` ... ``sonar_7``.
FRAMES: Final = {"world": "odom", "robot": "base_link", "laser": "laser"}
#: Topic -> type of every topic but the sonars' (``/sonar/k``, ``sensor_msgs/msg/Range``).
TOPICS: Final = {
    "/odom": "nav_msgs/msg/Odometry",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/scan": "sensor_msgs/msg/LaserScan",
    "/network_state": NETWORK_STATE,
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
}
SONAR_TYPE: Final = "sensor_msgs/msg/Range"
#: The log's columns an MCAP file carries: the replay's and the command (a full log's).
MCAP_COLUMNS: Final = (
    "t",
    "x",
    "y",
    "theta",
    "presenting",
    "dominant",
    "alpha",
    "executed",
    "tau",
    "rl_verdict",
    "doors_passed",
    "linear",
    "angular",
)
#: The name of the metadata record holding the run's identity (maze, system, paratope, seed).
METADATA: Final = "idiorust.run"
_PROFILE: Final = "ros2"
_ANTIGENS: Final = len(_core.antigens())
_NS: Final = 1_000_000_000


def mcap_topics(sonars: int) -> dict[str, str]:
    """Every topic of a run's MCAP file and its type."""
    return {
        **TOPICS,
        **{f"/sonar/{k}": SONAR_TYPE for k in range(sonars)},
    }


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // _NS, "nanosec": ns % _NS}


def _header(ns: int, frame: str) -> dict[str, Any]:
    return {"stamp": _stamp(ns), "frame_id": frame}


def _yaw(theta: float) -> dict[str, float]:
    half = theta / 2.0
    return {"x": 0.0, "y": 0.0, "z": math.sin(half), "w": math.cos(half)}


def _vector(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> dict[str, float]:
    return {"x": x, "y": y, "z": z}


def _transform(ns: int, parent: str, child: str, x: float, y: float, yaw: float) -> Any:
    return {
        "header": _header(ns, parent),
        "child_frame_id": child,
        "transform": {"translation": _vector(x, y), "rotation": _yaw(yaw)},
    }


def _nanoseconds(t: np.ndarray) -> list[int]:
    # Simulated seconds to whole nanoseconds (exact for the control interval's multiples).
    return [round(float(s) * _NS) for s in t]


def require_mcap(where: object) -> None:
    """A ``ConfigError`` naming ``where`` unless the mcap package (the ``mcap`` extra) that
    :func:`write_mcap` writes with can be imported: callers that write many logs ask before
    their runs start."""
    try:
        import mcap.writer  # noqa: F401
    except ImportError:
        raise ConfigError(
            f"{where}: an MCAP log needs the mcap package: pip install idiorust[mcap]"
        ) from None


def write_mcap(
    log: Mapping[str, np.ndarray],
    path: Path,
    maze: _core.Maze,
    identity: Mapping[str, object] | None = None,
) -> None:
    """Write a full log of a run on ``maze`` as MCAP (ROS 2 profile, CDR messages).
    ``identity`` (maze, system, paratope, seed) goes into the file's metadata."""
    require_mcap(path)
    from mcap.writer import Writer

    missing = [c for c in MCAP_COLUMNS if log.get(c) is None]
    if missing:
        raise ConfigError(
            f"{path}: an MCAP log needs a full log with the command (--log-level full): no "
            f"column {', '.join(missing)}"
        )
    x, y, theta = (np.asarray(log[c], dtype=np.float64) for c in ("x", "y", "theta"))
    closed = np.asarray(log["doors_passed"], dtype=np.int64)
    models = _core.sensor_models()
    laser, sonar = models["laser"], models["sonar"]
    scans = _core.query_laser(maze, x, y, theta, closed)
    sonars = _core.query_sonar(maze, x, y, theta, closed)
    stamps = _nanoseconds(np.asarray(log["t"]))
    concentrations = log.get("concentrations")
    presenting = np.asarray(log["presenting"], dtype=np.uint8)
    bits = (presenting[:, None] >> np.arange(_ANTIGENS, dtype=np.uint8)) & 1
    robot, world = FRAMES["robot"], FRAMES["world"]
    with path.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile=_PROFILE, library=f"idiorust {_core.__version__}")
        schemas: dict[str, int] = {}
        channels: dict[str, int] = {}
        types = mcap_topics(int(sonar["count"]))
        for topic, type_ in types.items():
            if type_ not in schemas:
                schemas[type_] = writer.register_schema(
                    name=type_, encoding="ros2msg", data=ros2msg.definition(type_).encode()
                )
            channels[topic] = writer.register_channel(
                topic=topic, message_encoding="cdr", schema_id=schemas[type_]
            )
        meta = {k: str(v) for k, v in (identity or {}).items()}
        writer.add_metadata(METADATA, {**meta, "rows": str(len(stamps))})

        def put(topic: str, ns: int, row: int, message: Mapping[str, Any]) -> None:
            data = ros2msg.encode(types[topic], message)
            writer.add_message(
                channels[topic], log_time=ns, data=data, publish_time=ns, sequence=row
            )

        start = stamps[0] if stamps else 0
        mounts = [
            _transform(start, robot, FRAMES["laser"], float(laser["mount_x"]), 0.0, 0.0),
            *(
                _transform(start, robot, f"sonar_{k}", mx, my, heading)
                for k, (mx, my, heading) in enumerate(sonar["mounts"])
            ),
        ]
        put("/tf_static", start, 0, {"transforms": mounts})
        zeros = np.zeros(36)
        for i, ns in enumerate(stamps):
            xi, yi, ti = float(x[i]), float(y[i]), float(theta[i])
            linear, angular = float(log["linear"][i]), float(log["angular"][i])
            twist = {"linear": _vector(linear), "angular": _vector(z=angular)}
            put("/tf", ns, i, {"transforms": [_transform(ns, world, robot, xi, yi, ti)]})
            put(
                "/odom",
                ns,
                i,
                {
                    "header": _header(ns, world),
                    "child_frame_id": robot,
                    "pose": {
                        "pose": {"position": _vector(xi, yi), "orientation": _yaw(ti)},
                        "covariance": zeros,
                    },
                    "twist": {"twist": twist, "covariance": zeros},
                },
            )
            put("/cmd_vel", ns, i, twist)
            put(
                "/scan",
                ns,
                i,
                {
                    "header": _header(ns, FRAMES["laser"]),
                    "angle_min": laser["angle_min"],
                    "angle_max": laser["angle_max"],
                    "angle_increment": laser["angle_increment"],
                    "time_increment": 0.0,
                    "scan_time": 0.0,
                    "range_min": laser["range_min"],
                    "range_max": laser["range_max"],
                    "ranges": scans[i],
                    "intensities": np.zeros(0, dtype=np.float32),
                },
            )
            for k in range(int(sonar["count"])):
                put(
                    f"/sonar/{k}",
                    ns,
                    i,
                    {
                        "header": _header(ns, f"sonar_{k}"),
                        "radiation_type": 0,
                        "field_of_view": sonar["field_of_view"],
                        "min_range": sonar["range_min"],
                        "max_range": sonar["range_max"],
                        "range": float(sonars[i, k]),
                    },
                )
            put(
                "/network_state",
                ns,
                i,
                {
                    "header": _header(ns, robot),
                    "presenting": bits[i].astype(bool),
                    "dominant": int(log["dominant"][i]),
                    "alpha": int(log["alpha"][i]),
                    "executed": int(log["executed"][i]),
                    "concentrations": (
                        np.zeros(0) if concentrations is None else concentrations[i]
                    ),
                    "tau": float(log["tau"][i]),
                    "rl_verdict": int(log["rl_verdict"][i]),
                    "doors_passed": int(log["doors_passed"][i]),
                },
            )
        writer.finish()  # type: ignore[no-untyped-call]


class _ChunkError(ValueError):
    """A chunk that does not open into the bytes it declares."""


def _unpacked(compression: str, data: bytes, size: int) -> bytes:
    """A chunk's records, decompressed to at most one byte past its declared ``size``: a
    frame that says it holds more (or a stream with no size of its own) is never inflated
    past that, and one that does not decompress is refused."""
    try:
        if compression == "":
            out = data
        elif compression == "zstd":
            import zstandard

            with zstandard.ZstdDecompressor().stream_reader(io.BytesIO(data)) as stream:
                out = stream.read(size + 1)
        elif compression == "lz4":
            import lz4.frame  # type: ignore[import-untyped]

            out = lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=size + 1)
        else:
            raise _ChunkError("a chunk of an unknown compression")
    except _ChunkError:
        raise
    except Exception:  # zstandard.ZstdError, lz4's RuntimeError: a corrupt stream
        raise _ChunkError("a chunk does not decompress") from None
    if len(out) != size:
        raise _ChunkError("a chunk does not hold the bytes it declares")
    return bytes(out)


def _records(path: Path, limit: int) -> Iterator[Any]:
    """The file's records in order, chunks opened (their declared sizes checked against
    ``limit`` together first, then each decompressed no further than it declares)."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader, breakup_chunk

    total = 0
    with path.open("rb") as stream:
        reader = StreamReader(stream, emit_chunks=True, validate_crcs=True, record_size_limit=limit)
        for record in reader.records:
            if isinstance(record, Chunk):
                total += record.uncompressed_size
                if total > limit:
                    raise ValueError(f"its chunks hold more than {limit} bytes")
                data = _unpacked(record.compression, record.data, record.uncompressed_size)
                plain = dataclasses.replace(record, compression="", data=data)
                yield from breakup_chunk(plain, validate_crc=True)
            else:
                yield record


def read_mcap(
    path: Path, *, limit: int, max_rows: int
) -> tuple[dict[str, np.ndarray | None], dict[str, str]]:
    """The log columns (:data:`MCAP_COLUMNS` and ``concentrations``) and the identity of an
    MCAP file :func:`write_mcap` wrote. A file that is not one (not MCAP, truncated, another
    profile, schema or encoding) is a ``ConfigError`` naming it."""
    try:
        from mcap.exceptions import EndOfFile, InvalidMagic, McapError
        from mcap.records import Channel, Header, Message, Metadata, Schema
    except ImportError:
        raise ConfigError(
            f"replay: reading {path} needs the mcap package: pip install idiorust[mcap]"
        ) from None

    def bad(reason: str) -> ConfigError:
        return ConfigError(f"replay: {path} is not a readable .mcap log ({reason:.200})")

    known = mcap_topics(int(_core.sensor_models()["sonar"]["count"]))
    schemas: dict[int, str] = {}
    topics: dict[int, str] = {}
    # The replay's columns are on these; the sensors' topics are the native queries' answers
    # (a replay asks the native module again) and are not decoded.
    read = ("/odom", "/cmd_vel", "/network_state")
    rows: dict[str, list[dict[str, Any]]] = {topic: [] for topic in read}
    times: dict[str, list[int]] = {topic: [] for topic in read}
    identity: dict[str, str] = {}
    try:
        for record in _records(path, limit):
            if isinstance(record, Header) and record.profile != _PROFILE:
                raise bad(f"not the {_PROFILE!r} profile")
            elif isinstance(record, Schema):
                if record.name not in ros2msg.MESSAGES or record.encoding != "ros2msg":
                    raise bad("a schema that is not one of idiorust's messages")
                if record.data.decode() != ros2msg.definition(record.name):
                    raise bad(f"the schema {record.name} is not idiorust's")
                schemas[record.id] = record.name
            elif isinstance(record, Channel):
                type_ = known.get(record.topic)
                if type_ is None or schemas.get(record.schema_id) != type_:
                    raise bad("a topic that is not one of idiorust's")
                if record.message_encoding != "cdr":
                    raise bad(f"topic {record.topic} is not CDR")
                topics[record.id] = record.topic
            elif isinstance(record, Message):
                topic = topics.get(record.channel_id)
                if topic is None:
                    raise bad(f"a message on channel {record.channel_id} before its channel")
                if topic not in rows:
                    continue
                if len(rows[topic]) >= max_rows:
                    raise bad(f"more than the {max_rows} rows a replay takes")
                rows[topic].append(ros2msg.decode(known[topic], record.data))
                times[topic].append(record.log_time)
            elif isinstance(record, Metadata) and record.name == METADATA:
                identity = dict(record.metadata)
    except ConfigError as exc:
        if str(exc).startswith("replay:"):
            raise
        raise bad(str(exc)) from None
    except _ChunkError as exc:
        raise bad(str(exc)) from None
    except (EndOfFile, EOFError, struct.error):
        raise bad("it ends early: truncated, or no MCAP file") from None
    except InvalidMagic:
        raise bad("no MCAP magic: not an MCAP file") from None
    except (McapError, ValueError, OSError, KeyError, UnicodeDecodeError) as exc:
        reason = " ".join(str(exc).split())
        name = type(exc).__name__
        raise bad(f"{name}: {reason}" if reason and reason != name else name) from None
    for topic in read:
        if len(rows[topic]) != len(rows["/odom"]) or times[topic] != times["/odom"]:
            raise bad(f"{topic} does not have one message per iteration")
    if not rows["/odom"]:
        raise bad("no iteration")
    identity.pop("rows", None)
    return _columns(rows, times["/odom"], bad), identity


def _columns(
    rows: Mapping[str, list[dict[str, Any]]], stamps: list[int], bad: Callable[[str], Exception]
) -> dict[str, np.ndarray | None]:
    odom, command, state = rows["/odom"], rows["/cmd_vel"], rows["/network_state"]
    pose = [m["pose"]["pose"] for m in odom]
    quaternion = np.array([(p["orientation"]["z"], p["orientation"]["w"]) for p in pose])
    presenting = np.array([m["presenting"] for m in state], dtype=np.uint8)
    weights = (1 << np.arange(_ANTIGENS)).astype(np.uint8)
    concentrations = [m["concentrations"] for m in state]
    widths = {len(c) for c in concentrations}
    columns: dict[str, np.ndarray | None] = {
        "t": np.array(stamps, dtype=np.float64) / _NS,
        "x": np.array([p["position"]["x"] for p in pose], dtype=np.float64),
        "y": np.array([p["position"]["y"] for p in pose], dtype=np.float64),
        "theta": 2.0 * np.arctan2(quaternion[:, 0], quaternion[:, 1]),
        "presenting": (presenting * weights).sum(axis=1).astype(np.uint8),
        "dominant": np.array([m["dominant"] for m in state], dtype=np.uint8),
        "alpha": np.array([m["alpha"] for m in state], dtype=np.uint8),
        "executed": np.array([m["executed"] for m in state], dtype=np.uint8),
        "tau": np.array([m["tau"] for m in state], dtype=np.float64),
        "concentrations": (
            np.stack(concentrations) if widths != {0} and len(widths) == 1 else None
        ),
        "rl_verdict": np.array([m["rl_verdict"] for m in state], dtype=np.int8),
        "doors_passed": np.array([m["doors_passed"] for m in state], dtype=np.uint16),
        "linear": np.array([m["linear"]["x"] for m in command], dtype=np.float64),
        "angular": np.array([m["angular"]["z"] for m in command], dtype=np.float64),
    }
    if len(widths) > 1:
        raise bad("the concentrations differ in length from row to row")
    return columns
