"""Only the plants the camera can see exist as PyBullet bodies: a pool per mesh prototype, moved into place.

Creating and removing bodies per frame spikes and, combined with batch creation, corrupted body ids
(PERF-NOTES); moving a parked body costs microseconds. So bodies are created on first need, never removed,
and parked far outside every view when no longer needed. Rendering cost follows what the camera sees, not
the size of the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from agritwin.sim._pybullet import p

from agritwin.sim.appearance import Appearance
from agritwin.sim.field import FieldModel
from agritwin.sim.plant_meshes import plant_mesh

PARK_POSITION = (1.0e5, 1.0e5, -1.0e3)


@dataclass(frozen=True)
class PoolParams:
    # Rendered size classes relative to the spec's nominal radius; a plant is drawn with the nearest one.
    size_bins: tuple[float, ...] = (0.6, 0.75, 0.9, 1.05, 1.2, 1.4)
    # Growth stage of a crop plant from its drawn radius: emergence at the first, rows closing at the second.
    stage_radius_m: tuple[float, float] = (0.03, 0.25)


class PlantPool:
    def __init__(self, client: int, field: FieldModel, *, appearance: Appearance | None = None,
                 params: PoolParams = PoolParams()) -> None:
        self.client = client
        self.appearance = appearance
        self.field = field
        self.params = params
        pl = field.plants
        spec = field.spec
        nominal = np.where(pl.kind == 0, spec.plants.radius_m, spec.weeds.radius_m)
        bins = np.asarray(params.size_bins)
        ratio = pl.radius_m / nominal
        self._bin = np.abs(ratio[:, None] - bins[None, :]).argmin(axis=1).astype(np.int16)
        self._height_ratio = pl.height_m / np.maximum(pl.radius_m, 1e-6)
        self._visual: dict[tuple[int, int, int], int] = {}
        self._free: dict[tuple[int, int, int], list[int]] = {}
        self._assigned: dict[int, int] = {}  # plant index -> body id
        self.bodies_created = 0

    def _prototype(self, i: int) -> tuple[int, int, int]:
        pl = self.field.plants
        return int(pl.kind[i]), int(pl.variant[i]), int(self._bin[i])

    def _visual_shape(self, key: tuple[int, int, int], i: int) -> int:
        vs = self._visual.get(key)
        if vs is None:
            kind, variant, b = key
            spec = self.field.spec
            nominal = spec.plants.radius_m if kind == 0 else spec.weeds.radius_m
            r = nominal * self.params.size_bins[b]
            look = self.appearance
            if look is None:  # the classic look: the prototypes' own shapes and colours
                mesh = plant_mesh(kind, variant, crop=spec.crop)
                rgba = mesh.rgba
            else:
                lo, hi = self.params.stage_radius_m
                mesh = plant_mesh(kind, variant, crop=spec.crop, stage=float(np.clip((r - lo) / (hi - lo), 0, 1)))
                rgba = look.leaf_rgba(key)
            # A weed prototype takes the height of its first plant in the field, not of whichever plant needed it
            # first: that depended on what was rendered before, and so did every frame after it.
            pl = self.field.plants
            first = int(np.argmax((pl.kind == kind) & (pl.variant == variant) & (self._bin == b)))
            nominal_h = spec.plants.height_m if kind == 0 else float(pl.height_m[first])
            h = nominal_h * self.params.size_bins[b] if kind == 0 else nominal_h
            vs = p.createVisualShape(
                p.GEOM_MESH, vertices=mesh.vertices.tolist(), indices=mesh.indices.ravel().tolist(),
                normals=mesh.normals.tolist(), meshScale=[r, r, h], rgbaColor=list(rgba),
                specularColor=[0.05, 0.05, 0.05], physicsClientId=self.client,
            )
            self._visual[key] = vs
        return vs

    def _acquire(self, i: int) -> int:
        key = self._prototype(i)
        free = self._free.setdefault(key, [])
        if free:
            return free.pop()
        body = p.createMultiBody(baseMass=0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=self._visual_shape(key, i),
                                 basePosition=PARK_POSITION, physicsClientId=self.client)
        self.bodies_created += 1
        return body

    def show(self, wanted: np.ndarray) -> int:
        """Make exactly the plants `wanted` (indices) present; returns how many bodies moved."""
        wanted_set = set(int(i) for i in wanted)
        moved = 0
        for i in [i for i in self._assigned if i not in wanted_set]:
            body = self._assigned.pop(i)
            p.resetBasePositionAndOrientation(body, PARK_POSITION, (0, 0, 0, 1), physicsClientId=self.client)
            self._free.setdefault(self._prototype(i), []).append(body)
            moved += 1
        pl = self.field.plants
        for i in wanted_set:
            if i in self._assigned:
                continue
            body = self._acquire(i)
            yaw = float(pl.yaw_rad[i])
            quat = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
            z = 0.0 if self.field.terrain is None else float(self.field.terrain.height_at(pl.xy[i]))
            p.resetBasePositionAndOrientation(body, (float(pl.xy[i, 0]), float(pl.xy[i, 1]), z), quat,
                                              physicsClientId=self.client)
            self._assigned[i] = body
            moved += 1
        return moved

    @property
    def shown(self) -> int:
        return len(self._assigned)
