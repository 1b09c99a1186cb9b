"""Low-poly plant meshes in unit size (radius 1, height 1), pure numpy.

The renderer scales them per prototype. Broad leaves are wide, rounded or lobed fans lying near the ground;
narrow leaves are long thin blades rising at a steep angle; maize leaves arch out and droop. At 400×300 from
1.1 m the two weed classes differ clearly in outline, which is what the weed unit's continuity features see.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agritwin.sim.field import KIND_BROAD, KIND_CROP, KIND_NARROW


@dataclass(frozen=True)
class Mesh:
    vertices: np.ndarray  # V×3 float
    indices: np.ndarray  # T×3 int, both windings present (leaves are seen from above and below)
    normals: np.ndarray  # V×3
    rgba: tuple[float, float, float, float]


@dataclass(frozen=True)
class MeshParams:
    broad_leaf_count_range: tuple[int, int] = (4, 7)
    broad_leaf_segments: int = 5
    broad_leaf_width: float = 0.55  # leaf half-width as a fraction of its length
    narrow_blade_count_range: tuple[int, int] = (6, 11)
    narrow_blade_width: float = 0.05  # of the plant radius
    maize_leaf_count_range: tuple[int, int] = (5, 8)
    maize_leaf_width: float = 0.13
    maize_leaf_segments: int = 4


def _double_sided(vertices: list, triangles: list, normals: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v = np.asarray(vertices, dtype=float)
    t = np.asarray(triangles, dtype=np.int32)
    n = np.asarray(normals, dtype=float)
    nv = len(v)
    v2 = np.concatenate([v, v])
    n2 = np.concatenate([n, -n])
    t2 = np.concatenate([t, t[:, ::-1] + nv])
    return v2, t2, n2


def _leaf_normal(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    n = np.cross(b - a, c - a)
    norm = np.linalg.norm(n)
    return n / norm if norm > 1e-12 else np.array([0.0, 0.0, 1.0])


def _broad_leaf(angle: float, length: float, lobed: bool, segs: int, width: float, lift: float, verts, tris, norms):
    """A fan-shaped leaf from the stem outwards: an outline of 2·segs+1 points, triangulated from the base."""
    base = np.array([0.0, 0.0, lift])
    ca, sa = math.cos(angle), math.sin(angle)
    outline = []
    for k in range(2 * segs + 1):
        s = k / (2 * segs)  # 0..1 around the outline from one side through the tip to the other
        phi = math.pi * s
        along = length * (0.15 + 0.85 * math.sin(phi / 2) ** 0.8) if s <= 0.5 else length * (0.15 + 0.85 * math.sin(phi / 2) ** 0.8)
        half = width * length * math.sin(phi) * (0.75 if lobed and k % 2 else 1.0)
        side = -half if s < 0.5 else half
        x_l = along * 0.6 + length * 0.4 * math.sin(phi) ** 2
        y_l = side * math.cos((s - 0.5) * math.pi / 2)
        z = lift + 0.15 * length * math.sin(phi)
        outline.append(np.array([ca * x_l - sa * y_l, sa * x_l + ca * y_l, z]))
    i0 = len(verts)
    verts.append(base)
    verts.extend(outline)
    for k in range(len(outline) - 1):
        tri = (i0, i0 + 1 + k, i0 + 2 + k)
        tris.append(tri)
    n = _leaf_normal(base, outline[0], outline[-1]) if np.linalg.norm(outline[0] - outline[-1]) > 1e-9 else np.array([0, 0, 1.0])
    up = n if n[2] >= 0 else -n
    norms.extend([up] * (len(outline) + 1))


def _blade(angle: float, length: float, rise: float, width: float, segs: int, droop: float, verts, tris, norms):
    """A strap: a ribbon along a curve that rises from the stem and (for maize) droops at the end."""
    ca, sa = math.cos(angle), math.sin(angle)
    side = np.array([-sa, ca, 0.0])
    pts = []
    for k in range(segs + 1):
        s = k / segs
        r = length * s
        z = rise * math.sin(min(s * 1.4, 1.0) * math.pi / 2) - droop * s * s
        pts.append(np.array([ca * r, sa * r, max(z, 0.01)]))
    i0 = len(verts)
    for k, p in enumerate(pts):
        w = width * (1.0 - (k / segs) ** 2 * 0.9)
        verts.append(p - side * w)
        verts.append(p + side * w)
        norms.extend([np.array([0.0, 0.0, 1.0])] * 2)
    for k in range(segs):
        a, b, c, d = i0 + 2 * k, i0 + 2 * k + 1, i0 + 2 * k + 2, i0 + 2 * k + 3
        tris.append((a, c, b))
        tris.append((b, c, d))


def _weed_rgba(kind: int, variant: int) -> tuple[float, float, float, float]:
    if kind == KIND_NARROW:
        return (0.45 + 0.05 * variant, 0.62, 0.18, 1.0)
    return (0.20 + 0.04 * variant, 0.50, 0.12, 1.0)


def plant_mesh(kind: int, variant: int, *, crop: str = "maize", stage: float | None = None,
               params: MeshParams = MeshParams()) -> Mesh:
    """The unit-size mesh of one (kind, variant) prototype; deterministic in its arguments. With a growth stage
    (0..1, the realistic look) crop plants come from agritwin.sim.crop_models, species by species; without one
    (the classic look) they are the simple shapes below."""
    if kind == KIND_CROP and stage is not None:
        from agritwin.sim.crop_models import crop_mesh

        return crop_mesh(crop, variant, stage=stage, params=params)
    # Issue 15: in the realistic look the weeds are the procedural seedlings' outlines. The classic look keeps the
    # meshes detect_weeds' frame model was trained on: retrained on seedling meshes it reaches 0.77, not 0.998.
    if kind in (KIND_BROAD, KIND_NARROW) and stage is not None:
        from agritwin.sim.weed_models import weed_mesh

        v, t, nrm = weed_mesh("broad" if kind == KIND_BROAD else "narrow", variant)
        v, t, nrm = _double_sided(v.tolist(), t.tolist(), nrm.tolist())
        return Mesh(vertices=v, indices=t, normals=nrm, rgba=_weed_rgba(kind, variant))
    rng = np.random.default_rng([kind, variant, sum(map(ord, crop))])
    verts: list = []
    tris: list = []
    norms: list = []
    if kind == KIND_NARROW:
        n = int(rng.integers(*params.narrow_blade_count_range))
        for j in range(n):
            angle = 2 * math.pi * j / n + rng.uniform(-0.3, 0.3)
            _blade(angle, rng.uniform(0.7, 1.0), rng.uniform(0.6, 1.0), params.narrow_blade_width, 3, 0.2, verts, tris, norms)
        rgba = (0.45 + 0.05 * variant, 0.62, 0.18, 1.0)
    elif kind == KIND_BROAD or (kind == KIND_CROP and crop != "maize"):
        n = int(rng.integers(*params.broad_leaf_count_range))
        lobed = variant % 2 == 1
        lift = 0.05 if kind == KIND_BROAD else 0.35
        for j in range(n):
            angle = 2 * math.pi * j / n + rng.uniform(-0.25, 0.25)
            _broad_leaf(angle, rng.uniform(0.75, 1.0), lobed, params.broad_leaf_segments, params.broad_leaf_width,
                        lift, verts, tris, norms)
        rgba = (0.20 + 0.04 * variant, 0.50, 0.12, 1.0) if kind == KIND_BROAD else (0.22, 0.55, 0.16, 1.0)
    else:  # maize crop: arching strap leaves around a short stem
        n = int(rng.integers(*params.maize_leaf_count_range))
        for j in range(n):
            angle = 2 * math.pi * j / n + rng.uniform(-0.4, 0.4)
            _blade(angle, rng.uniform(0.8, 1.0), rng.uniform(0.6, 1.0), params.maize_leaf_width,
                   params.maize_leaf_segments, 0.7, verts, tris, norms)
        rgba = (0.18 + 0.03 * variant, 0.52, 0.14, 1.0)
    v, t, nrm = _double_sided(verts, tris, norms)
    return Mesh(vertices=v, indices=t, normals=nrm, rgba=rgba)
