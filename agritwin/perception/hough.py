"""Stage 5: Hough transform of the localization points, one straight line per crop row.

Lines are (rho, theta) with theta the line's direction from the image x axis (x right, y down) and
rho = x·sin(theta) − y·cos(theta), so a vertical row at column c is (c, 90°) and x(y) = (rho + y·cos)/sin.
Only the localization points vote (tens, not the whole image); the accumulator and the loop below are one
compiled kernel (numba), as a few hundred numpy calls per frame would cost more than the arithmetic.
Rows are taken one at a time: the strongest peak, then its inlier points leave the vote, which keeps one row's
points from also propping up a ghost line through its neighbours. Votes only ever drop, so a cell below the
vote threshold at the start can never become a peak: the greedy loop runs on the few cells above it (a compact
accumulator), which gives the same lines as the full one at a fraction of the cost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

from agritwin.perception.small_kernels import median_of_sorted, sorted_copy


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
    """Lines through the localization points (x_px, y_px, in strips `strip`, ascending), strongest first."""
    min_votes = max(2, math.ceil(params.min_votes_strip_frac * n_strips))
    n_points = len(x_px)
    if n_points < min_votes:
        return []
    thetas, sin_t, cos_t = _angles(params.theta_min_deg, params.theta_max_deg, params.theta_step_deg)
    n_lines, line_t, line_rho, inliers, cuts = _hough_kernel(
        np.asarray(x_px, np.float64), np.asarray(y_px, np.float64), np.asarray(strip, np.int64), sin_t, cos_t,
        float(params.rho_step_px), min_votes, params.inlier_width_frac * width_px, int(params.max_lines))
    theta_l, rho_l, cut_l = thetas[line_t[:n_lines]].tolist(), line_rho[:n_lines].tolist(), cuts.tolist()
    return [HoughLine(rho_l[i], theta_l[i], cut_l[i + 1] - cut_l[i], inliers[cut_l[i]:cut_l[i + 1]])
            for i in range(n_lines)]


@njit(cache=True, nogil=True)
def _hough_kernel(x, y, strip, sin_t, cos_t, step, min_votes, tol_px, max_lines):
    """The accumulator and the greedy row loop. Returns the number of lines, each line's angle index and rho,
    and the lines' inlier indices (ascending within a line) with the cuts between lines."""
    n_points, n_theta = len(x), len(sin_t)
    out_t = np.zeros(max_lines, np.int64)
    out_rho = np.zeros(max_lines)
    out_idx = np.zeros(n_points, np.int64)
    cuts = np.zeros(1, np.int64)
    rho = np.empty((n_theta, n_points))
    for t in range(n_theta):
        for i in range(n_points):
            rho[t, i] = sin_t[t] * x[i] - cos_t[t] * y[i]
    rho_min = rho.min() - step
    # Each point votes in its own rho bin and the nearer neighbour bin, so points scattered across a bin edge add
    # up: the neighbour is 2·round(pos) − bin − 1 (bin − 1 below the bin's middle, bin + 1 from it on).
    inv_step = 1.0 / step
    own = np.empty((n_theta, n_points), np.int64)
    other = np.empty((n_theta, n_points), np.int64)
    for t in range(n_theta):
        for i in range(n_points):
            pos = (rho[t, i] - rho_min) * inv_step
            own[t, i] = int(pos)
            other[t, i] = int(pos + 0.5) * 2 - 1 - int(pos)
    n_rho = own.max() + 2
    # Votes only ever drop, so only cells at the vote threshold from the start can become peaks: a compact
    # accumulator of those, built one angle at a time in a reused row of rho bins. own/other become every
    # vote's compact cell (−1: not a candidate); cell holds (angle, bin) as angle·n_rho + bin for ties.
    row = np.zeros(n_rho, np.int64)
    row_id = np.full(n_rho, -1, np.int64)
    cells = np.empty(2 * n_theta * n_points, np.int64)
    votes = np.empty(2 * n_theta * n_points, np.int64)
    n_cells = 0
    for t in range(n_theta):
        first = n_cells
        own_t, other_t = own[t], other[t]
        for i in range(n_points):
            row[own_t[i]] += 1
            row[other_t[i]] += 1
        for i in range(n_points):
            # own and other written out: a loop over the pair ran ~0.1 ms a frame slower (bench perception).
            b = own_t[i]
            if row[b] >= min_votes:
                if row_id[b] < 0:
                    row_id[b] = n_cells
                    cells[n_cells] = t * n_rho + b
                    votes[n_cells] = row[b]
                    n_cells += 1
            b = other_t[i]
            if row[b] >= min_votes:
                if row_id[b] < 0:
                    row_id[b] = n_cells
                    cells[n_cells] = t * n_rho + b
                    votes[n_cells] = row[b]
                    n_cells += 1
        for i in range(n_points):
            row[own_t[i]] = 0
            row[other_t[i]] = 0
            own_t[i] = row_id[own_t[i]]
            other_t[i] = row_id[other_t[i]]
        for c in range(first, n_cells):
            row_id[cells[c] - t * n_rho] = -1
    if n_cells == 0:
        return 0, out_t, out_rho, out_idx, cuts
    taken = np.zeros(n_points, np.bool_)
    dist = np.empty(n_points)
    near = np.empty(n_points, np.int64)
    line_cuts = np.zeros(max_lines + 1, np.int64)
    n_alive, n_lines, n_out = n_points, 0, 0
    while n_lines < max_lines and n_alive >= min_votes:
        best = 0  # the most votes, the lowest (angle, bin) on ties, as the argmax of the full accumulator
        for c in range(1, n_cells):
            if votes[c] > votes[best] or (votes[c] == votes[best] and cells[c] < cells[best]):
                best = c
        if votes[best] < min_votes:
            break
        t, r = divmod(cells[best], n_rho)
        centre = rho_min + (r + 0.5) * step
        n_near = 0
        for i in range(n_points):
            if not taken[i]:
                dist[i] = abs(rho[t, i] - centre)
                if dist[i] <= tol_px:
                    near[n_near] = i
                    n_near += 1
        # A row crosses each strip once: of several points in one strip only the one nearest the line counts
        # (the first on ties). Points come in ascending strips, so each strip's points are contiguous.
        n_in = 0
        j = 0
        while j < n_near:
            pick = near[j]
            k = j + 1
            while k < n_near and strip[near[k]] == strip[near[j]]:
                if dist[near[k]] < dist[pick]:
                    pick = near[k]
                k += 1
            out_idx[n_out + n_in] = pick
            n_in += 1
            j = k
        if n_in < min_votes:
            break
        out_t[n_lines] = t
        out_rho[n_lines] = median_of_sorted(sorted_copy(rho[t][out_idx[n_out:n_out + n_in]]))
        n_out += n_in
        n_lines += 1
        line_cuts[n_lines] = n_out
        # The row's points leave the vote and are out of reach of every later line.
        for j in range(n_near):
            i = near[j]
            taken[i] = True
            for tt in range(n_theta):
                if own[tt, i] >= 0:
                    votes[own[tt, i]] -= 1
                if other[tt, i] >= 0:
                    votes[other[tt, i]] -= 1
        n_alive -= n_near
    return n_lines, out_t, out_rho, out_idx, line_cuts[:n_lines + 1]
