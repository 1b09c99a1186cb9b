"""The device interfaces the on-board code talks to. Small on purpose: a few methods each, no stubs "for later".

Sensors are polled: `read()` returns what arrived since the previous call (never blocks for long), so the same
loop runs against a simulated world stepped in lock-step or against real serial ports.
"""

from __future__ import annotations

from typing import Optional, Protocol, runtime_checkable

from agritwin.types import Frame

from .samples import EncoderSample, GpsFix, ImuSample


@runtime_checkable
class Clock(Protocol):
    def now_s(self) -> float: ...


@runtime_checkable
class Camera(Protocol):
    def read(self) -> Optional[Frame]:
        """The newest frame since the previous call, or None."""

    def close(self) -> None: ...


@runtime_checkable
class Imu(Protocol):
    def read(self) -> list[ImuSample]:
        """Every sample that arrived since the previous call, oldest first."""

    def close(self) -> None: ...


@runtime_checkable
class Gps(Protocol):
    def read(self) -> list[GpsFix]:
        """Every fix that arrived since the previous call, oldest first (no-fix epochs yield nothing)."""

    def close(self) -> None: ...


@runtime_checkable
class Encoders(Protocol):
    def read(self) -> list[EncoderSample]:
        """Every reading of both wheel encoders since the previous call, oldest first (cumulative counts)."""

    def close(self) -> None: ...


@runtime_checkable
class Drive(Protocol):
    def command(self, left_mps: float, right_mps: float) -> None:
        """Wheel speeds of the left and right pair; the board stops the motors if commands stop coming."""

    def close(self) -> None: ...


@runtime_checkable
class Sprayer(Protocol):
    def spray(self, valve_mask: int, *, duration_s: float) -> None:
        """Open the valves in valve_mask (bit i = valve i) for duration_s; 0 closes them."""

    def close(self) -> None: ...


class MonotonicClock:
    """The host's monotonic clock (real hardware)."""

    def now_s(self) -> float:
        import time

        return time.monotonic()


class ManualClock:
    """A clock the simulation sets: time moves only when the world steps."""

    def __init__(self, start_s: float = 0.0) -> None:
        self._t_s = float(start_s)

    def set(self, t_s: float) -> None:
        self._t_s = float(t_s)

    def now_s(self) -> float:
        return self._t_s
