"""Scoring: what the robot did against the truth (the field as planted). Pure numpy, no PyBullet, outside sim/
so that scoring a run never loads the simulation."""
