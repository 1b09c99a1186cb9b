import numpy as np

from agritwin.hal.protocol import (DRIVE_STRUCT, IMU_STRUCT, FrameDecoder, MsgType, crc16_ccitt, encode_frame)


def test_crc_check_value():
    assert crc16_ccitt(b"123456789") == 0x29B1       # CRC-16/CCITT-FALSE catalogue check value
    assert crc16_ccitt(b"") == 0xFFFF


def test_decoder_finds_every_good_frame_in_random_noise():
    rng = np.random.default_rng(3)
    frames = [encode_frame(MsgType.IMU, i, IMU_STRUCT.pack(i, 1, 2, 3, 4, 5, 6, 7)) for i in range(200)]
    stream = bytearray()
    for f in frames:
        # Noise is full of 0xAA 0x55 pairs: false starts must not swallow the frame that follows.
        stream += rng.integers(0, 256, rng.integers(0, 40)).astype(np.uint8).tobytes() + b"\xaa\x55" * 2 + f
    dec = FrameDecoder()
    got = []
    for i in range(0, len(stream), 13):
        got += dec.feed(bytes(stream[i:i + 13]))
    assert [f.seq for f in got] == [i % 256 for i in range(200)]
    assert dec.stats.lost == 0 and dec.stats.rejected > 0 and dec.stats.noise_bytes > 0


def test_wrong_length_for_a_known_type_and_sequence_gaps():
    dec = FrameDecoder()
    bad = encode_frame(MsgType.DRIVE, 0, b"\x00\x00\x00")       # DRIVE is 4 bytes
    good = [encode_frame(MsgType.DRIVE, s, DRIVE_STRUCT.pack(1, 2)) for s in (1, 4)]
    got = dec.feed(bad + good[0] + good[1])
    assert [f.seq for f in got] == [1, 4] and dec.stats.bad_length == 1 and dec.stats.lost == 2
