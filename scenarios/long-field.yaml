# A 100 m row at 1 m/s, then the turn and back along the next row.
name: long-field
seed: 17
duration_s: 240
field:
  file: demo-6rows.yaml
  overrides:
    perimeter: [[-3.5, -3.5], [103.5, -3.5], [103.5, 7.25], [-3.5, 7.25]]
    rows: {length_m: 100.0}
robots:
  - {id: r1, start_row: 2, rows: [2, 3], speed_mps: 1.0}
