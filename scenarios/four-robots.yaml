# Four robots on a 12-row field, three neighbouring rows each; cameras rendered in two worker processes.
name: four-robots
seed: 21
duration_s: 110
render_workers: 2
field:
  file: demo-6rows.yaml
  overrides:
    perimeter: [[-3.5, -3.5], [23.5, -3.5], [23.5, 11.75], [-3.5, 11.75]]
    rows: {count: 12, length_m: 15.0}
robots:
  - {id: r1, start_row: 0, rows: [0, 1, 2], speed_mps: 0.5}
  - {id: r2, start_row: 3, rows: [3, 4, 5], speed_mps: 0.5}
  - {id: r3, start_row: 6, rows: [6, 7, 8], speed_mps: 0.5}
  - {id: r4, start_row: 9, rows: [9, 10, 11], speed_mps: 0.5}
