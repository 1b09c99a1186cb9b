"""The fleet protocol: frozen message dataclasses and their versioned JSON encoding.

Wire form: one JSON object per message, `{"v": PROTOCOL_VERSION, "type": "<kind>", <fields>}`. `decode` checks
everything (size, JSON, version, type, the exact set of fields, each field's type and range) and raises
`ProtocolError` naming the field; a malformed message never raises anything else.

Sequence numbers: each direction of each robot's link has its own sequence space. A robot numbers its Hello and
Telemetry messages; the central unit numbers its Assignment and Reassign messages to that robot. An Ack travels the
other way and names the sequence number it acknowledges; acks themselves are not acknowledged.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, fields
from typing import Any, Callable, Optional, Union

from agritwin.errors import ProtocolError, excerpt

PROTOCOL_VERSION = 1
# Larger frames are refused before parsing: a mission of a few hundred rows is far below this.
MAX_MESSAGE_BYTES = 1 << 20
ROBOT_ID_PATTERN = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")
# Sequence numbers and row ids stay exact in every JSON reader (JavaScript's safe integers) and in the counts made
# of them; a robot would need 2^53 messages to run out.
MAX_SEQ = 2**53 - 1
MAX_ROW_ID = 2**31 - 1
MODES = ("row", "exit", "turn", "lost", "hold", "idle", "done")
# The on-board loop's modes as telemetry names them (the one table: the central unit and the mirror both use it).
# Parking, unparking and making way are moves in the headland, like a turn; waiting for a row is holding.
LOOP_MODE_ON_WIRE = {"wait": "hold", "park": "turn", "unpark": "turn", "shift": "turn"}


def wire_mode(loop_mode: str) -> str:
    """The telemetry mode of an on-board loop mode ("idle" for one the wire does not know)."""
    mode = LOOP_MODE_ON_WIRE.get(loop_mode, loop_mode)
    return mode if mode in MODES else "idle"
TANKS = ("broad", "narrow")


@dataclass(frozen=True)
class RowSpec:
    """A row to work: its id and centre-line waypoints (local metres, in driving order)."""

    row_id: int
    waypoints: tuple[tuple[float, float], ...]

    @property
    def length_m(self) -> float:
        return sum(math.dist(a, b) for a, b in zip(self.waypoints, self.waypoints[1:]))


@dataclass(frozen=True)
class Release:
    """Row `row_id` may be started even without a link, until central time `start_by_s`."""

    row_id: int
    start_by_s: float


@dataclass(frozen=True)
class SprayEvent:
    stamp_s: float
    x_m: float
    y_m: float
    tank: str  # one of TANKS
    volume_l: float


@dataclass(frozen=True)
class Hello:
    """A robot (re)joining; applied_seq: the last central message it has applied (-1: it has no mission)."""

    robot_id: str
    seq: int
    stamp_s: float
    applied_seq: int


@dataclass(frozen=True)
class Telemetry:
    robot_id: str
    seq: int
    stamp_s: float
    x_m: float
    y_m: float
    heading_rad: float
    row_id: Optional[int]  # the row being worked, None in the headland / idle
    progress_pct: float  # of the robot's assigned row length, 0…100
    mode: str  # one of MODES
    tank_broad_l: float
    tank_narrow_l: float
    battery_pct: float
    completed_rows: tuple[int, ...]  # every row this robot has finished (cumulative)
    spray_events: tuple[SprayEvent, ...]  # since the previous telemetry message
    # What (x_m, y_m) may be off by when stamped (an RTK fix's bound plus odometry drift since the fix); None: the
    # sender gives none. Optional on the wire (absent = None), so senders that predate it still speak the protocol.
    error_bound_m: Optional[float] = None


@dataclass(frozen=True)
class Assignment:
    """A robot's whole assignment (a snapshot: it replaces any earlier one). On the wire its type is still
    "mission"; the one Mission class is the on-board one (robot.mission.Mission) the robot builds from this."""

    robot_id: str
    seq: int
    rows: tuple[RowSpec, ...]
    released: tuple[Release, ...]
    speed_mps: float
    headland_width_m: float
    offline_after_s: float  # without an ack younger than this the robot counts itself offline
    telemetry_rate_hz: float


@dataclass(frozen=True)
class Reassign:
    """A change to a robot's assignment: rows added at the end of its order, rows taken away, new releases."""

    robot_id: str
    seq: int
    add: tuple[RowSpec, ...]
    revoke: tuple[int, ...]
    released: tuple[Release, ...]


