"""Validated description of a field: what a file in assets/fields/ holds. Pure data, no YAML, no PyBullet.

Rows are laid out in a row frame (u along the rows, v across, to the left) and placed in the field's local
metric frame by `rows.start` and `rows.direction_deg`. Row 0 is the right-most row; row i lies i·spacing to its left.
"""

from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field, model_validator

from agritwin.sim.terrain import TerrainSpec
from agritwin.strict_model import StrictModel

CropType = Literal["maize", "soybean", "sunflower", "sugar_beet"]
RowShape = Literal["straight", "arc", "sine"]

MIN_ARC_RADIUS_M = 3.0


class Wgs84Origin(StrictModel):
    lat_deg: float = Field(ge=-90, le=90)
    lon_deg: float = Field(ge=-180, le=180)
    alt_m: float = 0.0


class RowsSpec(StrictModel):
    direction_deg: float = 0.0
    start: tuple[float, float] = (0.0, 0.0)
    spacing_m: float = Field(0.75, gt=0.2, le=3.0)
    count: int = Field(6, ge=1, le=1000)
    length_m: float = Field(20.0, gt=0.5, le=2000.0)
    shape: RowShape = "straight"
    radius_m: Optional[float] = Field(None, gt=0)
    amplitude_m: float = Field(0.3, ge=0)
    period_m: float = Field(10.0, gt=0)
    phase_deg: float = 0.0
    # fill: the coverage planner lays straight rows over the whole field minus headlands and obstacles, on the
    # lattice through `start` at `spacing_m` along `direction_deg`; `count` and `length_m` then only describe the
    # band the simulator plants.
    fill: bool = False

    @model_validator(mode="after")
    def _shape_parameters(self) -> "RowsSpec":
        if self.fill and self.shape != "straight":
            raise ValueError("fill: true needs shape 'straight' (the planner fills a field with straight rows)")
        if self.shape == "arc":
            if self.radius_m is None:
                raise ValueError("shape 'arc' needs radius_m")
            inner = self.radius_m - (self.count - 1) * self.spacing_m
            if inner < MIN_ARC_RADIUS_M:
                raise ValueError(
                    f"arc radius_m {self.radius_m} leaves the innermost row at {inner:.2f} m; "
                    f"every row needs a radius >= {MIN_ARC_RADIUS_M} m"
                )
        return self


class PlantsSpec(StrictModel):
    spacing_m: float = Field(0.25, ge=0.15, le=0.35)
    jitter_along_m: float = Field(0.02, ge=0, le=0.1)
    jitter_across_m: float = Field(0.01, ge=0, le=0.1)
    gap_fraction: float = Field(0.05, ge=0, lt=1)
    radius_m: float = Field(0.13, gt=0.01, le=0.3)
    radius_variation: float = Field(0.2, ge=0, lt=1)
    height_m: float = Field(0.30, gt=0.01, le=0.4)


class SowingSpec(StrictModel):
    """How far the rows as planted are from the rows as planned (the farm's map). The planter sows
    rows_per_pass rows at once, so the rows of one pass share its errors: a lateral offset and a heading error
    (drawn per pass, normal, these standard deviations; the heading pivots about the pass's row starts) and a
    sideways wobble (a sine of this amplitude and wavelength, its phase drawn per pass). All zero: planted = planned.

    Defaults, for an RTK auto-steered planter: RTK keeps a vehicle on a straight line with a 1.4 cm standard
    deviation (Carballido et al. 2014, Appl. Eng. Agric. 30(3)); sowing executed with auto-steer (RTX) stays within
    3.8 cm of the designed lines, with the largest pass-to-pass errors 5.2 cm on straight and 8.8 cm on curved
    routes (peanut sowing, Eng. Agríc. 38(4), 2018). 2 cm offset, 0.02° heading (0.7 cm over 20 m) and a 1.5 cm
    wobble over 12 m give rows about 2.3 cm rms from their plan, at most ~6 cm. A manual planter is several times
    worse (offset 5–10 cm)."""

    pass_offset_sd_m: float = Field(0.02, ge=0, le=0.5)
    pass_heading_sd_deg: float = Field(0.02, ge=0, le=5)
    wobble_amplitude_m: float = Field(0.015, ge=0, le=0.2)
    wobble_wavelength_m: float = Field(12.0, gt=0.5, le=1000)
    rows_per_pass: int = Field(6, ge=1, le=100)


class WeedsSpec(StrictModel):
    density_per_m2: float = Field(1.0, ge=0, le=50)
    broad_fraction: float = Field(0.5, ge=0, le=1)
    patch_fraction: float = Field(0.5, ge=0, le=1)
    patch_radius_m: float = Field(0.4, gt=0, le=5)
    weeds_per_patch: float = Field(8.0, ge=1, le=200)
    radius_m: float = Field(0.05, gt=0.005, le=0.2)
    radius_variation: float = Field(0.3, ge=0, lt=1)


class SoilSpec(StrictModel):
    """Soil and residue; a knob left out (None) takes the scenario's appearance (drawn by the seed), or without
    an appearance section the classic look's value (agritwin.sim.ground CLASSIC_*)."""

    colour_rgb: Optional[tuple[int, int, int]] = Field(
        None, description="soil colour; default: drawn by the appearance, classic look (120, 92, 68)")
    texture: Optional[float] = Field(
        None, ge=0, le=1, description="coarse shading contrast; default: drawn by the appearance, classic look 0.15")
    clod_density_per_m2: Optional[float] = Field(
        None, ge=0, le=5000, description="clods per m²; default: drawn by the appearance, classic look 150")
    residue_fraction: float = Field(0.05, ge=0, le=0.8, description="share of the ground covered by crop residue")
    residue_colour_rgb: Optional[tuple[int, int, int]] = Field(
        None, description="straw colour; default: drawn by the appearance, classic look (186, 168, 130)")

    @model_validator(mode="after")
    def _colours(self) -> "SoilSpec":
        for name in ("colour_rgb", "residue_colour_rgb"):
            value = getattr(self, name)
            if value is not None and any(not 0 <= c <= 255 for c in value):
                raise ValueError(f"{name} components must be in 0..255")
        return self


class FieldSpec(StrictModel):
    name: str
    perimeter: list[tuple[float, float]] = Field(min_length=3)
    origin_wgs84: Optional[Wgs84Origin] = None
    crop: CropType = "maize"
    headland_width_m: float = Field(3.0, ge=0.5, le=50)
    # Areas no robot may enter and no plant grows in (a pond, a pylon): polygons in local metres.
    obstacles: list[list[tuple[float, float]]] = Field(default_factory=list)
    rows: RowsSpec = RowsSpec()
    plants: PlantsSpec = PlantsSpec()
    sowing: SowingSpec = SowingSpec()
    weeds: WeedsSpec = WeedsSpec()
    soil: SoilSpec = SoilSpec()
    # The ground's relief and soil patches (agritwin.sim.terrain); None: the flat plane.
    terrain: Optional[TerrainSpec] = None

    @model_validator(mode="after")
    def _obstacle_polygons(self) -> "FieldSpec":
        for i, polygon in enumerate(self.obstacles):
            if len(polygon) < 3:
                raise ValueError(f"obstacles[{i}]: a polygon needs at least 3 vertices, got {len(polygon)}")
        return self
