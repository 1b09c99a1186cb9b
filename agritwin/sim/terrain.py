"""Terrain geometry: a seeded heightmap over the field (beds and furrows, tyre tracks, roughness, slopes, bumps)
and the soil patches that make wheels slip. Pure numpy (no PyBullet): the world turns the heightmap into a
PyBullet heightfield, the plant pool stands plants on it, the camera draws the ground on its local plane.

The heightmap is a regular grid in the field's local frame (x east, y north, z up, metres) covering the
perimeter's bounding box plus a margin; heights between grid points are bilinear, as Bullet's heightfield
triangles are to within a grid cell's curvature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Callable, Literal, Optional

import numpy as np
from pydantic import Field, model_validator

from agritwin.strict_model import StrictModel

# A heightfield beyond this many grid points costs seconds to build and hundreds of MB in Bullet.
MAX_GRID_POINTS = 4_000_000
MAX_SLOPE_DEG = 10.0


class BedsSpec(StrictModel):
    """Raised beds (ridges) along the rows, furrows half way between: a raised-cosine profile across the rows,
    its crest on each row line, `height_m` from furrow bottom to crest.

    formed_on: "planted" (default): the bed former and the planter are one pass (or the planter is guided by the
    beds), so the crest lies where the planting pass went, its offset, heading error and wobble included (the
    plants stand on the crest). "planned": the beds were shaped in a separate pass that followed the farm's map
    exactly (an RTK bed former) and the planter sowed on its own unguided RTK line, so the plants stand off the
    crest by the planter's error."""

    height_m: float = Field(0.10, ge=0, le=0.4)
    formed_on: Literal["planted", "planned"] = "planted"


class RoughnessSpec(StrictModel):
    """Random relief (clods, cloddy zero-till ground): band-limited noise of this rms height between the two
    wavelengths (isotropic, seeded)."""

    rms_m: float = Field(0.02, ge=0, le=0.06)
    wavelength_min_m: float = Field(0.1, gt=0.02, le=10)
    wavelength_max_m: float = Field(1.0, gt=0.02, le=20)

    @model_validator(mode="after")
    def _band(self) -> "RoughnessSpec":
        if self.wavelength_min_m >= self.wavelength_max_m:
            raise ValueError("roughness: wavelength_min_m must be below wavelength_max_m")
        return self


class TrackSpec(StrictModel):
    """A tractor's pair of tyre ruts: straight, through `through` (local metres) along `direction_deg`,
    wheel centres `gauge_m` apart, each rut `width_m` wide and `depth_m` deep (a smooth trough)."""

    through: tuple[float, float]
    direction_deg: float = 90.0
    gauge_m: float = Field(1.8, gt=0, le=5)
    width_m: float = Field(0.4, gt=0.02, le=1.5)
    depth_m: float = Field(0.05, ge=0, le=0.3)


class BumpSpec(StrictModel):
    """A local mound (positive height) or hollow (negative): a Gaussian of this height and radius (1 sigma)."""

    at: tuple[float, float]
    radius_m: float = Field(0.3, gt=0.02, le=10)
    height_m: float = Field(0.05, ge=-0.5, le=0.5)


class SoilPatchSpec(StrictModel):
    """A patch of loose or wet soil (a polygon, local metres): the wheels slip by this fraction of their rim speed
    (longitudinal slip s = 1 - v_ground / v_rim) and sink this deep. Sliding on side slopes is Bullet's own (the
    tyres' reduced side grip)."""

    polygon: list[tuple[float, float]] = Field(min_length=3)
    slip: float = Field(0.15, ge=0, le=0.6)
    sinkage_m: float = Field(0.02, ge=0, le=0.1)
    # Wet or loose soil does not end at a line: slip and sinkage grow from nothing at the polygon's edge to their
    # full value this far inside it (a cosine ramp). 0: a sharp edge, where the sinkage is a step in the ground
    # that jolts the wheels crossing it (one at a time when the robot crosses the edge at an angle).
    edge_m: float = Field(0.3, ge=0, le=5)


class TerrainSpec(StrictModel):
    """The ground's shape. Every part is optional; an empty block is flat ground drawn as a heightfield.
    slope_deg tilts the field up along the rows (uphill towards +row direction), side_slope_deg up to the rows'
    left; both about the rows' start."""

    resolution_m: float = Field(0.04, ge=0.01, le=0.5)
    margin_m: float = Field(1.0, ge=0, le=20)
    slope_deg: float = Field(0.0, ge=-MAX_SLOPE_DEG, le=MAX_SLOPE_DEG)
    side_slope_deg: float = Field(0.0, ge=-MAX_SLOPE_DEG, le=MAX_SLOPE_DEG)
    beds: Optional[BedsSpec] = None
    roughness: Optional[RoughnessSpec] = None
    tracks: list[TrackSpec] = Field(default_factory=list)
    bumps: list[BumpSpec] = Field(default_factory=list)
    soil_patches: list[SoilPatchSpec] = Field(default_factory=list)


