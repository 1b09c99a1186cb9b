"""How big a field will be before anything is allocated, and the limit past which we refuse to build it.

Every value of a field file can be inside its own range while the product is not: 1000 rows x 2000 m at
50 weeds/m² is ~13 M plants and ~75 M weeds, which fills the memory long before the first frame. The estimate
is the mean of what agritwin.sim.field draws (plants every spacing_m along each row; weeds Poisson over the
planted band), so it is cheap and needs no random numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from agritwin.errors import ScenarioError
from agritwin.sim.field_spec import FieldSpec

# Weeds grow this many row spacings beyond the outer rows (agritwin.sim.field.BAND_MARGIN_ROWS).
WEED_BAND_MARGIN_ROWS = 0.5


@dataclass(frozen=True)
class FieldSizeLimits:
    # ~20 times the one-hectare field in assets/fields/hectare.yaml (52 k plants, 10 k weeds).
    max_objects: int = 1_500_000
    # Straight rows the coverage planner lays over the perimeter when rows.fill is on.
    max_fill_rows: int = 20_000


@dataclass(frozen=True)
class FieldSize:
    plants: int
    weeds: int
    fill_rows: int

    @property
    def objects(self) -> int:
        return self.plants + self.weeds


def estimate_field_size(spec: FieldSpec) -> FieldSize:
    rows = spec.rows
    length = rows.length_m
    if rows.shape == "sine":
        # Arc length of a sine is at most sqrt(1 + slope_max²) times its run.
        length *= math.sqrt(1.0 + (2 * math.pi * rows.amplitude_m / rows.period_m) ** 2)
    plants = rows.count * (int(length // spec.plants.spacing_m) + 1)
    band_m = (rows.count - 1 + 2 * WEED_BAND_MARGIN_ROWS) * rows.spacing_m
    weeds = int(math.ceil(spec.weeds.density_per_m2 * length * band_m))
    fill_rows = 0
    if rows.fill:
        xs = [p[0] for p in spec.perimeter]
        ys = [p[1] for p in spec.perimeter]
        fill_rows = int(math.hypot(max(xs) - min(xs), max(ys) - min(ys)) // rows.spacing_m) + 1
    return FieldSize(plants=plants, weeds=weeds, fill_rows=fill_rows)


def check_field_size(spec: FieldSpec, *, source: str, limits: FieldSizeLimits = FieldSizeLimits()) -> FieldSize:
    size = estimate_field_size(spec)
    if size.objects > limits.max_objects:
        raise ScenarioError(
            f"{source}: field too large to simulate: about {size.plants:,} plants and {size.weeds:,} weeds "
            f"(limit {limits.max_objects:,} in all; shorten rows.length_m, lower rows.count or weeds.density_per_m2)")
    if size.fill_rows > limits.max_fill_rows:
        raise ScenarioError(f"{source}: perimeter: about {size.fill_rows:,} rows to plan across it "
                            f"(limit {limits.max_fill_rows:,}); is the perimeter in metres?")
    return size
