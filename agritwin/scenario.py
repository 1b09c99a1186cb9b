"""Scenario files: which field, the lighting, the robots, the camera, the run. Validated when loaded."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal, Optional

from pydantic import Field, model_validator

from agritwin.strict_model import StrictModel

from agritwin.camera_model import CameraModel
from agritwin.config import FIELDS_DIR, deep_merge, read_yaml, validate
from agritwin.errors import ScenarioError, excerpt
from agritwin.field_size import check_field_size
from agritwin.sim.field import rows_outside_perimeter
from agritwin.sim.field_spec import FieldSpec
from agritwin.sim.appearance import AppearanceSpec
from agritwin.sim.lighting import LightingSpec


class FieldRef(StrictModel):
    file: str
    overrides: dict[str, Any] = Field(default_factory=dict)


class CameraSpec(StrictModel):
    width_px: int = Field(400, ge=16, le=4096)
    height_px: int = Field(300, ge=16, le=4096)
    fps: float = Field(15.0, gt=0, le=120)
    vfov_deg: float = Field(45.0, gt=5, lt=150)
    height_m: float = Field(1.10, gt=0.2, le=5)
    tilt_from_vertical_deg: float = Field(30.0, ge=0, lt=80)
    forward_m: float = Field(0.30, ge=-1, le=2)
    noise_std: Optional[float] = Field(None, ge=0, le=50,
                                       description="sensor read noise (0-255 units); default: appearance.read_noise_std "
                                                   "with an appearance section, else 2.0")
    auto_exposure: bool = True
    distortion_k1: float = Field(0.0, ge=-1, le=1, description="radial lens distortion k1 (OpenCV model)")
    distortion_k2: float = Field(0.0, ge=-1, le=1, description="radial lens distortion k2 (OpenCV model)")

    def model(self) -> CameraModel:
        return CameraModel(
            width_px=self.width_px, height_px=self.height_px, vfov_deg=self.vfov_deg, height_m=self.height_m,
            tilt_from_vertical_deg=self.tilt_from_vertical_deg, forward_m=self.forward_m, fps=self.fps,
            distortion_k1=self.distortion_k1, distortion_k2=self.distortion_k2,
        )


class RobotSpec(StrictModel):
    id: str = Field(pattern=r"^[A-Za-z0-9_-]{1,32}$")
    start_row: int = Field(0, ge=0)
    rows: Optional[list[int]] = Field(None, min_length=1, description="rows in the order to do them; default [start_row]")
    start_along_m: float = Field(0.0, ge=-10)
    start_offset_m: float = Field(0.0, ge=-1, le=1)
    start_heading_deg: float = Field(0.0, ge=-45, le=45)
    speed_mps: float = Field(0.5, gt=0, le=2.0)
    hal: Optional[dict[str, Any]] = Field(None, description="the robot's HAL (agritwin.hal.config); sim drivers only")


class OutputsSpec(StrictModel):
    trajectory: bool = True
    report: bool = True


class FleetLinkSpec(StrictModel):
    latency_s: float = Field(0.15, ge=0, le=30)
    jitter_s: float = Field(0.05, ge=0, le=30)
    loss: float = Field(0.0, ge=0, lt=1)


class FleetRtkSpec(StrictModel):
    """Each fleet robot's RTK receiver, as headland traffic sees it through the robot's reports (runner/rtk.py;
    the defaults are its RtkParams')."""

    rate_hz: float = Field(10.0, gt=0, le=100, description="fixes per second")
    noise_sd_m: float = Field(0.02, ge=0, le=1, description="fix noise, standard deviation per axis (m)")
    latency_s: float = Field(0.1, ge=0, le=5, description="from a fix's epoch to the robot having it (s)")
    outage_interval_s: float = Field(120.0, gt=0, le=1e9, description=(
        "mean time between losses of the RTK fix (s, exponential); a large value turns outages off"))
    outage_min_s: float = Field(2.0, ge=0, le=3600, description="shortest outage (s)")
    outage_max_s: float = Field(10.0, ge=0, le=3600, description="longest outage (s)")
    bound_sigmas: float = Field(3.0, ge=0, le=10, description="a fix's error bound, in noise standard deviations")
    odometry_drift_fraction: float = Field(0.02, ge=0, le=1, description=(
        "the report's bound grows by this share of the distance driven since its fix"))

    @model_validator(mode="after")
    def _outage_range(self) -> "FleetRtkSpec":
        if self.outage_min_s > self.outage_max_s:
            raise ValueError(f"outage_min_s ({self.outage_min_s}) must be <= outage_max_s ({self.outage_max_s})")
        return self


class FleetSpec(StrictModel):
    """The robots get their rows from the coverage planner through a central unit over lossy links."""

    link: FleetLinkSpec = FleetLinkSpec()
    rtk: FleetRtkSpec = Field(FleetRtkSpec(), description="the robots' RTK receivers (position reports for traffic)")
    outages_s: dict[str, list[tuple[float, float]]] = Field(default_factory=dict)  # robot id -> link down [start, end)
    failures_s: dict[str, float] = Field(default_factory=dict)  # robot id -> stops for good at this time
    offline_policy: Literal["hold", "continue_released"] = "hold"
    stale_after_s: float = Field(5.0, gt=0)
    lost_after_s: float = Field(60.0, gt=0)
    offline_after_s: float = Field(10.0, gt=0)
    telemetry_rate_hz: float = Field(1.0, gt=0, le=50)


class Scenario(StrictModel):
    name: str
    seed: int = Field(0, ge=0, lt=2**63)
    duration_s: float = Field(30.0, gt=0, le=36000)
    field: FieldRef
    lighting: LightingSpec = LightingSpec()
    camera: CameraSpec = CameraSpec()
    appearance: Optional[AppearanceSpec] = Field(None, description=(
        "the realistic look (issue 16): how the field and the camera look. Left out: the classic look (flat-coloured "
        "plants, plain soil and camera), which the closed-loop baselines were measured on. Given, even as "
        "'appearance: {}', it turns the realistic look on: every knob left out is drawn by the seed from a "
        "realistic range (domain randomisation)"))
    robots: list[RobotSpec] = Field(min_length=1)
    control: dict[str, Any] = Field(default_factory=dict, description="overrides of agritwin.robot ControlParams")
    outputs: OutputsSpec = OutputsSpec()
    transport: Literal["direct", "wire", "firmware"] = "direct"
    render_workers: int = Field(0, ge=0, le=16, description="camera render processes; 0 renders in the main process")
    fleet: Optional[FleetSpec] = None
    spraying: bool = Field(False, description="run the weed unit and the spot sprayer on board; score the sprays")

    @model_validator(mode="after")
    def _unique_ids(self) -> "Scenario":
        ids = [r.id for r in self.robots]
        dup = sorted({i for i in ids if ids.count(i) > 1})
        if dup:
            raise ValueError(f"robot ids must be unique, repeated: {', '.join(dup)}")
        if self.fleet is not None:
            for key in ("outages_s", "failures_s"):
                unknown = sorted(set(getattr(self.fleet, key)) - set(ids))
                if unknown:
                    raise ValueError(f"fleet.{key}: no robot '{unknown[0]}' (robots: {', '.join(ids)})")
            if not self.fleet.stale_after_s < self.fleet.lost_after_s:
                raise ValueError("fleet: stale_after_s must be below lost_after_s")
        return self


def resolve_field_path(name: str, *, relative_to: Path | None = None, source: Path | str | None = None) -> Path:
    """A field file is found as given, next to the scenario, or in assets/fields/."""
    candidates = [Path(name)]
    if relative_to is not None:
        candidates.append(relative_to / name)
    candidates.append(FIELDS_DIR / name)
    for c in candidates:
        if c.is_file():
            return c
    where = f"{source}: field.file: " if source else ""
    looked = ", ".join(str(c.parent) for c in candidates)
    raise ScenarioError(f"{where}field file '{name}' not found (looked in {looked})")


def load_field_spec(path: Path | str, overrides: Optional[dict] = None, *, source: Path | str | None = None) -> FieldSpec:
    """Read a field file, apply scenario overrides, validate. Errors name the file and the key path."""
    path = Path(path)
    data = read_yaml(path)
    if overrides:
        data = deep_merge(data, overrides)
    where = f"{source} (field.overrides on {path.name})" if (source and overrides) else str(path)
    spec = validate(FieldSpec, data, source=where)
    check_field_size(spec, source=where)
    outside = rows_outside_perimeter(spec)
    if outside:
        shown = ", ".join(str(i) for i in outside[:5]) + (" …" if len(outside) > 5 else "")
        raise ScenarioError(f"{where}: rows: rows {shown} leave the field perimeter")
    return spec


def load_scenario(path: Path | str) -> tuple[Scenario, FieldSpec]:
    path = Path(path)
    return scenario_from_data(read_yaml(path), path=path)


def scenario_from_data(data: dict, *, path: Path) -> tuple[Scenario, FieldSpec]:
    """A scenario mapping as read from `path` (which names it in errors and anchors its field file), validated."""
    path = Path(path)
    scenario = validate(Scenario, data, source=path)
    field_path = resolve_field_path(scenario.field.file, relative_to=path.parent, source=path)
    field = load_field_spec(field_path, scenario.field.overrides, source=path)
    for i, robot in enumerate(scenario.robots):
        if robot.start_row >= field.rows.count:
            raise ScenarioError(
                f"{path}: robots[{i}].start_row: row {robot.start_row} does not exist (the field has {field.rows.count} rows)"
            )
        for j, row in enumerate(robot.rows or []):
            if not 0 <= row < field.rows.count:
                raise ScenarioError(
                    f"{path}: robots[{i}].rows[{j}]: row {row} does not exist (the field has {field.rows.count} rows)"
                )
    control_params(scenario, source=path)
    for i, robot in enumerate(scenario.robots):
        robot_hal_config(scenario, field, robot, source=f"{path}: robots[{i}]")
    return scenario, field


def robot_hal_config(scenario: Scenario, field: FieldSpec, robot: RobotSpec, *, source: str = "scenario"):
    """The robot's validated HAL config (the field's WGS84 origin filled in), or None when it has none."""
    if robot.hal is None:
        return None
    from agritwin.errors import DeviceError
    from agritwin.hal.config import parse_hal

    data = dict(robot.hal)
    if "origin_wgs84" not in data and field.origin_wgs84 is not None:
        data["origin_wgs84"] = field.origin_wgs84.model_dump()
    try:
        config = parse_hal(data, source=source)
        for kind in ("imu", "gps"):
            spec = config.spec(kind)
            # The IMU is required (the estimator runs on gyro + wheels); a GPS is optional.
            if (spec is None and kind == "imu") or (spec is not None and spec.driver != "sim"):
                raise DeviceError(f"{source}: hal.{kind}: a simulated robot needs {{driver: sim}} here")
        for kind in ("camera", "drive", "sprayer", "encoders"):
            if config.spec(kind) is not None:
                raise DeviceError(f"{source}: hal.{kind}: the simulation provides it; leave it out")
        if config.origin_wgs84 is None and config.spec("gps") is not None:
            raise DeviceError(f"{source}: hal.origin_wgs84: missing (and the field has no origin_wgs84)")
    except DeviceError as exc:
        raise ScenarioError(str(exc)) from None
    return config


# A control value outside these ranges cannot be meant: it divides by zero (rate_hz, turn_path_step_m) or makes a
# run's tick count explode. Every other key: finite and in [0, CONTROL_MAX].
CONTROL_MAX = 1e4
CONTROL_RANGES = {"rate_hz": (1.0, 200.0), "turn_path_step_m": (0.001, 1.0), "end_lost_frames": (1, 1000)}


def control_params(scenario: Scenario, *, source: Path | str = "scenario"):
    """The scenario's `control:` mapping applied to the on-board ControlParams, unknown keys rejected."""
    import dataclasses

    from agritwin.robot.control import ControlParams

    known = {f.name: f for f in dataclasses.fields(ControlParams)}
    defaults = ControlParams()
    values = {}
    for key, value in scenario.control.items():
        if key not in known:
            raise ScenarioError(f"{source}: control.{key}: unknown key (known: {', '.join(sorted(known))})")
        default = getattr(defaults, key)
        if isinstance(default, bool):
            ok = isinstance(value, bool)
        elif isinstance(default, (int, float)):
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        else:
            ok = isinstance(value, type(default))
        if not ok:
            raise ScenarioError(f"{source}: control.{key}: expected {type(default).__name__}, got {excerpt(value)}")
        if isinstance(default, (int, float)) and not isinstance(default, bool):
            low, high = CONTROL_RANGES.get(key, (0.0, CONTROL_MAX))
            if not (math.isfinite(value) and low <= value <= high):
                raise ScenarioError(f"{source}: control.{key}: must be a finite number in [{low:g}, {high:g}], "
                                    f"got {excerpt(value)}")
        values[key] = type(default)(value) if isinstance(default, float) else value
    try:
        return dataclasses.replace(defaults, **values)
    except ValueError as exc:
        # ControlParams checks relations between keys (e.g. the turn radii's order).
        raise ScenarioError(f"{source}: control: {exc}") from None
