"""On-board code of the weeding robot: mission, path geometry, row/turn controller and the 10 Hz loop.

Free of PyBullet and of `agritwin.sim`: it sees only camera frames, odometry poses and the mission.
"""
