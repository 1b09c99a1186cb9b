"""The agribot's URDF, rendered from a `str.format` template so its track width can follow the row spacing.

`assets/urdf/agribot.urdf` is the rendering at the default geometry; other geometries are written once into a
cache directory under a name derived from their content, so that many processes can share them safely.
No PyBullet here: the text is plain data, loaded by `agritwin.sim.robot`.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from agritwin.resources import urdf_dir

SHIPPED_URDF_PATH = urdf_dir() / "agribot.urdf"

# Link names the robot code looks up; wheel order is the order of every per-wheel array in agritwin.sim.
WHEEL_LINKS = ("wheel_front_left", "wheel_front_right", "wheel_rear_left", "wheel_rear_right")
CHASSIS_LINK = "base_link"
MAST_LINK = "camera_mast"
NOZZLE_LINK = "spray_nozzle"
TANK_LINKS = {"broad": "tank_broad", "narrow": "tank_narrow"}


@dataclass(frozen=True)
class AgribotGeometry:
    """Dimensions (m), masses (kg) and colours of the agribot. Robot frame: x forward, y left, z up, origin on
    the ground under the chassis centre. Colours keep 2G - R - B < 0 so no part reads as vegetation."""

    track_width_m: float = 0.75
    wheelbase_m: float = 0.50
    wheel_radius_m: float = 0.15
    wheel_width_m: float = 0.08
    ground_clearance_m: float = 0.45
    chassis_length_m: float = 0.60
    chassis_thickness_m: float = 0.06
    post_width_m: float = 0.04
    wheel_to_post_gap_m: float = 0.01
    mast_forward_m: float = 0.27
    mast_radius_m: float = 0.02
    camera_forward_m: float = 0.30
    camera_height_m: float = 1.10
    camera_head_size_m: float = 0.06
    nozzle_forward_m: float = 0.28
    nozzle_height_m: float = 0.35
    nozzle_radius_m: float = 0.012
    # Tanks sit behind the mast so that the dry robot's centre of mass is over the chassis centre: an axle
    # carrying more load slips less, and a skid-steer then pivots about that axle instead of in place.
    tank_forward_m: float = -0.17
    tank_lateral_m: float = 0.14
    tank_size_m: tuple[float, float, float] = (0.16, 0.25, 0.25)
    chassis_mass_kg: float = 14.0
    wheel_mass_kg: float = 2.0
    mast_mass_kg: float = 0.8
    nozzle_mass_kg: float = 0.2
    tank_dry_mass_kg: float = 0.8
    rgba_chassis: str = "0.62 0.60 0.64 1"
    rgba_wheel: str = "0.12 0.12 0.13 1"
    rgba_mast: str = "0.25 0.25 0.28 1"
    rgba_camera: str = "0.05 0.05 0.05 1"
    rgba_nozzle: str = "0.85 0.10 0.10 1"
    rgba_tank_broad: str = "0.95 0.45 0.10 1"
    rgba_tank_narrow: str = "0.15 0.35 0.85 1"

    def __post_init__(self) -> None:
        inner_half_m = self.track_width_m / 2.0 - self.wheel_width_m / 2.0 - self.wheel_to_post_gap_m
        if inner_half_m <= self.post_width_m:
            raise ValueError(f"track_width_m={self.track_width_m} leaves no room between the wheels for the chassis")
        if self.wheelbase_m >= self.chassis_length_m + 2.0 * self.wheel_radius_m:
            raise ValueError(f"wheelbase_m={self.wheelbase_m} is too long for a {self.chassis_length_m} m chassis")
        if not 0.0 < self.wheel_radius_m < self.ground_clearance_m:
            raise ValueError(f"wheel_radius_m must be in (0, ground_clearance_m), got {self.wheel_radius_m}")

    @property
    def chassis_centre_height_m(self) -> float:
        """Height of the base link's origin (and its centre of mass) above the ground."""
        return self.ground_clearance_m + self.chassis_thickness_m / 2.0

    @property
    def post_lateral_m(self) -> float:
        """Lateral position of the wheel posts' centres, just inboard of the wheels."""
        return self.track_width_m / 2.0 - self.wheel_width_m / 2.0 - self.wheel_to_post_gap_m - self.post_width_m / 2

    @property
    def chassis_width_m(self) -> float:
        return 2.0 * self.post_lateral_m + self.post_width_m

    @property
    def total_mass_kg(self) -> float:
        return (self.chassis_mass_kg + len(WHEEL_LINKS) * self.wheel_mass_kg + self.mast_mass_kg
                + self.nozzle_mass_kg + len(TANK_LINKS) * self.tank_dry_mass_kg)

    def wheel_offsets_m(self) -> tuple[tuple[float, float], ...]:
        """(forward, left) of each wheel centre in WHEEL_LINKS order."""
        half_base, half_track = self.wheelbase_m / 2.0, self.track_width_m / 2.0
        return ((half_base, half_track), (half_base, -half_track), (-half_base, half_track), (-half_base, -half_track))


