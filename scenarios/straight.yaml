# Straight rows: one robot follows row 2, turns in the headland and comes back along row 3.
name: straight
seed: 11
duration_s: 80
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 15.0}
lighting: {sun_elevation_deg: 55, sun_azimuth_deg: 135}
robots:
  - {id: r1, start_row: 2, rows: [2, 3], speed_mps: 0.5}
