# Four robots share a 12-row field through the central unit: the coverage planner gives each three neighbouring
# rows, missions and telemetry go over 3G-like links losing 10 % of the messages; robots park in the headlands
# while they wait and keep clear of each other there. Each robot dead-reckons on its gyro and wheels (through its
# HAL, no GPS). Cameras are rendered in two worker processes.
name: fleet-four
seed: 31
duration_s: 240
render_workers: 2
field:
  file: demo-6rows.yaml
  overrides:
    perimeter: [[-3.5, -3.5], [23.5, -3.5], [23.5, 11.75], [-3.5, 11.75]]
    headland_width_m: 3.5  # the perimeter leaves 3.5 m before the rows: room for turns and parked robots
    rows: {count: 12, length_m: 15.0}
fleet:
  link: {latency_s: 0.3, jitter_s: 0.15, loss: 0.1}
robots:
  - {id: r1, speed_mps: 0.5, hal: {imu: {driver: sim}}}
  - {id: r2, speed_mps: 0.5, hal: {imu: {driver: sim}}}
  - {id: r3, speed_mps: 0.5, hal: {imu: {driver: sim}}}
  - {id: r4, speed_mps: 0.5, hal: {imu: {driver: sim}}}
