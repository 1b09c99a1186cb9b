"""Protocol version 3: the ENCODER frame (wheel encoders' cumulative counts) — byte layout, wrapping, the host
driver, the simulated board's 50 Hz stream and the direct backend that hands the same counts over as values."""

import math

import numpy as np
import pytest

from agritwin.errors import ProtocolError
from agritwin.hal.board import ArduinoBoard, BoardEncoders
from agritwin.hal.config import parse_hal
from agritwin.hal.interfaces import Encoders
from agritwin.hal.port import ReconnectingPort
from agritwin.hal.protocol import (ENCODER_STRUCT, ENCODER_TICKS_PER_REV, PROTOCOL_VERSION, FrameDecoder, MsgType,
                                   decode_encoder, encode_encoder, encode_frame, tick_delta, wrap_int32)
from agritwin.hal.resolve import open_hal
from agritwin.hal.samples import TruthState
from agritwin.hal.sim_devices import make_sim_board
from agritwin.hal.sim_direct import DirectEncoders
from agritwin.hal.sim_encoders import SimEncoderParams, encoder_counts


def test_version_3_encoder_payload_is_u32_time_and_two_i32_counts():
    assert PROTOCOL_VERSION == 3 and ENCODER_STRUCT.size == 12 and MsgType.ENCODER == 0x04
    assert ENCODER_TICKS_PER_REV == 1024
    payload = encode_encoder(0x01020304, -2, 70000)
    assert payload == bytes([4, 3, 2, 1, 0xFE, 0xFF, 0xFF, 0xFF, 0x70, 0x11, 0x01, 0x00])
    assert decode_encoder(payload) == (0x01020304, -2, 70000)
    with pytest.raises(ProtocolError, match="expected 12"):
        decode_encoder(payload[:8])
    frames = FrameDecoder().feed(encode_frame(MsgType.ENCODER, 5, payload) + encode_frame(MsgType.ENCODER, 6, b"\0" * 8))
    assert [(f.seq, f.payload) for f in frames] == [(5, payload)]   # the short one is a bad length


def test_counts_wrap_as_int32_and_deltas_cross_the_wrap():
    assert wrap_int32(2 ** 31) == -2 ** 31 and wrap_int32(-2 ** 31 - 1) == 2 ** 31 - 1
    assert tick_delta(wrap_int32(2 ** 31 + 5), 2 ** 31 - 10) == 15
    assert tick_delta(-2 ** 31 + 3, 2 ** 31 - 2) == 5 and tick_delta(10, 30) == -20


def test_simulated_counts_are_whole_ticks_of_the_rolled_distance():
    p = SimEncoderParams(wheel_radius_m=0.15)
    per_tick = 2 * math.pi * 0.15 / 1024
    t = TruthState(stamp_s=0.0, x_m=0, y_m=0, yaw_rad=0, left_wheel_m=10.5 * per_tick, right_wheel_m=-0.5 * per_tick)
    assert encoder_counts(t, params=p) == (10, -1)


def _drive(feed, seconds, left_mps, right_mps, dt=1 / 240):
    for k in range(1, int(round(seconds / dt)) + 1):
        t = k * dt
        feed(TruthState(stamp_s=t, x_m=0, y_m=0, yaw_rad=0, left_wheel_m=left_mps * t, right_wheel_m=right_mps * t))


def test_simulated_board_sends_encoders_at_50_hz_and_the_host_reads_them():
    board = make_sim_board(rng=np.random.default_rng(0), encoders=SimEncoderParams())
    host = ArduinoBoard(ReconnectingPort(lambda: board.line, name="sim:board"), clock=lambda: 0.0)
    enc = BoardEncoders(host)
    assert isinstance(enc, Encoders)
    _drive(board.feed, 1.0, 0.5, -0.25)
    got = enc.read()
    assert len(got) == 50 and [s.board_time_us for s in got[:2]] == [10000, 30000]
    per_tick = SimEncoderParams().metres_per_tick
    # The counts of the physics step in which the board's tick fell (within 1/240 s after 0.99 s).
    for ticks, speed in ((got[-1].left_ticks, 0.5), (got[-1].right_ticks, -0.25)):
        rolled = sorted((speed * 0.99, speed * (0.99 + 1 / 240)))
        assert rolled[0] - per_tick <= ticks * per_tick <= rolled[1]
    assert host.decoder.stats.lost == 0 and host.decoder.stats.rejected == 0
    assert len(host.imu_queue) == 101   # the IMU stream (ticks 0..100) is unchanged beside it


def test_direct_encoders_give_the_same_counts_as_the_wire():
    board = make_sim_board(rng=np.random.default_rng(0), encoders=SimEncoderParams())
    host = ArduinoBoard(ReconnectingPort(lambda: board.line, name="sim:board"), clock=lambda: 0.0)
    direct = DirectEncoders(SimEncoderParams())
    _drive(lambda t: (board.feed(t), direct.feed(t)), 0.7, 0.4, 0.3)
    wire = [(s.board_time_us, s.left_ticks, s.right_ticks) for s in BoardEncoders(host).read()]
    assert wire == [(s.board_time_us, s.left_ticks, s.right_ticks) for s in direct.read()]


def test_open_hal_gives_encoders_on_the_simulated_board_and_on_a_serial_board():
    cfg = parse_hal({"imu": {"driver": "sim"}, "encoders": {"driver": "sim", "wheel_radius_m": 0.2}})
    hal = open_hal(cfg, rng=np.random.default_rng(0), clock=lambda: 0.0)
    assert hal.encoders.board is hal.imu.board
    _drive(hal.feed, 0.1, 1.0, 1.0)
    assert len(hal.encoders.read()) == 5
    assert parse_hal({"encoders": {"driver": "serial", "port": "/dev/ttyACM0"}}).spec("encoders").port == "/dev/ttyACM0"
