"""`agritwin plan`: JSON on stdout, the map image, one-line errors with exit status 2."""

import json
import subprocess
import sys

import cv2

POND = "assets/fields/pond-field.yaml"


def run(*args):
    return subprocess.run([sys.executable, "-m", "agritwin.cli", "plan", *args], capture_output=True, text=True)


def test_json_and_map(tmp_path):
    out = run(POND, "--robots", "3", "--json", "--out", str(tmp_path / "plan.png"))
    assert out.returncode == 0, out.stderr
    plan = json.loads(out.stdout)
    assert plan["field"] == "pond-field" and len(plan["robots_plan"]) == 3
    image = cv2.imread(str(tmp_path / "plan.png"))
    assert image is not None and image.shape[0] > 200 and image.shape[1] > 200
    again = run(POND, "--robots", "3", "--json")
    assert again.stdout == out.stdout


def test_summary_names_every_robot():
    out = run(POND, "--robots", "2")
    assert out.returncode == 0 and "r1:" in out.stdout and "r2:" in out.stdout and "makespan" in out.stdout


def test_bad_field_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "bow.yaml"
    bad.write_text("name: bow\nperimeter: [[-4,-4],[30,10],[30,-4],[-4,10]]\n"
                   "rows: {count: 2, length_m: 5, start: [0, 0]}\n")
    out = run(str(bad), "--robots", "2")
    assert out.returncode == 2 and out.stderr.count("\n") == 1
    assert str(bad) in out.stderr and "perimeter" in out.stderr


def test_zero_robots_exits_2():
    out = run(POND, "--robots", "0")
    assert out.returncode == 2 and "--robots" in out.stderr
