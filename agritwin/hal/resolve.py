"""Config → devices, in one function (`open_hal`) over one plain dict registry (`OPENERS`).

Serial devices that name the same port share one Arduino board connection (IMU, wheel encoders, drive, sprayer and
a GPS wired to the board all travel on it). Simulated IMU, encoders, drive and sprayer share one simulated board; the world drives the
simulated devices through `Hal.feed(truth)` and receives commands through the `on_drive` / `on_spray` hooks.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import numpy as np

from agritwin.errors import DeviceError
from agritwin.types import Frame

from .board import ArduinoBoard, BoardDrive, BoardEncoders, BoardGps, BoardImu, BoardSprayer, DriveParams
from .config import HalConfig
from .gps_serial import NmeaGps
from .ip_camera import IpCamera, IpCameraParams
from .port import SERIAL_READ_TIMEOUT_S, ReconnectingPort, serial_opener
from .samples import TruthState
from .sim_devices import SimBoard, SimNmeaGps, make_sim_board
from .sim_encoders import sim_encoder_params
from .sim_gps import SimGps
from .sim_params import sim_gps_params, sim_imu_params

@dataclass
class Hal:
    """The opened devices (None where not configured) and the simulated ones the world must feed."""

    imu: Any = None
    gps: Any = None
    encoders: Any = None
    camera: Any = None
    drive: Any = None
    sprayer: Any = None
    sim_feeds: list = field(default_factory=list)
    closers: list = field(default_factory=list)

    def feed(self, truth: TruthState) -> None:
        """World side: give every simulated device the robot's true state at the current simulated time."""
        for f in self.sim_feeds:
            f.feed(truth)

    def close(self) -> None:
        for c in self.closers:
            c.close()


@dataclass
class _Context:
    config: HalConfig
    clock: Callable[[], float]
    rng: np.random.Generator
    open_port: Callable[[str, int], Callable]
    on_drive: Optional[Callable[[int, int], None]]
    on_spray: Optional[Callable[[int, int], None]]
    frame_source: Optional[Callable[[], Optional[Frame]]]
    boards: dict = field(default_factory=dict)       # port → ArduinoBoard
    raw_ports: set = field(default_factory=set)      # ports held by raw NMEA receivers
    sim_board: Optional[SimBoard] = None
    sim_host: Optional[ArduinoBoard] = None
    hal: Hal = field(default_factory=Hal)


def _board(ctx: _Context, spec) -> ArduinoBoard:
    if spec.port in ctx.raw_ports:
        raise DeviceError(f"hal: port {spec.port} is both a raw NMEA GPS and an Arduino board")
    if spec.port not in ctx.boards:
        port = ReconnectingPort(ctx.open_port(spec.port, spec.baud), name=spec.port)
        ctx.boards[spec.port] = ArduinoBoard(port, clock=ctx.clock)
        ctx.hal.closers.append(ctx.boards[spec.port])
    return ctx.boards[spec.port]


def _sim_host(ctx: _Context) -> ArduinoBoard:
    if ctx.sim_host is None:
        imu = ctx.config.spec("imu")
        params = sim_imu_params(imu if imu is not None and imu.driver == "sim" else None)
        enc = ctx.config.spec("encoders")
        encoders = sim_encoder_params(enc) if enc is not None and enc.driver == "sim" else None
        ctx.sim_board = make_sim_board(rng=ctx.rng.spawn(1)[0], imu=params, encoders=encoders, on_drive=ctx.on_drive,
                                       on_spray=ctx.on_spray)
        ctx.sim_host = ArduinoBoard(ReconnectingPort(lambda: ctx.sim_board.line, name="sim:board"), clock=ctx.clock)
        ctx.hal.sim_feeds.append(ctx.sim_board)
    return ctx.sim_host