@dataclass(frozen=True)
class SoilContact:
    """The wheel-soil parameters at one point (the patch it lies in, or firm ground); edge_m: the patch's ramp."""

    slip: float = 0.0
    sinkage_m: float = 0.0
    edge_m: float = 0.0


FIRM = SoilContact()


@dataclass(frozen=True)
class Terrain:
    """Heights on a regular grid: heights_m[j, i] at (x0_m + i·res, y0_m + j·res)."""

    x0_m: float
    y0_m: float
    resolution_m: float
    heights_m: np.ndarray
    patches: tuple[tuple[np.ndarray, SoilContact], ...] = ()

    @property
    def shape(self) -> tuple[int, int]:
        return self.heights_m.shape

    @property
    def extent_m(self) -> tuple[float, float, float, float]:
        ny, nx = self.heights_m.shape
        return (self.x0_m, self.x0_m + (nx - 1) * self.resolution_m,
                self.y0_m, self.y0_m + (ny - 1) * self.resolution_m)

    @cached_property
    def max_step_m(self) -> float:
        """The largest height difference between neighbouring grid points (m; computed once, the grid is fixed)."""
        h = self.heights_m
        steps = [np.abs(np.diff(h, axis=ax)).max() if h.shape[ax] > 1 else 0.0 for ax in (0, 1)]
        return float(max(steps))

    def height_at(self, xy: np.ndarray) -> np.ndarray:
        """Bilinear height (m) at N×2 points (or one point); outside the grid the nearest edge value."""
        pts = np.atleast_2d(np.asarray(xy, dtype=float))
        ny, nx = self.heights_m.shape
        gx = np.clip((pts[:, 0] - self.x0_m) / self.resolution_m, 0.0, nx - 1.000001)
        gy = np.clip((pts[:, 1] - self.y0_m) / self.resolution_m, 0.0, ny - 1.000001)
        i, j = np.floor(gx).astype(int), np.floor(gy).astype(int)
        fx, fy = gx - i, gy - j
        h = self.heights_m
        out = ((1 - fx) * (1 - fy) * h[j, i] + fx * (1 - fy) * h[j, i + 1]
               + (1 - fx) * fy * h[j + 1, i] + fx * fy * h[j + 1, i + 1])
        return out if np.ndim(xy) > 1 else out[:1].reshape(())

    def gradient_at(self, xy: np.ndarray, *, baseline_m: float) -> np.ndarray:
        """N×2 (dz/dx, dz/dy) by central differences over `baseline_m` (the scale that matters to the caller)."""
        pts = np.atleast_2d(np.asarray(xy, dtype=float))
        d = baseline_m / 2.0
        ex, ey = np.array([d, 0.0]), np.array([0.0, d])
        gx = (self.height_at(pts + ex) - self.height_at(pts - ex)) / baseline_m
        gy = (self.height_at(pts + ey) - self.height_at(pts - ey)) / baseline_m
        return np.stack([gx, gy], axis=1)

    def soil_at(self, xy: tuple[float, float]) -> SoilContact:
        """The soil under one point: the last listed patch containing it (its slip and sinkage scaled by the edge
        ramp there), else firm ground."""
        pt = np.asarray([xy], dtype=float)
        for polygon, contact in reversed(self.patches):
            if inside_polygon(pt, polygon)[0]:
                ramp = float(edge_ramp(pt, polygon, edge_m=contact.edge_m)[0])
                return SoilContact(slip=contact.slip * ramp, sinkage_m=contact.sinkage_m * ramp, edge_m=contact.edge_m)
        return FIRM

    def local_plane(self, xy: np.ndarray) -> tuple[float, float, float]:
        """Least-squares plane z = a + b·x + c·y through the terrain at N×2 points (N ≥ 3, not collinear)."""
        pts = np.atleast_2d(np.asarray(xy, dtype=float))
        z = self.height_at(pts)
        design = np.column_stack([np.ones(len(pts)), pts[:, 0], pts[:, 1]])
        coef, *_ = np.linalg.lstsq(design, z, rcond=None)
        return float(coef[0]), float(coef[1]), float(coef[2])


