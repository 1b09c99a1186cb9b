"""The simulation: the only package (with the simulated HAL backends) that imports PyBullet."""
