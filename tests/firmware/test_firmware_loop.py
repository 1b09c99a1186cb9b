"""The real sketch, built with the Debian toolchain, running in simavr against the real host driver."""

import math
import statistics
import struct

import pytest

from agritwin.hal.board import STANDARD_GRAVITY_MPS2, ArduinoBoard, BoardImu
from agritwin.hal.firmware_board import FirmwareBoard, FirmwareParams, SensorInput
from agritwin.hal.port import ReconnectingPort
from agritwin.hal.protocol import DRIVE_STRUCT, MsgType, encode_frame

STEP_S = 0.01
ENCODER_TYPE = 0x04                  # protocol v3: u32 t_us, i32 left_ticks, i32 right_ticks
ENCODER = struct.Struct("<Iii")
TRUTH = SensorInput(rate_dps=(12.3, -45.6, 78.9), specific_force_g=(0.12, -0.34, 0.98), temperature_c=31.5)
GYRO_LSB_RADPS = math.radians(1.0 / 14.375)
ACCEL_LSB_MPS2 = 0.0039 * STANDARD_GRAVITY_MPS2


class Rig:
    """A harness and the host driver on its pty, stepped together on one simulated clock."""

    def __init__(self, build_dir, params=FirmwareParams()):
        self.fw = FirmwareBoard(params, build_dir=build_dir)
        self.t_s = 0.0
        self.host = ArduinoBoard(ReconnectingPort(self.fw.open_port, name="fil"), clock=lambda: self.t_s)
        self.imu = BoardImu(self.host)
        self.encoder_frames = []
        dispatch = self.host._dispatch

        def record(msg_type, seq, payload, now):
            if msg_type == ENCODER_TYPE:
                self.encoder_frames.append(ENCODER.unpack(payload))
            dispatch(msg_type, seq, payload, now)

        self.host._dispatch = record
        self.ticks = (0, 0)

    def run(self, seconds, *, sensors=TRUTH, bus_held=False, drive=None, drive_period_s=0.1, step_s=STEP_S,
            ticks_per_step=(0, 0)):
        """Steps for `seconds`; `drive` (left, right ‰) is sent every drive_period_s; the encoders turn by
        ticks_per_step. Yields (t_s, pins)."""
        next_drive = self.t_s
        for _ in range(round(seconds / step_s)):
            if drive is not None and self.t_s >= next_drive - 1e-9:
                self.host.send(MsgType.DRIVE, DRIVE_STRUCT.pack(*drive))
                next_drive += drive_period_s
            self.ticks = (self.ticks[0] + ticks_per_step[0], self.ticks[1] + ticks_per_step[1])
            pins = self.fw.step(step_s, sensors, left_ticks=self.ticks[0], right_ticks=self.ticks[1],
                                bus_held=bus_held)
            self.t_s += step_s
            self.host.poll()
            yield self.t_s, pins

    def advance(self, seconds, **kw):
        return list(self.run(seconds, **kw))

    def close(self):
        self.host.close()
        self.fw.close()


@pytest.fixture(scope="module")
def session(firmware_built):
    """One board, booted once, through every scene in turn; each test checks what its scene recorded. The held bus
    comes last (it resets the board). Returns {scene: what it saw}."""
    rig = Rig(firmware_built)
    seen = {}
    try:
        rig.advance(0.3)                     # boot and sensor set-up
        rig.imu.read()
        rig.encoder_frames.clear()
        # IMU at rest on the bench while the wheels turn: 700 ticks/s forward on the left, 300 back on the right
        rig.advance(1.0, ticks_per_step=(7, -3))
        seen["imu"] = (rig.imu.read(), rig.host.status)
        frames = list(rig.encoder_frames)
        fed = rig.ticks
        rig.advance(0.1, ticks_per_step=(-7, 3))       # reversing counts back down
        seen["encoders"] = (frames, fed, rig.encoder_frames[-1])

        frame = bytearray(encode_frame(MsgType.DRIVE, 0, DRIVE_STRUCT.pack(700, 700)))
        frame[-1] ^= 0xFF                    # CRC broken
        rig.host.port.write(bytes(frame))
        ignored = rig.advance(1.0)
        status = rig.host.status
        obeyed = rig.advance(0.2, drive=(700, -700))   # the same command, intact, is obeyed
        seen["corrupted"] = (ignored, status, obeyed[-1][1])

        driven = rig.advance(0.5, drive=(500, -300))
        last_drive_s = rig.t_s - 0.1 + STEP_S          # the last DRIVE went out one period before the end
        silent = rig.advance(0.7, step_s=0.002)
        seen["watchdog"] = (driven[-1][1], last_drive_s, silent)

        rig.advance(0.3, drive=(600, 600))
        rig.imu.read()
        hold_s = rig.t_s
        first = rig.advance(1.0, drive=(600, 600), bus_held=True)
        second = rig.advance(0.8, drive=(600, 600), bus_held=True)
        held_imu, held_status = rig.imu.read(), rig.host.status
        rig.advance(0.5, drive=(600, 600))                 # released
        seen["held_bus"] = (hold_s, first, second, held_imu, held_status, rig.imu.read(), rig.fw.pins)
    finally:
        rig.close()
    return seen


