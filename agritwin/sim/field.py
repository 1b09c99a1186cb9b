"""The procedural field model: rows, crop plants, weeds and their ground truth, from a spec and a seed.

Two descriptions of the rows: as planned (the farm's map, the spec's geometry: what missions carry) and as planted
(where the planter really put them: the plan moved by the sowing errors of `spec.sowing`; the plants grow on it,
and scoring measures against it). Pure numpy (no PyBullet) so perception and planning tests can use the ground
truth without a world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agritwin.sim.field_spec import FieldSpec
from agritwin.sim.spatial import GridIndex
from agritwin.sim.terrain import Terrain, build_terrain, inside_polygon

KIND_CROP = 0
KIND_BROAD = 1
KIND_NARROW = 2
KIND_NAMES = {KIND_CROP: "crop", KIND_BROAD: "broad", KIND_NARROW: "narrow"}

# Mesh variants per kind; the renderer holds one prototype per (kind, variant).
VARIANTS_PER_KIND = 4
# Centre-line sampling step: fine enough that polyline distance errors stay far below 1 mm on arcs >= 3 m.
POLYLINE_STEP_M = 0.05
# The weed band reaches half a row spacing beyond the outer rows.
BAND_MARGIN_ROWS = 0.5


@dataclass(frozen=True)
class RowTruth:
    index: int
    centerline: np.ndarray  # N×2 local metres, from row start to row end
    length_m: float


@dataclass(frozen=True)
class Plants:
    """Every plant of the field as parallel arrays (struct of arrays keeps 50k+ plants cheap)."""

    xy: np.ndarray  # N×2 local metres
    radius_m: np.ndarray
    height_m: np.ndarray
    yaw_rad: np.ndarray
    kind: np.ndarray  # KIND_CROP / KIND_BROAD / KIND_NARROW
    variant: np.ndarray  # 0..VARIANTS_PER_KIND-1
    row: np.ndarray  # row index for crop plants, -1 for weeds

    def __len__(self) -> int:
        return len(self.kind)


@dataclass(frozen=True)
class SowingErrors:
    """One planter pass's errors (spec.sowing): lateral offset to the left, heading error about the row start,
    the wobble's phase."""

    offset_m: float
    heading_rad: float
    wobble_phase_rad: float


@dataclass(frozen=True)
class FieldModel:
    spec: FieldSpec
    seed: int
    rows: tuple[RowTruth, ...]  # as planted: the truth the world grows and scoring measures against
    plants: Plants
    index: GridIndex
    planned_rows: tuple[RowTruth, ...] = ()  # as planned: the farm's map, all on-board code may know of the rows
    terrain: Terrain | None = None  # the ground's relief (truth); None: the flat plane z = 0

    def __post_init__(self) -> None:
        if not self.planned_rows:
            object.__setattr__(self, "planned_rows", self.rows)

    @property
    def perimeter(self) -> np.ndarray:
        return np.asarray(self.spec.perimeter, dtype=float)

    def truth_dict(self) -> dict:
        """The ground truth as plain JSON-able data."""
        p = self.plants
        return {
            "field": self.spec.name,
            "seed": self.seed,
            "perimeter": self.perimeter.tolist(),
            "rows": [
                {"index": r.index, "length_m": round(r.length_m, 4), "centerline": np.round(r.centerline, 4).tolist()}
                for r in self.rows
            ],
            "planned_rows": [
                {"index": r.index, "length_m": round(r.length_m, 4), "centerline": np.round(r.centerline, 4).tolist()}
                for r in self.planned_rows
            ],
            "plants": [
                {
                    "x_m": round(float(p.xy[i, 0]), 4),
                    "y_m": round(float(p.xy[i, 1]), 4),
                    "radius_m": round(float(p.radius_m[i]), 4),
                    "height_m": round(float(p.height_m[i]), 4),
                    "class": KIND_NAMES[int(p.kind[i])],
                    "row": int(p.row[i]),
                }
                for i in range(len(p))
            ],
        }


