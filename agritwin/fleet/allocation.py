"""Stage 4, allocation: the ordered row pieces cut into contiguous blocks, one per robot, minimising the longest
robot's path (rows plus the headland turns inside its block, driven in lawnmower order).

A block's cost grows when it takes one more piece and shrinks when it gives one up, so "can N robots do it with
paths ≤ T?" is answered exactly by filling blocks greedily, and the smallest such T is found by bisection.
With as many robots as pieces every robot gets one piece (a single piece is the longest anyone can be given).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from agritwin.fleet.route import Pass, join_length_m
from agritwin.fleet.swaths import RowPiece
from agritwin.robot.turns import TurnParams


@dataclass(frozen=True)
class AllocationParams:
    # The bisection on the makespan stops when the bracket is this narrow; the plan is then within it of optimal.
    makespan_tolerance_m: float = 1e-6


@dataclass(frozen=True)
class Blocks:
    """bounds: (first, last) piece index per non-empty block, in order; costs_m: each block's path length."""

    bounds: tuple[tuple[int, int], ...]
    costs_m: tuple[float, ...]


class _Costs:
    """O(1) block costs from prefix sums: rows, and turns for both parities of the first pass's direction."""

    def __init__(self, pieces: Sequence[RowPiece], turn: TurnParams):
        lengths = np.array([p.length_m for p in pieces])
        # Turn j joins piece j and j+1; "ends": the passes meet at the u_end ends (piece j driven forward).
        at_ends = np.array([join_length_m(Pass(a, True), Pass(b, False), params=turn) for a, b in zip(pieces, pieces[1:])])
        at_starts = np.array([join_length_m(Pass(a, False), Pass(b, True), params=turn) for a, b in zip(pieces, pieces[1:])])
        even = np.arange(len(at_ends)) % 2 == 0
        self.rows = np.concatenate([[0.0], np.cumsum(lengths)])
        self.turn_even = np.concatenate([[0.0], np.cumsum(np.where(even, at_ends, at_starts))])
        self.turn_odd = np.concatenate([[0.0], np.cumsum(np.where(even, at_starts, at_ends))])
        self.longest_piece_m = float(lengths.max())

    def cost(self, a: int, b: int) -> float:
        """Path length of pieces a..b (inclusive) driven as one lawnmower block, best starting direction."""
        turns = min(self.turn_even[b] - self.turn_even[a], self.turn_odd[b] - self.turn_odd[a])
        return float(self.rows[b + 1] - self.rows[a] + turns)


def _greedy(costs: _Costs, n: int, limit_m: float) -> list[tuple[int, int]]:
    blocks, a = [], 0
    for b in range(1, n + 1):
        if b == n or costs.cost(a, b) > limit_m:
            blocks.append((a, b - 1))
            a = b
    return blocks


def _split_largest(costs: _Costs, blocks: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """Give one more robot work: split the costliest block of 2+ pieces where the larger half is smallest."""
    splittable = [k for k, (a, b) in enumerate(blocks) if b > a]
    k = max(splittable, key=lambda j: (costs.cost(*blocks[j]), -j))
    a, b = blocks[k]
    cut = min(range(a, b), key=lambda m: (max(costs.cost(a, m), costs.cost(m + 1, b)), m))
    return blocks[:k] + [(a, cut), (cut + 1, b)] + blocks[k + 1:]


def allocate(pieces: Sequence[RowPiece], *, robots: int, turn: TurnParams, params: AllocationParams) -> Blocks:
    """Contiguous blocks over the pieces in their working order, min(robots, pieces) of them, minimising the
    largest block cost (within params.makespan_tolerance_m)."""
    n = len(pieces)
    if n == 0 or robots < 1:
        return Blocks(bounds=(), costs_m=())
    costs = _Costs(pieces, turn)
    lo, hi = costs.longest_piece_m, costs.cost(0, n - 1)
    if len(_greedy(costs, n, lo)) <= robots:
        hi = lo
    while hi - lo > params.makespan_tolerance_m:
        mid = 0.5 * (lo + hi)
        if len(_greedy(costs, n, mid)) <= robots:
            hi = mid
        else:
            lo = mid
    blocks = _greedy(costs, n, hi)
    while len(blocks) < min(robots, n):
        blocks = _split_largest(costs, blocks)
    return Blocks(bounds=tuple(blocks), costs_m=tuple(costs.cost(a, b) for a, b in blocks))
