"""Procedural weed seedlings: deterministic, the right size, green plants on soil, a transparent sprite."""

from __future__ import annotations

import numpy as np
import pytest

from agritwin.perception.greenness import excess_green
from agritwin.sim.weed_models import weed_patch, weed_sprite


def test_patches_are_deterministic_and_show_a_plant_on_soil():
    for kind in ("broad", "narrow"):
        a = weed_patch(kind, rng=np.random.default_rng(3))
        b = weed_patch(kind, rng=np.random.default_rng(3))
        assert a.shape == (150, 150, 3) and a.dtype == np.uint8 and np.array_equal(a, b)
        green = excess_green(a) > 28
        assert 0.002 < green.mean() < 0.8  # some plant, mostly soil


def test_sprite_is_transparent_around_the_plant():
    s = weed_sprite("broad", rng=np.random.default_rng(1), size_px=64)
    assert s.shape == (64, 64, 4) and s.dtype == np.uint8
    assert s[0, 0, 3] == 0 and s[..., 3].max() == 255


def test_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="weed kind"):
        weed_patch("tree", rng=np.random.default_rng(0))
