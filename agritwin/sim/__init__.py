"""The simulation: the only package (with the simulated HAL backends) that imports PyBullet.

The field model (field_spec, field, spatial) is pure numpy; PyBullet is loaded only by the modules that use it."""
