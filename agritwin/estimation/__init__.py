"""State estimation (pure numpy): the pose EKF fusing GPS, gyro and wheel odometry."""
