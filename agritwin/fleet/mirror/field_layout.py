"""The field as the mirror shows it: perimeter, row centre-lines (thinned for the page), lengths and spacing.

`run_field` rebuilds a run's field from its spec and seed the way a run does (`agritwin.sim.setup.build_sim`: the
field gets the first of four children of the run's root generator), so the twin's plants are the run's plants.
Pure numpy: no PyBullet.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from agritwin.sim.field import FieldModel, build_field
from agritwin.sim.field_spec import FieldSpec
from agritwin.sim.robot_urdf import AgribotGeometry

# The page numbers rows for the farmer from 1 (row id 0, the right-most, is "row 1"); the protocol and the API keep
# the field's row indices. static/app.js uses the same base.
ROW_NUMBER_BASE = 1
# build_sim spawns (field, camera, hal, fleet) from the root generator, in this order.
RUN_STREAMS = 4
FIELD_STREAM = 0


@dataclass(frozen=True)
class LayoutParams:
    max_points_per_row: int = 60  # a curved row drawn with this many points is smooth on any screen


def robot_outline_m(geometry: AgribotGeometry) -> tuple[float, float]:
    """(length, width) of the robot seen from above, wheels included."""
    return (max(geometry.chassis_length_m, geometry.wheelbase_m + 2 * geometry.wheel_radius_m),
            geometry.track_width_m + geometry.wheel_width_m)


@dataclass(frozen=True)
class RowLine:
    row_id: int
    line: np.ndarray  # N×2 local metres, row start to row end
    length_m: float


@dataclass(frozen=True)
class FieldLayout:
    name: str
    perimeter: np.ndarray  # K×2 local metres
    rows: tuple[RowLine, ...]
    row_spacing_m: float
    obstacles: tuple[np.ndarray, ...] = ()
    # The agribot's outline as the page draws it (metres): wheels included, track width set to the row spacing
    # as a run builds it. Real robots of another size are drawn the same.
    robot_length_m: float = robot_outline_m(AgribotGeometry())[0]
    robot_width_m: float = robot_outline_m(AgribotGeometry())[1]

    def row(self, row_id: int) -> Optional[RowLine]:
        return self.rows[row_id] if 0 <= row_id < len(self.rows) else None

    def as_dict(self, *, params: LayoutParams = LayoutParams()) -> dict:
        def thin(line: np.ndarray) -> list:
            step = max(1, int(np.ceil((len(line) - 1) / max(params.max_points_per_row - 1, 1))))
            pts = line[::step]
            if not np.array_equal(pts[-1], line[-1]):
                pts = np.vstack([pts, line[-1:]])
            return np.round(pts, 3).tolist()

        return {"name": self.name, "perimeter": np.round(self.perimeter, 3).tolist(),
                "row_spacing_m": self.row_spacing_m,
                "robot_m": {"length": round(self.robot_length_m, 3), "width": round(self.robot_width_m, 3)},
                "obstacles": [np.round(o, 3).tolist() for o in self.obstacles],
                "rows": [{"id": r.row_id, "line": thin(r.line), "length_m": round(r.length_m, 3)} for r in self.rows]}


def row_name(row_id: int) -> str:
    """A row as the farmer's page names it."""
    return f"row {row_id + ROW_NUMBER_BASE}"


def run_field(spec: FieldSpec, seed: int) -> FieldModel:
    """The field a run with this spec and seed works in, plant for plant."""
    root = np.random.default_rng(seed)
    return build_field(spec, rng=root.spawn(RUN_STREAMS)[FIELD_STREAM], seed=seed)


def layout_of(field: FieldModel) -> FieldLayout:
    spacing = float(field.spec.rows.spacing_m)
    try:
        geometry = replace(AgribotGeometry(), track_width_m=spacing)
    except ValueError:  # rows too close for the agribot to straddle: draw it at its default size
        geometry = AgribotGeometry()
    length, width = robot_outline_m(geometry)
    return FieldLayout(name=field.spec.name, perimeter=field.perimeter,
                       rows=tuple(RowLine(r.index, r.centerline, float(r.length_m)) for r in field.rows),
                       row_spacing_m=spacing,
                       obstacles=tuple(np.asarray(o, dtype=float) for o in field.spec.obstacles),
                       robot_length_m=length, robot_width_m=width)
