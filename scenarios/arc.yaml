# Rows on concentric arcs; the robot's row has a 10.5 m radius.
name: arc
seed: 13
duration_s: 40
field:
  file: demo-6rows.yaml
  overrides:
    perimeter: [[-3.5, -3.5], [23.5, -3.5], [23.5, 16.0], [-3.5, 16.0]]
    rows: {length_m: 12.0, shape: arc, radius_m: 12.0}
lighting: {sun_elevation_deg: 55, sun_azimuth_deg: 135}
robots:
  - {id: r1, start_row: 2, speed_mps: 0.5}
