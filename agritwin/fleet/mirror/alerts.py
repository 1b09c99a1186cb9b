"""What the farmer must be told about a robot: link lost or stale, a tank empty, the robot stuck, crop damaged.

A pure function of the robot's state and its link status; an alert is a plain dict (robot_id, kind, level,
text) so the page shows it as it comes. Levels: "alarm" wants someone to go to the robot, "warning" does not.
"""

from __future__ import annotations

from dataclasses import dataclass

from agritwin.fleet.mirror.field_layout import row_name

TANK_NAMES = {"broad": "broad-leaf herbicide", "narrow": "grass herbicide"}


@dataclass(frozen=True)
class AlertParams:
    tank_empty_below_l: float = 0.01
    # Driving (these modes) without getting this far for this long (robot time) is being stuck.
    stuck_after_s: float = 15.0
    stuck_distance_m: float = 0.05
    moving_modes: tuple[str, ...] = ("row", "exit", "turn")


def _alert(robot_id: str, kind: str, level: str, text: str) -> dict:
    return {"robot_id": robot_id, "kind": kind, "level": level, "text": text}


def robot_alerts(rec, link: dict, *, params: AlertParams = AlertParams()) -> list[dict]:
    """rec: a state.RobotState; link: its {"status", "age_s"}."""
    rid, out = rec.robot_id, []
    t = rec.telemetry
    # A robot that went off the link when it was done is no news.
    signed_off = t is not None and t.mode == "done" and not rec.connected
    if link["status"] == "lost" and not signed_off:
        age = link["age_s"]
        out.append(_alert(rid, "link", "alarm", "link lost" + (f": no message for {age:.0f} s" if age else "")))
    elif link["status"] == "stale" and not signed_off:
        out.append(_alert(rid, "link", "warning", f"link stale: no message for {link['age_s']:.0f} s"))
    if t is not None and rec.tanks_known:
        for tank, level in (("broad", t.tank_broad_l), ("narrow", t.tank_narrow_l)):
            if level <= params.tank_empty_below_l:
                out.append(_alert(rid, "tank", "alarm", f"{TANK_NAMES[tank]} tank empty"))
    if t is not None:
        if t.mode == "lost":
            where = f" in {row_name(t.row_id)}" if t.row_id is not None else ""
            out.append(_alert(rid, "stuck", "alarm", f"stopped{where}: it cannot see the crop row"))
        elif (t.mode in params.moving_modes and rec.moved_stamp_s is not None
              and t.stamp_s - rec.moved_stamp_s >= params.stuck_after_s):
            out.append(_alert(rid, "stuck", "alarm", f"stuck: has not moved for {t.stamp_s - rec.moved_stamp_s:.0f} s"))
    if rec.work is not None and rec.work.plants_damaged > 0:
        n = rec.work.plants_damaged
        out.append(_alert(rid, "damage", "warning", f"{n} crop plant{'s' if n != 1 else ''} damaged"))
    return out
