"""How a field and its camera look: soil, residue, plant colour, sky and camera effects.

A scenario's `appearance:` section may fix any knob; every knob it leaves out is drawn by the seed from a realistic
range (domain randomisation), so a scenario that names none still looks like some real field. The ranges were
fitted to statistics of real photos (the even-numbered half of crdld-photos and crbd-train, by
../shared/tools/realism.py features; the odd half is held out for reporting: docs/realism.md).

`AppearanceSpec` is the validated config (None = draw); `Appearance` the concrete values a world renders with.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from agritwin.strict_model import StrictModel

# knob -> (hard lower bound, hard upper bound, default range drawn by the seed, description)
KNOBS: dict[str, tuple[float, float, tuple[float, float], str]] = {
    "soil_value": (20, 240, (95, 150), "soil brightness before light, 0-255"),
    "soil_warmth": (-0.5, 1.5, (-0.3, 1.1), "soil colour: 0 grey loam, 1 warm brown (beyond: greyer, browner)"),
    "soil_texture": (0, 1, (0.05, 0.25), "contrast of coarse soil shading (value noise amplitude)"),
    "soil_grain_std": (0, 60, (16, 34), "fine soil grain (crumbs, pores), standard deviation in 0-255 units"),
    "soil_moisture": (0, 1, (0.0, 0.7), "darker, less saturated moist patches: share of full strength"),
    "clod_density_per_m2": (0, 5000, (50, 400), "soil clods per square metre"),
    "stone_density_per_m2": (0, 500, (0, 120), "small stones per square metre"),
    "residue_value": (40, 255, (120, 200), "straw brightness, 0-255 (weathered straw is grey, fresh straw pale)"),
    "residue_warmth": (0, 1, (0.0, 0.6), "straw colour: 0 grey, 1 yellow"),
    "plant_hue_deg": (30, 150, (70, 104), "mean leaf hue in degrees (60 yellow, 120 green)"),
    "plant_saturation": (0, 1, (0.14, 0.40), "mean leaf saturation (HSV)"),
    "plant_value": (0.1, 1, (0.40, 0.62), "mean leaf brightness (HSV value, 0-1)"),
    "plant_colour_variation": (0, 1, (0.02, 0.06), "spread of leaf colour between plants (HSV units)"),
    "leaf_texture": (0, 80, (6, 16), "leaf surface texture (veins, speckle, gloss), contrast in 0-255 units"),
    "yellowed_fraction": (0, 1, (0.0, 0.15), "share of plants with yellowed or damaged leaves"),
    "cloud_cover": (0, 1, (0.0, 1.0), "share of the sky under cloud"),
    "exposure_target_luma": (40, 220, (105, 150), "auto-exposure's target mean brightness, 0-255"),
    "read_noise_std": (0, 30, (3.0, 6.0), "sensor read noise, standard deviation in 0-255 units"),
    "shot_noise_gain": (0, 5, (0.05, 0.40), "sensor shot noise: variance per unit of signal (0-255 units)"),
    "defocus_sigma_px": (0, 5, (0.1, 0.6), "lens blur, Gaussian sigma in pixels"),
    "exposure_time_ms": (0, 100, (2.0, 12.0), "shutter time: motion blur is speed x time"),
    "vignetting": (0, 0.9, (0.05, 0.35), "brightness lost in the image corners, share"),
    "jpeg_quality": (10, 100, (70, 95), "JPEG quality of the camera's stream (100: no compression)"),
    # Added by i16c, after the others so that their draws for a seed stay what they were.
    "overcast": (0, 1, (0.0, 1.0), "share of the sun's direct light the clouds hold back (1: diffuse light, "
                                   "no shadows); the sky shows at least this much cloud"),
    "tyre_tracks": (0, 1, (0.0, 1.0), "strength of earlier passes' wheel marks along the rows (compacted, "
                                      "smoother, darker soil with tread marks); 0: none"),
    "rolling_shutter_ms": (0, 60, (0.0, 30.0), "sensor readout time top to bottom (rolling shutter skews "
                                               "moving scenes); 0: global shutter"),
    # Added by i16d, last for the same reason. Real cameras' auto white balance misses: crdld's photos range
    # from blue-grey to violet soil under one sky (realism.py's soil hue and saturation spread, fit half).
    "white_balance_shift": (-0.5, 0.5, (-0.12, 0.06), "error of the camera's white balance: red gain 1 + s, "
                                                       "blue gain 1 - s at equal brightness (negative: a cold, "
                                                       "blue cast; positive: warm)"),
    # Added by i16e, last for the same reason. Auto white balance misses across the temperature axis too (a
    # green or magenta tint): crdld's soils run to violet, crbd's to olive (soil hue, fit halves).
    "white_balance_tint": (-0.3, 0.3, (0.0, 0.0), "error of the camera's white balance across the colour "
                                                  "temperature: green gain 1 + t at equal brightness (negative: "
                                                  "magenta cast; positive: green)"),
    "sharpening": (0, 3, (0.0, 0.0), "the camera's unsharp mask after the sensor (as IP cameras sharpen before "
                                     "JPEG): share of fine detail added back; 0: none"),
}


class AppearanceSpec(StrictModel):
    """Appearance knobs of a scenario; each one left out is drawn by the seed from its default range."""

    soil_value: float | None = None
    soil_warmth: float | None = None
    soil_texture: float | None = None
    soil_grain_std: float | None = None
    soil_moisture: float | None = None
    clod_density_per_m2: float | None = None
    stone_density_per_m2: float | None = None
    residue_value: float | None = None
    residue_warmth: float | None = None
    plant_hue_deg: float | None = None
    plant_saturation: float | None = None
    plant_value: float | None = None
    plant_colour_variation: float | None = None
    leaf_texture: float | None = None
    yellowed_fraction: float | None = None
    cloud_cover: float | None = None
    exposure_target_luma: float | None = None
    read_noise_std: float | None = None
    shot_noise_gain: float | None = None
    defocus_sigma_px: float | None = None
    exposure_time_ms: float | None = None
    vignetting: float | None = None
    jpeg_quality: float | None = None
    overcast: float | None = None
    tyre_tracks: float | None = None
    rolling_shutter_ms: float | None = None
    white_balance_shift: float | None = None
    white_balance_tint: float | None = None
    sharpening: float | None = None


# Bounds and descriptions live once, in KNOBS; pydantic gets them field by field here.
for _name, (_lo, _hi, (_dlo, _dhi), _desc) in KNOBS.items():
    _f = AppearanceSpec.model_fields[_name]
    _f.description = f"{_desc}; default: drawn from [{_dlo:g}, {_dhi:g}] by the seed"
    _f.metadata.extend(Field(ge=_lo, le=_hi).metadata)
AppearanceSpec.model_rebuild(force=True)


@dataclass(frozen=True)
class Appearance:
    soil_value: float
    soil_warmth: float
    soil_texture: float
    soil_grain_std: float
    soil_moisture: float
    clod_density_per_m2: float
    stone_density_per_m2: float
    residue_value: float
    residue_warmth: float
    plant_hue_deg: float
    plant_saturation: float
    plant_value: float
    plant_colour_variation: float
    leaf_texture: float
    yellowed_fraction: float
    cloud_cover: float
    exposure_target_luma: float
    read_noise_std: float
    shot_noise_gain: float
    defocus_sigma_px: float
    exposure_time_ms: float
    vignetting: float
    jpeg_quality: float
    overcast: float
    tyre_tracks: float
    rolling_shutter_ms: float
    white_balance_shift: float = 0.0
    white_balance_tint: float = 0.0
    sharpening: float = 0.0
    seed: int = 0

    # Chromaticity of soil (channel / mean) at the two ends of soil_warmth, from the photos' soil medians: grey
    # loam with red and blue equal, and warm brown. Fields are mostly one or the other, so the warmth is eased
    # towards the ends (smoothstep) and the in-between browns-greys are rarer.
    # Iteration 2 (i16b): the grey end a shade bluer, as straw and clods warm a grey field's pixels.
    _GREY_SOIL = (1.02, 0.96, 1.02)
    _BROWN_SOIL = (1.12, 1.045, 0.835)

    @property
    def soil_rgb(self) -> np.ndarray:
        t = float(np.clip(self.soil_warmth, 0.0, 1.0))
        t = t * t * (3 - 2 * t) + (self.soil_warmth - np.clip(self.soil_warmth, 0.0, 1.0)) * 0.3
        c = np.asarray(self._GREY_SOIL) + t * (np.asarray(self._BROWN_SOIL) - self._GREY_SOIL)
        return (c * self.soil_value).astype(np.float32)

    @property
    def residue_rgb(self) -> np.ndarray:
        grey, yellow = np.array([1.0, 0.98, 0.92]), np.array([1.12, 1.02, 0.78])
        return ((grey + self.residue_warmth * (yellow - grey)) * self.residue_value).clip(0, 255).astype(np.float32)

    def leaf_rgba(self, key: tuple[int, ...]) -> tuple[float, float, float, float]:
        """Colour of one plant prototype (kind, variant, size bin): the field's leaf colour varied per prototype,
        some yellowed. Deterministic in the key and the seed."""
        rng = np.random.default_rng([self.seed & 0xFFFFFFFF, 0x1EAF, *[int(k) & 0xFFFF for k in key]])
        v = self.plant_colour_variation
        hue = self.plant_hue_deg + rng.normal(0, 60 * v)
        sat = self.plant_saturation + rng.normal(0, v)
        val = self.plant_value + rng.normal(0, v)
        if rng.random() < self.yellowed_fraction:
            hue, sat = hue - rng.uniform(15, 35), sat * rng.uniform(0.8, 1.2)
        r, g, b = colorsys.hsv_to_rgb(float(np.clip(hue, 20, 160)) / 360.0, float(np.clip(sat, 0.05, 0.95)),
                                      float(np.clip(val, 0.1, 1.0)))
        return (r, g, b, 1.0)


def draw_appearance(spec: AppearanceSpec, seed: int) -> Appearance:
    """Concrete appearance: the spec's values, the rest drawn from their ranges by the seed (one stream, in the
    fixed order of KNOBS, every knob drawn even when given, so fixing one knob leaves the others unchanged)."""
    rng = np.random.default_rng([seed & 0xFFFFFFFF, 0xA99EA2])
    values = {}
    for name, (_, _, (lo, hi), _) in KNOBS.items():
        drawn = float(rng.uniform(lo, hi))
        given = getattr(spec, name)
        values[name] = drawn if given is None else float(given)
    return Appearance(**values, seed=seed)
