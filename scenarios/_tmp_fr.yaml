name: fleet-short
seed: 23
duration_s: 150
render_workers: 0
field:
  file: demo-6rows.yaml
  overrides:
    perimeter: [[-3.5, -3.5], [14.5, -3.5], [14.5, 11.75], [-3.5, 11.75]]
    rows: {count: 12, length_m: 6.0}
fleet:
  link: {latency_s: 0.3, jitter_s: 0.15, loss: 0.3}
  outages_s: {r2: [[10.0, 60.0]]}
  failures_s: {r4: 5.0}
  offline_policy: hold
  lost_after_s: 15.0
robots:
  - {id: r1, speed_mps: 0.5}
  - {id: r2, speed_mps: 0.5}
  - {id: r3, speed_mps: 0.5}
  - {id: r4, speed_mps: 0.5}
