"""Differentiable box geometry in torch: parametric TSDFs (paper eq. 2-4), door diamonds, IoU, adjacency."""

from boxmap.geometry.boxes import (
    EDGE_PAIRS,
    Adjacency,
    box_area,
    box_cxcywh_to_xyxy,
    box_iou,
    box_xyxy_to_cxcywh,
    door_boxes_from_edges,
    generalized_box_iou,
    room_adjacency,
    upper_pairs,
)
from boxmap.geometry.tsdf import (
    box_tsdf,
    composite_diamond,
    composite_tsdf,
    door_diamond,
    pixel_centers,
    render_boxmap,
    tsdf_1d,
)

__all__ = [
    "EDGE_PAIRS",
    "Adjacency",
    "box_area",
    "box_cxcywh_to_xyxy",
    "box_iou",
    "box_xyxy_to_cxcywh",
    "door_boxes_from_edges",
    "generalized_box_iou",
    "room_adjacency",
    "upper_pairs",
    "box_tsdf",
    "composite_diamond",
    "composite_tsdf",
    "door_diamond",
    "pixel_centers",
    "render_boxmap",
    "tsdf_1d",
]
