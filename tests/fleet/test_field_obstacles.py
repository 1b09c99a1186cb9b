"""The field model with obstacles (agritwin.sim.field, spec keys added for the planner): nothing grows in a pond,
and fields without obstacles are unchanged."""

import numpy as np
import pytest
from pydantic import ValidationError

from agritwin.scenario import load_field_spec
from agritwin.sim.field import KIND_CROP, build_field
from agritwin.sim.terrain import inside_polygon
from agritwin.sim.field_spec import FieldSpec


def test_no_plant_inside_an_obstacle_and_plants_all_around():
    spec = load_field_spec("assets/fields/pond-field.yaml")
    field = build_field(spec, rng=np.random.default_rng(0))
    for polygon in spec.obstacles:
        assert not inside_polygon(field.plants.xy, np.asarray(polygon, dtype=float)).any()
    crop = field.plants.xy[field.plants.kind == KIND_CROP]
    near_pond = np.linalg.norm(crop - [12.0, 8.0], axis=1)
    assert ((near_pond > 2.6) & (near_pond < 4.0)).any()  # the rows run right up to the water


def test_defaults_keep_existing_fields_as_they_were():
    spec = load_field_spec("assets/fields/demo-6rows.yaml")
    assert spec.obstacles == [] and spec.rows.fill is False


def test_fill_needs_straight_rows_and_obstacles_need_three_vertices():
    with pytest.raises(ValidationError, match="fill"):
        FieldSpec(name="f", perimeter=[(0, 0), (9, 0), (9, 9)], rows={"fill": True, "shape": "sine"})
    with pytest.raises(ValidationError, match=r"obstacles\[0\]"):
        FieldSpec(name="f", perimeter=[(0, 0), (9, 0), (9, 9)], obstacles=[[(1, 1), (2, 2)]])
