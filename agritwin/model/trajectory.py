"""A run's trajectory record as written to trajectory.csv, and which rows it completed: readable without the
simulation (the mirror's replay and the tools load run records with this alone)."""

from __future__ import annotations

TRAJECTORY_COLUMNS = (
    "time_s", "robot", "x_m", "y_m", "yaw_rad", "est_offset_m", "est_heading_rad", "confidence",
    "cmd_speed_mps", "cmd_yaw_rate_radps", "mode", "row_id", "cte_m", "heading_err_rad",
)

# A row counts as done when it was driven to within this of its end.
ROW_DONE_MARGIN_M = 0.25


def rows_done(max_along: dict[int, float], lengths: dict[int, float]) -> set[int]:
    """The rows driven to within ROW_DONE_MARGIN_M of their end (max_along: the furthest reached along each)."""
    return {row for row, along in max_along.items() if along >= lengths[row] - ROW_DONE_MARGIN_M}
