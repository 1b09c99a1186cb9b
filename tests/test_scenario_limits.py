"""Numbers in scenario and field files: finite, in range, seeds >= 0, and a field too large to build refused
before anything is allocated (issue 19)."""

from pathlib import Path

import pytest

from agritwin.errors import ScenarioError
from agritwin.field_size import FieldSizeLimits, check_field_size, estimate_field_size
from agritwin.scenario import load_field_spec, load_scenario

GOOD = Path("scenarios/quickstart.yaml").read_text()
FIELD = Path("assets/fields/demo-6rows.yaml").resolve()


def scenario(tmp_path, old, new):
    assert old in GOOD
    path = tmp_path / "s.yaml"
    path.write_text(GOOD.replace("file: demo-6rows.yaml", f"file: {FIELD}").replace(old, new))
    return path


@pytest.mark.parametrize("old, new, match", [
    ("seed: 7", "seed: -5", "seed"),
    ("seed: 7", "seed: 99999999999999999999999", "seed"),
    ("duration_s: 60", "duration_s: .nan", "duration_s"),
    ("duration_s: 60", "duration_s: .inf", "duration_s"),
    ("speed_mps: 0.5", "speed_mps: .nan", "speed_mps"),
    ("sun_azimuth_deg: 135", "sun_azimuth_deg: .nan", "sun_azimuth_deg"),
    ("rows: {length_m: 10.0}", "rows: {length_m: 10.0, direction_deg: .inf}", "direction_deg"),
    ("seed: 7", "seed: 7\ncontrol: {rate_hz: 0}", r"control.rate_hz: must be a finite number in \[1, 200\]"),
    ("seed: 7", "seed: 7\ncontrol: {turn_path_step_m: 0}", "control.turn_path_step_m"),
    ("seed: 7", "seed: 7\ncontrol: {max_yaw_rate_radps: .nan}", "control.max_yaw_rate_radps: must be a finite"),
    ("seed: 7", "seed: 7\ncontrol: {max_yaw_rate_radps: -1}", "control.max_yaw_rate_radps"),
    ("seed: 7", "seed: 7\ncontrol: {vision_smoothing: 0}", "control: vision_smoothing must be in"),
    ("seed: 7", "seed: 7\ncontrol: {tight_turn_radius_m: 5.0}", "control: turn radii"),
    ("seed: 7", "seed: 7\ncontrol: {rate_hz: [" + ", ".join(["1"] * 500) + "]}", "got a list of 500 items"),
    ("seed: 7", "seed: 7\ncontrol: {rate_hz: '" + "x" * 5000 + "'}", "expected float"),
])
def test_bad_numbers_name_the_key(tmp_path, old, new, match):
    with pytest.raises(ScenarioError, match=match) as info:
        load_scenario(scenario(tmp_path, old, new))
    assert "\n" not in str(info.value) and len(str(info.value)) < 300


def test_control_values_in_range_are_taken(tmp_path):
    from agritwin.scenario import control_params

    s, _ = load_scenario(scenario(tmp_path, "seed: 7", "seed: 7\ncontrol: {rate_hz: 20, max_yaw_rate_radps: 1.0}"))
    assert control_params(s).rate_hz == 20.0


def test_a_field_too_large_is_refused_before_it_is_built(tmp_path):
    path = tmp_path / "f.yaml"
    path.write_text(FIELD.read_text().replace("count: 6", "count: 1000").replace("length_m: 20.0", "length_m: 2000.0")
                    .replace("density_per_m2: 1.0", "density_per_m2: 50").replace("[23.5, -3.5], [23.5, 7.25]",
                                                                                 "[2003.5, -3.5], [2003.5, 753]")
                    .replace("[-3.5, 7.25]", "[-3.5, 753]"))
    with pytest.raises(ScenarioError, match=r"field too large to simulate: about 8,00\d,000 plants"):
        load_field_spec(path)


def test_estimate_matches_the_builder():
    import numpy as np

    from agritwin.sim.field import KIND_CROP, build_field

    spec = load_field_spec(FIELD)
    size = estimate_field_size(spec)
    field = build_field(spec, rng=np.random.default_rng(0), seed=0)
    crops = int((field.plants.kind == KIND_CROP).sum())
    weeds = len(field.plants.kind) - crops
    assert crops <= size.plants <= crops / (1 - spec.plants.gap_fraction) * 1.2
    assert 0.5 * size.weeds <= weeds <= 1.5 * size.weeds
    assert check_field_size(spec, source="x") == size
    with pytest.raises(ScenarioError, match="limit 100 in all"):
        check_field_size(spec, source="x", limits=FieldSizeLimits(max_objects=100))


def test_the_shipped_fields_are_far_below_the_limit():
    for path in Path("assets/fields").glob("*.yaml"):
        assert estimate_field_size(load_field_spec(path)).objects < FieldSizeLimits().max_objects / 10
