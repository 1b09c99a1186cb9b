# Everything at once: beds, roughness, a 4 degree side slope, a tyre track, a wet patch, a low evening sun
# across the rows and a weedy field, in the realistic look.
# Issue 18's realistic suite (docs/terrain.md); IMU with its datasheet errors.
name: combined
seed: 186
duration_s: 24
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 8.0}
    perimeter: [[-3.5, -3.5], [11.5, -3.5], [11.5, 7.25], [-3.5, 7.25]]
    terrain:
      resolution_m: 0.04
      margin_m: 0.5
      side_slope_deg: 4
      beds: {height_m: 0.08}
      roughness: {rms_m: 0.012, wavelength_min_m: 0.25, wavelength_max_m: 1.0}
      tracks:
        - {through: [4.0, 2.0], direction_deg: 85, gauge_m: 1.8, width_m: 0.4, depth_m: 0.05}
      soil_patches:
        - {polygon: [[5.0, -3.0], [7.0, -3.0], [7.0, 6.0], [5.0, 6.0]], slip: 0.2, sinkage_m: 0.015}
    weeds: {density_per_m2: 6.0}
lighting: {sun_elevation_deg: 15, sun_azimuth_deg: 270}
appearance: {}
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
