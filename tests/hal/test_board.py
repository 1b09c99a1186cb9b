import math
import threading
import time

from agritwin.hal.board import ArduinoBoard, BoardDrive, BoardGps, BoardImu, BoardSprayer
from agritwin.hal.nmea import encode
from agritwin.hal.protocol import (DRIVE_STRUCT, IMU_STRUCT, SPRAY_STRUCT, STATUS_STRUCT, FrameDecoder, MsgType,
                                   encode_frame)

from .ptys import PtyDevice, run_until, start_thread

JOIN_S = 5.0


def imu_frame(seq: int) -> bytes:
    # gyro z = 115 counts = 8 °/s per seq (14.375 LSB per °/s), accel z = 1 g (256 counts of 3.9 mg ≈ 0.998 g)
    return encode_frame(MsgType.IMU, seq, IMU_STRUCT.pack(seq * 10_000, 0, 0, 115 * seq, 0, 0, 256, -13200))


def test_imu_and_gps_pass_through_survive_noise_corruption_and_a_replug():
    dev = PtyDevice()
    board = ArduinoBoard(dev.port(), clock=time.monotonic)
    imu, gps = BoardImu(board), BoardGps(board)
    samples, fixes = [], []
    gga = encode("GNGGA,120000.00,4723.86200,N,00832.73600,E,4,12,0.6,410.0,M,47.0,M,1.0,0001")

    def device():
        bad = bytearray(imu_frame(1))
        bad[9] ^= 0xFF                                                    # payload corrupted: CRC fails
        dev.write(imu_frame(0) + bytes(bad) + b"\xaa\x00\x55\xaa\xaa" + imu_frame(2))
        dev.write(encode_frame(MsgType.GPS_NMEA, 3, gga[:40]) + encode_frame(MsgType.GPS_NMEA, 4, gga[40:]))
        dev.write(imu_frame(5)[:10])                                      # cut short by the unplug
        time.sleep(0.2)
        dev.unplug()
        time.sleep(0.2)
        dev.plug()
        time.sleep(0.3)
        dev.write(encode_frame(MsgType.STATUS, 0, STATUS_STRUCT.pack(1234, 0x03, 1, 0, 0)))
        dev.write(b"".join(imu_frame(s) for s in range(1, 4)))

    worker = start_thread(device)

    def step():
        samples.extend(imu.read())
        fixes.extend(gps.read())

    ok = run_until(step, lambda: len(samples) >= 5 and not worker.is_alive(), timeout_s=JOIN_S)
    worker.join(JOIN_S)
    assert ok and not worker.is_alive(), f"{len(samples)} samples"
    assert [s.seq for s in samples] == [0, 2, 1, 2, 3]
    assert abs(samples[1].gyro_radps[2] - math.radians(16.0)) < 1e-12
    assert abs(samples[0].accel_mps2[2] - 9.79) < 0.02 and abs(samples[0].temperature_c - 35.0) < 1e-9
    assert len(fixes) == 1 and fixes[0].fix_quality == 4 and fixes[0].talker == "GN"
    assert abs(fixes[0].lat_deg - (47 + 23.862 / 60)) < 1e-9
    assert board.status is not None and board.status.imu_ok and board.status.gps_seen and board.status.uptime_ms == 1234
    assert board.decoder.stats.bad_crc >= 1 and board.nmea.stats.rejected == 0
    assert board.port.disconnects >= 1 and board.port.reconnects >= 1
    board.close()
    dev.close()


def test_drive_and_spray_commands_reach_the_device_framed():
    dev = PtyDevice()
    board = ArduinoBoard(dev.port(), clock=time.monotonic)
    drive, sprayer = BoardDrive(board), BoardSprayer(board)
    drive.command(0.5, -2.0)            # clipped to full reverse
    sprayer.spray(0b10, duration_s=0.25)
    got = []
    decoder = FrameDecoder()
    run_until(lambda: got.extend(decoder.feed(dev.read_available())), lambda: len(got) >= 2, timeout_s=JOIN_S)
    assert [f.msg_type for f in got] == [MsgType.DRIVE, MsgType.SPRAY] and [f.seq for f in got] == [0, 1]
    assert DRIVE_STRUCT.unpack(got[0].payload) == (500, -1000)
    assert SPRAY_STRUCT.unpack(got[1].payload) == (0b10, 250)
    board.close()
    dev.close()


def test_writes_to_an_unplugged_board_fail_soft():
    dev = PtyDevice()
    board = ArduinoBoard(dev.port(), clock=time.monotonic)
    dev.unplug()
    done = threading.Event()

    def hammer():
        for _ in range(50):
            BoardDrive(board).command(0.1, 0.1)
            board.poll()
        done.set()

    t = start_thread(hammer)
    t.join(JOIN_S)
    assert done.is_set()
    board.close()


def test_poll_returns_while_the_board_never_stops_talking():
    dev = PtyDevice()
    board = ArduinoBoard(dev.port(), clock=time.monotonic)
    stop = threading.Event()

    def chatter():
        seq = 0
        while not stop.is_set():
            dev.write(imu_frame(seq % 256))
            seq += 1
            time.sleep(0.0005)

    worker = start_thread(chatter)
    try:
        durations, total = [], 0
        for _ in range(20):
            t0 = time.monotonic()
            total += len(BoardImu(board).read())
            durations.append(time.monotonic() - t0)
        assert max(durations) < 0.2 and total > 0
    finally:
        stop.set()
        worker.join(JOIN_S)
        board.close()
        dev.close()
