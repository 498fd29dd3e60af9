"""ROS 2 message definitions and their CDR encoding: the one home of the schemas a run's MCAP
log carries (docs/mcap.md).

A message type is a tuple of fields ``(type, name)``: ``type`` a primitive (``bool``,
``uint8`` ... ``float64``, ``string``), another message's full name (``std_msgs/msg/Header``),
either followed by ``[]`` (a sequence) or ``[N]`` (a fixed array). :func:`definition` is the
type's ``ros2msg`` text as rosbag2 stores it in an MCAP schema (the type's own lines, then each
type it depends on, first use first, after a line of 80 ``=`` and ``MSG: pkg/Name``).
:func:`encode` and :func:`decode` are CDR as ROS 2 writes it: the 4-byte encapsulation header
``00 01 00 00`` (little-endian plain CDR), each primitive aligned to its size counted from
the end of the header, strings and sequences as a ``uint32`` count first (a string's count
includes its NUL). A primitive array is a numpy array (decoded: read-only, little-endian).
"""

from __future__ import annotations

import re
import struct
from collections.abc import Mapping
from typing import Any, Final

import numpy as np

from idiorust import _core
from idiorust.errors import ConfigError

__all__ = ["CDR_HEADER", "MESSAGES", "NETWORK_STATE", "decode", "definition", "encode"]

#: Little-endian plain CDR (the encapsulation ROS 2's middlewares write).
CDR_HEADER: Final = b"\x00\x01\x00\x00"

#: The message this project defines: one control iteration's network state.
NETWORK_STATE: Final = "idiorust_msgs/msg/NetworkState"

_PRIMITIVES: Final[dict[str, str]] = {
    "bool": "?",
    "int8": "b",
    "uint8": "B",
    "int16": "h",
    "uint16": "H",
    "int32": "i",
    "uint32": "I",
    "int64": "q",
    "uint64": "Q",
    "float32": "f",
    "float64": "d",
}
_NUMPY: Final[dict[str, str]] = {
    "bool": "?",
    "int8": "i1",
    "uint8": "u1",
    "int16": "<i2",
    "uint16": "<u2",
    "int32": "<i4",
    "uint32": "<u4",
    "int64": "<i8",
    "uint64": "<u8",
    "float32": "<f4",
    "float64": "<f8",
}
_ARRAY: Final = re.compile(r"^(?P<base>[^\[\]]+)(\[(?P<size>\d*)\])?$")

Fields = tuple[tuple[str, str], ...]

