"""Species-specific crop plant meshes in unit size (radius 1, height 1), pure numpy, at a growth stage.

The stage runs from 0 (just emerged: seed leaves) to 1 (the rows close): leaves are added and grow with it.
- maize: arching strap leaves, alternate, more of them later;
- soybean: two opposite unifoliate leaves, then trifoliate leaves (three ovate leaflets) on petioles;
- sunflower: oval cotyledons, then opposite pairs of large ovate leaves, each pair turned a quarter;
- sugar beet: a rosette of spatulate leaves on long petioles, rising from the crown.
Leaves are double-sided (seen from above and below), overlap freely and droop towards their tips.
"""

from __future__ import annotations

import math

import numpy as np

from agritwin.sim.plant_meshes import Mesh, MeshParams, _blade, _double_sided

CROP_RGBA = (0.30, 0.45, 0.22, 1.0)  # overridden per prototype by the appearance
LEAF_SEGMENTS = 5


def _ovate_leaf(base: np.ndarray, angle: float, tilt: float, length: float, width: float, verts, tris, norms, *,
                droop: float = 0.25, taper: float = 0.35, petiole: float = 0.0) -> None:
    """A leaf blade along a midrib from `base` (after a petiole of length `petiole`), heading `angle`, rising at
    `tilt` rad and drooping at its tip; half-width `width`·length at its widest, ovate (widest nearer the base
    as taper grows). Triangulated as a strip: midrib points and the two edges."""
    ca, sa = math.cos(angle), math.sin(angle)
    fwd = np.array([ca, sa, 0.0])
    side = np.array([-sa, ca, 0.0])
    ct, st = math.cos(tilt), math.sin(tilt)
    start = base + petiole * (fwd * ct + np.array([0, 0, st]))
    i0 = len(verts)
    n = LEAF_SEGMENTS
    for k in range(n + 1):
        s = k / n
        along = length * s
        z = along * st - droop * length * s * s
        mid = start + fwd * (along * ct) + np.array([0.0, 0.0, z])
        mid[2] = max(mid[2], 0.005)
        half = width * length * math.sin(math.pi * min(1.0, s ** (1.0 - taper * 0.5))) ** 0.9
        # The two halves fold up a little along the midrib (a shallow V), which catches light unevenly.
        fold = np.array([0.0, 0.0, 0.15 * half])
        verts.extend([mid - side * half + fold, mid, mid + side * half + fold])
        normal = np.array([-st * ca, -st * sa, ct])
        norms.extend([normal, normal, normal])
    for k in range(n):
        a = i0 + 3 * k
        b = a + 3
        tris.extend([(a, b, a + 1), (a + 1, b, b + 1), (a + 1, b + 1, a + 2), (a + 2, b + 1, b + 2)])


def _maize(rng, stage, params, verts, tris, norms):
    lo, hi = params.maize_leaf_count_range
    n = int(round(3 + stage * (hi - 3))) + int(rng.integers(0, 2))
    for j in range(n):
        # Alternate (two-ranked) leaves, the plane of the ranks turned at random per plant.
        angle = math.pi * j + rng.uniform(-0.5, 0.5) + (0.3 * j)
        young = 1.0 - j / max(n, 1) * 0.4
        _blade(angle, rng.uniform(0.75, 1.0) * young, rng.uniform(0.6, 1.0), params.maize_leaf_width,
               params.maize_leaf_segments, 0.5 + 0.4 * stage, verts, tris, norms)


def _soybean(rng, stage, verts, tris, norms):
    axis = rng.uniform(0, math.pi)
    for side in (0, 1):  # unifoliate pair
        _ovate_leaf(np.array([0, 0, 0.45]), axis + math.pi * side + rng.uniform(-0.2, 0.2), rng.uniform(0.1, 0.4),
                    rng.uniform(0.35, 0.45), 0.45, verts, tris, norms, petiole=0.1)
    n_tri = int(round(stage * 3 + rng.uniform(0, 1)))
    for j in range(n_tri):
        a = axis + math.pi / 2 + j * 2.4 + rng.uniform(-0.3, 0.3)
        hub = np.array([0.35 * math.cos(a), 0.35 * math.sin(a), 0.55 + 0.1 * j])
        for k, da in enumerate((-0.9, 0.0, 0.9)):
            ln = rng.uniform(0.45, 0.6) * (1.15 if k == 1 else 1.0)
            _ovate_leaf(hub, a + da + rng.uniform(-0.15, 0.15), rng.uniform(-0.1, 0.3), ln, 0.33, verts, tris, norms,
                        petiole=0.05 if k == 1 else 0.0)


def _sunflower(rng, stage, verts, tris, norms):
    axis = rng.uniform(0, math.pi)
    for side in (0, 1):  # cotyledons
        _ovate_leaf(np.array([0, 0, 0.3]), axis + math.pi * side, 0.1, 0.3, 0.35, verts, tris, norms, taper=0.0)
    pairs = int(round(1 + stage * 3))
    for j in range(pairs):
        a = axis + math.pi / 2 * (j + 1) + rng.uniform(-0.2, 0.2)
        z = 0.35 + 0.2 * j
        size = 1.0 - 0.18 * (pairs - 1 - j)  # the lower, older pairs are the biggest
        for side in (0, 1):
            _ovate_leaf(np.array([0, 0, z]), a + math.pi * side + rng.uniform(-0.15, 0.15), rng.uniform(0.2, 0.6),
                        rng.uniform(0.7, 0.85) * size, 0.42, verts, tris, norms, petiole=0.12, droop=0.35)


def _sugar_beet(rng, stage, verts, tris, norms):
    n = int(round(4 + stage * 8 + rng.uniform(0, 2)))
    golden = math.pi * (3 - math.sqrt(5))  # leaves of a rosette follow the golden angle
    a0 = rng.uniform(0, 2 * math.pi)
    for j in range(n):
        older = 1.0 - j / max(n, 1)
        _ovate_leaf(np.array([0, 0, 0.05]), a0 + golden * j + rng.uniform(-0.1, 0.1),
                    0.35 + 0.6 * (1 - older) + rng.uniform(-0.1, 0.1), rng.uniform(0.45, 0.6) * (0.6 + 0.4 * older),
                    0.38, verts, tris, norms, petiole=0.35 * (0.6 + 0.4 * older), droop=0.3, taper=0.0)


def crop_mesh(crop: str, variant: int, *, stage: float, params: MeshParams = MeshParams()) -> Mesh:
    """The unit-size mesh of one crop prototype; deterministic in its arguments."""
    rng = np.random.default_rng([0xC409, variant, sum(map(ord, crop)), int(stage * 1000)])
    verts: list = []
    tris: list = []
    norms: list = []
    stage = float(np.clip(stage, 0.0, 1.0))
    if crop == "maize":
        _maize(rng, stage, params, verts, tris, norms)
    elif crop == "soybean":
        _soybean(rng, stage, verts, tris, norms)
    elif crop == "sunflower":
        _sunflower(rng, stage, verts, tris, norms)
    elif crop == "sugar_beet":
        _sugar_beet(rng, stage, verts, tris, norms)
    else:
        raise ValueError(f"crop '{crop}': no plant model (known: maize, soybean, sunflower, sugar_beet)")
    v, t, n = _double_sided(verts, tris, norms)
    # Scale to the unit envelope: radius 1 across, height 1, so the renderer's size classes stay true.
    r = max(float(np.abs(v[:, :2]).max()), 1e-9)
    h = max(float(v[:, 2].max()), 1e-9)
    v = v / np.array([r, r, h])
    return Mesh(vertices=v, indices=t, normals=n, rgba=CROP_RGBA)
