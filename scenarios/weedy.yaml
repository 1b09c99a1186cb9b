# Five weeds per square metre, in and between the rows, half of them in patches.
name: weedy
seed: 15
duration_s: 40
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 15.0}
    weeds: {density_per_m2: 5.0, patch_fraction: 0.5}
robots:
  - {id: r1, start_row: 2, speed_mps: 0.5}