@dataclass(frozen=True)
class Ack:
    """Acknowledges message `seq` of the other side. Sent by the central unit, sync_seq is the last message it
    has sent to this robot (the robot is in sync once it has applied that one); sent by a robot, it is -1."""

    robot_id: str
    seq: int
    sent_s: float
    sync_seq: int


Message = Union[Hello, Telemetry, Assignment, Reassign, Ack]
_TYPES: dict[str, type] = {"hello": Hello, "telemetry": Telemetry, "mission": Assignment, "reassign": Reassign,
                           "ack": Ack}
_NAMES = {cls: name for name, cls in _TYPES.items()}


# ---- field validators: value → checked value, or ProtocolError naming the path ----------------------------------
def _int(*, lo: int = 0, hi: int = MAX_SEQ) -> Callable[[Any, str], int]:
    def check(v: Any, path: str) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise ProtocolError(f"{path}: expected an integer, got {type(v).__name__}")
        if not lo <= v <= hi:
            raise ProtocolError(f"{path}: must be in [{lo}, {hi}], got {excerpt(v)}")
        return v
    return check


def _float(*, lo: float = -math.inf, hi: float = math.inf) -> Callable[[Any, str], float]:
    def check(v: Any, path: str) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ProtocolError(f"{path}: expected a number, got {type(v).__name__}")
        try:
            x = float(v)
        except OverflowError:  # an integer of hundreds of digits
            raise ProtocolError(f"{path}: {excerpt(v)} is out of range") from None
        if not math.isfinite(x):
            raise ProtocolError(f"{path}: must be finite")
        if not lo <= x <= hi:
            raise ProtocolError(f"{path}: must be in [{lo}, {hi}], got {x}")
        return x
    return check


def _robot_id(v: Any, path: str) -> str:
    if not isinstance(v, str) or not ROBOT_ID_PATTERN.match(v):
        raise ProtocolError(f"{path}: expected 1-64 characters of [A-Za-z0-9_.-]")
    return v


def _choice(options: tuple[str, ...]) -> Callable[[Any, str], str]:
    def check(v: Any, path: str) -> str:
        if v not in options:
            raise ProtocolError(f"{path}: expected one of {', '.join(options)}")
        return v
    return check


def _optional(inner: Callable[[Any, str], Any]) -> Callable[[Any, str], Any]:
    return lambda v, path: None if v is None else inner(v, path)


def _list(inner: Callable[[Any, str], Any], *, min_len: int = 0) -> Callable[[Any, str], tuple]:
    def check(v: Any, path: str) -> tuple:
        if not isinstance(v, list):
            raise ProtocolError(f"{path}: expected a list, got {type(v).__name__}")
        if len(v) < min_len:
            raise ProtocolError(f"{path}: needs at least {min_len} items, got {len(v)}")
        return tuple(inner(x, f"{path}[{i}]") for i, x in enumerate(v))
    return check


def _point(v: Any, path: str) -> tuple[float, float]:
    if not isinstance(v, list) or len(v) != 2:
        raise ProtocolError(f"{path}: expected [x, y]")
    return (_float()(v[0], f"{path}[0]"), _float()(v[1], f"{path}[1]"))


def _object(cls: type) -> Callable[[Any, str], Any]:
    return lambda v, path: _build(cls, v, path)


_FLOAT = _float()
_ROW = _int(hi=MAX_ROW_ID)
_SCHEMAS: dict[type, dict[str, Callable[[Any, str], Any]]] = {
    RowSpec: {"row_id": _ROW, "waypoints": _list(_point, min_len=2)},
    Release: {"row_id": _ROW, "start_by_s": _FLOAT},
    SprayEvent: {"stamp_s": _FLOAT, "x_m": _FLOAT, "y_m": _FLOAT, "tank": _choice(TANKS),
                 "volume_l": _float(lo=0.0)},
    Hello: {"robot_id": _robot_id, "seq": _int(), "stamp_s": _FLOAT, "applied_seq": _int(lo=-1)},
    Telemetry: {"robot_id": _robot_id, "seq": _int(), "stamp_s": _FLOAT, "x_m": _FLOAT, "y_m": _FLOAT,
                "heading_rad": _FLOAT, "row_id": _optional(_ROW), "progress_pct": _float(lo=0.0, hi=100.0),
                "mode": _choice(MODES), "tank_broad_l": _float(lo=0.0), "tank_narrow_l": _float(lo=0.0),
                "battery_pct": _float(lo=0.0, hi=100.0), "completed_rows": _list(_ROW),
                "spray_events": _list(_object(SprayEvent)), "error_bound_m": _optional(_float(lo=0.0))},
    Assignment: {"robot_id": _robot_id, "seq": _int(), "rows": _list(_object(RowSpec)),
              "released": _list(_object(Release)), "speed_mps": _float(lo=1e-9),
              "headland_width_m": _float(lo=0.0), "offline_after_s": _float(lo=0.0),
              "telemetry_rate_hz": _float(lo=1e-9)},
    Reassign: {"robot_id": _robot_id, "seq": _int(), "add": _list(_object(RowSpec)), "revoke": _list(_ROW),
               "released": _list(_object(Release))},
    Ack: {"robot_id": _robot_id, "seq": _int(), "sent_s": _FLOAT, "sync_seq": _int(lo=-1)},
}


