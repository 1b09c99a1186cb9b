"""`agritwin weeds classify` on image files."""

from __future__ import annotations

import json

import cv2
import numpy as np

from agritwin.cli import main
from tests.perception.weeds.synth_plants import plant_image


def test_classify_prints_json_for_each_image(tmp_path, capsys):
    from agritwin.sim.weed_models import weed_patch

    # The broad plant is a synthetic rosette: the shipped model was trained with an earlier version of the
    # procedural seedlings and calls most of the current broad ones narrow (docs/weeds.md, "Sim-to-real").
    images = {"broad": plant_image("broad", rng=np.random.default_rng(1), size_px=150),
              "narrow": weed_patch("narrow", rng=np.random.default_rng(7001))}
    paths = []
    for kind, im in images.items():
        p = tmp_path / f"{kind}.png"
        cv2.imwrite(str(p), im[..., ::-1])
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


def test_train_never_overwrites_the_shipped_model_without_install(capsys):
    from agritwin.perception.weeds.unit import PARAMS_FILE

    before = PARAMS_FILE.read_bytes()
    assert main(["weeds", "train", "--source", "real"]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["weeds", "train", "--source", "real", "--out", str(PARAMS_FILE)]) == 2
    assert "--install" in capsys.readouterr().err
    assert PARAMS_FILE.read_bytes() == before


def test_corrupt_or_foreign_model_is_one_line_and_exit_2(tmp_path, capsys):
    from agritwin.perception.weeds.unit import FRAME_PARAMS_FILE, PARAMS_FILE

    before = PARAMS_FILE.read_bytes()
    img = tmp_path / "p.png"
    cv2.imwrite(str(img), plant_image("broad", rng=np.random.default_rng(1))[..., ::-1])
    bad = tmp_path / "bad.json"
    for content in ("{not json", json.dumps({"format": "agritwin-weed-model", "version": 99})):
        bad.write_text(content)
        assert main(["weeds", "classify", "--model", str(bad), str(img)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and str(bad) in err
    assert main(["weeds", "classify", "--model", str(FRAME_PARAMS_FILE), str(img)]) == 2
    assert "'frame' weed model" in capsys.readouterr().err
    assert PARAMS_FILE.read_bytes() == before


def test_classify_with_an_explicit_model_file(capsys):
    from agritwin.perception.weeds.unit import PARAMS_FILE
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        img = f"{d}/n.png"
        cv2.imwrite(img, plant_image("narrow", rng=np.random.default_rng(2))[..., ::-1])
        assert main(["weeds", "classify", "--model", str(PARAMS_FILE), img, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)[0]["class"] in ("broad", "narrow")
