# Differential spraying at about 6 % weed cover (issue 5's acceptance): 12 weeds/m², half of them in patches,
# three robots at 0.5 m/s on one 10 m row each, the five 3.9 cm sections a side of the default boom.
name: weedy-spray
seed: 15
duration_s: 30
spraying: true
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 10.0}
    weeds: {density_per_m2: 12.0, patch_fraction: 0.5}
robots:
  - {id: r1, start_row: 1, start_along_m: -0.6, speed_mps: 0.5}
  - {id: r2, start_row: 3, start_along_m: -0.6, speed_mps: 0.5}
  - {id: r3, start_row: 5, start_along_m: -0.6, speed_mps: 0.5}
