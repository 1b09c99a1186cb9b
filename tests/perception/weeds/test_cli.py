"""`agritwin weeds classify` on image files."""

from __future__ import annotations

import json

import cv2
import numpy as np

from agritwin.cli import main
from tests.perception.weeds.synth_plants import plant_image


def test_classify_prints_json_for_each_image(tmp_path, capsys):
    rng = np.random.default_rng(5)
    paths = []
    for kind in ("broad", "narrow"):
        p = tmp_path / f"{kind}.png"
        cv2.imwrite(str(p), plant_image(kind, rng=rng)[..., ::-1])
        paths.append(str(p))
    assert main(["weeds", "classify", *paths, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["class"] for r in out] == ["broad", "narrow"]


def test_unreadable_image_is_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "x.png"
    bad.write_text("not an image")
    assert main(["weeds", "classify", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "cannot read" in err
