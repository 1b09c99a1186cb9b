"""Illumination of the field: the sun's direction, its strength and colour, ambient light, shadows."""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field, model_validator

from agritwin.strict_model import StrictModel


class LightingSpec(StrictModel):
    """Sun azimuth is in compass degrees (0 = +y "north", 90 = +x "east") of the field's local frame."""

    sun_elevation_deg: float = Field(55.0, ge=5, le=90)
    sun_azimuth_deg: float = Field(135.0, ge=0, lt=360)
    intensity: float = Field(1.0, ge=0.2, le=2.0)
    colour_cast_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)
    ambient: float = Field(0.45, ge=0, le=1)
    shadows: bool = True

    @model_validator(mode="after")
    def _cast(self) -> "LightingSpec":
        if any(not 0.5 <= c <= 1.5 for c in self.colour_cast_rgb):
            raise ValueError("colour_cast_rgb components must be in 0.5..1.5")
        return self

    def sun_vector(self) -> np.ndarray:
        """Unit vector from the ground towards the sun."""
        el, az = math.radians(self.sun_elevation_deg), math.radians(self.sun_azimuth_deg)
        return np.array([math.sin(az) * math.cos(el), math.cos(az) * math.cos(el), math.sin(el)])

    def direct_fraction(self) -> float:
        """Share of full brightness that direct sun adds on flat ground."""
        return (1.0 - self.ambient) * math.sin(math.radians(self.sun_elevation_deg))

    def gain_rgb(self) -> np.ndarray:
        return self.intensity * np.asarray(self.colour_cast_rgb, dtype=np.float32)

    def under_clouds(self, overcast: float, *, diffuse_limit: float = 0.85) -> "LightingSpec":
        """The same sun behind clouds: a share `overcast` (0-1) of its direct light becomes diffuse sky light, so
        shadows fade and plants shade more softly. `diffuse_limit` keeps a trace of direction under full cloud
        (an overcast sky is brighter towards the sun)."""
        a = self.ambient
        return self.model_copy(update={"ambient": a + (1.0 - a) * overcast * diffuse_limit})
