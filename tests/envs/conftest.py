import pytest
import yaml


@pytest.fixture
def short_row_scenario(tmp_path):
    """A 3 m row (about 60 control steps at 0.5 m/s) in a 10 s scenario: whole episodes stay cheap."""
    data = {"name": "short-row", "seed": 5, "duration_s": 10.0,
            "field": {"file": "demo-6rows.yaml", "overrides": {"rows": {"length_m": 3.0}}},
            "robots": [{"id": "r1", "start_row": 2, "speed_mps": 0.5}]}
    path = tmp_path / "short-row.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


# RowFollow-v0 randomises the start and the field at each reset by default; these keep the scenario as it is
# (tests comparing with the runner, or asserting on one known field).
AS_SCENARIO = {"start_offset_range_m": 0.0, "start_heading_range_deg": 0.0, "variety": None}
