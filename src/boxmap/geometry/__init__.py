"""Geometry: torch box ops (boxes.py) and box TSDFs (tsdf.py), numpy pixel-box ops (pixel_boxes.py), the TSDF
convention (conventions.py). Knows nothing of the rest of the package."""
