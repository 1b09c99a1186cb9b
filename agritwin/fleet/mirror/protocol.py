"""What robots send the mirror: the fleet protocol's Hello and Telemetry, plus two mirror messages.

Same wire form as the fleet protocol (`agritwin.fleet.messages`: one JSON object, `{"v": 1, "type": ...}`, every
field checked, a `ProtocolError` naming the field for anything malformed):

- `work`: what Telemetry does not carry and a farmer asks about: crop plants damaged, the rows the robot has been
  given, herbicide used so far and what spraying its whole band would have used (for "herbicide saved"), and
  whether the robot is simulated or real;
- `frame`: the robot's latest camera frame as a JPEG (base64 in JSON), the detected rows already drawn on it.

Row ids are the field's row indices (row 0 the right-most). A connection's first message must be a Hello; it binds
the connection to that robot id and starts a new sequence (seq numbers then only grow).
"""

from __future__ import annotations

import base64
import binascii
import json
from dataclasses import dataclass
from typing import Union

from agritwin.errors import ProtocolError
from agritwin.fleet.messages import (PROTOCOL_VERSION, Hello, Telemetry, _choice, _float, _int, _list, _robot_id,
                                     build_message, check_fields, parse_envelope)
# A robot's connection taken over by a newer one closes as on the fleet transport (re-exported for the client).
from agritwin.fleet.ws_transport import CLOSE_REPLACED  # noqa: F401

SOURCES = ("sim", "real", "replay")
JPEG_START = b"\xff\xd8"
JPEG_END = b"\xff\xd9"
# Browsers show the frame as it is: a frame is a small camera image, far below the message limit.
MAX_FRAME_BYTES = 512 * 1024


@dataclass(frozen=True)
class WorkReport:
    robot_id: str
    seq: int
    stamp_s: float
    source: str  # one of SOURCES
    plants_damaged: int  # crop plants a wheel went over, cumulative
    rows_assigned: tuple[int, ...]
    herbicide_used_l: float  # cumulative, both tanks
    herbicide_blanket_l: float  # what spraying the whole band on every row metre driven so far would have used


@dataclass(frozen=True)
class CameraFrame:
    robot_id: str
    seq: int
    stamp_s: float
    jpeg: bytes


RobotMessage = Union[Hello, Telemetry, WorkReport, CameraFrame]

_WORK_SCHEMA = {"robot_id": _robot_id, "seq": _int(), "stamp_s": _float(), "source": _choice(SOURCES),
                "plants_damaged": _int(), "rows_assigned": _list(_int()), "herbicide_used_l": _float(lo=0.0),
                "herbicide_blanket_l": _float(lo=0.0)}
_FRAME_SCHEMA = {"robot_id": _robot_id, "seq": _int(), "stamp_s": _float()}


def _jpeg(v, path: str) -> bytes:
    if not isinstance(v, str):
        raise ProtocolError(f"{path}: expected base64 text")
    try:
        data = base64.b64decode(v, validate=True)
    except (binascii.Error, ValueError):
        raise ProtocolError(f"{path}: not valid base64") from None
    if len(data) > MAX_FRAME_BYTES:
        raise ProtocolError(f"{path}: {len(data)} bytes is over the frame limit of {MAX_FRAME_BYTES}")
    if not (data.startswith(JPEG_START) and data.endswith(JPEG_END)):
        raise ProtocolError(f"{path}: not a JPEG image")
    return data


def decode(data: Union[str, bytes]) -> RobotMessage:
    """Parse and validate one robot message; ProtocolError (naming the field) for anything malformed."""
    kind, body = parse_envelope(data)
    if kind == "work":
        return WorkReport(**check_fields(_WORK_SCHEMA, body))
    if kind == "frame":
        jpeg = body.pop("jpeg_b64", None)
        if jpeg is None:
            raise ProtocolError("jpeg_b64: missing")
        return CameraFrame(**check_fields(_FRAME_SCHEMA, body), jpeg=_jpeg(jpeg, "jpeg_b64"))
    msg = build_message(kind, body)
    if not isinstance(msg, (Hello, Telemetry)):
        raise ProtocolError(f"type: the mirror does not accept {type(msg).__name__} messages")
    return msg


def encode(msg: RobotMessage) -> str:
    """One line of JSON; checked, so encode never produces what decode would refuse."""
    from agritwin.fleet.messages import encode as encode_fleet

    if isinstance(msg, (Hello, Telemetry)):
        return encode_fleet(msg)
    if isinstance(msg, WorkReport):
        body = {"robot_id": msg.robot_id, "seq": msg.seq, "stamp_s": msg.stamp_s, "source": msg.source,
                "plants_damaged": msg.plants_damaged, "rows_assigned": list(msg.rows_assigned),
                "herbicide_used_l": msg.herbicide_used_l, "herbicide_blanket_l": msg.herbicide_blanket_l}
        check_fields(_WORK_SCHEMA, body)
        kind = "work"
    elif isinstance(msg, CameraFrame):
        body = {"robot_id": msg.robot_id, "seq": msg.seq, "stamp_s": msg.stamp_s}
        check_fields(_FRAME_SCHEMA, body)
        body["jpeg_b64"] = base64.b64encode(msg.jpeg).decode("ascii")
        _jpeg(body["jpeg_b64"], "jpeg_b64")
        kind = "frame"
    else:
        raise ProtocolError(f"type: cannot encode {type(msg).__name__}")
    return json.dumps({"v": PROTOCOL_VERSION, "type": kind, **body}, separators=(",", ":"), allow_nan=False)
