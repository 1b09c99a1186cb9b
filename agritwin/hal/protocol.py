"""The Arduino board protocol (docs/arduino-protocol.md): framing, CRC and the message payloads.

Frame: 0xAA 0x55 | length (payload bytes) | type | seq | payload | CRC-16/CCITT-FALSE (little-endian) over
length..payload. All multi-byte fields are little-endian (the AVR's byte order). Pure code, no I/O.

Version 2 widened the SPRAY valve mask from 8 to 32 bits (a boom of 16 sections × 2 tanks): its payload grew from
3 to 6 bytes, so a board and a host of different versions reject each other's SPRAY frames by their length
(counted as bad frames) instead of opening the wrong valves.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Optional

from agritwin.errors import ProtocolError

SYNC = b"\xAA\x55"
HEADER_BYTES = 5              # sync (2) + length + type + seq
CRC_BYTES = 2
MAX_PAYLOAD_BYTES = 96        # the longest NMEA chunk (82) fits with room; bounds the resync cost
CRC_INIT = 0xFFFF
CRC_POLY = 0x1021
SEQ_MODULO = 256
PROTOCOL_VERSION = 2
BAUD = 115200
IMU_RATE_HZ = 100.0
DRIVE_FULL_SCALE_PERMILLE = 1000


class MsgType(IntEnum):
    IMU = 0x01        # board → host, 100 Hz
    GPS_NMEA = 0x02   # board → host, raw bytes from the GPS UART
    STATUS = 0x03     # board → host, 1 Hz
    DRIVE = 0x10      # host → board
    SPRAY = 0x11      # host → board


IMU_STRUCT = struct.Struct("<I3h3hh")       # board µs, gyro x y z, accel x y z, ITG-3200 temperature (raw)
STATUS_STRUCT = struct.Struct("<IBHhh")     # uptime ms, flags, bad frames received, left, right (‰)
DRIVE_STRUCT = struct.Struct("<hh")         # left, right (‰ of full PWM, signed)
SPRAY_STRUCT = struct.Struct("<IH")         # valve mask (bit i = valve i), open time ms (0 closes)
SPRAY_VALVES = 8 * 4                        # the mask's bits: u32
SPRAY_MAX_MS = 0xFFFF                       # u16
STATUS_IMU_OK, STATUS_GPS_SEEN, STATUS_WATCHDOG = 0x01, 0x02, 0x04

PAYLOAD_SIZES = {MsgType.IMU: IMU_STRUCT.size, MsgType.STATUS: STATUS_STRUCT.size,
                 MsgType.DRIVE: DRIVE_STRUCT.size, MsgType.SPRAY: SPRAY_STRUCT.size}


def _crc_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ CRC_POLY) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


_CRC_TABLE = _crc_table()


def crc16_ccitt(data: bytes, crc: int = CRC_INIT) -> int:
    """CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no final xor ("123456789" → 0x29B1)."""
    for b in data:
        crc = ((crc << 8) & 0xFFFF) ^ _CRC_TABLE[((crc >> 8) ^ b) & 0xFF]
    return crc


@dataclass(frozen=True)
class BoardFrame:
    msg_type: int
    seq: int
    payload: bytes


def encode_spray(valve_mask: int, open_ms: int) -> bytes:
    """The SPRAY payload: the valves of valve_mask (bit i = valve i) open for open_ms, 0 closes them; valves not in
    the mask keep their state."""
    if not 0 <= valve_mask < (1 << SPRAY_VALVES):
        raise ProtocolError(f"valve mask {valve_mask:#x} does not fit the {SPRAY_VALVES}-bit SPRAY mask")
    if not 0 <= open_ms <= SPRAY_MAX_MS:
        raise ProtocolError(f"spray open time {open_ms} ms is outside 0..{SPRAY_MAX_MS}")
    return SPRAY_STRUCT.pack(valve_mask, open_ms)


def decode_spray(payload: bytes) -> tuple[int, int]:
    """(valve_mask, open_ms) of a SPRAY payload."""
    if len(payload) != SPRAY_STRUCT.size:
        raise ProtocolError(f"SPRAY payload of {len(payload)} bytes, expected {SPRAY_STRUCT.size} "
                            f"(protocol version {PROTOCOL_VERSION})")
    mask, ms = SPRAY_STRUCT.unpack(payload)
    return mask, ms


def encode_frame(msg_type: int, seq: int, payload: bytes) -> bytes:
    if len(payload) > MAX_PAYLOAD_BYTES:
        raise ProtocolError(f"payload of {len(payload)} bytes exceeds {MAX_PAYLOAD_BYTES}")
    body = bytes((len(payload), int(msg_type), seq % SEQ_MODULO)) + payload
    return SYNC + body + struct.pack("<H", crc16_ccitt(body))


@dataclass
class FrameStats:
    good: int = 0
    bad_crc: int = 0
    bad_length: int = 0
    noise_bytes: int = 0
    lost: int = 0                 # frames missing by sequence number
    duplicates: int = 0           # a frame repeated with the previous one's sequence number (dropped)

    def as_dict(self) -> dict:
        return {"good": self.good, "bad_crc": self.bad_crc, "bad_length": self.bad_length,
                "noise_bytes": self.noise_bytes, "lost": self.lost, "duplicates": self.duplicates}

    @property
    def rejected(self) -> int:
        return self.bad_crc + self.bad_length


@dataclass
class FrameDecoder:
    """A streaming decoder. A bad CRC drops only the first sync byte, so a real frame hidden inside is found."""

    stats: FrameStats = field(default_factory=FrameStats)
    _buf: bytearray = field(default_factory=bytearray)
    _last_seq: Optional[int] = None

    def feed(self, data: bytes) -> list[BoardFrame]:
        self._buf += data
        out: list[BoardFrame] = []
        buf = self._buf
        while True:
            start = buf.find(SYNC)
            if start < 0:
                # Keep a trailing 0xAA: it may be the first half of a sync split across reads.
                keep = 1 if buf.endswith(SYNC[:1]) else 0
                self.stats.noise_bytes += len(buf) - keep
                del buf[:len(buf) - keep]
                break
            if start:
                self.stats.noise_bytes += start
                del buf[:start]
            if len(buf) < HEADER_BYTES:
                break
            length, msg_type = buf[2], buf[3]
            expected = PAYLOAD_SIZES.get(msg_type)
            if length > MAX_PAYLOAD_BYTES or (expected is not None and length != expected):
                self.stats.bad_length += 1
                del buf[:1]
                continue
            total = HEADER_BYTES + length + CRC_BYTES
            if len(buf) < total:
                break
            body = bytes(buf[2:HEADER_BYTES + length])
            (crc,) = struct.unpack_from("<H", buf, HEADER_BYTES + length)
            if crc != crc16_ccitt(body):
                self.stats.bad_crc += 1
                del buf[:1]
                continue
            seq = buf[4]
            if seq == self._last_seq:
                # The same number again is a repeat (a serial bridge resending), not 255 frames lost.
                self.stats.duplicates += 1
                del buf[:total]
                continue
            self._count_gap(seq)
            out.append(BoardFrame(msg_type=msg_type, seq=seq, payload=bytes(buf[HEADER_BYTES:HEADER_BYTES + length])))
            self.stats.good += 1
            del buf[:total]
        return out

    def _count_gap(self, seq: int) -> None:
        # One sequence counter per direction (docs): every frame this side receives shares it.
        if self._last_seq is not None:
            self.stats.lost += (seq - self._last_seq - 1) % SEQ_MODULO
        self._last_seq = seq

    def reset(self) -> None:
        """Forget partial input and sequence history (after a reconnect the board may have restarted)."""
        self._buf.clear()
        self._last_seq = None


class Sequencer:
    """The sender's per-direction sequence counter."""

    def __init__(self) -> None:
        self._seq = 0

    def next(self) -> int:
        s = self._seq
        self._seq = (self._seq + 1) % SEQ_MODULO
        return s
