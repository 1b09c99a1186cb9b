"""Stage 5: Hough transform of the localization points, one straight line per crop row.

Lines are (rho, theta) with theta the line's direction from the image x axis (x right, y down) and
rho = x·sin(theta) − y·cos(theta), so a vertical row at column c is (c, 90°) and x(y) = (rho + y·cos)/sin.
Only the localization points vote (tens, not the whole image), so the accumulator is a single numpy bincount.
Rows are taken one at a time: the strongest peak, then its inlier points leave the vote, which keeps one row's
points from also propping up a ghost line through its neighbours.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HoughParams:
    """theta_*_deg: the paper's angle range 30°–150° and 1° step. rho_step_px: accumulator bin size (a point
    votes in its bin and the nearer neighbour, so a peak gathers points within ±rho_step_px).
    min_votes_strip_frac: fewest points (as a fraction of the strip count) that make a row.
    inlier_width_frac: how far (fraction of image width) a point may lie from a line and still belong to it.
    max_lines: most rows taken from one frame.
    """

    theta_min_deg: float = 30.0
    theta_max_deg: float = 150.0
    theta_step_deg: float = 1.0
    rho_step_px: float = 2.0
    min_votes_strip_frac: float = 0.4
    inlier_width_frac: float = 0.015
    max_lines: int = 24


@dataclass(frozen=True)
class HoughLine:
    """One row's straight line and the indices of the localization points that voted for it."""

    rho_px: float
    theta_rad: float
    votes: int
    inliers: np.ndarray

    def x_at(self, y_px):
        return (self.rho_px + np.asarray(y_px, float) * np.cos(self.theta_rad)) / np.sin(self.theta_rad)


def hough_lines(x_px: np.ndarray, y_px: np.ndarray, strip: np.ndarray, *, n_strips: int, width_px: int,
                params: HoughParams) -> list[HoughLine]:
    """Lines through the localization points (x_px, y_px, in strips `strip`), strongest first."""
    min_votes = max(2, int(np.ceil(params.min_votes_strip_frac * n_strips)))
    if len(x_px) < min_votes:
        return []
    thetas = np.deg2rad(np.arange(params.theta_min_deg, params.theta_max_deg + params.theta_step_deg / 2,
                                  params.theta_step_deg))
    rho = x_px[:, None] * np.sin(thetas)[None, :] - y_px[:, None] * np.cos(thetas)[None, :]
    rho_min = rho.min() - params.rho_step_px
    # Each point votes in its own rho bin and the nearer neighbour bin, so points scattered across a bin edge add up.
    pos = (rho - rho_min) / params.rho_step_px
    bins = pos.astype(np.int64)
    other = np.where(pos - bins < 0.5, bins - 1, bins + 1)
    n_rho = int(bins.max()) + 2
    offsets = (np.arange(len(thetas)) * n_rho)[None, :]
    flat = np.concatenate([bins + offsets, other + offsets], axis=1)
    acc = np.bincount(flat.ravel(), minlength=len(thetas) * n_rho)
    tol_px = params.inlier_width_frac * width_px
    alive = np.ones(len(x_px), bool)
    lines: list[HoughLine] = []
    while len(lines) < params.max_lines and alive.sum() >= min_votes:
        peak = int(acc.argmax())
        t, r = divmod(peak, n_rho)
        if acc[peak] < min_votes:
            break
        rho_peak = rho_min + (r + 0.5) * params.rho_step_px
        near = np.flatnonzero(alive & (np.abs(rho[:, t] - rho_peak) <= tol_px))
        # A row crosses each strip once: of several points in one strip only the one nearest the line counts.
        by_dist = near[np.argsort(np.abs(rho[near, t] - rho_peak), kind="stable")]
        _, first = np.unique(strip[by_dist], return_index=True)
        inliers = by_dist[first]
        if len(inliers) < min_votes:
            break
        lines.append(HoughLine(float(np.median(rho[inliers, t])), float(thetas[t]), len(inliers), inliers))
        alive[near] = False
        # Take the removed points' votes out of the accumulator instead of voting again.
        acc -= np.bincount(flat[near].ravel(), minlength=len(acc))
    return lines