#: Every type a run's MCAP log uses: its fields, and its constants' lines (not encoded).
MESSAGES: Final[dict[str, tuple[Fields, tuple[str, ...]]]] = {
    "builtin_interfaces/msg/Time": ((("int32", "sec"), ("uint32", "nanosec")), ()),
    "std_msgs/msg/Header": (
        (("builtin_interfaces/msg/Time", "stamp"), ("string", "frame_id")),
        (),
    ),
    "geometry_msgs/msg/Vector3": ((("float64", "x"), ("float64", "y"), ("float64", "z")), ()),
    "geometry_msgs/msg/Point": ((("float64", "x"), ("float64", "y"), ("float64", "z")), ()),
    "geometry_msgs/msg/Quaternion": (
        (("float64", "x"), ("float64", "y"), ("float64", "z"), ("float64", "w")),
        (),
    ),
    "geometry_msgs/msg/Pose": (
        (
            ("geometry_msgs/msg/Point", "position"),
            ("geometry_msgs/msg/Quaternion", "orientation"),
        ),
        (),
    ),
    "geometry_msgs/msg/PoseWithCovariance": (
        (("geometry_msgs/msg/Pose", "pose"), ("float64[36]", "covariance")),
        (),
    ),
    "geometry_msgs/msg/Twist": (
        (("geometry_msgs/msg/Vector3", "linear"), ("geometry_msgs/msg/Vector3", "angular")),
        (),
    ),
    "geometry_msgs/msg/TwistWithCovariance": (
        (("geometry_msgs/msg/Twist", "twist"), ("float64[36]", "covariance")),
        (),
    ),
    "geometry_msgs/msg/Transform": (
        (
            ("geometry_msgs/msg/Vector3", "translation"),
            ("geometry_msgs/msg/Quaternion", "rotation"),
        ),
        (),
    ),
    "geometry_msgs/msg/TransformStamped": (
        (
            ("std_msgs/msg/Header", "header"),
            ("string", "child_frame_id"),
            ("geometry_msgs/msg/Transform", "transform"),
        ),
        (),
    ),
    "tf2_msgs/msg/TFMessage": ((("geometry_msgs/msg/TransformStamped[]", "transforms"),), ()),
    "nav_msgs/msg/Odometry": (
        (
            ("std_msgs/msg/Header", "header"),
            ("string", "child_frame_id"),
            ("geometry_msgs/msg/PoseWithCovariance", "pose"),
            ("geometry_msgs/msg/TwistWithCovariance", "twist"),
        ),
        (),
    ),
    "sensor_msgs/msg/LaserScan": (
        (
            ("std_msgs/msg/Header", "header"),
            ("float32", "angle_min"),
            ("float32", "angle_max"),
            ("float32", "angle_increment"),
            ("float32", "time_increment"),
            ("float32", "scan_time"),
            ("float32", "range_min"),
            ("float32", "range_max"),
            ("float32[]", "ranges"),
            ("float32[]", "intensities"),
        ),
        (),
    ),
    "sensor_msgs/msg/Range": (
        (
            ("std_msgs/msg/Header", "header"),
            ("uint8", "radiation_type"),
            ("float32", "field_of_view"),
            ("float32", "min_range"),
            ("float32", "max_range"),
            ("float32", "range"),
        ),
        ("uint8 ULTRASOUND=0", "uint8 INFRARED=1"),
    ),
    NETWORK_STATE: (
        (
            ("std_msgs/msg/Header", "header"),
            (f"bool[{len(_core.antigens())}]", "presenting"),
            ("uint8", "dominant"),
            ("uint8", "alpha"),
            ("uint8", "executed"),
            ("float64[]", "concentrations"),
            ("float64", "tau"),
            ("int8", "rl_verdict"),
            ("uint16", "doors_passed"),
        ),
        (),
    ),
}


def _split(type_: str) -> tuple[str, int | None]:
    """A field type's element type and its length: None for a single value, -1 for a
    sequence, N for a fixed array."""
    match = _ARRAY.match(type_)
    if match is None:
        raise ValueError(f"not a field type: {type_!r}")
    size = match.group("size")
    if match.group(2) is None:
        return match.group("base"), None
    return match.group("base"), -1 if size == "" else int(size)


def _short(name: str) -> str:
    """``pkg/msg/Name`` as a .msg file names it: ``pkg/Name``."""
    package, _, base = name.rpartition("/msg/")
    return f"{package}/{base}" if package else name


def _text(name: str) -> str:
    fields, constants = MESSAGES[name]
    lines = list(constants)
    for type_, field in fields:
        base, size = _split(type_)
        shown = base if base in _PRIMITIVES or base == "string" else _short(base)
        suffix = "" if size is None else "[]" if size < 0 else f"[{size}]"
        lines.append(f"{shown}{suffix} {field}")
    return "\n".join(lines) + "\n"


def _dependencies(name: str, seen: list[str]) -> list[str]:
    for type_, _ in MESSAGES[name][0]:
        base, _ = _split(type_)
        if base in MESSAGES and base not in seen:
            seen.append(base)
            _dependencies(base, seen)
    return seen


def definition(name: str) -> str:
    """The ``ros2msg`` schema text of ``name`` with its dependent definitions, as rosbag2
    writes it."""
    parts = [_text(name)]
    for dependency in _dependencies(name, []):
        parts.append("=" * 80 + f"\nMSG: {_short(dependency)}\n" + _text(dependency))
    return "\n".join(parts)


