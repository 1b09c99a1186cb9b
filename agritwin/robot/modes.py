"""The on-board loop's modes: the one list of them, what each means, and which are moves in the headland.
(How telemetry names them is agritwin.fleet.messages.LOOP_MODE_ON_WIRE.)"""

from __future__ import annotations

LOOP_MODES: dict[str, str] = {
    "row": "following a row, steered on odometry + map corrected by vision",
    "lost": "stopped inside a row: vision gone for longer than max_blind_m",
    "exit": "past the row end, straight on until the wheels clear the last plants",
    "turn": "a headland turn, tracked on odometry",
    "wait": "stopped: waiting for the next row to be released (fleet robots)",
    "park": "forward along the finished row's line to the parking spot",
    "unpark": "back along the finished row's line to the exit point, then the turn",
    "shift": "along the finished row's line to another waiting spot (making way)",
    "done": "stopped for good",
}
# Moves along the finished row's line (robot/parking.py).
LINE_MOVES = ("park", "unpark", "shift")
