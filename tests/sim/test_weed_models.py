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


def test_soil_never_passes_the_vegetation_threshold():
    """The photos' soil is orange-brown (hue ≈ 15 of 180), whose excess green is about zero: no pebble or patch of
    earth may look like a plant (v4's yellowish pebbles did, and broke masks into specks)."""
    from agritwin.sim.weed_models import WeedModelParams, _soil

    for seed in range(12):
        rng = np.random.default_rng(seed)
        soil = np.clip(_soil((150, 150), ("gravel", "earth")[seed % 2], rng, WeedModelParams()), 0, 255)
        assert (excess_green(soil.astype(np.uint8)) > 28).mean() < 0.005  # v4: up to 0.67 of the soil


def test_maize_like_blades_are_long_for_their_width():
    """The photos' maize (tuning half): width / sqrt(area) 0.35, skeleton length / sqrt(area) 2.9; the rendered
    broad blades must not be the short, fat leaves of v4 (0.47 and 2.1 once the masks were solid)."""
    from agritwin.perception.weeds.plant_features import normalise_patch, skeleton_features
    from agritwin.perception.weeds.regions import RegionParams, vegetation_mask

    widths, lengths = [], []
    for seed in range(8):
        img = weed_patch("narrow", rng=np.random.default_rng(seed), form="broad_blade")
        _, mask = normalise_patch(img, vegetation_mask(img, params=RegionParams()), target_size_px=128, margin_px=2)
        f = skeleton_features(mask)
        widths.append(f[0])
        lengths.append(f[1])
    assert 0.2 < np.median(widths) < 0.42 and 2.4 < np.median(lengths) < 4.5


def test_sprite_is_transparent_around_the_plant():
    s = weed_sprite("broad", rng=np.random.default_rng(1), size_px=64)
    assert s.shape == (64, 64, 4) and s.dtype == np.uint8
    assert s[0, 0, 3] == 0 and s[..., 3].max() == 255


def test_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="weed kind"):
        weed_patch("tree", rng=np.random.default_rng(0))


def test_field_meshes_are_the_seedling_outlines_fitted_to_the_plant():
    from agritwin.sim.field import KIND_BROAD, KIND_NARROW, VARIANTS_PER_KIND
    from agritwin.sim.plant_meshes import plant_mesh
    from agritwin.sim.weed_models import weed_mesh

    for kind, name in ((KIND_BROAD, "broad"), (KIND_NARROW, "narrow")):
        for variant in range(VARIANTS_PER_KIND):
            v, t, n = weed_mesh(name, variant)
            again = weed_mesh(name, variant)[0]
            assert np.array_equal(v, again)
            r = np.linalg.norm(v[:, :2], axis=1)
            assert r.max() == pytest.approx(1.0) and 0.0 <= v[:, 2].min() and v[:, 2].max() <= 1.0
            e1, e2 = v[t[:, 1], :2] - v[t[:, 0], :2], v[t[:, 2], :2] - v[t[:, 0], :2]
            assert np.all(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] >= 0)  # front faces wind up, towards the sun
            mesh = plant_mesh(kind, variant, stage=0.5)  # the realistic look
            assert len(mesh.vertices) == 2 * len(v) and mesh.indices.max() < len(mesh.vertices)
            classic = plant_mesh(kind, variant)  # the classic look keeps its own weeds
            assert len(classic.vertices) != len(mesh.vertices) or not np.allclose(classic.vertices, mesh.vertices)
    # grass blades rise, broad leaves lie low
    assert weed_mesh("narrow", 1)[0][:, 2].max() > 0.9 and weed_mesh("broad", 1)[0][:, 2].max() < 0.5
