# Evening sun 15 degrees above the horizon, across the rows, with long plant shadows and a warm cast.
name: low-sun
seed: 16
duration_s: 40
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 15.0}
lighting: {sun_elevation_deg: 15, sun_azimuth_deg: 250, intensity: 0.8, colour_cast_rgb: [1.1, 1.0, 0.85], shadows: true}
robots:
  - {id: r1, start_row: 2, speed_mps: 0.5}
