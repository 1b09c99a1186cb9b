"""`agritwin hal gps|imu|probe`: read a GPS or the Arduino board on a serial port, or probe a config's devices."""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

from agritwin.hal.port import ReconnectParams   # light: pyserial and OpenCV load only when a port opens
from agritwin import cli_args

SECONDS_PER_HOUR, SECONDS_PER_MINUTE = 3600, 60
POLL_IDLE_S = 0.005   # sleep between polls of a quiet line (the port read itself waits up to its timeout)


def register(sub) -> None:
    p = sub.add_parser("hal", help="hardware-abstraction layer: read devices, probe a config")
    hs = p.add_subparsers(dest="hal_command", metavar="DEVICE")
    hs.required = True
    for name, what in (("gps", "print GPS fixes from an NMEA 0183 serial port"),
                       ("imu", "print IMU samples from the Arduino board (docs/arduino-protocol.md)")):
        q = hs.add_parser(name, help=what)
        q.add_argument("--port", required=True, help="serial port, e.g. /dev/ttyUSB0, or - to read a capture on stdin")
        q.add_argument("--baud", type=cli_args.count, default=None, help="baud rate (default 9600 for gps, 115200 for imu)")
        q.add_argument("--json", action="store_true", help="one JSON object per line")
        q.add_argument("--duration", type=cli_args.positive_float, default=None, help="stop after this many seconds")
        q.add_argument("--count", type=cli_args.count, default=None, help="stop after this many fixes / samples")
        q.set_defaults(func=run_gps if name == "gps" else run_imu)
    q = hs.add_parser("probe", help="open every device of a config's hal: section and report what it sees")
    q.add_argument("config", type=Path, help="a YAML file with a hal: mapping")
    q.add_argument("--seconds", type=cli_args.positive_float, default=2.0, help="how long to listen to each device (default 2)")
    q.set_defaults(func=run_probe)


def _time_text(utc_time_s: float) -> str:
    h, rem = divmod(utc_time_s, SECONDS_PER_HOUR)
    m, s = divmod(rem, SECONDS_PER_MINUTE)
    return f"{int(h):02d}:{int(m):02d}:{s:05.2f}"


def fix_record(fix) -> dict:
    t = _time_text(fix.utc_time_s)
    rec = {"time": f"{fix.utc_date}T{t}Z" if fix.utc_date else t, "lat": fix.lat_deg, "lon": fix.lon_deg,
           "altitude_m": fix.altitude_m, "fix_quality": fix.fix_quality, "satellites": fix.satellites,
           "hdop": fix.hdop, "talker": fix.talker}
    if fix.speed_mps is not None:
        rec["speed_mps"] = round(fix.speed_mps, 3)
    if fix.course_deg is not None:
        rec["course_deg"] = fix.course_deg
    return rec


def json_line(rec: dict) -> str:
    """One record as strict JSON: a non-finite number (which JSON cannot hold) becomes null, never NaN."""
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        return v
    return json.dumps(clean(rec), allow_nan=False)


def imu_record(s) -> dict:
    return {"board_time_us": s.board_time_us, "seq": s.seq,
            "gyro_dps": [round(math.degrees(v), 4) for v in s.gyro_radps],
            "accel_mps2": [round(v, 4) for v in s.accel_mps2], "temperature_c": round(s.temperature_c, 2)}


class StdinPort:
    """A recorded capture piped in (`--port -`): the same bytes a port would give, ending at end of input."""

    reconnects = disconnects = 0
    name = "stdin"
    params = ReconnectParams()

    def __init__(self) -> None:
        self.eof = False

    def read(self) -> bytes:
        if self.eof:
            return b""
        stream = sys.stdin.buffer
        data = stream.read1(STDIN_CHUNK_BYTES) if hasattr(stream, "read1") else stream.read(STDIN_CHUNK_BYTES)
        self.eof = not data
        return data

    def close(self) -> None:
        pass


STDIN_CHUNK_BYTES = 4096


def _loop(read, emit, args, port) -> None:
    """Read until Ctrl-C, --duration, --count or the end of a piped capture; a serial port reconnects by itself
    if the device goes away."""
    start = time.monotonic()
    seen = 0
    try:
        while (args.duration is None or time.monotonic() - start < args.duration) and not getattr(port, "eof", False):
            items = read()
            for item in items:
                emit(item)
                seen += 1
                if args.count is not None and seen >= args.count:
                    return
            if not items:
                time.sleep(POLL_IDLE_S)
    except KeyboardInterrupt:
        pass


def _open_port(args, default_baud: int):
    from agritwin.hal import port

    if args.port == "-":
        return StdinPort()

    baud = args.baud or default_baud
    opener = port.serial_opener(args.port, baud, read_timeout_s=port.SERIAL_READ_TIMEOUT_S)
    return port.ReconnectingPort(opener, name=args.port)


NMEA_DEFAULT_BAUD = 9600   # the NMEA 0183 standard rate; most USB receivers start there


def run_gps(args) -> int:
    from agritwin.hal.gps_serial import NmeaGps

    gps = NmeaGps(_open_port(args, NMEA_DEFAULT_BAUD), clock=time.monotonic)

    def emit(fix):
        rec = fix_record(fix)
        print(json_line(rec) if args.json else
              f"{rec['time']}  {fix.lat_deg:.7f} {fix.lon_deg:.7f}  q={fix.fix_quality} sats={fix.satellites} "
              f"hdop={fix.hdop}", flush=True)

    try:
        _loop(gps.read, emit, args, gps.port)
    finally:
        gps.close()
        if getattr(gps.port, "eof", False):
            gps.stream.finish()
        st = gps.stats
        reasons = ", ".join(f"{k} {v}" for k, v in sorted(st.reasons.items()))
        print(f"gps: {st.good} good, {st.rejected} rejected sentences{f' ({reasons})' if reasons else ''}; "
              f"{st.fixes} fixes, {st.noise_bytes} noise bytes, {gps.port.disconnects} disconnects", file=sys.stderr)
    return 0


def run_imu(args) -> int:
    from agritwin.hal.board import ArduinoBoard, BoardImu
    from agritwin.hal.protocol import BAUD

    board = ArduinoBoard(_open_port(args, BAUD), clock=time.monotonic)
    imu = BoardImu(board)

    def emit(s):
        rec = imu_record(s)
        print(json_line(rec) if args.json else
              f"{s.board_time_us:>11d}  gyro {rec['gyro_dps']} °/s  accel {rec['accel_mps2']} m/s²", flush=True)

    try:
        _loop(imu.read, emit, args, board.port)
    finally:
        board.close()
        st = board.decoder.stats
        print(f"imu: {st.good} good, {st.rejected} rejected frames (crc {st.bad_crc}, length {st.bad_length}); "
              f"{st.lost} lost by sequence, {st.duplicates} duplicates, {st.noise_bytes} noise bytes, {board.port.disconnects} disconnects",
              file=sys.stderr)
    return 0


def run_probe(args) -> int:
    from agritwin.hal.probe import probe

    for line in probe(args.config, seconds=args.seconds):
        print(line, flush=True)
    return 0
