"""The TSDF convention's one number (docs/design.md, "Conventions"): signed L-infinity distance to the nearest
wall in pixels, positive in free space, truncated at +-gamma and stored divided by gamma."""

GAMMA_PX: float = 4.0
"""The truncation gamma in pixels: the library default (training runs take ``model.gamma_px`` from
``conf/``)."""
