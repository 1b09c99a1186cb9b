"""Stage 5, route: one robot's rows in lawnmower order (alternating directions) with headland-turn lengths.

Turn lengths are estimated in closed form with the on-board turn planner's geometry and radii
(agritwin.robot.turns): a U of radius r = min(turn_radius, w/2) when the rows are w ≥ 2·min_turn_radius apart
(π·r + w − 2r), otherwise the Ω turn at min_turn_radius (r·(π + 4α)); plus the straight that takes up the
difference in where the two rows end. Between cells (rows far apart) the same formula gives the headland transit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from agritwin.fleet.swaths import RowPiece
from agritwin.robot.turns import TurnParams


@dataclass(frozen=True)
class Pass:
    piece: RowPiece
    forward: bool  # driven along the row direction (from u_start to u_end)

    @property
    def entry_u_m(self) -> float:
        return self.piece.u_start_m if self.forward else self.piece.u_end_m

    @property
    def exit_u_m(self) -> float:
        return self.piece.u_end_m if self.forward else self.piece.u_start_m


@dataclass(frozen=True)
class RobotRoute:
    passes: tuple[Pass, ...]
    turn_lengths_m: tuple[float, ...]  # turn i joins pass i to pass i + 1

    @property
    def row_length_m(self) -> float:
        return sum(p.piece.length_m for p in self.passes)

    @property
    def turn_length_m(self) -> float:
        return sum(self.turn_lengths_m)

    @property
    def path_length_m(self) -> float:
        return self.row_length_m + self.turn_length_m


def turn_length_m(lateral_m: float, along_m: float, *, params: TurnParams) -> float:
    """Length of a headland turn between antiparallel passes lateral_m apart whose exit and entry points differ by
    along_m along the rows."""
    w = abs(lateral_m)
    r_u = min(params.turn_radius_m, w / 2.0)
    if r_u >= params.min_turn_radius_m:
        arc = math.pi * r_u + (w - 2.0 * r_u)
    else:
        r = params.min_turn_radius_m
        alpha = math.atan2(math.sqrt(max(4.0 * r * r - (w / 2.0 + r) ** 2, 0.0)), w / 2.0 + r)
        arc = r * (math.pi + 4.0 * alpha)
    return arc + abs(along_m)


def join_length_m(a: Pass, b: Pass, *, params: TurnParams) -> float:
    return turn_length_m(b.piece.v_m - a.piece.v_m, b.entry_u_m - a.exit_u_m, params=params)


def lawnmower(pieces: Sequence[RowPiece], *, first_forward: bool, params: TurnParams) -> RobotRoute:
    """Drive the pieces in the given order, the first one forward or backward, then alternating."""
    passes = tuple(Pass(piece, forward=(k % 2 == 0) == first_forward) for k, piece in enumerate(pieces))
    turns = tuple(join_length_m(a, b, params=params) for a, b in zip(passes[:-1], passes[1:]))
    return RobotRoute(passes=passes, turn_lengths_m=turns)
