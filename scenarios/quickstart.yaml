# The quick-start scenario run by `make demo`: one robot follows a 10 m maize row, turns in the headland
# and follows the next row back.
name: quickstart
seed: 7
duration_s: 60
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 10.0}
    perimeter: [[-3.5, -3.5], [13.5, -3.5], [13.5, 7.25], [-3.5, 7.25]]
    weeds: {density_per_m2: 1.0}
lighting:
  sun_elevation_deg: 50
  sun_azimuth_deg: 135
camera:
  width_px: 400
  height_px: 300
  fps: 15
  height_m: 1.10
  tilt_from_vertical_deg: 30
robots:
  - id: r1
    start_row: 2
    rows: [2, 3]
    speed_mps: 0.5