# Fields a message may leave out (added after version 1 went out); absent, they take None.
_MAY_BE_ABSENT: dict[type, frozenset[str]] = {Telemetry: frozenset({"error_bound_m"})}


def check_fields(schema: dict[str, Callable[[Any, str], Any]], data: Any, path: str = "", *,
                 may_be_absent: frozenset[str] = frozenset()) -> dict[str, Any]:
    """An object's fields checked against a schema (name → check): exactly its fields (those in may_be_absent
    may be missing: None), each valid; the values."""
    if not isinstance(data, dict):
        raise ProtocolError(f"{path or 'message'}: expected an object, got {type(data).__name__}")
    prefix = f"{path}." if path else ""
    for key in data:
        if key not in schema:
            raise ProtocolError(f"{prefix}{key}: unknown field")
    values = {}
    for name, check in schema.items():
        if name not in data:
            if name in may_be_absent:
                values[name] = None
                continue
            raise ProtocolError(f"{prefix}{name}: missing")
        values[name] = check(data[name], prefix + name)
    return values


def _build(cls: type, data: Any, path: str) -> Any:
    return cls(**check_fields(_SCHEMAS[cls], data, path, may_be_absent=_MAY_BE_ABSENT.get(cls, frozenset())))


def _plain(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if type(value) in _SCHEMAS:
        return {f.name: _plain(getattr(value, f.name)) for f in fields(value)}
    return value


def encode(msg: Message) -> str:
    """The message as one line of JSON (checked: encode never produces what decode would refuse)."""
    if type(msg) not in _NAMES:
        raise ProtocolError(f"type: cannot encode {type(msg).__name__}")
    body = _plain(msg)
    text = json.dumps({"v": PROTOCOL_VERSION, "type": _NAMES[type(msg)], **body}, separators=(",", ":"),
                      allow_nan=False)
    _build(type(msg), body, "")  # validates the outgoing fields the same way the receiver will
    return text


def decode(data: Union[str, bytes]) -> Message:
    """Parse and validate one message. Raises ProtocolError (naming the field) for anything malformed."""
    return build_message(*parse_envelope(data))


def parse_envelope(data: Union[str, bytes]) -> tuple[Any, dict]:
    """One message's JSON checked up to its envelope (size, JSON, an object, the protocol version): its "type"
    (unchecked, for protocols that add types of their own) and the body without "v" and "type"."""
    if not isinstance(data, (str, bytes, bytearray)):
        raise ProtocolError(f"message: expected text, got {type(data).__name__}")
    if len(data) > MAX_MESSAGE_BYTES:
        raise ProtocolError(f"message: {len(data)} bytes is over the limit of {MAX_MESSAGE_BYTES}")
    try:
        obj = json.loads(data, parse_constant=_reject_constant)
    except (ValueError, RecursionError) as exc:  # UnicodeDecodeError and JSONDecodeError are ValueErrors
        raise ProtocolError(f"message: not valid JSON ({str(exc).splitlines()[0][:80]})") from None
    if not isinstance(obj, dict):
        raise ProtocolError(f"message: expected a JSON object, got {type(obj).__name__}")
    if type(obj.get("v")) is not int or obj["v"] != PROTOCOL_VERSION:
        raise ProtocolError(f"v: unsupported protocol version {excerpt(obj.get('v'))} (expected {PROTOCOL_VERSION})")
    return obj.get("type"), {k: v for k, v in obj.items() if k not in ("v", "type")}


def build_message(kind: Any, body: dict) -> Message:
    """The fleet message of this type from its checked fields (see `parse_envelope`)."""
    if not isinstance(kind, str) or kind not in _TYPES:
        raise ProtocolError(f"type: unknown message type {excerpt(kind)}")
    return _build(_TYPES[kind], body, "")


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not allowed")
