"""The shared model layer: descriptions every stage uses (geodesy, angles, …), importing nothing of agritwin.

Anything here may be imported by the on-board code, the simulation, the fleet and the tools alike, so it depends
only on the standard library and numpy.
"""
