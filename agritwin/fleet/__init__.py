"""The fleet: the coverage planner (headlands → cells → rows → allocation → route, `plan.plan_field`).

Pure geometry (shapely, numpy): no PyBullet, no I/O; the `agritwin plan` command reads the field and writes the plan.
"""
