"""Plan splits and plan loading: the one place that says which plans a run sees.

Generated plans come from disjoint generator-seed ranges per split (``SPLITS``); plan ``k`` of a split is
``GENERATORS[generator](start + k, n_rooms)``: homes (the default), offices or apartments. Folders (and their
subfolders) hold plan files of any supported format and occupancy maps (:mod:`boxmap.world.worlds` reads
both), taken in sorted order; a folder's files split into train / val / test by a stable hash of each file's
path relative to the folder (``FOLDER_SPLITS``), so a file keeps its split when files are added or removed.
"""

from __future__ import annotations

import zlib
from pathlib import Path

from boxmap.errors import BoxMapError
from boxmap.world.apartment import random_apartment
from boxmap.world.generate import generate
from boxmap.world.office import random_office
from boxmap.world.worlds import file_world_name, read_world, read_world_files, world_files

SPLITS = {"train": (0, 1_000_000), "val": (1_000_000, 1_100_000), "test": (1_100_000, 1_200_000)}
"""Disjoint generator-seed ranges of the splits."""

GENERATORS = {"home": generate, "office": random_office, "apartment": random_apartment}
"""The plan generators by name: RPLAN-like homes (:func:`~boxmap.world.generate.generate`), office
buildings of corridors lined with offices (:func:`~boxmap.world.office.random_office`) and apartments of
small rooms (:func:`~boxmap.world.apartment.random_apartment`)."""


def generator_of(name: str, what: str = "generator"):
    """The generator called ``name``; a :class:`BoxMapError` naming ``what`` for an unknown one."""
    if name not in GENERATORS:
        raise BoxMapError(f"{what} must be one of {sorted(GENERATORS)}, got {name!r}")
    return GENERATORS[name]


def split_start(split: str, what: str = "split") -> int:
    """First generator seed of ``split``; a :class:`BoxMapError` naming ``what`` for an unknown split."""
    if split not in SPLITS:
        raise BoxMapError(f"{what} must be one of {sorted(SPLITS)}, got {split!r}")
    return SPLITS[split][0]


FOLDER_SPLITS = {"train": (0, 60), "val": (60, 80), "test": (80, 100)}
"""Percent buckets of a folder's files per split: ``crc32(relative path) % 100`` in ``[lo, hi)``."""


def folder_split(relative_path: str | Path) -> str:
    """The split of a folder's file (its path relative to the folder, as POSIX)."""
    bucket = zlib.crc32(Path(relative_path).as_posix().encode()) % 100
    return next(name for name, (lo, hi) in FOLDER_SPLITS.items() if lo <= bucket < hi)


def plan_files(folder: str | Path, split: str = "all") -> list[Path]:
    """The plan and map files of ``folder`` (known suffixes, subfolders included), sorted
    (:func:`~boxmap.world.worlds.world_files`): all of them, or those of ``split`` (:func:`folder_split`)."""
    files = world_files(folder)
    if split == "all":
        return files
    if split not in FOLDER_SPLITS:
        raise BoxMapError(f"a folder's split must be all or one of {sorted(FOLDER_SPLITS)}, got {split!r}")
    return [f for f in files if folder_split(f.relative_to(folder)) == split]


def rooms_of_seed(seed: int, n_rooms: int | tuple[int, int]) -> int:
    """Room count of generated plan ``seed``: ``n_rooms``, or ``lo + seed % (hi - lo + 1)`` for a range."""
    if isinstance(n_rooms, int):
        return n_rooms
    lo, hi = n_rooms
    return int(lo) + seed % (int(hi) - int(lo) + 1)


class PlanSource:
    """Plans by index: generated from ``seed_start + k`` by ``generator`` (:data:`GENERATORS`) or read from
    the k-th file of ``folder`` (a plan, or a map as its world: :func:`~boxmap.world.worlds.read_world`)."""

    def __init__(
        self,
        n_plans: int | None = None,
        seed_start: int = 0,
        n_rooms: int | tuple[int, int] = 5,
        folder: str | None = None,
        split: str = "all",
        generator: str = "home",
    ):
        self.folder = folder
        self.seed_start = int(seed_start)
        self.n_rooms = n_rooms
        self.generator = str(generator)
        self._generate = generator_of(self.generator)
        if folder is not None:
            files = plan_files(folder, split)
            if not files:
                what = "no plan files" if split == "all" else f"no plan files in its {split} part"
                raise FileNotFoundError(2, what, str(folder))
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
            return file_world_name(self.folder, self.files[k])
        seed = self.seed_start + k
        prefix = "gen" if self.generator == "home" else self.generator
        return f"{prefix}-{seed}-{rooms_of_seed(seed, self.n_rooms)}"

    def get(self, k: int):
        if self.files is not None:
            return read_world(self.files[k])
        seed = self.seed_start + k
        return self._generate(seed, rooms_of_seed(seed, self.n_rooms))


class MixedSource:
    """Plans of several sources taken in turn: index ``k`` is plan ``(k // n) % len`` of source ``k % n``
    (a short source goes around again), for ``n`` times the longest source's plans."""

    def __init__(self, *sources: PlanSource):
        if not sources:
            raise ValueError("a mix needs at least one source")
        self.sources = sources
        self.n_plans = len(sources) * max(len(s) for s in sources)

    def __len__(self) -> int:
        return self.n_plans

    def _at(self, k: int) -> tuple[PlanSource, int]:
        src = self.sources[k % len(self.sources)]
        return src, (k // len(self.sources)) % len(src)

    def name(self, k: int) -> str:
        src, j = self._at(k)
        return src.name(j)

    def get(self, k: int):
        src, j = self._at(k)
        return src.get(j)


def load_plans(plans: str | None, n_plans: int | None, n_rooms: int = 5,
               split: str = "test", plans_split: str = "all",
               generator: str = "home") -> list[tuple[str, object]]:
    """``[(name, Floorplan or Raster)]``: plans of ``split`` made by ``generator`` (``test``; ``val`` to
    tune settings without touching the test plans; 41 when ``n_plans`` is not given), or the readable plan
    and map files of a folder, all of them or those of ``plans_split`` (:func:`plan_files`; read by
    :func:`~boxmap.world.worlds.read_world`; unreadable ones are skipped, a line on stderr)."""
    if plans:
        folder = Path(plans)
        if not folder.is_dir():
            raise BoxMapError(f"{folder}: eval.plans is not a folder")
        files = plan_files(folder, plans_split)
        if n_plans:
            files = files[: int(n_plans)]
        out = read_world_files(folder, files)
        if not out:
            part = "" if plans_split == "all" else f" in its {plans_split} part"
            raise BoxMapError(f"{folder}: no readable plan files{part}")
        return out
    generator_of(generator, "eval.generator")
    source = PlanSource(int(n_plans or 41), split_start(split, "eval.split"), int(n_rooms),
                        generator=generator)
    return [(source.name(k), source.get(k)) for k in range(len(source))]
