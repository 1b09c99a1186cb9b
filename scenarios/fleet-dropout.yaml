# Four robots share a 12-row field through the central unit: 30 % message loss on every link, r2's link down for
# 120 s, and r4 breaking down for good at its first headland stop after 20 s (its other rows go to the others).
# Each robot dead-reckons on its gyro and wheels (an ITG-3200 through its HAL, no GPS): wheel odometry alone drifts
# degrees in heading over a headland turn, too much for the long turns to rows handed over from other robots.
name: fleet-dropout
seed: 23
duration_s: 360
render_workers: 0
field:
  file: demo-6rows.yaml
  overrides:
    perimeter: [[-3.5, -3.5], [23.5, -3.5], [23.5, 11.75], [-3.5, 11.75]]
    headland_width_m: 3.5  # the perimeter leaves 3.5 m before the rows: room for turns and parked robots
    rows: {count: 12, length_m: 15.0}
fleet:
  link: {latency_s: 0.3, jitter_s: 0.15, loss: 0.3}
  outages_s: {r2: [[20.0, 140.0]]}
  failures_s: {r4: 20.0}
  offline_policy: hold
  lost_after_s: 30.0
robots:
  - {id: r1, speed_mps: 0.5, hal: {imu: {driver: sim}}}
  - {id: r2, speed_mps: 0.5, hal: {imu: {driver: sim}}}
  - {id: r3, speed_mps: 0.5, hal: {imu: {driver: sim}}}
  - {id: r4, speed_mps: 0.5, hal: {imu: {driver: sim}}}
