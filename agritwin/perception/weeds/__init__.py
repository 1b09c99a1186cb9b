"""The weed unit: broad- or narrow-leaf weeds from the continuity of filtered edges (issue 5).

Stages, one module each, pure numpy/OpenCV: `regions` (excess-green vegetation mask, blobs off the crop rows),
`filters` (the paper's kernel scales a–e, ideal low/high-pass), `continuity` (CE along 0°, 45°, 90°, 135°),
`features` (the region's feature vector), `classifier` (linear discriminant, its JSON file). `dataset` renders
labelled weeds in the simulation for training (it alone imports agritwin.sim, lazily).
"""

from agritwin.perception.weeds.unit import WeedDetection, WeedParams, classify_patch, detect_weeds

__all__ = ["WeedDetection", "WeedParams", "classify_patch", "detect_weeds"]