def _align(buf: bytearray, size: int) -> None:
    # Alignment counts from the end of the encapsulation header.
    pad = -(len(buf) - 4) % size
    if pad:
        buf.extend(b"\x00" * pad)


def _encode_value(buf: bytearray, base: str, value: Any) -> None:
    if base in _PRIMITIVES:
        code = _PRIMITIVES[base]
        size = struct.calcsize(code)
        _align(buf, size)
        buf.extend(struct.pack("<" + code, value))
    elif base == "string":
        data = str(value).encode() + b"\x00"
        _align(buf, 4)
        buf.extend(struct.pack("<I", len(data)))
        buf.extend(data)
    else:
        _encode_fields(buf, base, value)


def _encode_fields(buf: bytearray, name: str, message: Mapping[str, Any]) -> None:
    for type_, field in MESSAGES[name][0]:
        base, size = _split(type_)
        value = message[field]
        if size is None:
            _encode_value(buf, base, value)
            continue
        items = np.asarray(value) if base in _PRIMITIVES else value
        if size < 0:
            _align(buf, 4)
            buf.extend(struct.pack("<I", len(items)))
        elif len(items) != size:
            raise ValueError(f"{name}.{field} has {len(items)} values, not {size}")
        if base in _PRIMITIVES:
            if len(items):
                _align(buf, np.dtype(_NUMPY[base]).itemsize)
                buf.extend(np.ascontiguousarray(items, dtype=_NUMPY[base]).tobytes())
        else:
            for item in items:
                _encode_value(buf, base, item)


def encode(name: str, message: Mapping[str, Any]) -> bytes:
    """``message`` (a mapping of field names to values, nested messages as mappings) as CDR."""
    buf = bytearray(CDR_HEADER)
    _encode_fields(buf, name, message)
    return bytes(buf)


class _Reader:
    def __init__(self, data: bytes) -> None:
        self.data = data
        self.pos = 4

    def take(self, size: int, align: int) -> bytes:
        self.pos += -(self.pos - 4) % align
        end = self.pos + size
        if end > len(self.data):
            raise ValueError("the message ends early")
        out = self.data[self.pos : end]
        self.pos = end
        return out


def _decode_value(reader: _Reader, base: str) -> Any:
    if base in _PRIMITIVES:
        code = "<" + _PRIMITIVES[base]
        size = struct.calcsize(code)
        return struct.unpack(code, reader.take(size, size))[0]
    if base == "string":
        (length,) = struct.unpack("<I", reader.take(4, 4))
        data = reader.take(length, 1)
        if not data.endswith(b"\x00"):
            raise ValueError("a string without its NUL")
        return data[:-1].decode()
    return _decode_fields(reader, base)


def _decode_fields(reader: _Reader, name: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for type_, field in MESSAGES[name][0]:
        base, size = _split(type_)
        if size is None:
            out[field] = _decode_value(reader, base)
            continue
        count = size
        if size < 0:
            (count,) = struct.unpack("<I", reader.take(4, 4))
        if base in _PRIMITIVES:
            dtype = np.dtype(_NUMPY[base])
            if count * dtype.itemsize > len(reader.data):
                raise ValueError(f"{name}.{field}: {count} values do not fit in the message")
            data = reader.take(count * dtype.itemsize, dtype.itemsize) if count else b""
            out[field] = np.frombuffer(data, dtype=dtype)
        else:
            if count > len(reader.data):
                raise ValueError(f"{name}.{field}: {count} values do not fit in the message")
            out[field] = [_decode_value(reader, base) for _ in range(count)]
    return out


def decode(name: str, data: bytes) -> dict[str, Any]:
    """A CDR message of type ``name`` (little-endian, as :func:`encode` writes) as a dict;
    ``ConfigError`` when it is not one."""
    if data[:4] != CDR_HEADER:
        raise ConfigError(f"a {_short(name)} message is not little-endian CDR")
    try:
        return _decode_fields(_Reader(data), name)
    except (ValueError, struct.error, UnicodeDecodeError) as exc:
        raise ConfigError(f"a {_short(name)} message does not decode ({exc})") from None
