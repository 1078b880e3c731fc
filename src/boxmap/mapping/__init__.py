"""Graphs of rooms and doors: the topological graph Ĝ^topo and the planning graph Ĝ^nav (§IV.E, §V.A)."""

from boxmap.mapping.nav import ROBOT, NavGraph, build_nav
from boxmap.mapping.topo import TopoGraph, crop_to_world, iou_np, world_to_crop

__all__ = ["ROBOT", "NavGraph", "TopoGraph", "build_nav", "crop_to_world", "iou_np", "world_to_crop"]
