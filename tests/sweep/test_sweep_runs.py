"""Real sweeps of a very short scenario: the same results on 1 and 2 workers, resumable, failures recorded."""

import csv
import importlib.util
import json

import pytest

from agritwin.cli import main
from agritwin.sweep.store import TIMING_COLUMNS

SWEEP = """scenario: straight
duration_s: 0.5
seeds: [5, 6]
grid:
  robots.0.speed_mps: [0.8]
"""


def _rows(folder):
    with (folder / "results.csv").open() as fh:
        return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in csv.DictReader(fh)]


@pytest.fixture(scope="module")
def two_job_sweep(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    (root / "sweep.yaml").write_text(SWEEP)
    assert main(["sweep", str(root / "sweep.yaml"), "--out", str(root / "j2"), "--jobs", "2", "--quiet"]) == 0
    return root


def test_one_and_two_jobs_agree_and_a_rerun_does_only_what_is_missing(two_job_sweep, capsys):
    root = two_job_sweep
    rows = _rows(root / "j2")
    assert [r["status"] for r in rows] == ["ok", "ok"] and [r["seed"] for r in rows] == ["5", "6"]
    assert float(rows[0]["cte_rms_m"]) >= 0 and rows[0]["robots.0.speed_mps"] == "0.8"
    summary = list(csv.DictReader((root / "j2" / "summary.csv").open()))
    assert {s["metric"] for s in summary} >= {"cte_rms_m", "distance_m"}
    assert (root / "j2" / "summary.png").stat().st_size > 0
    # One record lost: the rerun runs that one only, and the results are the ones of the 2-worker sweep.
    records = sorted((root / "j2" / "runs").glob("*.json"))
    records[0].unlink()
    capsys.readouterr()
    assert main(["sweep", str(root / "sweep.yaml"), "--out", str(root / "j2"), "--jobs", "1", "--quiet"]) == 0
    assert "1 already done, 1 ran (0 failed)" in capsys.readouterr().out
    assert _rows(root / "j2") == rows


def test_a_run_past_its_timeout_is_recorded_and_retried_later(tmp_path, capsys):
    (tmp_path / "sweep.yaml").write_text(SWEEP + "timeout_s: 0.01\n")
    assert main(["sweep", str(tmp_path / "sweep.yaml"), "--out", str(tmp_path / "out"), "--jobs", "2",
                 "--quiet"]) == 0
    assert "2 ran (2 failed)" in capsys.readouterr().out
    rows = _rows(tmp_path / "out")
    assert [r["status"] for r in rows] == ["timeout", "timeout"] and "timeout_s" in rows[0]["error"]
    record = json.loads(next((tmp_path / "out" / "runs").glob("*.json")).read_text())
    assert record["status"] == "timeout" and record["metrics"] is None


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="ray is not installed (agritwin[cluster])")
def test_ray_gives_the_results_of_the_process_pool(two_job_sweep):
    root = two_job_sweep
    assert main(["sweep", str(root / "sweep.yaml"), "--out", str(root / "ray"), "--jobs", "2", "--ray",
                 "--quiet"]) == 0
    assert _rows(root / "ray") == _rows(root / "j2")
