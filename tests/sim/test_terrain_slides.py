"""The body's sudden sideways slides on terrain (docs/terrain.md "The two causes removed"): a truth-steered drive
over the start of the combined scenario's terrain, where in development (seed 186) the body stepped 2 cm sideways
within 0.3 s at 0.53 m without Bullet's friction anchors on the heightfield. With them it must not; the control run
without them shows the case still exercises the cause (else the test could not fail)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _probe():
    spec = importlib.util.spec_from_file_location("terrain_slides", REPO / "benchmarks" / "terrain_slides.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.probe


@pytest.mark.parametrize("anchor", [True, False])
def test_friction_anchors_stop_the_slides(anchor):
    result = _probe()(REPO / "scenarios" / "realistic" / "combined.yaml", 186, ["appearance=null"],
                      friction_anchor=anchor, until_m=1.2)
    after_start = [s for s in result["slides_at_m"] if s > 0.2]  # the first 0.2 m: settling and pulling away
    if anchor:
        assert after_start == [], result
    else:
        assert after_start, result
