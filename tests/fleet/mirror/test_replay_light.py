"""Run records load without the simulation: importing the mirror's replay loads neither PyBullet nor the runner."""

import subprocess
import sys


def test_replay_imports_without_pybullet():
    code = ("import sys, agritwin.fleet.mirror.replay as r; "
            "bad = [m for m in sys.modules if m.split('.')[0] == 'pybullet' or m.startswith('agritwin.runner.simrun')]; "
            "print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
