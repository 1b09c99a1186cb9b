# Sun straight overhead (no side shadows, the harshest contrast) over a weedy field.
name: noon
seed: 18
duration_s: 40
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 15.0}
    weeds: {density_per_m2: 5.0}
lighting: {sun_elevation_deg: 90, sun_azimuth_deg: 0, intensity: 1.2}
robots:
  - {id: r1, start_row: 2, speed_mps: 0.5}
