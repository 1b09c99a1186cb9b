"""Cross-track geometry used by the metrics."""

import numpy as np

from agritwin.scoring.follow import follow_stats, project_onto_polyline


def test_signed_distance_along_and_inside_on_a_straight_line():
    line = np.array([[0.0, 0.0], [10.0, 0.0]])
    proj = project_onto_polyline(np.array([[2.0, 0.05], [5.0, -0.02], [-1.0, 0.0], [11.0, 0.0]]), line)
    assert np.allclose(proj.signed_m[:2], [0.05, -0.02])
    assert np.allclose(proj.along_m[:2], [2.0, 5.0])
    assert proj.inside.tolist() == [True, True, False, False]


def test_distance_to_an_arc_polyline_matches_the_radius():
    phi = np.linspace(0, 1.0, 400)
    line = np.stack([10 * np.sin(phi), 10 - 10 * np.cos(phi)], axis=1)
    pts = np.stack([9.9 * np.sin(phi[50:350:25]), 10 - 9.9 * np.cos(phi[50:350:25])], axis=1)
    proj = project_onto_polyline(pts, line)
    assert np.allclose(proj.signed_m, 0.1, atol=1e-3)  # inside the arc = left of the line


def test_follow_stats():
    s = follow_stats(np.array([0.01, -0.01, 0.02, -0.02]), np.radians([1.0, -1.0, 1.0, -1.0]))
    assert abs(s.cte_rms_m - np.sqrt((2 * 0.01**2 + 2 * 0.02**2) / 4)) < 1e-12
    assert s.cte_max_m == 0.02 and abs(s.heading_rms_deg - 1.0) < 1e-9 and s.samples == 4