def inside_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd rule, vectorised over N×2 points."""
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(len(points), dtype=bool)
    px, py = polygon[:, 0], polygon[:, 1]
    for j in range(len(polygon)):
        x1, y1, x2, y2 = px[j - 1], py[j - 1], px[j], py[j]
        crosses = (y1 > y) != (y2 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_at = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (x < x_at)
    return inside


def distance_to_edges(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Distance (m) from each of N×2 points to the polygon's nearest edge."""
    best = np.full(len(points), np.inf)
    for j in range(len(polygon)):
        a, b = polygon[j - 1], polygon[j]
        ab = b - a
        t = np.clip(((points - a) @ ab) / max(float(ab @ ab), 1e-18), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - (a + t[:, None] * ab), axis=1))
    return best


def edge_ramp(points: np.ndarray, polygon: np.ndarray, *, edge_m: float) -> np.ndarray:
    """0 at the polygon's edge rising to 1 at edge_m inside it (raised cosine; 1 everywhere when edge_m is 0).
    Meant for points inside the polygon."""
    if edge_m <= 0:
        return np.ones(len(points))
    d = np.clip(distance_to_edges(points, polygon) / edge_m, 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(math.pi * d))


def _band_noise(shape: tuple[int, int], resolution_m: float, spec: RoughnessSpec, rng: np.random.Generator) -> np.ndarray:
    """White noise filtered to the wavelength band in the Fourier domain, scaled to spec.rms_m."""
    ny, nx = shape
    white = rng.standard_normal(shape)
    fx = np.fft.rfftfreq(nx, d=resolution_m)
    fy = np.fft.fftfreq(ny, d=resolution_m)
    f = np.hypot(fx[None, :], fy[:, None])
    band = (f >= 1.0 / spec.wavelength_max_m) & (f <= 1.0 / spec.wavelength_min_m)
    relief = np.fft.irfft2(np.fft.rfft2(white) * band, s=shape)
    rms = float(np.sqrt(np.mean(relief ** 2)))
    return relief * (spec.rms_m / rms) if rms > 0 else relief


# The planting pass's lateral offset (m, to the rows' left) at distances u along the rows (m from their start)
# for row indices k (same shape as u): where the planter put row k.
PlantedShift = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _bed_shift_m(v: np.ndarray, u: np.ndarray, *, row_spacing_m: float, row_count: int,
                 planted_shift: PlantedShift) -> np.ndarray:
    """The beds' lateral shift at each grid point: the planted shift of the row on either side, blended linearly
    across the furrow between them so the surface stays continuous where two planter passes meet (within one pass
    both rows share the shift and the crest is exactly on the planted line)."""
    w = v / row_spacing_m
    k0 = np.clip(np.floor(w), 0, max(row_count - 1, 0)).astype(int)
    k1 = np.clip(k0 + 1, 0, max(row_count - 1, 0))
    t = np.clip(w - k0, 0.0, 1.0)
    return (1.0 - t) * planted_shift(u, k0) + t * planted_shift(u, k1)


