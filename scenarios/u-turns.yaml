# One robot on three 15 m rows joined by a left and a right U-turn between neighbouring rows, on wheel odometry:
# the turns a skid-steer slides in (four-robots' r1 alone). The regression suite guards the row starts after them.
name: u-turns
seed: 21
duration_s: 110
field:
  file: demo-6rows.yaml
  overrides:
    perimeter: [[-3.5, -3.5], [23.5, -3.5], [23.5, 11.75], [-3.5, 11.75]]
    rows: {count: 12, length_m: 15.0}
robots:
  - {id: r1, start_row: 0, rows: [0, 1, 2], speed_mps: 0.5}
