"""The runner's `fleet` metrics block, as a pure function over the central unit's records (and, in simulation,
the link counters).

Messages: the central unit numbers nothing of the robots', so a robot's messages "sent" are inferred from its
sequence numbers (highest seen + 1); "lost" are the numbers below that which never arrived, "duplicated" the
copies the central unit received and dropped. Idle time: telemetry time spent holding, idle or done before the
last telemetry of the fleet (a robot done early waits for the others).
"""

from __future__ import annotations

from typing import Mapping, Optional

from agritwin.fleet.central import CentralUnit
from agritwin.fleet.link import DuplexLink

IDLE_MODES = ("hold", "idle", "done")


def fleet_metrics(central: CentralUnit, *, links: Optional[Mapping[str, DuplexLink]] = None,
                  transport_rejected: int = 0) -> dict:
    fleet_end = max((t.stamp_s for rec in central.robots.values() for t in rec.telemetry), default=0.0)
    robots = {}
    totals = {"sent": 0, "delivered": 0, "duplicated": 0, "lost": 0}
    for robot_id, rec in sorted(central.robots.items()):
        sent = max(rec.seen_seqs) + 1 if rec.seen_seqs else 0
        counts = {"sent": sent, "delivered": len(rec.seen_seqs), "duplicated": rec.duplicates,
                  "lost": sent - len(rec.seen_seqs)}
        for k, v in counts.items():
            totals[k] += v
        # Handovers: rows the central unit took from this robot for another, and rows it gave this robot.
        handed = sum(1 for e in central.events if e.kind == "revoke" and e.robot_id == robot_id
                     and e.detail.startswith("to "))
        taken = sum(1 for e in central.events if e.kind == "reassign" and e.robot_id == robot_id)
        robots[robot_id] = {"status": rec.status, "rows_completed": len(rec.completed), "rows_assigned": len(rec.order),
                            "rows_handed_over": handed, "rows_taken_over": taken,
                            "idle_s": round(_idle_s(rec.telemetry, fleet_end), 3), "messages": counts}
    completions = central.completed_by
    done = [r for r in central.rows if completions.get(r)]
    total_m = sum(row.length_m for row in central.rows.values())
    finished = [e.t_s for e in central.events if e.kind == "complete"]
    out = {
        "rows": {"total": len(central.rows), "completed": len(done),
                 "covered_twice": sum(1 for r in central.rows if len(completions.get(r, ())) > 1),
                 "reassigned": sum(1 for e in central.events if e.kind == "reassign")},
        # Share of the rows' length done; makespan: when the last row was reported done, counted from the central
        # unit's start (over a network its clock is the wall clock's epoch), None until all are.
        "coverage_fraction": round(sum(central.rows[r].length_m for r in done) / total_m, 4) if total_m > 0 else 0.0,
        "makespan_s": round(max(finished) - central.start_s, 3) if finished and len(done) == len(central.rows) else None,
        "messages": totals,
        "rejected": central.rejected + transport_rejected,
        "robots": robots,
    }
    if links is not None:
        out["link"] = {direction: {"sent": sum(getattr(l, direction).stats.sent for l in links.values()),
                                   "delivered": sum(getattr(l, direction).stats.delivered for l in links.values()),
                                   "lost": sum(getattr(l, direction).stats.lost for l in links.values())}
                       for direction in ("uplink", "downlink")}
    return out


def _idle_s(telemetry, end_s: float) -> float:
    """Time between consecutive telemetry stamps (in stamp order) spent in an idle mode, up to end_s."""
    ordered = sorted(telemetry, key=lambda t: t.stamp_s)
    idle = 0.0
    for a, b in zip(ordered, ordered[1:] + [None]):
        t_next = b.stamp_s if b is not None else end_s
        if a.mode in IDLE_MODES:
            idle += max(0.0, t_next - a.stamp_s)
    return idle
