"""Parameters of the row-following environment: action scaling, reward weights, start-state randomisation."""

from __future__ import annotations

from dataclasses import dataclass

from agritwin.errors import AgritwinError

OBS_MODES = ("image", "features")


class EnvError(AgritwinError):
    """An environment that cannot be built as asked (unknown observation mode, robot, scenario value …)."""


@dataclass(frozen=True)
class ActionParams:
    """action[0] ∈ [-1, 1] × max_yaw_rate_radps is the yaw rate (left > 0); action[1] ∈ [-1, 1] maps linearly to a
    forward speed in [0, max_speed_mps] (the robot does not reverse along a row). The on-board loop's default
    speed, 0.5 m/s, is action[1] = 0; its yaw-rate clamp, 1.5 rad/s, is action[0] = ±1."""

    max_yaw_rate_radps: float = 1.5
    max_speed_mps: float = 1.0

    def __post_init__(self) -> None:
        if not (self.max_yaw_rate_radps > 0 and self.max_speed_mps > 0):
            raise EnvError("max_yaw_rate_radps and max_speed_mps must be > 0")


@dataclass(frozen=True)
class RewardParams:
    """Per step: progress_per_m · (metres gained along the row) − dt · (cross_track_per_m_s · |cross-track m| +
    heading_per_rad_s · |heading error rad|) − per_damaged_plant · (crop plants crushed this step).

    At 0.5 m/s along the centre-line a step earns 0.5; 5 cm off the line costs 0.1 a step, 0.1 rad of heading
    0.05; a crushed plant costs as much as 0.2 m of progress."""

    progress_per_m: float = 10.0
    cross_track_per_m_s: float = 20.0
    heading_per_rad_s: float = 5.0
    per_damaged_plant: float = 2.0


@dataclass(frozen=True)
class StartParams:
    """The robot starts at the scenario's start pose, shifted across the row by a uniform draw in
    ±offset_range_m and turned by one in ±heading_range_deg (from the environment's np_random; 0 keeps the
    scenario's pose, as the runner does). The defaults make a fixed straight action leave the row band
    (0.375 m) within a few metres on most episodes: 10° of heading error is 0.17 m of drift per metre."""

    offset_range_m: float = 0.15
    heading_range_deg: float = 10.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.offset_range_m <= 0.5:
            raise EnvError(f"start offset range must be in [0, 0.5] m, got {self.offset_range_m}")
        if not 0.0 <= self.heading_range_deg <= 30.0:
            raise EnvError(f"start heading range must be in [0, 30] deg, got {self.heading_range_deg}")


@dataclass(frozen=True)
class FeatureParams:
    """Bounds of the "features" observation; values beyond them are clipped. A row found more than
    offset_limit_m to the side is not the robot's row anyway (rows are 0.75 m apart); the wheels saturate at
    1.5 m/s rim speed, so the body moves slower than speed_limit_mps and turns slower than
    yaw_rate_limit_radps (1.5 m/s on opposite sides of a 0.75 m track: 4 rad/s)."""

    offset_limit_m: float = 1.0
    speed_limit_mps: float = 2.0
    yaw_rate_limit_radps: float = 5.0


@dataclass(frozen=True)
class VarietyParams:
    """What every reset draws on top of the scenario (uniform draws from the environment's np_random), so an
    agent meets curved and straight rows, gaps, weeds and low and high sun: sine rows in sine_fraction of the
    episodes (amplitude and period in their ranges; the scenario's shape otherwise), the plants' gap fraction, the
    weed density, the sun's elevation and azimuth. Ranges stay inside the shipped scenarios' (curved: 0.3 m over
    10 m; gappy, weedy, low-sun, noon)."""

    sine_fraction: float = 0.5
    amplitude_range_m: tuple[float, float] = (0.1, 0.3)
    period_range_m: tuple[float, float] = (10.0, 20.0)
    gap_fraction_range: tuple[float, float] = (0.0, 0.25)
    weed_density_range_per_m2: tuple[float, float] = (0.0, 4.0)
    sun_elevation_range_deg: tuple[float, float] = (25.0, 80.0)
    sun_azimuth_range_deg: tuple[float, float] = (0.0, 359.0)

    def __post_init__(self) -> None:
        if not 0.0 <= self.sine_fraction <= 1.0:
            raise EnvError(f"sine_fraction must be in [0, 1], got {self.sine_fraction}")
        for name in ("amplitude_range_m", "period_range_m", "gap_fraction_range", "weed_density_range_per_m2",
                     "sun_elevation_range_deg", "sun_azimuth_range_deg"):
            lo, hi = getattr(self, name)
            if not lo <= hi:
                raise EnvError(f"{name}: low {lo} above high {hi}")
