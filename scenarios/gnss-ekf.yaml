# The robot steers on an EKF pose (wheel odometry + ITG-3200 gyro + 5 Hz GPS) instead of wheel odometry alone,
# through its HAL; with `transport: wire` every IMU frame and NMEA sentence goes through the real drivers.
name: gnss-ekf
seed: 19
duration_s: 80
transport: wire
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 15.0, shape: sine, amplitude_m: 0.3, period_m: 10.0}
robots:
  - id: r1
    start_row: 2
    rows: [2, 3]
    speed_mps: 0.5
    hal:
      imu: {driver: sim}
      gps: {driver: sim, rate_hz: 5, horizontal_noise_m: 0.5}
