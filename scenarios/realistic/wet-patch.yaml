# A wet patch across the rows from 3 to 6 m: 25 % wheel slip and 2 cm sinkage; the encoders over-count there.
# Issue 18's realistic suite (docs/terrain.md); IMU with its datasheet errors.
name: wet-patch
seed: 184
duration_s: 24
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 8.0}
    perimeter: [[-3.5, -3.5], [11.5, -3.5], [11.5, 7.25], [-3.5, 7.25]]
    terrain:
      resolution_m: 0.04
      margin_m: 0.5
      roughness: {rms_m: 0.008, wavelength_min_m: 0.25, wavelength_max_m: 1.0}
      soil_patches:
        - {polygon: [[3.0, -3.0], [6.0, -3.0], [6.0, 6.0], [3.0, 6.0]], slip: 0.25, sinkage_m: 0.02}
lighting: {sun_elevation_deg: 40, sun_azimuth_deg: 160}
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