def _box_inertia(mass_kg: float, sx: float, sy: float, sz: float) -> str:
    k = mass_kg / 12.0
    return f'ixx="{k * (sy * sy + sz * sz):.6g}" ixy="0" ixz="0" iyy="{k * (sx * sx + sz * sz):.6g}" iyz="0" ' \
           f'izz="{k * (sx * sx + sy * sy):.6g}"'


def _cylinder_inertia(mass_kg: float, radius: float, length: float, *, axis: str) -> str:
    """Inertia of a solid cylinder whose axis is `axis` ("y" or "z") of the link frame."""
    along = mass_kg * radius * radius / 2.0
    across = mass_kg * (3.0 * radius * radius + length * length) / 12.0
    ixx, iyy, izz = (across, along, across) if axis == "y" else (across, across, along)
    return f'ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"'


_HEADER = """<?xml version="1.0"?>
<!-- Generated by agritwin/sim/robot_urdf.py; edit the template there, not this file. -->
<robot name="agribot">
  <material name="chassis"><color rgba="{g.rgba_chassis}"/></material>
  <material name="wheel"><color rgba="{g.rgba_wheel}"/></material>
  <material name="mast"><color rgba="{g.rgba_mast}"/></material>
  <material name="camera"><color rgba="{g.rgba_camera}"/></material>
  <material name="nozzle"><color rgba="{g.rgba_nozzle}"/></material>
  <material name="tank_broad"><color rgba="{g.rgba_tank_broad}"/></material>
  <material name="tank_narrow"><color rgba="{g.rgba_tank_narrow}"/></material>
  <link name="{chassis}">
    <inertial><origin xyz="0 0 0"/><mass value="{g.chassis_mass_kg}"/><inertia {chassis_inertia}/></inertial>
    <visual><geometry><box size="{g.chassis_length_m} {chassis_width:.6g} {g.chassis_thickness_m}"/></geometry>
      <material name="chassis"/></visual>
    <collision><geometry><box size="{g.chassis_length_m} {chassis_width:.6g} {g.chassis_thickness_m}"/></geometry>
    </collision>
{posts}  </link>
"""

_POST = """    <visual><origin xyz="{x:.6g} {y:.6g} {z:.6g}"/>
      <geometry><box size="{w} {w} {h:.6g}"/></geometry><material name="chassis"/></visual>
"""

_WHEEL = """  <link name="{name}">
    <inertial><origin xyz="0 0 0"/><mass value="{g.wheel_mass_kg}"/><inertia {inertia}/></inertial>
    <visual><origin rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="{g.wheel_radius_m}" length="{g.wheel_width_m}"/></geometry>
      <material name="wheel"/></visual>
    <collision><geometry><sphere radius="{g.wheel_radius_m}"/></geometry></collision>
  </link>
  <joint name="{name}_joint" type="continuous">
    <parent link="{chassis}"/><child link="{name}"/>
    <origin xyz="{x:.6g} {y:.6g} {z:.6g}"/><axis xyz="0 1 0"/>
  </joint>
"""

_FIXED_PARTS = """  <link name="{mast}">
    <inertial><origin xyz="0 0 {mast_half:.6g}"/><mass value="{g.mast_mass_kg}"/><inertia {mast_inertia}/>
    </inertial>
    <visual><origin xyz="0 0 {mast_half:.6g}"/>
      <geometry><cylinder radius="{g.mast_radius_m}" length="{mast_length:.6g}"/></geometry>
      <material name="mast"/></visual>
    <visual><origin xyz="{head_x:.6g} 0 {head_z:.6g}"/>
      <geometry><box size="{g.camera_head_size_m} {g.camera_head_size_m} {g.camera_head_size_m}"/></geometry>
      <material name="camera"/></visual>
  </link>
  <joint name="{mast}_joint" type="fixed">
    <parent link="{chassis}"/><child link="{mast}"/><origin xyz="{g.mast_forward_m} 0 {deck_top:.6g}"/>
  </joint>
  <link name="{nozzle}">
    <inertial><origin xyz="0 0 0"/><mass value="{g.nozzle_mass_kg}"/><inertia {nozzle_inertia}/></inertial>
    <visual><origin xyz="0 0 {boom_half:.6g}"/>
      <geometry><cylinder radius="{g.nozzle_radius_m}" length="{boom_length:.6g}"/></geometry>
      <material name="nozzle"/></visual>
  </link>
  <joint name="{nozzle}_joint" type="fixed">
    <parent link="{chassis}"/><child link="{nozzle}"/><origin xyz="{g.nozzle_forward_m} 0 {nozzle_z:.6g}"/>
  </joint>
"""

