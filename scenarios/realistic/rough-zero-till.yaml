# Rough zero-till ground: clods and residue, 1.5 cm rms relief over 0.25-1 m wavelengths (shorter ones a
# 0.3 m wheel bridges), a gentle slope along the rows.
# Issue 18's realistic suite (docs/terrain.md); IMU with its datasheet errors.
name: rough-zero-till
seed: 181
duration_s: 24
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 8.0}
    perimeter: [[-3.5, -3.5], [11.5, -3.5], [11.5, 7.25], [-3.5, 7.25]]
    terrain:
      resolution_m: 0.04
      margin_m: 0.5
      slope_deg: 2
      roughness: {rms_m: 0.015, wavelength_min_m: 0.25, wavelength_max_m: 1.0}
lighting: {sun_elevation_deg: 50, sun_azimuth_deg: 135}
# Integral action on the row's lateral error (agritwin.robot.control): beds, ruts and slopes push the robot off the
# plant line; 2 s chosen on ridged-beds and tyre-tracks at seed 1 among 0, 2, 5 s (docs/terrain.md).
control: {row_integral_time_s: 2.0}
robots:
  - id: r1
    start_row: 2
    rows: [2]
    speed_mps: 0.5
    hal:
      imu: {driver: sim, datasheet_errors: true}
