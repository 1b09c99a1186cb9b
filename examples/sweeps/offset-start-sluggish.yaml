# The same runs with a deliberately sluggish steering law (settle distance 2 m instead of 0.5 m):
#   agritwin compare runs/offset-start runs/offset-start-sluggish   → exit 1, cte_rms_m WORSE
scenario: straight
duration_s: 4
seeds: {start: 200, count: 3}
grid:
  robots.0.start_offset_m: [0.1]
  robots.0.speed_mps: [0.5, 1.0]
  control.row_settle_distance_m: [2.0]
