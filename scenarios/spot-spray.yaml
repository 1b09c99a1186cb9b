# Spot spraying: the weed unit classifies the weeds off the crop row, the tracker follows them, and a four-section
# boom with one valve per herbicide opens the right tank as each weed passes under it.
name: spot-spray
seed: 15
duration_s: 40
spraying: true
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 15.0}
    weeds: {density_per_m2: 5.0, patch_fraction: 0.5}
robots:
  - {id: r1, start_row: 2, speed_mps: 0.5}
