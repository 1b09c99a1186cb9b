"""The SPRAY frame of protocol version 2 (32-bit valve mask): byte layout, round trip host → simulated board, and
the frames a receiver must refuse (version-1 length, bad CRC, masks that do not fit)."""

import numpy as np
import pytest

from agritwin.errors import ProtocolError
from agritwin.hal.protocol import (PROTOCOL_VERSION, SPRAY_STRUCT, SPRAY_VALVES, FrameDecoder, MsgType, crc16_ccitt,
                                   decode_spray, encode_frame, encode_spray)
from agritwin.hal.samples import TruthState
from agritwin.hal.sim_devices import make_sim_board, sim_board_views


def test_version_2_spray_payload_is_a_little_endian_u32_mask_and_u16_time():
    assert PROTOCOL_VERSION >= 2 and SPRAY_VALVES == 32 and SPRAY_STRUCT.size == 6
    payload = encode_spray((1 << 31) | 0b101, 250)
    assert payload == bytes([0x05, 0x00, 0x00, 0x80, 0xFA, 0x00])
    frame = encode_frame(MsgType.SPRAY, 7, payload)
    body = bytes([6, 0x11, 7]) + payload
    crc = crc16_ccitt(body)
    assert frame == b"\xAA\x55" + body + bytes([crc & 0xFF, crc >> 8])
    assert decode_spray(payload) == ((1 << 31) | 0b101, 250)


def test_every_valve_bit_round_trips_through_the_decoder():
    dec = FrameDecoder()
    stream = b"".join(encode_frame(MsgType.SPRAY, v, encode_spray(1 << v, 10 * v)) for v in range(SPRAY_VALVES))
    got = [decode_spray(f.payload) for f in dec.feed(stream)]
    assert got == [(1 << v, 10 * v) for v in range(SPRAY_VALVES)]
    assert dec.stats.rejected == 0 and dec.stats.lost == 0


def test_malformed_spray_frames_are_refused_and_the_next_good_one_is_found():
    dec = FrameDecoder()
    v1 = encode_frame(MsgType.SPRAY, 0, bytes([0b11, 0xFA, 0x00]))        # version 1: u8 mask, 3 bytes
    corrupt = bytearray(encode_frame(MsgType.SPRAY, 1, encode_spray(0xFFFF_FFFF, 100)))
    corrupt[8] ^= 0x01                                                     # one bit of the mask flipped
    long = encode_frame(MsgType.SPRAY, 2, encode_spray(1, 5) + b"\x00")    # 7 bytes
    good = encode_frame(MsgType.SPRAY, 3, encode_spray(1 << 20, 40))
    got = dec.feed(v1 + bytes(corrupt) + long + good)
    assert [(f.seq, decode_spray(f.payload)) for f in got] == [(3, (1 << 20, 40))]
    assert dec.stats.bad_length == 2 and dec.stats.bad_crc == 1


def test_encoder_refuses_masks_and_times_that_do_not_fit():
    for mask in (1 << 32, -1):
        with pytest.raises(ProtocolError, match="32-bit"):
            encode_spray(mask, 10)
    for ms in (-1, 65536):
        with pytest.raises(ProtocolError, match="open time"):
            encode_spray(1, ms)
    with pytest.raises(ProtocolError, match="expected 6"):
        decode_spray(bytes([1, 0, 0]))


def test_host_sprayer_reaches_the_simulated_board_with_high_valves():
    sprays = []
    board = make_sim_board(rng=np.random.default_rng(0), on_spray=lambda mask, ms: sprays.append((mask, ms)))
    _, _, _, _, sprayer = sim_board_views(board, clock=lambda: 0.0)
    sprayer.spray((1 << 31) | (1 << 17), duration_s=0.125)
    sprayer.spray(1 << 3, duration_s=0.0)
    sprayer.spray(1, duration_s=100.0)                                     # clipped to 65.535 s
    board.feed(TruthState(stamp_s=0.01, x_m=0.0, y_m=0.0, yaw_rad=0.0, speed_mps=0.0, yaw_rate_radps=0.0,
                          accel_fwd_mps2=0.0))
    assert sprays == [((1 << 31) | (1 << 17), 125), (1 << 3, 0), (1, 65535)]
    with pytest.raises(ProtocolError, match="32-bit"):
        sprayer.spray(1 << 32, duration_s=0.1)
    assert board.rx.stats.rejected == 0
