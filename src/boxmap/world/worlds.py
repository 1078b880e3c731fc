"""Worlds from paths: the one place that decides how a file becomes what the simulator explores.

A world is a :class:`~boxmap.world.raster.Raster`. A plan file of any supported format
(:data:`~boxmap.world.formats.PLAN_SUFFIXES`) is read into a :class:`~boxmap.world.floorplan.Floorplan` and
rasterised at the simulator's resolution; an occupancy map (ROS ``map_server`` YAML or an ipa ground truth,
:func:`boxmap.world.formats.is_map_file`) is read by :func:`boxmap.world.formats.read_any_map` and turned
into a world by :func:`boxmap.world.formats.map_world` (resampled to the simulator's resolution). A folder
of worlds (:func:`world_files`) holds either kind; the images a map's YAML names (its ``image`` and
``rooms``) are that map's, not plans of their own (a ``STEM_rooms.png`` would otherwise pass for an RPLAN
PNG), and so is the map beside an ipa ground truth.

Free space the robot cannot reach from its start is no part of the task (:func:`reachable_free`).
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np
import yaml

from boxmap.errors import BoxMapError
from boxmap.world.floorplan import Floorplan
from boxmap.world.formats import (
    PLAN_SUFFIXES,
    is_map_file,
    map_world,
    reachable_free,
    read_any_map,
    read_plan,
)
from boxmap.world.formats.ipa import is_ipa_gt, map_path_of
from boxmap.world.grid import DEFAULT_RESOLUTION, FREE
from boxmap.world.raster import Raster, rasterize

MAP_SUFFIXES = frozenset({".yaml", ".yml"})
"""Extensions of occupancy maps (ROS ``map_server`` YAML)."""
WORLD_SUFFIXES = PLAN_SUFFIXES | MAP_SUFFIXES


def is_map(path) -> bool:
    """Whether ``path`` is read as an occupancy map (a ROS YAML or an ipa ground truth), not a plan."""
    return is_map_file(path)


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


def file_world_name(folder, path) -> str:
    """The name of world file ``path`` of ``folder``: its stem (an ipa ground truth: its map's), and for a
    file in a subfolder its relative path joined by ``-`` (datasets such as R2V name every file 0001.txt)."""
    rel = Path(path).relative_to(folder)
    if len(rel.parts) == 1:
        return world_name(path, None)
    return "-".join((*rel.parts[:-1], world_name(path, None)))


def world_name(path, plan_or_world) -> str:
    """A plan's own name, else the file's stem (an ipa ground truth: its map's)."""
    name = getattr(plan_or_world, "name", "") if isinstance(plan_or_world, Floorplan) else ""
    if name or not path:
        return name
    p = Path(path)
    return map_path_of(p).stem if is_ipa_gt(p) else p.stem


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
    """The plan and map files of ``folder`` and its subfolders, sorted: map YAMLs, ipa ground truths, and
    the plan files that are not images of a YAML or the map of an ipa ground truth."""
    files = sorted(p for p in Path(folder).rglob("*") if p.is_file())
    taken: set[Path] = set()
    for p in files:
        if p.suffix.lower() in MAP_SUFFIXES:
            taken |= _map_images(p)
        elif is_ipa_gt(p):
            taken.add(map_path_of(p).resolve())
    return [p for p in files if p.resolve() not in taken
            and (p.suffix.lower() in WORLD_SUFFIXES or is_ipa_gt(p))]


def read_world_files(folder: str | Path, files) -> list[tuple[str, Floorplan | Raster]]:
    """``[(name, plan or map)]`` of the readable ``files`` of ``folder`` (:func:`read_world`, named by
    :func:`file_world_name`); an unreadable one is skipped with a line on stderr."""
    out = []
    for f in files:
        try:
            out.append((file_world_name(folder, f), read_world(f)))
        except BoxMapError as e:
            print(f"skipping {f}: {e}", file=sys.stderr)
    return out


def load_worlds(folder: str | Path, n: int | None = None) -> list[tuple[str, Raster]]:
    """``[(name, Raster)]`` of the first ``n`` (all when None) readable files of :func:`world_files`
    (:func:`read_world_files`); a folder with none is a :class:`BoxMapError`."""
    folder = Path(folder)
    if not folder.is_dir():
        raise BoxMapError(f"{folder}: not a folder")
    files = world_files(folder)[: n or None]
    out = [(name, as_world(plan)) for name, plan in read_world_files(folder, files)]
    if not out:
        raise BoxMapError(f"{folder}: no readable plan or map files")
    return out


def largest_free_component(occupancy: np.ndarray) -> np.ndarray:
    """``bool [H, W]``: the largest 4-connected component of FREE cells (where episodes start)."""
    free = (np.asarray(occupancy) == FREE).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(free, connectivity=4)
    if n <= 1:
        return np.zeros(free.shape, bool)
    return labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))


__all__ = ["MAP_SUFFIXES", "as_world", "file_world_name", "is_map", "largest_free_component", "load_worlds",
           "reachable_free", "read_world", "read_world_files", "world_files", "world_name"]
