"""BoxMap: learned topological maps of rooms and doors from 2-D laser scans, and exploration on them."""

__version__ = "0.1.0"
