"""Run a scenario given as a dict (written to a temporary YAML file, so it goes through the same validation as a
user's file); returns the run and its metrics."""

import yaml

from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario


def run_scenario_dict(data: dict, tmp_path_factory, name: str):
    path = tmp_path_factory.mktemp(name) / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    scenario, field = load_scenario(path)
    result = run_scenario(scenario, field)
    return result, result.metrics()
