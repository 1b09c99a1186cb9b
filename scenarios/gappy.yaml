# A third of the crop plants missing: the navigation unit must bridge gaps in its row.
name: gappy
seed: 14
duration_s: 40
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 15.0}
    plants: {gap_fraction: 0.3}
robots:
  - {id: r1, start_row: 2, speed_mps: 0.5}
