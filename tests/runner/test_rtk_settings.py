"""The fleet's RTK receivers in scenario files (issue 17): optional keys under fleet.rtk, defaults as RtkParams',
bad values refused with one line naming the key and exit status 2 (issue 19's rules)."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from agritwin.errors import ScenarioError
from agritwin.runner.rtk import RtkParams
from agritwin.scenario import FleetRtkSpec, load_scenario

FLEET = yaml.safe_load(Path("scenarios/fleet-four.yaml").read_text())
FIELDS = Path("assets/fields").resolve()


def _write(tmp_path, rtk):
    data = {**FLEET, "field": {**FLEET["field"], "file": str(FIELDS / FLEET["field"]["file"])},
            "fleet": {**FLEET["fleet"], "rtk": rtk}}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_defaults_are_the_receiver_models():
    assert RtkParams(**FleetRtkSpec().model_dump()) == RtkParams()
    assert {f.name for f in dataclasses.fields(RtkParams)} == set(FleetRtkSpec.model_fields)


def test_settings_reach_the_receiver_model(tmp_path):
    sc, _ = load_scenario(_write(tmp_path, {"noise_sd_m": 0.01, "outage_interval_s": 1e9}))
    params = RtkParams(**sc.fleet.rtk.model_dump())
    assert params.noise_sd_m == 0.01 and params.outage_interval_s == 1e9 and params.latency_s == 0.1


@pytest.mark.parametrize("rtk, key", [
    ({"noise_sd_m": -0.01}, "noise_sd_m"), ({"rate_hz": 0}, "rate_hz"), ({"latency_s": float("nan")}, "latency_s"),
    ({"outage_min_s": 5.0, "outage_max_s": 2.0}, "outage_min_s"), ({"bogus_m": 1}, "bogus_m"),
])
def test_bad_values_name_the_key(tmp_path, rtk, key):
    path = _write(tmp_path, rtk)
    with pytest.raises(ScenarioError, match=key):
        load_scenario(path)


def test_the_cli_refuses_a_bad_value_in_one_line_with_status_2(tmp_path):
    path = _write(tmp_path, {"noise_sd_m": -1})
    out = subprocess.run([sys.executable, "-m", "agritwin.cli", "run", str(path), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "fleet.rtk.noise_sd_m" in lines[0], out.stderr
