"""The simulated clock's two schedules, camera frames and control ticks, shared by the runner and the gym env so
both fire their ticks at the same physics steps (the baseline policy then drives exactly as `agritwin run` does).

No PyBullet: the caller advances time (world.time_s) and asks which ticks are due, camera first, as the runner does.
"""

from __future__ import annotations

from dataclasses import dataclass

# Physics time accumulates dt steps in floating point: a tick is due within this much of its nominal time.
TICK_EPS_S = 1e-9


@dataclass
class TickSchedule:
    camera_period_s: float
    control_period_s: float
    next_camera_s: float = 0.0
    next_control_s: float = 0.0

    @classmethod
    def from_rates(cls, *, camera_fps: float, control_rate_hz: float) -> "TickSchedule":
        return cls(camera_period_s=1.0 / camera_fps, control_period_s=1.0 / control_rate_hz)

    def camera_due(self, t_s: float) -> bool:
        """True (and the next frame scheduled) when a camera frame is due at t_s."""
        if t_s >= self.next_camera_s - TICK_EPS_S:
            self.next_camera_s += self.camera_period_s
            return True
        return False

    def control_due(self, t_s: float) -> bool:
        """True (and the next control tick scheduled) when a control tick is due at t_s."""
        if t_s >= self.next_control_s - TICK_EPS_S:
            self.next_control_s += self.control_period_s
            return True
        return False

    def control_takes_next_frame(self) -> bool:
        """Whether the next control tick comes before the next camera frame (so it will use the latest one)."""
        return self.next_control_s < self.next_camera_s - TICK_EPS_S

    def ended(self, t_s: float, duration_s: float) -> bool:
        return t_s >= duration_s - TICK_EPS_S
