"""Scenario and field files: bad input gives one line naming the file, the key path and the problem."""

import subprocess
import sys
from pathlib import Path

import pytest

from agritwin.errors import ScenarioError
from agritwin.scenario import load_scenario

GOOD = Path("scenarios/quickstart.yaml").read_text()


def write(tmp_path, text, name="s.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("name", sorted(p.name for p in Path("scenarios").glob("*.yaml")))
def test_shipped_scenarios_load(name):
    scenario, field = load_scenario(Path("scenarios") / name)
    assert scenario.robots and field.rows.count >= 1


@pytest.mark.parametrize(
    "edit, expected",
    [
        (("seed: 7", "seed: 7\ncolour: red"), "colour: unknown key"),
        (("speed_mps: 0.5", "speed_mps: fast"), "robots[0].speed_mps"),
        (("sun_elevation_deg: 50", "sun_elevation_deg: -10"), "lighting.sun_elevation_deg"),
        (("file: demo-6rows.yaml", "file: nowhere.yaml"), "nowhere.yaml"),
        (("rows: {length_m: 10.0}", "rows: {spacing_m: -0.5}"), "rows.spacing_m"),
        (("rows: {length_m: 10.0}", "rows: {shape: zigzag}"), "rows.shape"),
        (("start_row: 2", "start_row: 9"), "robots[0].start_row"),
        (("name: quickstart\n", ""), "name: missing required key"),
    ],
)
def test_bad_scenarios_name_the_key(tmp_path, edit, expected):
    text = GOOD.replace(*edit)
    assert text != GOOD
    path = write(tmp_path, text.replace("file: demo-6rows.yaml", "file: demo-6rows.yaml", 1))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert str(path) in message and expected in message and "\n" not in message


def test_yaml_syntax_error_names_the_line(tmp_path):
    path = write(tmp_path, "name: x\nrobots: [\n")
    with pytest.raises(ScenarioError, match=r"line \d+"):
        load_scenario(path)


def test_broken_field_file_names_file_and_key(tmp_path):
    field = write(tmp_path, "name: f\nperimeter: [[0,0],[10,0],[10,10]]\nrows: {count: two}\n", "f.yaml")
    scen = write(tmp_path, GOOD.replace("file: demo-6rows.yaml", f"file: {field}"))
    with pytest.raises(ScenarioError, match=r"rows\.count"):
        load_scenario(scen)


def test_rows_outside_the_perimeter_are_rejected(tmp_path):
    scen = write(tmp_path, GOOD.replace("rows: {length_m: 10.0}", "rows: {length_m: 40.0}"))
    with pytest.raises(ScenarioError, match="leave the field perimeter"):
        load_scenario(scen)


def test_cli_exits_2_with_one_line(tmp_path):
    path = write(tmp_path, GOOD.replace("spacing_m", "spacing_m").replace("speed_mps: 0.5", "speed_mps: -1"))
    out = subprocess.run([sys.executable, "-m", "agritwin.cli", "render", str(path), "--out", str(tmp_path / "f.png")],
                         capture_output=True, text=True)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "robots[0].speed_mps" in lines[0] and str(path) in lines[0]


def test_cli_field_on_broken_field_file(tmp_path):
    field = write(tmp_path, "name: f\nperimeter: [[0,0],[10,0],[10,10]]\nrows: {spacing_m: -1}\n", "f.yaml")
    out = subprocess.run([sys.executable, "-m", "agritwin.cli", "field", str(field), "--out", str(tmp_path / "m.png")],
                         capture_output=True, text=True)
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "rows.spacing_m" in out.stderr


def test_published_json_schema_is_current():
    import json

    from agritwin.commands.schema import scenario_schema

    shipped = json.loads(Path("scenarios/scenario.schema.json").read_text())
    assert shipped == json.loads(json.dumps(scenario_schema())), "run: agritwin schema --out scenarios/scenario.schema.json"