def test_imu_frames_at_100_hz_within_one_lsb_of_the_truth(session):
    samples, status = session["imu"]
    assert 99 <= len(samples) <= 101
    periods = [b.board_time_us - a.board_time_us for a, b in zip(samples, samples[1:])]
    assert abs(statistics.mean(periods) - 10_000) < 50 and max(periods) - min(periods) < 1_000
    for s in samples:
        for got, want_dps in zip(s.gyro_radps, TRUTH.rate_dps):
            assert abs(got - math.radians(want_dps)) <= GYRO_LSB_RADPS
        for got, want_g in zip(s.accel_mps2, TRUTH.specific_force_g):
            assert abs(got - want_g * STANDARD_GRAVITY_MPS2) <= ACCEL_LSB_MPS2
        assert abs(s.temperature_c - TRUTH.temperature_c) <= 1.0 / 280.0
    assert status is not None and status.imu_ok


def test_a_corrupted_drive_frame_is_counted_not_obeyed(session):
    ignored, status, pins = session["corrupted"]
    assert all(p.left_permille == 0 and p.right_permille == 0 for _, p in ignored)
    assert status.rx_bad_frames == 1 and status.watchdog_stopped
    assert abs(pins.left_permille - 700) <= 4 and abs(pins.right_permille + 700) <= 4


def test_the_drive_watchdog_stops_the_motors_within_500_ms_of_silence(session):
    driven, last_drive_s, silent = session["watchdog"]
    assert abs(driven.left_permille - 500) <= 4 and abs(driven.right_permille + 300) <= 4
    stopped = [t for t, p in silent if p.left_permille == 0 and p.right_permille == 0]
    assert stopped, "motors never stopped"
    assert stopped[0] - last_drive_s <= 0.500 + 0.002   # + the frame's 1 ms on the wire and one step
    assert stopped[0] - last_drive_s > 0.4              # and not early: the host was only 100 ms late


def test_a_held_i2c_bus_resets_the_board_stops_the_motors_and_imu_frames_resume(session):
    hold_s, first, second, held_imu, held_status, resumed, pins = session["held_bus"]
    resets = [t for t, p in first if p.resets > 0]
    assert resets and resets[0] - hold_s <= 1.0
    stopped = [t for t, p in first if p.left_permille == 0 and p.right_permille == 0]
    assert stopped and stopped[0] - hold_s <= 1.0
    assert not held_imu and not held_status.imu_ok
    assert second[-1][1].resets == 1                   # one reset per held bus, not a reset loop
    # after the reset the host's commands are obeyed (the host decides; it sees imu_ok false), and a DRIVE frame
    # arriving during a slow I2C retry is not undone by the drive watchdog
    assert all(abs(p.left_permille - 600) <= 4 for _, p in second[-40:])
    assert len(resumed) >= 30                          # released: IMU frames again
    assert abs(resumed[-1].gyro_radps[2] - math.radians(TRUTH.rate_dps[2])) <= GYRO_LSB_RADPS
    assert abs(pins.left_permille - 600) <= 4          # the host's commands are obeyed again


def test_wheel_encoders_counted_on_interrupts_sent_at_50_hz(session):
    frames, fed, after_reverse = session["encoders"]
    assert 49 <= len(frames) <= 51
    periods = [b[0] - a[0] for a, b in zip(frames, frames[1:])]
    assert abs(statistics.mean(periods) - 20_000) < 100
    lefts, rights = [f[1] for f in frames], [f[2] for f in frames]
    assert lefts == sorted(lefts) and rights == sorted(rights, reverse=True)
    # the newest frame received was sent in the last encoder period (two steps) or, when that one is still on the
    # wire at the end (about 1.4 ms at 115200 baud; whether it is depends on the phase of the board's 100 Hz timer),
    # just before it: within three steps' ticks of what was fed
    assert fed[0] - 21 <= lefts[-1] <= fed[0] and fed[1] <= rights[-1] <= fed[1] + 9
    assert after_reverse[1] < lefts[-1] and after_reverse[2] > rights[-1]


@pytest.fixture(scope="module")
def strapped_twice(firmware_built):
    """Two boards with the gyro strapped to 0x69 given the same inputs: (frames, pins, IMU samples) of each."""

    def one_run():
        rig = Rig(firmware_built, FirmwareParams(gyro_address=0x69))
        frames = []
        dispatch = rig.host._dispatch
        rig.host._dispatch = lambda t, seq, payload, now: (frames.append((t, seq, payload, now)),
                                                           dispatch(t, seq, payload, now))
        try:
            pins = [p for _, p in rig.run(0.6, drive=(250, -400), ticks_per_step=(5, -2))]
            return frames, pins, rig.imu.read()
        finally:
            rig.close()

    return one_run(), one_run()


def test_a_gyro_strapped_to_0x69_is_found(strapped_twice):
    samples = strapped_twice[0][2]
    assert len(samples) >= 15
    assert abs(samples[-1].gyro_radps[1] - math.radians(TRUTH.rate_dps[1])) <= GYRO_LSB_RADPS


def test_the_lockstep_is_deterministic(strapped_twice):
    """Two runs with the same inputs see the same frames and pins, whatever the machine's load."""
    first, second = strapped_twice
    assert len(first[0]) > 60 and first[:2] == second[:2]
