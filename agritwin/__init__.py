"""agritwin: a simulation-first digital twin of vision-guided weeding robots."""

__version__ = "0.1.0"
