"""Plan splits and plan loading: the one place that says which plans a run sees.

Generated plans come from disjoint generator-seed ranges per split (``SPLITS``); plan ``k`` of a split is
``generate(start + k, n_rooms)``. Folders hold plan files of any supported format and occupancy maps
(:mod:`boxmap.world.worlds` reads both), taken in sorted order.
"""

from __future__ import annotations

import sys
from pathlib import Path

from boxmap.errors import BoxMapError
from boxmap.world.generate import generate
from boxmap.world.worlds import read_world, world_files

SPLITS = {"train": (0, 1_000_000), "val": (1_000_000, 1_100_000), "test": (1_100_000, 1_200_000)}
"""Disjoint generator-seed ranges of the splits."""


def split_start(split: str, what: str = "split") -> int:
    """First generator seed of ``split``; a :class:`BoxMapError` naming ``what`` for an unknown split."""
    if split not in SPLITS:
        raise BoxMapError(f"{what} must be one of {sorted(SPLITS)}, got {split!r}")
    return SPLITS[split][0]


def plan_files(folder: str | Path) -> list[Path]:
    """The plan and map files of ``folder`` (known suffixes), sorted
    (:func:`~boxmap.world.worlds.world_files`)."""
    return world_files(folder)


def rooms_of_seed(seed: int, n_rooms: int | tuple[int, int]) -> int:
    """Room count of generated plan ``seed``: ``n_rooms``, or ``lo + seed % (hi - lo + 1)`` for a range."""
    if isinstance(n_rooms, int):
        return n_rooms
    lo, hi = n_rooms
    return int(lo) + seed % (int(hi) - int(lo) + 1)


class PlanSource:
    """Plans by index: generated from ``seed_start + k`` or read from the k-th file of ``folder`` (a plan, or
    a map as its world: :func:`~boxmap.world.worlds.read_world`)."""

    def __init__(
        self,
        n_plans: int | None = None,
        seed_start: int = 0,
        n_rooms: int | tuple[int, int] = 5,
        folder: str | None = None,
    ):
        self.folder = folder
        self.seed_start = int(seed_start)
        self.n_rooms = n_rooms
        if folder is not None:
            files = plan_files(folder)
            if not files:
                raise FileNotFoundError(2, "no plan files", str(folder))
            self.files = files[:n_plans] if n_plans else files
            self.n_plans = len(self.files)
        else:
            if not n_plans or n_plans <= 0:
                raise ValueError("n_plans must be positive for generated plans")
            self.files = None
            self.n_plans = int(n_plans)

    def __len__(self) -> int:
        return self.n_plans

    def name(self, k: int) -> str:
        if self.files is not None:
            return self.files[k].stem
        seed = self.seed_start + k
        return f"gen-{seed}-{rooms_of_seed(seed, self.n_rooms)}"

    def get(self, k: int):
        if self.files is not None:
            return read_world(self.files[k])
        seed = self.seed_start + k
        return generate(seed, rooms_of_seed(seed, self.n_rooms))


def load_plans(plans: str | None, n_plans: int | None, n_rooms: int = 5,
               split: str = "test") -> list[tuple[str, object]]:
    """``[(name, Floorplan or Raster)]``: generated plans of ``split`` (``test``; ``val`` to tune settings
    without touching the test plans; 41 when ``n_plans`` is not given), or the readable plan and map files
    of a folder (:func:`~boxmap.world.worlds.read_world`; unreadable ones are skipped, a line on stderr)."""
    if plans:
        folder = Path(plans)
        if not folder.is_dir():
            raise BoxMapError(f"{folder}: eval.plans is not a folder")
        files = plan_files(folder)
        if n_plans:
            files = files[: int(n_plans)]
        out = []
        for f in files:
            try:
                out.append((f.stem, read_world(f)))
            except BoxMapError as e:
                print(f"skipping {f}: {e}", file=sys.stderr)
        if not out:
            raise BoxMapError(f"{folder}: no readable plan files")
        return out
    source = PlanSource(int(n_plans or 41), split_start(split, "eval.split"), int(n_rooms))
    return [(source.name(k), source.get(k)) for k in range(len(source))]