def _serial_gps(ctx: _Context, spec):
    if spec.port in ctx.boards:
        raise DeviceError(f"hal.gps.port: {spec.port} is the Arduino board's port (use driver: board)")
    ctx.raw_ports.add(spec.port)
    gps = NmeaGps(ReconnectingPort(ctx.open_port(spec.port, spec.baud), name=spec.port), clock=ctx.clock)
    ctx.hal.closers.append(gps)
    return gps


def _sim_gps(ctx: _Context, spec):
    if ctx.config.origin_wgs84 is None:
        raise DeviceError("hal.origin_wgs84: missing required key (the simulated GPS needs the field's WGS84 origin)")
    sim = SimNmeaGps(SimGps(sim_gps_params(spec), origin=ctx.config.origin_wgs84.origin(), rng=ctx.rng.spawn(1)[0]), clock=ctx.clock)
    ctx.hal.sim_feeds.append(sim)
    return sim.driver


class SourceCamera:
    """The simulated camera: frames rendered by the world (agritwin.sim.camera) handed over as they are."""

    def __init__(self, source: Callable[[], Optional[Frame]]) -> None:
        self.source = source

    def read(self) -> Optional[Frame]:
        return self.source()

    def close(self) -> None:
        pass


def _sim_camera(ctx: _Context, spec):
    if ctx.frame_source is None:
        raise DeviceError("hal.camera: driver sim needs a simulated world to render frames (agritwin run)")
    return SourceCamera(ctx.frame_source)


def _ip_camera(ctx: _Context, spec):
    cam = IpCamera(spec.url, params=IpCameraParams(width_px=spec.width_px, height_px=spec.height_px), clock=ctx.clock)
    ctx.hal.closers.append(cam)
    return cam


OPENERS: dict[tuple[str, str], Callable[[_Context, Any], Any]] = {
    ("imu", "serial"): lambda ctx, spec: BoardImu(_board(ctx, spec)),
    ("imu", "sim"): lambda ctx, spec: BoardImu(_sim_host(ctx)),
    ("encoders", "serial"): lambda ctx, spec: BoardEncoders(_board(ctx, spec)),
    ("encoders", "sim"): lambda ctx, spec: BoardEncoders(_sim_host(ctx)),
    ("gps", "serial"): _serial_gps,
    ("gps", "board"): lambda ctx, spec: BoardGps(_board(ctx, spec)),
    ("gps", "sim"): _sim_gps,
    ("camera", "ip"): _ip_camera,
    ("camera", "sim"): _sim_camera,
    ("drive", "serial"): lambda ctx, spec: BoardDrive(_board(ctx, spec), DriveParams(spec.max_wheel_speed_mps)),
    ("drive", "sim"): lambda ctx, spec: BoardDrive(_sim_host(ctx), DriveParams(spec.max_wheel_speed_mps)),
    ("sprayer", "serial"): lambda ctx, spec: BoardSprayer(_board(ctx, spec)),
    ("sprayer", "sim"): lambda ctx, spec: BoardSprayer(_sim_host(ctx)),
}


def default_port_opener(port: str, baud: int) -> Callable:
    return serial_opener(port, baud, read_timeout_s=SERIAL_READ_TIMEOUT_S)


def open_hal(config: HalConfig, *, rng: np.random.Generator, clock: Callable[[], float] = time.monotonic,
             open_port: Callable[[str, int], Callable] = default_port_opener,
             on_drive: Optional[Callable[[int, int], None]] = None, on_spray: Optional[Callable[[int, int], None]] = None,
             frame_source: Optional[Callable[[], Optional[Frame]]] = None) -> Hal:
    """Open every configured device. Raises DeviceError (one line) if any cannot be opened; opened ones are closed."""
    ctx = _Context(config=config, clock=clock, rng=rng, open_port=open_port, on_drive=on_drive, on_spray=on_spray,
                   frame_source=frame_source)
    try:
        for kind, spec in config.devices.items():
            setattr(ctx.hal, kind, OPENERS[(kind, spec.driver)](ctx, spec))
    except DeviceError:
        ctx.hal.close()
        raise
    return ctx.hal


__all__ = ["Hal", "OPENERS", "open_hal"]
