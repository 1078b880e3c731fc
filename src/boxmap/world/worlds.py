"""Worlds from paths: the one place that decides how a file becomes what the simulator explores.

A world is a :class:`~boxmap.world.raster.Raster`. A plan file of any supported format
(:data:`~boxmap.world.formats.PLAN_SUFFIXES`) is read into a :class:`~boxmap.world.floorplan.Floorplan` and
rasterised at the simulator's resolution; an occupancy map (ROS ``map_server`` YAML,
:data:`MAP_SUFFIXES`) is read by :func:`boxmap.world.formats.read_any_map` and turned into a world by
:func:`boxmap.world.formats.map_world` (resampled to the simulator's resolution). A folder of
worlds (:func:`world_files`) holds either kind; the images a map's YAML names (its ``image`` and ``rooms``)
are that map's, not plans of their own.

Free space the robot cannot reach from its start is no part of the task (:func:`reachable_free`).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import yaml

from boxmap.world.floorplan import Floorplan
from boxmap.world.formats import PLAN_SUFFIXES, map_world, read_any_map, read_plan
from boxmap.world.grid import DEFAULT_RESOLUTION, FREE
from boxmap.world.raster import Raster, rasterize

MAP_SUFFIXES = frozenset({".yaml", ".yml"})
"""Extensions of occupancy maps (ROS ``map_server`` YAML)."""
WORLD_SUFFIXES = PLAN_SUFFIXES | MAP_SUFFIXES


def is_map(path) -> bool:
    return Path(path).suffix.lower() in MAP_SUFFIXES


def read_world(path) -> Floorplan | Raster:
    """The plan (a :class:`Floorplan`) or the map (a :class:`Raster` at the simulator's resolution) in
    ``path``; every reader raises :class:`~boxmap.errors.BoxMapError` naming the file and the problem."""
    if is_map(path):
        return map_world(read_any_map(path), DEFAULT_RESOLUTION)
    return read_plan(path)


def as_world(plan_or_world) -> Raster:
    """A :class:`Raster` as it is; a :class:`Floorplan` rasterised at the simulator's resolution."""
    if isinstance(plan_or_world, Raster):
        return plan_or_world
    return rasterize(plan_or_world)


def world_name(path, plan_or_world) -> str:
    """A plan's own name, else the file's stem."""
    name = getattr(plan_or_world, "name", "") if isinstance(plan_or_world, Floorplan) else ""
    return name or Path(path).stem


def _map_images(path: Path) -> set[Path]:
    """The files a map YAML names (``image``, ``rooms``), resolved against its folder; none if unreadable."""
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError):
        return set()
    if not isinstance(data, dict):
        return set()
    return {(path.parent / str(data[k])).resolve() for k in ("image", "rooms") if data.get(k)}


def world_files(folder) -> list[Path]:
    """The plan and map files of ``folder``, sorted, without the images its maps' YAML files name."""
    files = sorted(p for p in Path(folder).iterdir() if p.suffix.lower() in WORLD_SUFFIXES)
    owned = set().union(*(_map_images(p) for p in files if is_map(p)))
    return [p for p in files if p.resolve() not in owned]


def reachable_free(occupancy: np.ndarray, start_rc) -> np.ndarray:
    """``bool [H, W]``: the FREE cells 4-connected to the cell ``start_rc`` (none when it is not FREE)."""
    free = (np.asarray(occupancy) == FREE).astype(np.uint8)
    r, c = int(start_rc[0]), int(start_rc[1])
    if not free[r, c]:
        return np.zeros(free.shape, bool)
    _, labels = cv2.connectedComponents(free, connectivity=4)
    return labels == labels[r, c]


def largest_free_component(occupancy: np.ndarray) -> np.ndarray:
    """``bool [H, W]``: the largest 4-connected component of FREE cells (where episodes start)."""
    free = (np.asarray(occupancy) == FREE).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(free, connectivity=4)
    if n <= 1:
        return np.zeros(free.shape, bool)
    return labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
