"""Sweep files: expansion, dotted paths, one-line errors. No simulation runs here."""

from pathlib import Path

import pytest

from agritwin.errors import ScenarioError
from agritwin.sweep.spec import load_sweep, set_dotted


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "sweep.yaml"
    p.write_text(text)
    return p


def test_set_dotted_indexes_lists_and_creates_mappings():
    data = {"robots": [{"id": "r1", "speed_mps": 0.5}], "field": {"file": "f.yaml"}}
    out = set_dotted(data, "robots.0.speed_mps", 1.0)
    out = set_dotted(out, "field.overrides.plants.gap_fraction", 0.3)
    assert out["robots"][0]["speed_mps"] == 1.0
    assert out["field"]["overrides"] == {"plants": {"gap_fraction": 0.3}}
    assert data["robots"][0]["speed_mps"] == 0.5  # the input is left alone
    with pytest.raises(ScenarioError, match=r"robots.3: index 3 out of range"):
        set_dotted(data, "robots.3.speed_mps", 1.0)
    with pytest.raises(ScenarioError, match="indexes a list"):
        set_dotted(data, "robots.first.speed_mps", 1.0)


def test_grid_times_seeds_and_keys(tmp_path):
    p = _write(tmp_path, "scenario: straight\nduration_s: 2\nseeds: {start: 100, count: 3}\n"
                         "grid:\n  robots.0.speed_mps: [0.5, 1.0]\n  field.overrides.plants.gap_fraction: [0.0, 0.3]\n")
    plan = load_sweep(p, code_version="v1")
    assert len(plan.runs) == 12
    assert plan.grid_keys == ("robots.0.speed_mps", "field.overrides.plants.gap_fraction")
    assert [r.seed for r in plan.runs[:4]] == [100, 101, 102, 100]
    assert plan.runs[3].cell == (("robots.0.speed_mps", 0.5), ("field.overrides.plants.gap_fraction", 0.3))
    assert len({r.run_id for r in plan.runs}) == 12
    # The key follows the code version and the resolved scenario, not the order the file was written in.
    assert load_sweep(p, code_version="v1").runs[5].run_id == plan.runs[5].run_id
    assert load_sweep(p, code_version="v2").runs[5].run_id != plan.runs[5].run_id


@pytest.mark.parametrize("text, message", [
    ("scenario: straight\ngrid: {robots.0.speed_mps: [9.0]}\n", r"grid cell robots.0.speed_mps=9.0: .*speed_mps"),
    ("scenario: straight\ngrid: {robots.0.speed_mps: []}\n", "at least one value"),
    ("scenario: straight\nseeds: [1, 1]\n", "repeated seed"),
    ("scenario: straight\nsed: [1]\n", "sed: unknown key"),
    ("scenario: no-such-scenario\n", "'no-such-scenario' not found"),
    ("scenario: straight\ngrid: {field.overrides.nope: [1]}\n", r"nope"),
])
def test_bad_sweep_files_fail_in_one_line(tmp_path, text, message):
    with pytest.raises(ScenarioError, match=message) as info:
        load_sweep(_write(tmp_path, text), code_version="v")
    assert "\n" not in str(info.value)


def test_a_run_that_breaks_becomes_an_error_outcome():
    from agritwin.resources import scenario_path
    from agritwin.sweep.execute import RunTask, execute

    outcome = execute(RunTask("x", str(scenario_path("straight")), {"name": "broken"}, 1, 1.0))
    assert outcome.status == "error" and outcome.metrics is None
    assert outcome.error.startswith("ScenarioError: ") and "\n" not in outcome.error
