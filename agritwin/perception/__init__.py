"""Perception: pure functions from a numpy image to typed results (no PyBullet, no I/O).

`rows` detects crop rows in a camera frame (the navigation unit); `guidance` turns the robot's own row into a
lateral offset and heading error on the ground.
"""
