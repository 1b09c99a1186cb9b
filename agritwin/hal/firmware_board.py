"""The board's own firmware in the loop: the built sketch runs in simavr (firmware/fil/, `make firmware`) and the
real host driver (`ArduinoBoard`) talks to it over a pseudo-terminal, as it would over the USB serial port.

`FirmwareBoard` owns the harness process. Simulated time moves only in `step()`: the chips' physical input
(angular rate, specific force, temperature) and the wheel encoders' cumulative ticks go in, the AVR runs that many
cycles, and the pins come back (wheel PWM and direction as the H-bridges see them, the 32 valve outputs). Every
step waits until the harness has taken exactly the bytes the host wrote before it and the host's side of the pty
holds exactly the bytes the board wrote during it, so a run is deterministic whatever the machine's load.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from agritwin.errors import DeviceError

from .protocol import BAUD, DRIVE_FULL_SCALE_PERMILLE

BUILD_DIR_ENV = "AGRITWIN_FIRMWARE_BUILD"
HARNESS_NAME = "agribot-fil"
FIRMWARE_NAME = "agribot_board.elf"
PWM_FULL_DUTY = 255               # the sketch's analogWrite range
MICRO = 1e6


def firmware_build_dir() -> Path:
    """Where `make firmware` puts the image and the harness (the repository's firmware/build/ unless the
    environment names another)."""
    env = os.environ.get(BUILD_DIR_ENV)
    return Path(env) if env else Path(__file__).resolve().parents[2] / "firmware" / "build"


def firmware_missing(build_dir: Optional[Path] = None) -> Optional[str]:
    """None when the harness and the image are built, else the one-line reason."""
    d = build_dir or firmware_build_dir()
    for name in (HARNESS_NAME, FIRMWARE_NAME):
        if not (d / name).is_file():
            return f"firmware not built ({d / name} missing: run `make firmware`)"
    return None


@dataclass(frozen=True)
class FirmwareParams:
    gyro_address: int = 0x68          # ITG-3200 AD0 low; 0x69 when strapped high (most breakouts)
    accel_address: int = 0x53         # ADXL345 SDO low; 0x1D when high
    # A step's reply or the board's bytes in the pty taking longer than this means the harness has died.
    reply_timeout_s: float = 30.0
    pty_poll_s: float = 0.0002


@dataclass(frozen=True)
class SensorInput:
    """What the two chips physically sense (body axes x forward, y left, z up)."""

    rate_dps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    specific_force_g: tuple[float, float, float] = (0.0, 0.0, 1.0)
    temperature_c: float = 25.0


@dataclass(frozen=True)
class BoardPins:
    """The board's outputs after a step, in the protocol's units."""

    board_time_us: int                # simulated time since the harness started (over resets)
    left_permille: int
    right_permille: int
    valve_mask: int
    resets: int                       # board resets seen (watchdog, ...)


def duty_to_permille(duty: int, forward: bool) -> int:
    magnitude = round(duty * DRIVE_FULL_SCALE_PERMILLE / PWM_FULL_DUTY)
    return magnitude if forward else -magnitude


class CountingPort:
    """The pty opened with pyserial, as the real serial port is, counting bytes each way for the lockstep."""

    def __init__(self, serial_port) -> None:
        self._port = serial_port
        self.written = 0
        self.read_total = 0

    @property
    def in_waiting(self) -> int:
        return self._port.in_waiting

    def read(self, size: int) -> bytes:
        data = self._port.read(size)
        self.read_total += len(data)
        return data

    def write(self, data: bytes) -> int:
        n = self._port.write(data)
        self._port.flush()
        self.written += len(data)
        return n

    def close(self) -> None:
        self._port.close()


class FirmwareBoard:
    def __init__(self, params: FirmwareParams = FirmwareParams(), *, build_dir: Optional[Path] = None) -> None:
        reason = firmware_missing(build_dir)
        if reason is not None:
            raise DeviceError(reason)
        d = build_dir or firmware_build_dir()
        self.params = params
        # The harness's messages go to a file, not a pipe: a pipe nobody drains fills up and blocks it mid-step.
        self._stderr = tempfile.TemporaryFile(mode="w+")
        try:
            self._proc = subprocess.Popen(
                [str(d / HARNESS_NAME), str(d / FIRMWARE_NAME), hex(params.gyro_address), hex(params.accel_address)],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr, text=True, bufsize=1)
        except OSError as exc:
            raise DeviceError(f"firmware harness {d / HARNESS_NAME}: cannot start ({exc.strerror or exc})") from None
        first = self._proc.stdout.readline().split()
        if len(first) != 2 or first[0] != "PTY":
            raise DeviceError(f"firmware harness did not start: {self._stderr_line()}")
        self.pty_path = first[1]
        self.port: Optional[CountingPort] = None
        self._host_bytes_before = 0     # written by ports closed earlier
        self._board_bytes = 0
        self._board_bytes_at_open = 0
        self.pins = BoardPins(0, 0, 0, 0, 0)

    def open_port(self) -> CountingPort:
        """The opener for the host driver's ReconnectingPort: the pty, raw, non-blocking."""
        import serial

        if self.port is not None:
            self._host_bytes_before += self.port.written
        # Bytes the board wrote before this port opened went to the earlier one: not waited for.
        self._board_bytes_at_open = self._board_bytes
        self.port = CountingPort(serial.Serial(self.pty_path, baudrate=BAUD, timeout=0))
        return self.port

    @property
    def host_bytes(self) -> int:
        return self._host_bytes_before + (self.port.written if self.port is not None else 0)

    def send_gps(self, data: bytes) -> None:
        """Bytes from the GPS receiver onto the board's Serial1 (paced there at the baud rate the firmware set)."""
        if data:
            self._command(f"G {data.hex()}\n", reply=False)

    def step(self, dt_s: float, sensors: SensorInput, *, left_ticks: int, right_ticks: int,
             bus_held: bool = False) -> BoardPins:
        dt_us = max(0, round(dt_s * MICRO))
        g, a = sensors.rate_dps, sensors.specific_force_g
        reply = self._command(
            f"S {dt_us} {self.host_bytes} {g[0]:.6f} {g[1]:.6f} {g[2]:.6f} {a[0]:.6f} {a[1]:.6f} {a[2]:.6f} "
            f"{sensors.temperature_c:.3f} {int(left_ticks)} {int(right_ticks)} {1 if bus_held else 0}\n", reply=True)
        fields = reply.split()
        if len(fields) != 9 or fields[0] != "R":
            raise DeviceError(f"firmware harness: unexpected reply {reply.strip()!r}")
        t_us, ld, ldir, rd, rdir, valves, resets, board_bytes = (int(x) for x in fields[1:])
        self._board_bytes = board_bytes
        self._wait_for_board_bytes()
        self.pins = BoardPins(board_time_us=t_us, left_permille=duty_to_permille(ld, bool(ldir)),
                              right_permille=duty_to_permille(rd, bool(rdir)), valve_mask=valves, resets=resets)
        return self.pins

    def _wait_for_board_bytes(self) -> None:
        if self.port is None:
            return
        deadline = time.monotonic() + self.params.reply_timeout_s
        while self.port.read_total + self.port.in_waiting < self._board_bytes - self._board_bytes_at_open:
            if time.monotonic() > deadline:
                raise DeviceError("firmware harness: the board's bytes did not reach the pty")
            time.sleep(self.params.pty_poll_s)

    def _command(self, line: str, *, reply: bool) -> str:
        if self._proc.poll() is not None:
            raise DeviceError(f"firmware harness exited: {self._stderr_line()}")
        try:
            self._proc.stdin.write(line)
            self._proc.stdin.flush()
            if not reply:
                return ""
            out = self._proc.stdout.readline()
        except (BrokenPipeError, OSError):
            out = ""
        if not out:
            raise DeviceError(f"firmware harness exited: {self._stderr_line()}")
        return out

    def _stderr_line(self) -> str:
        if self._proc.poll() is None:
            return "no reply"
        self._stderr.seek(0)
        text = self._stderr.read().strip()
        return text.splitlines()[-1] if text else f"exit status {self._proc.returncode}"

    def close(self) -> None:
        if self.port is not None:
            self.port.close()
            self.port = None
        if self._proc.poll() is None:
            try:
                self._proc.stdin.write("Q\n")
                self._proc.stdin.flush()
                self._proc.wait(timeout=5)
            except (BrokenPipeError, OSError, subprocess.TimeoutExpired):
                self._proc.kill()
                self._proc.wait()
        self._stderr.close()
