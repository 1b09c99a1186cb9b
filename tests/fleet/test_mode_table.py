"""One table from the on-board loop's modes to telemetry's: the central unit and the mirror agree."""

from agritwin.fleet import messages
from agritwin.fleet.messages import MODES, wire_mode


def test_headland_moves_are_turns_waiting_is_holding_and_unknown_is_idle():
    assert [wire_mode(m) for m in ("park", "unpark", "shift", "wait")] == ["turn", "turn", "turn", "hold"]
    assert [wire_mode(m) for m in ("row", "exit", "turn", "lost", "done")] == ["row", "exit", "turn", "lost", "done"]
    assert wire_mode("somersault") == "idle" and set(messages.LOOP_MODE_ON_WIRE.values()) <= set(MODES)


def test_the_central_units_feed_and_the_mirrors_use_the_same_table():
    from agritwin.fleet.mirror import replay, run_feed
    from agritwin.runner import fleet_run

    assert fleet_run.wire_mode is run_feed.wire_mode is replay.wire_mode is wire_mode


def test_every_loop_mode_has_a_wire_mode_and_the_wire_table_names_only_loop_modes():
    from agritwin.robot.modes import LINE_MOVES, LOOP_MODES

    assert set(messages.LOOP_MODE_ON_WIRE) <= set(LOOP_MODES) and set(LINE_MOVES) <= set(LOOP_MODES)
    assert all(wire_mode(m) in MODES and wire_mode(m) != "idle" for m in LOOP_MODES)
