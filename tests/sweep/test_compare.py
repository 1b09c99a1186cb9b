"""compare on results.csv files written as a sweep writes them: flags a worse B, passes an identical one."""

import numpy as np
import pytest

from agritwin.cli import main
from agritwin.sweep.store import write_results

GRID = ("robots.0.speed_mps",)


def _sweep(tmp_path, name, cte, *, extra=None):
    rows = []
    for k, (speed, seed) in enumerate([(s, seed) for s in (0.5, 1.0) for seed in (1, 2, 3, 4)]):
        rows.append({"run_id": f"{name}{k}", "scenario": "straight", "seed": seed, "robots.0.speed_mps": speed,
                     **(extra or {}), "status": "ok", "error": "", "robot": "r1", "cte_rms_m": cte[k],
                     "cte_p95_m": 2 * cte[k], "plants_damaged": 0, "wall_time_s": 10.0 + k})
    d = tmp_path / name
    d.mkdir()
    write_results(d / "results.csv", rows, GRID + tuple(extra or {}))
    return d


def test_compare_identical_passes_worse_is_flagged(tmp_path, capsys):
    cte = list(np.random.default_rng(0).uniform(0.01, 0.02, 8))
    a = _sweep(tmp_path, "a", cte)
    same = _sweep(tmp_path, "same", cte)
    worse = _sweep(tmp_path, "worse", [c * 1.5 for c in cte], extra={"control.row_damping_ratio": 0.2})
    assert main(["compare", str(a), str(same)]) == 0
    assert main(["compare", str(a), str(worse)]) == 1
    out = capsys.readouterr().out
    assert "WORSE" in out and "robots.0.speed_mps=0.5" in out
    # 50 % worse is within a threshold of 60 %.
    assert main(["compare", str(a), str(worse), "--threshold", "0.6"]) == 0
    # Better is never worse.
    assert main(["compare", str(worse), str(a)]) == 0


def test_compare_bad_inputs_exit_2(tmp_path, capsys):
    a = _sweep(tmp_path, "a", [0.01] * 8)
    assert main(["compare", str(a), str(tmp_path / "missing")]) == 2
    assert main(["compare", str(a), str(a), "--metric", "no_such_metric"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 2 and "no such file" in err