_TANK = """  <link name="{name}">
    <inertial><origin xyz="0 0 0"/><mass value="{g.tank_dry_mass_kg}"/><inertia {inertia}/></inertial>
    <visual><geometry><box size="{sx} {sy} {sz}"/></geometry><material name="{name}"/></visual>
  </link>
  <joint name="{name}_joint" type="fixed">
    <parent link="{chassis}"/><child link="{name}"/><origin xyz="{g.tank_forward_m} {y:.6g} {z:.6g}"/>
  </joint>
"""


def render_agribot_urdf(geometry: AgribotGeometry = AgribotGeometry()) -> str:
    """The URDF text for `geometry`. The base link's origin is its centre of mass, so PyBullet's base pose is
    the chassis centre, straight above the robot frame's origin."""
    g = geometry
    base_z = g.chassis_centre_height_m
    deck_top = g.chassis_thickness_m / 2.0
    post_height = g.ground_clearance_m - g.wheel_radius_m
    post_z = g.wheel_radius_m + post_height / 2.0 - base_z
    posts = "".join(
        _POST.format(x=fx, y=side * g.post_lateral_m, z=post_z, w=g.post_width_m, h=post_height)
        for fx, _ in g.wheel_offsets_m()[::2] for side in (1.0, -1.0)
    )
    text = _HEADER.format(
        g=g, chassis=CHASSIS_LINK, chassis_width=g.chassis_width_m, posts=posts,
        chassis_inertia=_box_inertia(g.chassis_mass_kg, g.chassis_length_m, g.chassis_width_m, g.chassis_thickness_m),
    )
    wheel_inertia = _cylinder_inertia(g.wheel_mass_kg, g.wheel_radius_m, g.wheel_width_m, axis="y")
    for name, (fx, fy) in zip(WHEEL_LINKS, g.wheel_offsets_m()):
        text += _WHEEL.format(name=name, g=g, chassis=CHASSIS_LINK, inertia=wheel_inertia,
                              x=fx, y=fy, z=g.wheel_radius_m - base_z)
    mast_length = g.camera_height_m - (base_z + deck_top)
    boom_length = g.ground_clearance_m - g.nozzle_height_m
    text += _FIXED_PARTS.format(
        g=g, chassis=CHASSIS_LINK, mast=MAST_LINK, nozzle=NOZZLE_LINK, deck_top=deck_top,
        mast_length=mast_length, mast_half=mast_length / 2.0,
        mast_inertia=_cylinder_inertia(g.mast_mass_kg, g.mast_radius_m, mast_length, axis="z"),
        # The head sits behind and above the optical centre, so the robot's own camera never looks out of it.
        head_x=g.camera_forward_m - g.mast_forward_m - g.camera_head_size_m / 2.0,
        head_z=mast_length + g.camera_head_size_m / 2.0,
        nozzle_z=g.nozzle_height_m - base_z, boom_length=boom_length, boom_half=boom_length / 2.0,
        nozzle_inertia=_cylinder_inertia(g.nozzle_mass_kg, g.nozzle_radius_m, boom_length, axis="z"),
    )
    sx, sy, sz = g.tank_size_m
    tank_inertia = _box_inertia(g.tank_dry_mass_kg, sx, sy, sz)
    for side, name in zip((1.0, -1.0), TANK_LINKS.values()):
        text += _TANK.format(name=name, g=g, chassis=CHASSIS_LINK, inertia=tank_inertia, sx=sx, sy=sy, sz=sz,
                             y=side * g.tank_lateral_m, z=deck_top + sz / 2.0)
    return text + "</robot>\n"


def agribot_urdf_path(geometry: AgribotGeometry = AgribotGeometry(), *, cache_dir: Path | None = None) -> Path:
    """A URDF file for `geometry`: the shipped asset at the defaults, else a cached rendering."""
    text = render_agribot_urdf(geometry)
    if SHIPPED_URDF_PATH.is_file() and SHIPPED_URDF_PATH.read_text() == text:
        return SHIPPED_URDF_PATH
    directory = cache_dir if cache_dir is not None else Path(tempfile.gettempdir()) / "agritwin-urdf"
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"agribot-{hashlib.sha256(text.encode()).hexdigest()[:16]}.urdf"
    if not path.is_file():
        # Write then rename: concurrent render workers must never read a half-written file.
        fd, tmp = tempfile.mkstemp(dir=directory, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    return path


def _write_shipped() -> None:
    SHIPPED_URDF_PATH.parent.mkdir(parents=True, exist_ok=True)
    SHIPPED_URDF_PATH.write_text(render_agribot_urdf())


if __name__ == "__main__":
    _write_shipped()
