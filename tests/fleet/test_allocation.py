"""Allocation: contiguous blocks whose longest path is the smallest possible (checked by brute force)."""

import itertools

import numpy as np
import pytest

from agritwin.fleet.allocation import AllocationParams, allocate
from agritwin.fleet.route import lawnmower
from agritwin.fleet.swaths import RowPiece
from agritwin.robot.turns import TurnParams

T = TurnParams()
A = AllocationParams()


def pieces_of(lengths, starts=None):
    starts = starts if starts is not None else [0.0] * len(lengths)
    return [RowPiece(i, i, 0, 0.75 * i, s, s + l) for i, (s, l) in enumerate(zip(starts, lengths))]


def block_cost(block):
    return min(lawnmower(block, first_forward=f, params=T).path_length_m for f in (True, False))


def brute_force(pieces, robots):
    n, best = len(pieces), float("inf")
    for cuts in itertools.combinations(range(1, n), min(robots, n) - 1):
        bounds = [0, *cuts, n]
        best = min(best, max(block_cost(pieces[a:b]) for a, b in zip(bounds, bounds[1:])))
    return best


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("robots", [2, 3, 4])
def test_makespan_is_optimal_against_brute_force(seed, robots):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(robots, 9))
    pieces = pieces_of(rng.uniform(2, 30, n), rng.uniform(-3, 3, n))
    blocks = allocate(pieces, robots=robots, turn=T, params=A)
    assert max(blocks.costs_m) == pytest.approx(brute_force(pieces, robots), abs=1e-5)
    # Contiguous, in order, each piece exactly once, one block per robot.
    flat = [i for a, b in blocks.bounds for i in range(a, b + 1)]
    assert flat == list(range(n)) and len(blocks.bounds) == robots
    assert blocks.costs_m == pytest.approx([block_cost(pieces[a:b + 1]) for a, b in blocks.bounds])


def test_as_many_robots_as_rows_gives_one_row_each():
    pieces = pieces_of([10, 20, 15, 12])
    blocks = allocate(pieces, robots=4, turn=T, params=A)
    assert blocks.bounds == ((0, 0), (1, 1), (2, 2), (3, 3))
    assert max(blocks.costs_m) == pytest.approx(20.0)


def test_more_robots_than_rows_leaves_the_rest_without_work():
    blocks = allocate(pieces_of([10, 20]), robots=5, turn=T, params=A)
    assert blocks.bounds == ((0, 0), (1, 1))


def test_equal_rows_are_shared_equally():
    blocks = allocate(pieces_of([50.0] * 12), robots=3, turn=T, params=A)
    assert [b - a + 1 for a, b in blocks.bounds] == [4, 4, 4]