def band_points(spec: FieldSpec, t: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Map band coordinates to local metres: t along the rows (0..length), w across in row units
    (w = i is the centre-line of row i). Every row shape is one formula, so plants and weeds share it."""
    rows = spec.rows
    t = np.asarray(t, dtype=float)
    w = np.asarray(w, dtype=float)
    if rows.shape == "straight":
        u, v = t, w * rows.spacing_m
    elif rows.shape == "sine":
        u = t
        v = w * rows.spacing_m + rows.amplitude_m * np.sin(2 * math.pi * t / rows.period_m + math.radians(rows.phase_deg))
    else:  # arc around a centre to the left of row 0; rows further left are inner rows
        big_r = float(rows.radius_m)
        phi = t / big_r
        r = big_r - w * rows.spacing_m
        u, v = r * np.sin(phi), big_r - r * np.cos(phi)
    a = math.radians(rows.direction_deg)
    ca, sa = math.cos(a), math.sin(a)
    x = rows.start[0] + ca * u - sa * v
    y = rows.start[1] + sa * u + ca * v
    return np.stack([x, y], axis=-1)


def _row_centerline(spec: FieldSpec, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Dense centre-line of row i and the cumulative arc length at each vertex."""
    n = max(2, int(math.ceil(spec.rows.length_m / POLYLINE_STEP_M)) + 1)
    t = np.linspace(0.0, spec.rows.length_m, n)
    pts = band_points(spec, t, np.full(n, float(i)))
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    return pts, np.concatenate([[0.0], np.cumsum(seg)])


def _left_normals(line: np.ndarray) -> np.ndarray:
    tangent = np.gradient(line, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    return np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)


def sowing_errors(spec: FieldSpec, rng: np.random.Generator) -> tuple[SowingErrors, ...]:
    """Each planter pass's errors, drawn from spec.sowing (pass k sows rows k·rows_per_pass onwards)."""
    sw = spec.sowing
    passes = -(-spec.rows.count // sw.rows_per_pass)
    offset = rng.normal(0.0, 1.0, passes) * sw.pass_offset_sd_m
    heading = rng.normal(0.0, 1.0, passes) * math.radians(sw.pass_heading_sd_deg)
    phase = rng.uniform(0.0, 2 * math.pi, passes)
    return tuple(SowingErrors(float(o), float(h), float(p)) for o, h, p in zip(offset, heading, phase))


def planted_lateral_m(spec: FieldSpec, s: np.ndarray, errors: SowingErrors) -> np.ndarray:
    """How far to the left of its plan the pass put a row at distances s along the plan: the pass's offset, its
    heading error (growing from the row start) and the wobble."""
    return _lateral_m(spec.sowing, s, errors.offset_m, math.tan(errors.heading_rad), errors.wobble_phase_rad)


def _lateral_m(sw, s, offset_m, tan_heading, phase_rad):
    """The one formula of a pass's lateral error at distance s along the row, for scalars or arrays."""
    return offset_m + s * tan_heading + sw.wobble_amplitude_m * np.sin(2 * math.pi * s / sw.wobble_wavelength_m
                                                                        + phase_rad)


def planted_centerline(spec: FieldSpec, planned: np.ndarray, s: np.ndarray, errors: SowingErrors) -> np.ndarray:
    """The row as planted: the planned centre-line moved to its left by planted_lateral_m."""
    return planned + _left_normals(planned) * planted_lateral_m(spec, s, errors)[:, None]


def _planted_shift(spec: FieldSpec, errors: tuple[SowingErrors, ...]):
    """planted_lateral_m for grids of (u along the rows, row index k): what the terrain's beds follow."""
    offset = np.array([e.offset_m for e in errors])
    tan_heading = np.tan(np.array([e.heading_rad for e in errors]))
    phase = np.array([e.wobble_phase_rad for e in errors])
    sw = spec.sowing

    def shift(u: np.ndarray, k: np.ndarray) -> np.ndarray:
        pas = k // sw.rows_per_pass
        return _lateral_m(sw, u, offset[pas], tan_heading[pas], phase[pas])
    return shift


def _crop_row(spec: FieldSpec, i: int, rng: np.random.Generator, line: np.ndarray) -> tuple[RowTruth, dict]:
    seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    ps = spec.plants
    length = float(s[-1])
    k = np.arange(int(length // ps.spacing_m) + 1)
    s_nom = 0.5 * (length - k[-1] * ps.spacing_m) + k * ps.spacing_m
    s_plant = np.clip(s_nom + rng.uniform(-1, 1, len(k)) * ps.jitter_along_m, 0.0, length)
    keep = rng.random(len(k)) >= ps.gap_fraction
    s_plant = s_plant[keep]
    xy = np.stack([np.interp(s_plant, s, line[:, 0]), np.interp(s_plant, s, line[:, 1])], axis=1)
    # Across-row jitter along the local normal (the centre-line's left-hand perpendicular).
    normal = _left_normals(line)
    idx = np.clip(np.searchsorted(s, s_plant), 0, len(s) - 1)
    xy += normal[idx] * (rng.uniform(-1, 1, len(s_plant)) * ps.jitter_across_m)[:, None]
    n = len(s_plant)
    plants = {
        "xy": xy,
        "radius_m": ps.radius_m * (1 + ps.radius_variation * rng.uniform(-1, 1, n)),
        "height_m": ps.height_m * (1 + ps.radius_variation * rng.uniform(-1, 1, n)),
        "yaw_rad": rng.uniform(0, 2 * math.pi, n),
        "kind": np.full(n, KIND_CROP, dtype=np.int8),
        "variant": rng.integers(0, VARIANTS_PER_KIND, n).astype(np.int8),
        "row": np.full(n, i, dtype=np.int32),
    }
    return RowTruth(index=i, centerline=line, length_m=length), plants


def _weeds(spec: FieldSpec, rng: np.random.Generator) -> dict:
    ws, rows = spec.weeds, spec.rows
    w_lo, w_hi = -BAND_MARGIN_ROWS, rows.count - 1 + BAND_MARGIN_ROWS
    area = rows.length_m * (w_hi - w_lo) * rows.spacing_m
    total = rng.poisson(ws.density_per_m2 * area)
    n_patch_weeds = int(round(total * ws.patch_fraction))
    n_patches = int(math.ceil(n_patch_weeds / ws.weeds_per_patch)) if n_patch_weeds else 0
    # Patches: a centre in the band, weeds scattered around it; a patch is of one class, as real patches are.
    centres_t = rng.uniform(0, rows.length_m, n_patches)
    centres_w = rng.uniform(w_lo, w_hi, n_patches)
    patch_broad = rng.random(n_patches) < ws.broad_fraction
    which = rng.integers(0, max(n_patches, 1), n_patch_weeds)
    t_p = centres_t[which] + rng.normal(0, ws.patch_radius_m / 2, n_patch_weeds) if n_patches else np.zeros(0)
    w_p = centres_w[which] + rng.normal(0, ws.patch_radius_m / 2, n_patch_weeds) / rows.spacing_m if n_patches else np.zeros(0)
    broad_p = patch_broad[which] if n_patches else np.zeros(0, dtype=bool)
    n_single = total - n_patch_weeds
    t_s = rng.uniform(0, rows.length_m, n_single)
    w_s = rng.uniform(w_lo, w_hi, n_single)
    broad_s = rng.random(n_single) < ws.broad_fraction
    t = np.concatenate([t_p, t_s])
    w = np.concatenate([w_p, w_s])
    broad = np.concatenate([broad_p, broad_s])
    inside = (t >= 0) & (t <= rows.length_m) & (w >= w_lo) & (w <= w_hi)
    t, w, broad = t[inside], w[inside], broad[inside]
    n = len(t)
    return {
        "xy": band_points(spec, t, w).reshape(n, 2),
        "radius_m": ws.radius_m * (1 + ws.radius_variation * rng.uniform(-1, 1, n)),
        "height_m": np.where(broad, 0.04, 0.12) * (1 + ws.radius_variation * rng.uniform(-1, 1, n)),
        "yaw_rad": rng.uniform(0, 2 * math.pi, n),
        "kind": np.where(broad, KIND_BROAD, KIND_NARROW).astype(np.int8),
        "variant": rng.integers(0, VARIANTS_PER_KIND, n).astype(np.int8),
        "row": np.full(n, -1, dtype=np.int32),
    }


def rows_outside_perimeter(spec: FieldSpec) -> list[int]:
    """Indices of rows whose centre-line leaves the field perimeter."""
    poly = np.asarray(spec.perimeter, dtype=float)
    bad = []
    for i in range(spec.rows.count):
        line, _ = _row_centerline(spec, i)
        if not inside_polygon(line[:: max(1, len(line) // 200)], poly).all() or not inside_polygon(line[-1:], poly).all():
            bad.append(i)
    return bad


def build_field(spec: FieldSpec, *, rng: np.random.Generator, seed: int = 0) -> FieldModel:
    """Generate the whole field. The same spec and generator state give the same field, bit for bit."""
    # The sowing stream is spawned third, so the plants and weeds of a field without sowing error are the same as
    # before the as-planted layer existed.
    row_rng, weed_rng, sowing_rng = rng.spawn(3)
    errors = sowing_errors(spec, sowing_rng)
    rows, planned, parts = [], [], []
    for i, child in enumerate(row_rng.spawn(spec.rows.count)):
        plan, s = _row_centerline(spec, i)
        planned.append(RowTruth(index=i, centerline=plan, length_m=float(s[-1])))
        line = planted_centerline(spec, plan, s, errors[i // spec.sowing.rows_per_pass])
        truth, plants = _crop_row(spec, i, child, line)
        rows.append(truth)
        parts.append(plants)
    parts.append(_weeds(spec, weed_rng))
    merged = {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}
    merged["xy"] = merged["xy"].reshape(-1, 2)
    # Nothing grows inside an obstacle (a pond, a pylon's footing); the rows' centre-lines still cross it.
    in_obstacle = np.zeros(len(merged["xy"]), dtype=bool)
    for polygon in spec.obstacles:
        in_obstacle |= inside_polygon(merged["xy"], np.asarray(polygon, dtype=float))
    merged = {key: value[~in_obstacle] for key, value in merged.items()}
    plants = Plants(**merged)
    terrain = None
    if spec.terrain is not None:
        # Spawned after the others and only with terrain, so a flat field's plants are those of before terrain.
        terrain = build_terrain(spec.terrain, perimeter=np.asarray(spec.perimeter, dtype=float),
                                rows_start=spec.rows.start, rows_direction_deg=spec.rows.direction_deg,
                                row_spacing_m=spec.rows.spacing_m, bed_rows=spec.rows.shape == "straight",
                                rng=rng.spawn(1)[0], row_count=spec.rows.count,
                                planted_shift=_planted_shift(spec, errors))
    return FieldModel(spec=spec, seed=seed, rows=tuple(rows), plants=plants, index=GridIndex.build(plants.xy),
                      planned_rows=tuple(planned), terrain=terrain)


def row_pose(row: RowTruth, along_m: float, *, offset_m: float = 0.0, heading_offset_rad: float = 0.0):
    """Pose on row `row`, `along_m` from its start (negative: before it, on the start tangent), `offset_m` to
    the left of the centre-line, heading along the row plus `heading_offset_rad`."""
    from agritwin.types import Pose2D

    line = row.centerline
    seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    k = int(np.clip(np.searchsorted(s, along_m) - 1, 0, len(line) - 2))
    tangent = (line[k + 1] - line[k]) / max(seg[k], 1e-12)
    point = line[k] + tangent * (along_m - s[k])
    normal = np.array([-tangent[1], tangent[0]])
    point = point + normal * offset_m
    yaw = math.atan2(tangent[1], tangent[0]) + heading_offset_rad
    return Pose2D(float(point[0]), float(point[1]), float(yaw))
