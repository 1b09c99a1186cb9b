import json
import threading
import time

import pytest

import agritwin.hal.port
from agritwin.cli import main
from agritwin.hal.nmea import encode
from agritwin.hal.protocol import IMU_STRUCT, STATUS_STRUCT, MsgType, encode_frame

from .ptys import PtyDevice, start_thread

JOIN_S = 5.0
GGA = "GPGGA,120001.00,4723.86200,N,00832.73600,E,1,08,0.9,410.0,M,47.0,M,,"
RMC = "GPRMC,120001.00,A,4723.86200,N,00832.73600,E,0.972,45.00,010626,,,A"


@pytest.fixture
def opened(monkeypatch):
    """Set once the CLI has opened its port: pyserial flushes the input on open, so the device waits for it."""
    event = threading.Event()
    real = agritwin.hal.port.serial_opener

    def signalling_opener(*args, **kwargs):
        open_port = real(*args, **kwargs)

        def open_and_signal():
            dev = open_port()
            event.set()
            return dev

        return open_and_signal

    monkeypatch.setattr(agritwin.hal.port, "serial_opener", signalling_opener)
    return event


def test_hal_gps_prints_one_json_line_per_fix_and_the_counts(capsys, opened):
    dev = PtyDevice()

    def device():
        assert opened.wait(JOIN_S)
        bad = bytearray(encode(GGA))
        bad[8] ^= 0x04
        dev.write(encode(RMC) + encode(GGA) + bytes(bad) + b"\x7f\x00garbage" + encode(GGA.replace("120001", "120002")))

    worker = start_thread(device)
    assert main(["hal", "gps", "--port", dev.path, "--json", "--count", "2", "--duration", "4"]) == 0
    worker.join(JOIN_S)
    out, err = capsys.readouterr()
    lines = [json.loads(line) for line in out.splitlines()]
    assert len(lines) == 2
    assert lines[0]["time"] == "2026-06-01T12:00:01.00Z" and abs(lines[0]["lat"] - 47.397700) < 1e-6
    assert lines[0]["fix_quality"] == 1 and lines[0]["satellites"] == 8 and lines[0]["hdop"] == 0.9
    assert abs(lines[0]["speed_mps"] - 0.5) < 1e-3 and lines[0]["course_deg"] == 45.0
    assert "speed_mps" in lines[1]     # RMC of the previous second, within max_velocity_age_s
    assert "gps: 3 good, 1 rejected sentences (checksum 1)" in err
    dev.close()


def test_hal_imu_json_over_a_pty(capsys, opened):
    dev = PtyDevice()

    def device():
        assert opened.wait(JOIN_S)
        dev.write(b"".join(encode_frame(MsgType.IMU, i, IMU_STRUCT.pack(i * 10_000, 0, 0, 1150, 0, 0, 256, -13200))
                           for i in range(3)))

    worker = start_thread(device)
    assert main(["hal", "imu", "--port", dev.path, "--json", "--count", "3", "--duration", "4"]) == 0
    worker.join(JOIN_S)
    out, err = capsys.readouterr()
    recs = [json.loads(line) for line in out.splitlines()]
    assert [r["seq"] for r in recs] == [0, 1, 2] and recs[2]["board_time_us"] == 20_000
    assert abs(recs[0]["gyro_dps"][2] - 80.0) < 1e-9 and abs(recs[0]["temperature_c"] - 35.0) < 1e-9
    assert "imu: 3 good, 0 rejected frames" in err
    dev.close()


def test_hal_probe_reads_a_board_over_a_pty(tmp_path, capsys):
    dev = PtyDevice()
    cfg = tmp_path / "hal.yaml"
    cfg.write_text(f"hal:\n  imu: {{driver: serial, port: {dev.path}}}\n  drive: {{driver: serial, port: {dev.path}}}\n")
    stop = []

    def device():
        i = 0
        while not stop and i < 200:
            dev.write(encode_frame(MsgType.IMU, i, IMU_STRUCT.pack(i * 10_000, 14, 0, 0, 0, 0, 256, -13200)))
            if i % 50 == 0:
                dev.write(encode_frame(MsgType.STATUS, i, STATUS_STRUCT.pack(i * 10, 1, 0, 0, 0)))
            i += 1
            time.sleep(0.005)

    worker = start_thread(device)
    assert main(["hal", "probe", str(cfg), "--seconds", "0.5"]) == 0
    stop.append(True)
    worker.join(JOIN_S)
    out = capsys.readouterr().out
    assert "opened imu (serial), drive (serial)" in out
    imu_line = next(line for line in out.splitlines() if line.startswith("imu:"))
    assert "no samples" not in imu_line and "+0.97" in imu_line   # 14 counts = 0.974 °/s on x
    assert f"drive: connected on {dev.path} (nothing sent)" in out
    # The probe must not have commanded anything: nothing came back to the device.
    assert dev.read_available() == b""
    dev.close()


def test_bad_configs_fail_in_one_line_with_exit_2(tmp_path, capsys):
    cases = {
        "hal:\n  imu: {driver: usb}\n": "hal.imu.driver: unknown driver 'usb' (known: sim, serial)",
        "hal:\n  imu: {driver: serial}\n": "hal.imu.port: missing required key",
        "hal:\n  gps: {driver: sim}\n": "hal.origin_wgs84: missing required key",
        "hal:\n  imu: {driver: serial, port: /dev/ttyNOPE9}\n": "/dev/ttyNOPE9: cannot open",
        "hal:\n  lidar: {driver: sim}\n": "hal.lidar: unknown key",
        "other: 1\n": "hal: missing required key",
    }
    for i, (text, expected) in enumerate(cases.items()):
        cfg = tmp_path / f"c{i}.yaml"
        cfg.write_text(text)
        assert main(["hal", "probe", str(cfg), "--seconds", "0.1"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and expected in err[0], (text, err)


def test_a_capture_on_stdin_is_read_to_the_end(monkeypatch, capsys):
    import io

    import numpy as np

    from agritwin.hal.samples import TruthState
    from agritwin.hal.sim_imu import SimImu

    capture = SimImu(rng=np.random.default_rng(0)).feed(TruthState(stamp_s=0.49, x_m=0, y_m=0, yaw_rad=0))
    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(b"\x00junk" + capture)))
    assert main(["hal", "imu", "--port", "-", "--json"]) == 0
    out, err = capsys.readouterr()
    assert len(out.splitlines()) == 50 and "imu: 50 good, 0 rejected frames" in err and "5 noise bytes" in err
    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(encode(GGA) + encode(GGA)[:20])))
    assert main(["hal", "gps", "--port", "-"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("12:00:01.00  47.3977000 8.5456000  q=1 sats=8") and "1 good, 1 rejected sentences (truncated 1)" in err
