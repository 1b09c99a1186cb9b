import json

import cv2
import numpy as np
import pytest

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


def test_rows_goes_on_past_an_unreadable_file(tmp_path, capsys):
    good = tmp_path / "field.png"
    cv2.imwrite(str(good), cv2.cvtColor(render(SynthRows(), rng=np.random.default_rng(0)), cv2.COLOR_RGB2BGR))
    bad = tmp_path / "broken.jpg"
    bad.write_bytes(b"not a jpeg")
    assert main(["rows", str(bad), str(good)]) == 2
    captured = capsys.readouterr()
    assert "field.png: 5 rows" in captured.out
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and "broken.jpg" in err[0]


def test_rows_method_option(tmp_path, capsys):
    path = tmp_path / "field.png"
    cv2.imwrite(str(path), cv2.cvtColor(render(SynthRows(), rng=np.random.default_rng(0)), cv2.COLOR_RGB2BGR))
    assert main(["rows", str(path), "--method", "pencil"]) == 0
    assert "field.png: " in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        main(["rows", str(path), "--method", "hough"])
    assert exc.value.code == 2
