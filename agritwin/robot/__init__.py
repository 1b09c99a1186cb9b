"""On-board code of the weeding robot: the robot (onboard.py) built from a HAL, a clock and a mission; odometry,
perception once per frame, mission, path geometry, row/turn controller, the 10 Hz loop, weed tracker, sprayer.

Free of PyBullet, `agritwin.sim`, `agritwin.runner` and `agritwin.envs` (tests/robot/test_boundary.py): it sees
the world only through its HAL devices.
"""
