"""A built (not editable) install works outside a checkout: shipped scenarios, fields, URDF and baseline come from
inside the package. The fresh venv reuses this interpreter's site-packages (no downloads of dependencies)."""

import importlib.util
import json
import os
import shutil
import site
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SOURCES = ("agritwin", "assets", "scenarios", "pyproject.toml", "setup.py", "README.md",
           "tests/regression/baseline.json")


def test_wheel_install_runs_a_shipped_scenario_from_another_folder(tmp_path):
    src = tmp_path / "src"
    for name in SOURCES:
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        if (REPO / name).is_dir():
            shutil.copytree(REPO / name, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
        else:
            shutil.copy2(REPO / name, src / name)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    purelib = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             check=True, capture_output=True, text=True).stdout.strip()
    ours = [p for p in {sysconfig.get_paths()["purelib"], *site.getsitepackages()} if Path(p).is_dir()]
    Path(purelib, "reuse-deps.pth").write_text("\n".join(ours) + "\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    # The installed copy lives at a new path, so numba's cache misses and its first frames would compile every
    # kernel (~35 s CPU). This test is about what the package ships; every other test runs the compiled kernels.
    env["NUMBA_DISABLE_JIT"] = "1"
    # Without `wheel` here, pip's build isolation fetches setuptools and wheel from the configured index.
    isolation = ["--no-build-isolation"] if importlib.util.find_spec("wheel") else []
    pip = subprocess.run([str(py), "-m", "pip", "install", "--no-deps", "-q", *isolation, str(src)], env=env,
                         capture_output=True, text=True, cwd=tmp_path)
    assert pip.returncode == 0, pip.stderr[-2000:]
    assert (Path(purelib) / "agritwin" / "_data" / "scenarios" / "quickstart.yaml").is_file()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    exe = venv / "bin" / "agritwin"
    version = subprocess.run([str(exe), "--version"], env=env, cwd=elsewhere, capture_output=True, text=True)
    assert version.returncode == 0 and version.stdout.startswith("agritwin 0.")
    where = subprocess.run([str(py), "-c", "import agritwin.resources as r; print(r.data_root())"], env=env,
                           cwd=elsewhere, capture_output=True, text=True)
    assert str(Path(purelib) / "agritwin" / "_data") in where.stdout and "True" in where.stdout
    run = subprocess.run([str(exe), "run", "quickstart", "--duration", "0.3", "--out", "out", "--quiet"], env=env,
                         cwd=elsewhere, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-2000:]
    metrics = json.loads((elsewhere / "out" / "metrics.json").read_text())
    assert metrics["scenario"] == "quickstart" and metrics["sim"]["sim_time_s"] > 0.2
