"""From crop predictions to graphs of rooms and doors: refinement on the measured map (:mod:`.refine`), the
topological graph Ĝ^topo and its update (:mod:`.topo`, §IV.E), the planning graph Ĝ^nav (:mod:`.nav`, §V.A)
and the one input -> predict -> refine -> update step (:mod:`.step`)."""

from boxmap.geometry.pixel_boxes import iou_np
from boxmap.mapping.nav import ROBOT, NavGraph, build_nav
from boxmap.mapping.topo import TopoGraph
from boxmap.world.grid import crop_to_world, world_to_crop

__all__ = ["ROBOT", "NavGraph", "TopoGraph", "build_nav", "crop_to_world", "iou_np", "world_to_crop"]
