"""Worlds from files: folders holding floorplans and occupancy maps side by side.

A folder of maps holds, for each map, its YAML and the images the YAML names (``image``, ``rooms``); those
images are part of the map, not plans of their own (a ``STEM_rooms.png`` would otherwise pass for an RPLAN
PNG). :func:`world_files` lists the YAMLs, the ipa ground truths and the plan files no YAML names;
:func:`load_worlds` reads them all into simulator worlds.
"""

from __future__ import annotations

import sys
from pathlib import Path

import yaml

from boxmap.errors import BoxMapError
from boxmap.world.formats import PLAN_SUFFIXES, read_world
from boxmap.world.formats.ipa import is_ipa_gt, map_path_of
from boxmap.world.formats.occupancy import YAML_SUFFIXES
from boxmap.world.grid import DEFAULT_RESOLUTION
from boxmap.world.raster import Raster


def _named_by_yaml(path: Path) -> set[Path]:
    """The files a map YAML names (``image``, ``rooms``); none when it cannot be read (reading it later
    reports the problem)."""
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return set()
    if not isinstance(data, dict):
        return set()
    return {(path.parent / data[k]).resolve() for k in ("image", "rooms") if isinstance(data.get(k), str)}


def world_files(folder: str | Path) -> list[Path]:
    """The plan and map files of ``folder``, sorted: map YAMLs, ipa ground truths (not their maps), and the
    plan files (``PLAN_SUFFIXES``) that are not images of a YAML or the map of an ipa ground truth."""
    files = sorted(p for p in Path(folder).iterdir() if p.is_file())
    taken: set[Path] = set()
    for p in files:
        if p.suffix.lower() in YAML_SUFFIXES:
            taken |= _named_by_yaml(p)
        elif is_ipa_gt(p):
            taken.add(map_path_of(p).resolve())
    out = []
    for p in files:
        if p.resolve() in taken:
            continue
        if p.suffix.lower() in YAML_SUFFIXES or is_ipa_gt(p) or p.suffix.lower() in PLAN_SUFFIXES:
            out.append(p)
    return out


def world_name(path: str | Path) -> str:
    """A world's name: the file's stem, without ``_gt_segmentation`` for an ipa ground truth."""
    p = Path(path)
    return map_path_of(p).stem if is_ipa_gt(p) else p.stem


def load_worlds(folder: str | Path, resolution: float = DEFAULT_RESOLUTION,
                n: int | None = None) -> list[tuple[str, Raster]]:
    """``[(name, Raster)]`` of the first ``n`` (all when None) readable files of :func:`world_files`; an
    unreadable one is skipped with a line on stderr, and a folder with none is a :class:`BoxMapError`."""
    folder = Path(folder)
    if not folder.is_dir():
        raise BoxMapError(f"{folder}: not a folder")
    out = []
    for f in world_files(folder)[: n or None]:
        try:
            out.append((world_name(f), read_world(f, resolution)))
        except BoxMapError as e:
            print(f"skipping {f}: {e}", file=sys.stderr)
    if not out:
        raise BoxMapError(f"{folder}: no readable plan or map files")
    return out


__all__ = ["load_worlds", "world_files", "world_name"]
