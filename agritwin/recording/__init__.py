"""Recordings of runs for the tools of the field: MCAP in ROS 2 encoding (Foxglove, ros2 bag)."""
