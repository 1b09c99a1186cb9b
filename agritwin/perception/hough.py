"""Stage 5: Hough transform of the localization points, one straight line per crop row.

Lines are (rho, theta) with theta the line's direction from the image x axis (x right, y down) and
rho = x·sin(theta) − y·cos(theta), so a vertical row at column c is (c, 90°) and x(y) = (rho + y·cos)/sin.
Only the localization points vote (tens, not the whole image), so the accumulator is a single numpy bincount.
Rows are taken one at a time: the strongest peak, then its inlier points leave the vote, which keeps one row's
points from also propping up a ghost line through its neighbours. Votes only ever drop, so a cell below the
vote threshold at the start can never become a peak: the greedy loop runs on the few cells above it (a compact
accumulator), which gives the same lines as the full one at a fraction of the cost.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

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


@lru_cache(maxsize=8)
def _angles(theta_min_deg: float, theta_max_deg: float, theta_step_deg: float):
    """The accumulator's angles and their sines and cosines (read-only, shared between frames)."""
    thetas = np.deg2rad(np.arange(theta_min_deg, theta_max_deg + theta_step_deg / 2, theta_step_deg))
    out = (thetas, np.sin(thetas), np.cos(thetas))
    for a in out:
        a.flags.writeable = False
    return out


def hough_lines(x_px: np.ndarray, y_px: np.ndarray, strip: np.ndarray, *, n_strips: int, width_px: int,
                params: HoughParams) -> list[HoughLine]:
    """Lines through the localization points (x_px, y_px, in strips `strip`), strongest first."""
    min_votes = max(2, int(np.ceil(params.min_votes_strip_frac * n_strips)))
    if len(x_px) < min_votes:
        return []
    thetas, sin_t, cos_t = _angles(params.theta_min_deg, params.theta_max_deg, params.theta_step_deg)
    n_theta = len(thetas)
    # theta-major (angles × points), so one angle's rho values are contiguous in the greedy loop.
    rho = np.multiply.outer(sin_t, x_px) - np.multiply.outer(cos_t, y_px)
    rho_min = rho.min() - params.rho_step_px
    # Each point votes in its own rho bin and the nearer neighbour bin, so points scattered across a bin edge add up.
    pos = (rho - rho_min) * (1.0 / params.rho_step_px)
    bins = pos.astype(np.intp)
    neighbour = np.where(pos - bins < 0.5, -1, 1)
    n_rho = int(bins.max()) + 2
    bins += (np.arange(n_theta) * n_rho)[:, None]
    other = bins + neighbour
    flat = np.concatenate([bins, other], axis=0)  # (2·angles) × points cell indices
    acc = np.bincount(flat.ravel(), minlength=n_theta * n_rho)
    cells = np.flatnonzero(acc >= min_votes)
    if not len(cells):
        return []
    # Compact accumulator: the candidate cells (ascending, so ties break as in the full one) and, per point,
    # which of them it votes for (−1: none).
    lut = np.full(len(acc), -1, np.intp)
    lut[cells] = np.arange(len(cells))
    point_cells = lut[flat].T  # points × (2·angles)
    votes = acc[cells]
    tol_px = params.inlier_width_frac * width_px
    alive = np.ones(len(x_px), bool)
    n_alive = len(x_px)
    lines: list[HoughLine] = []
    while len(lines) < params.max_lines and n_alive >= min_votes:
        best = int(votes.argmax())
        if votes[best] < min_votes:
            break
        t, r = divmod(int(cells[best]), n_rho)
        rho_t = rho[t]
        dist = np.abs(rho_t - (rho_min + (r + 0.5) * params.rho_step_px))
        near = np.flatnonzero(alive & (dist <= tol_px))
        # A row crosses each strip once: of several points in one strip only the one nearest the line counts.
        order = np.lexsort((dist[near], strip[near]))
        by_strip = near[order]
        s = strip[by_strip]
        first = np.ones(len(s), bool)
        first[1:] = s[1:] != s[:-1]
        inliers = by_strip[first]
        if len(inliers) < min_votes:
            break
        lines.append(HoughLine(_median(rho_t[inliers]), float(thetas[t]), len(inliers), inliers))
        alive[near] = False
        n_alive -= len(near)
        # Take the removed points' votes out of the compact accumulator instead of voting again.
        removed = point_cells[near].ravel()
        votes -= np.bincount(removed[removed >= 0], minlength=len(votes))
    return lines


def _median(values: np.ndarray) -> float:
    """Median of a short array by one sort (np.median's generality costs more than the sort on a dozen values)."""
    v = np.sort(values)
    m = len(v) // 2
    return float(v[m]) if len(v) % 2 else float(0.5 * (v[m - 1] + v[m]))
