"""A uniform-grid spatial index over 2-D points: the renderer and the damage check ask it for what is near."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_CELL_M = 1.0


@dataclass(frozen=True)
class GridIndex:
    cell_m: float
    origin: np.ndarray  # lower-left corner of cell (0, 0)
    shape: tuple[int, int]  # cells along x, y
    order: np.ndarray  # point indices sorted by cell
    starts: np.ndarray  # starts[c]..starts[c+1] slices `order` for flat cell c

    @classmethod
    def build(cls, xy: np.ndarray, *, cell_m: float = DEFAULT_CELL_M) -> "GridIndex":
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        origin = xy.min(axis=0) if len(xy) else np.zeros(2)
        ij = np.floor((xy - origin) / cell_m).astype(np.int64)
        shape = tuple(int(v) for v in (ij.max(axis=0) + 1 if len(xy) else (1, 1)))
        flat = ij[:, 0] * shape[1] + ij[:, 1]
        order = np.argsort(flat, kind="stable")
        starts = np.searchsorted(flat[order], np.arange(shape[0] * shape[1] + 1))
        return cls(cell_m=cell_m, origin=origin, shape=shape, order=order, starts=starts)

    def query_box(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Indices of points whose cell overlaps the axis-aligned box [lo, hi] (a superset; callers filter)."""
        i0, j0 = np.floor((np.asarray(lo) - self.origin) / self.cell_m).astype(int)
        i1, j1 = np.floor((np.asarray(hi) - self.origin) / self.cell_m).astype(int)
        i0, i1 = max(i0, 0), min(i1, self.shape[0] - 1)
        j0, j1 = max(j0, 0), min(j1, self.shape[1] - 1)
        if i0 > i1 or j0 > j1:
            return np.zeros(0, dtype=np.int64)
        chunks = []
        for i in range(i0, i1 + 1):
            a = self.starts[i * self.shape[1] + j0]
            b = self.starts[i * self.shape[1] + j1 + 1]
            chunks.append(self.order[a:b])
        return np.concatenate(chunks) if chunks else np.zeros(0, dtype=np.int64)

    def query_radius(self, xy: np.ndarray, centre: np.ndarray, radius_m: float) -> np.ndarray:
        c = np.asarray(centre, dtype=float)
        cand = self.query_box(c - radius_m, c + radius_m)
        if len(cand) == 0:
            return cand
        d2 = ((xy[cand] - c) ** 2).sum(axis=1)
        return cand[d2 <= radius_m * radius_m]
