"""The `hal:` section of a config file: one entry per device kind, each with a `driver` and that driver's keys.

    hal:
      origin_wgs84: {lat_deg: 47.3977, lon_deg: 8.5456, alt_m: 410}
      imu:    {driver: serial, port: /dev/ttyUSB0, baud: 115200}
      gps:    {driver: sim, rate_hz: 5, horizontal_noise_m: 0.5}
      camera: {driver: ip, url: "http://192.168.1.20/stream.mjpg"}

`DRIVER_SPECS` (kind → driver → model) is the registry of what may be configured; errors become one
DeviceError line naming the key path.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal, Optional

from pydantic import BaseModel, Field, ValidationError

from agritwin.strict_model import StrictModel

from agritwin.config import describe_validation_error, read_yaml
from agritwin.errors import DeviceError, ScenarioError, excerpt

from agritwin.model.geodesy import GeoOrigin
from .protocol import BAUD

KINDS = ("imu", "gps", "camera", "drive", "sprayer", "encoders")


class OriginSpec(StrictModel):
    lat_deg: float = Field(ge=-90, le=90)
    lon_deg: float = Field(ge=-180, le=180)
    alt_m: float = 0.0

    def origin(self) -> GeoOrigin:
        return GeoOrigin(self.lat_deg, self.lon_deg, self.alt_m)


class SerialSpec(StrictModel):
    """A device on the Arduino board (IMU, drive, sprayer) or a raw NMEA receiver (gps)."""

    driver: Literal["serial"]
    port: str = Field(min_length=1)
    baud: int = Field(BAUD, gt=0)


class BoardGpsSpec(StrictModel):
    """The GPS wired to the Arduino board, its NMEA passed through in GPS_NMEA frames."""

    driver: Literal["board"]
    port: str = Field(min_length=1)
    baud: int = Field(BAUD, gt=0)


class SerialDriveSpec(SerialSpec):
    max_wheel_speed_mps: float = Field(1.0, gt=0, le=10)


class SimDriveSpec(StrictModel):
    driver: Literal["sim"]
    max_wheel_speed_mps: float = Field(1.0, gt=0, le=10)


class SimEncoderSpec(StrictModel):
    driver: Literal["sim"]
    # The simulated wheels' rolling radius: the encoders count the wheel's turns, the world knows the distance.
    wheel_radius_m: float = Field(0.15, gt=0, le=2)
    ticks_per_rev: int = Field(1024, ge=1)


class SimImuSpec(StrictModel):
    driver: Literal["sim"]
    gyro_bias_dps: tuple[float, float, float] = (0.5, -0.3, 0.8)
    gyro_noise_density_dps_per_rthz: float = Field(0.03, ge=0)
    accel_bias_mg: tuple[float, float, float] = (20.0, -15.0, 30.0)
    accel_noise_density_ug_per_rthz: tuple[float, float, float] = (290.0, 290.0, 430.0)
    # Per-device sensitivity errors (±6 %) and gyro bias instability (agritwin.hal.sim_imu DatasheetErrorParams).
    datasheet_errors: bool = False


class SimGpsSpec(StrictModel):
    driver: Literal["sim"]
    rate_hz: float = Field(5.0, gt=0, le=20)
    horizontal_noise_m: float = Field(0.5, ge=0)
    vertical_noise_m: float = Field(1.0, ge=0)
    fix_quality: int = Field(1, ge=1, le=8)
    satellites: int = Field(9, ge=0, le=99)
    hdop: float = Field(0.9, gt=0)
    outages_s: list[tuple[float, float]] = Field(default_factory=list)
    talker: Literal["GP", "GN", "GL", "GA", "GB"] = "GP"


class SimSpec(StrictModel):
    driver: Literal["sim"]


class IpCameraSpec(StrictModel):
    driver: Literal["ip"]
    url: str = Field(pattern=r"^(https?|rtsp)://")
    width_px: int = Field(400, ge=16, le=4096)
    height_px: int = Field(300, ge=16, le=4096)


DRIVER_SPECS: dict[str, dict[str, type[BaseModel]]] = {
    "imu": {"sim": SimImuSpec, "serial": SerialSpec},
    "gps": {"sim": SimGpsSpec, "serial": SerialSpec, "board": BoardGpsSpec},
    "camera": {"sim": SimSpec, "ip": IpCameraSpec},
    "drive": {"sim": SimDriveSpec, "serial": SerialDriveSpec},
    "sprayer": {"sim": SimSpec, "serial": SerialSpec},
    "encoders": {"sim": SimEncoderSpec, "serial": SerialSpec},
}


class HalConfig(StrictModel):
    origin_wgs84: Optional[OriginSpec] = None
    devices: dict[str, Any] = Field(default_factory=dict)  # kind → validated spec

    def spec(self, kind: str):
        return self.devices.get(kind)


def parse_hal(data: Any, *, source: Path | str = "config") -> HalConfig:
    """Validate a `hal:` mapping. Raises DeviceError with the file, key path and problem."""
    where = f"{source}: hal"
    if not isinstance(data, dict):
        raise DeviceError(f"{where}: expected a mapping of devices, got {type(data).__name__}")
    unknown = sorted(str(k) for k in set(data) - set(KINDS) - {"origin_wgs84"})  # keys may be of any type
    if unknown:
        raise DeviceError(f"{where}.{unknown[0]}: unknown key (known: origin_wgs84, {', '.join(KINDS)})")
    origin = None
    if data.get("origin_wgs84") is not None:
        origin = _validate(OriginSpec, data["origin_wgs84"], f"{where}.origin_wgs84")
    devices = {}
    for kind in KINDS:
        entry = data.get(kind)
        if entry is None:
            continue
        if not isinstance(entry, dict) or "driver" not in entry:
            raise DeviceError(f"{where}.{kind}.driver: missing required key (known drivers: "
                              f"{', '.join(DRIVER_SPECS[kind])})")
        driver = entry["driver"]
        model = DRIVER_SPECS[kind].get(driver) if isinstance(driver, str) else None  # (a list is unhashable)
        if model is None:
            raise DeviceError(f"{where}.{kind}.driver: unknown driver {excerpt(driver)} "
                              f"(known: {', '.join(DRIVER_SPECS[kind])})")
        devices[kind] = _validate(model, entry, f"{where}.{kind}")
    return HalConfig(origin_wgs84=origin, devices=devices)


def _validate(model: type[BaseModel], data: Any, where: str):
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise DeviceError(f"{where}.{describe_validation_error(exc)}") from None


def load_hal_config(path: Path | str) -> HalConfig:
    """A YAML file with a top-level `hal:` mapping (other top-level keys are left to their owners)."""
    try:
        data = read_yaml(Path(path))
    except ScenarioError as exc:
        raise DeviceError(str(exc)) from None
    if "hal" not in data:
        raise DeviceError(f"{path}: hal: missing required key")
    return parse_hal(data["hal"], source=path)
