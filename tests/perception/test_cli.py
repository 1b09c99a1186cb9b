import json

import cv2
import numpy as np

from agritwin.cli import main

from .synth import SynthRows, render


def test_rows_json_and_overlay(tmp_path, capsys):
    path = tmp_path / "field.png"
    cv2.imwrite(str(path), cv2.cvtColor(render(SynthRows(), rng=np.random.default_rng(0)), cv2.COLOR_RGB2BGR))
    assert main(["rows", str(path), "--json", "--overlay", str(tmp_path / "out")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["rows"]) == 5 and all(len(p) == 2 for p in out["rows"][0])
    assert (tmp_path / "out" / "field-rows.png").is_file()


def test_rows_bad_path_is_one_line_exit_2(tmp_path, capsys):
    assert main(["rows", str(tmp_path / "missing.jpg")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.jpg" in err[0]