def build_terrain(spec: TerrainSpec, *, perimeter: np.ndarray, rows_start: tuple[float, float],
                  rows_direction_deg: float, row_spacing_m: float, bed_rows: bool,
                  rng: np.random.Generator, row_count: int = 1,
                  planted_shift: Optional[PlantedShift] = None) -> Terrain:
    """The heightmap of a field: its perimeter's bounding box plus the margin, at the spec's resolution.
    bed_rows: whether beds can follow the rows (straight rows only); beds on other shapes are refused.
    planted_shift: where the planting pass put each row (beds `formed_on: planted` follow it); None: as planned."""
    from agritwin.errors import ScenarioError

    lo = perimeter.min(axis=0) - spec.margin_m
    hi = perimeter.max(axis=0) + spec.margin_m
    res = spec.resolution_m
    nx = int(math.ceil((hi[0] - lo[0]) / res)) + 1
    ny = int(math.ceil((hi[1] - lo[1]) / res)) + 1
    if nx * ny > MAX_GRID_POINTS:
        raise ScenarioError(f"field.terrain: a {nx}×{ny} heightmap is more than {MAX_GRID_POINTS} points; "
                            f"raise resolution_m or use a smaller field")
    x = lo[0] + np.arange(nx) * res
    y = lo[1] + np.arange(ny) * res
    gx, gy = np.meshgrid(x, y)
    a = math.radians(rows_direction_deg)
    # Row frame: u along the rows from the start, v across to their left.
    u = math.cos(a) * (gx - rows_start[0]) + math.sin(a) * (gy - rows_start[1])
    v = -math.sin(a) * (gx - rows_start[0]) + math.cos(a) * (gy - rows_start[1])
    z = u * math.tan(math.radians(spec.slope_deg)) + v * math.tan(math.radians(spec.side_slope_deg))
    if spec.beds is not None and spec.beds.height_m > 0:
        if not bed_rows:
            raise ScenarioError("field.terrain.beds: beds follow straight rows only (rows.shape: straight)")
        shift = 0.0
        if spec.beds.formed_on == "planted" and planted_shift is not None:
            shift = _bed_shift_m(v, u, row_spacing_m=row_spacing_m, row_count=row_count, planted_shift=planted_shift)
        z = z + spec.beds.height_m * 0.5 * (1.0 + np.cos(2 * math.pi * (v - shift) / row_spacing_m))
    for track in spec.tracks:
        b = math.radians(track.direction_deg)
        across = -math.sin(b) * (gx - track.through[0]) + math.cos(b) * (gy - track.through[1])
        for centre in (-track.gauge_m / 2.0, track.gauge_m / 2.0):
            d = np.abs(across - centre) / (track.width_m / 2.0)
            z = z - track.depth_m * np.where(d < 1.0, 0.5 * (1.0 + np.cos(math.pi * d)), 0.0)
    for bump in spec.bumps:
        r2 = (gx - bump.at[0]) ** 2 + (gy - bump.at[1]) ** 2
        z = z + bump.height_m * np.exp(-0.5 * r2 / bump.radius_m ** 2)
    if spec.roughness is not None and spec.roughness.rms_m > 0:
        z = z + _band_noise((ny, nx), res, spec.roughness, rng)
    patches = tuple((np.asarray(pt.polygon, dtype=float),
                     SoilContact(slip=pt.slip, sinkage_m=pt.sinkage_m, edge_m=pt.edge_m))
                    for pt in spec.soil_patches)
    # Sinkage: the soil of a patch is lower where wheels pass (they sink in): modelled as a lowered surface,
    # sloping down over the patch's edge ramp.
    for polygon, contact in patches:
        if contact.sinkage_m > 0:
            pts = np.column_stack([gx.ravel(), gy.ravel()])
            inside = inside_polygon(pts, polygon)
            depth = np.zeros(len(pts))
            depth[inside] = contact.sinkage_m * edge_ramp(pts[inside], polygon, edge_m=contact.edge_m)
            z = z - depth.reshape(z.shape)
    return Terrain(x0_m=float(lo[0]), y0_m=float(lo[1]), resolution_m=res, heights_m=np.ascontiguousarray(z),
                   patches=patches)


def resting_attitude(terrain: Terrain, x_m: float, y_m: float, yaw_rad: float, *, wheel_offsets_m: np.ndarray,
                     base_height_m: float) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """Where a body whose wheels touch at `wheel_offsets_m` (N×2, body frame) rests at (x, y, yaw): the base
    position and orientation quaternion (x, y, z, w) of the plane through the terrain under its wheels (least
    squares, so a four-wheeler on uneven ground rests on the plane between its contacts)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    offsets = np.asarray(wheel_offsets_m, dtype=float)
    contacts = np.column_stack([x_m + c * offsets[:, 0] - s * offsets[:, 1], y_m + s * offsets[:, 0] + c * offsets[:, 1]])
    _, gx, gy = terrain.local_plane(contacts)  # four contacts: the least-squares plane between them
    up = np.array([-gx, -gy, 1.0])
    up /= np.linalg.norm(up)
    forward = np.array([c, s, 0.0])
    forward -= up * (forward @ up)
    forward /= np.linalg.norm(forward)
    left = np.cross(up, forward)
    rot = np.column_stack([forward, left, up])
    a, _, _ = terrain.local_plane(contacts)
    ground = np.array([x_m, y_m, a + gx * x_m + gy * y_m])
    base = ground + up * base_height_m
    return tuple(float(v) for v in base), _quaternion(rot)


def _quaternion(rot: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a proper rotation matrix (Shepperd's method, the branch of the largest component)."""
    m = rot
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        k = 2.0 * math.sqrt(1.0 + tr)
        q = ((m[2, 1] - m[1, 2]) / k, (m[0, 2] - m[2, 0]) / k, (m[1, 0] - m[0, 1]) / k, k / 4.0)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        k = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = (k / 4.0, (m[0, 1] + m[1, 0]) / k, (m[0, 2] + m[2, 0]) / k, (m[2, 1] - m[1, 2]) / k)
    elif m[1, 1] > m[2, 2]:
        k = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 1] + m[1, 0]) / k, k / 4.0, (m[1, 2] + m[2, 1]) / k, (m[0, 2] - m[2, 0]) / k)
    else:
        k = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[0, 2] + m[2, 0]) / k, (m[1, 2] + m[2, 1]) / k, k / 4.0, (m[1, 0] - m[0, 1]) / k)
    return tuple(float(v) for v in q)
