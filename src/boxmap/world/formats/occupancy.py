"""Occupancy maps: ROS ``map_server`` YAML + PGM/PNG, or a bare grey/RGB(A) image, with optional room labels.

**Frame.** :attr:`OccupancyMap.grid` is the image as stored: row 0 is the image's top row. The project's
frame has y growing with the row (docs/design.md, "Frame"), ROS's map frame has y growing upwards, so
**BoxMap world (x, y) = ROS map frame (x, -y)**. :attr:`OccupancyMap.origin` is the BoxMap-frame position of
pixel (0, 0)'s corner (the image's top-left corner): for a YAML whose ``origin`` is ``[ox, oy, yaw]`` (ROS:
the lower-left corner of the image), ``origin = (ox, -(oy + H * resolution))`` for an image of H rows;
:meth:`OccupancyMap.ros_origin` gives the YAML's back. A bare image has ``origin = (0, 0)``. ``yaw`` is
kept for writing back and otherwise ignored (maps are taken as axis-aligned, as ROS tools mostly do).

**YAML keys** (ROS): ``image`` (path relative to the YAML), ``resolution`` (m/px), ``origin`` ``[x, y,
yaw]``, ``negate`` (0/1), ``occupied_thresh``, ``free_thresh``, optional ``mode`` (``trinary`` default,
``scale``, ``raw``; :mod:`.map_image` has the rules) and BoxMap's optional ``rooms``: a single-channel 8-
or 16-bit PNG of room labels of the image's size (0 = no room, one id per room), relative to the YAML.

**Resampling** (:func:`resample`): a target cell takes every source pixel whose centre falls in it; its
occupancy is OCCUPIED if any of them is a wall, else FREE if any is free, else UNKNOWN; its room label is
the most frequent label among them (0 counted; a tie goes to a room, the smaller id first). A target cell
that no source centre falls in (upsampling) takes the source pixel under its own centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from boxmap.errors import FormatError
from boxmap.world.formats import map_image
from boxmap.world.grid import GridSpec

YAML_SUFFIXES = (".yaml", ".yml")


@dataclass(frozen=True)
class OccupancyMap:
    """An occupancy map in the project's codes and frame (module docstring).

    Attributes:
        grid: ``uint8 [H, W]`` codes UNKNOWN = 0, FREE = 1, OCCUPIED = 2 (:mod:`boxmap.world.grid`).
        resolution: metres per pixel.
        origin: BoxMap-frame ``(x, y)`` in metres of pixel (0, 0)'s corner (the image's top-left corner).
        rooms: ``int32 [H, W]`` room labels (0 = no room) or None.
        path: the file it was read from ("" when built in memory).
        name: a short name (the file's stem).
        yaw: the YAML origin's yaw, radians (kept, not applied).
    """

    grid: np.ndarray
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)
    rooms: np.ndarray | None = None
    path: str = ""
    name: str = ""
    yaw: float = 0.0

    def __post_init__(self) -> None:
        grid = np.asarray(self.grid)
        if grid.ndim != 2 or grid.size == 0 or grid.dtype != np.uint8 or grid.max() > 2:
            raise ValueError(f"grid must be a uint8 [H, W] of codes 0..2, got {grid.dtype} {grid.shape}")
        res = self.resolution
        if isinstance(res, bool) or not isinstance(res, (int, float)) or not (math.isfinite(res) and res > 0):
            raise ValueError(f"resolution must be a positive number of metres, got {self.resolution!r}")
        object.__setattr__(self, "resolution", float(self.resolution))
        object.__setattr__(self, "origin", (float(self.origin[0]) + 0.0, float(self.origin[1]) + 0.0))
        if self.rooms is not None:
            rooms = np.asarray(self.rooms)
            if rooms.shape != grid.shape:
                raise ValueError(f"rooms {rooms.shape} and grid {grid.shape} differ in shape")
            object.__setattr__(self, "rooms", rooms.astype(np.int32, copy=False))

    @property
    def shape(self) -> tuple[int, int]:
        return tuple(self.grid.shape)

    @property
    def spec(self) -> GridSpec:
        """The map's grid frame (shape, resolution, origin)."""
        return GridSpec(self.shape, self.resolution, self.origin)

    @property
    def n_rooms(self) -> int:
        return 0 if self.rooms is None else int(len(np.setdiff1d(np.unique(self.rooms), [0])))

    def ros_origin(self) -> tuple[float, float, float]:
        """The YAML ``origin`` ``[x, y, yaw]``: the ROS map-frame position of the image's lower-left
        corner."""
        ox, oy = self.origin
        return (ox, -(oy + self.shape[0] * self.resolution), self.yaw)

    @staticmethod
    def ros_to_world(xy) -> np.ndarray:
        """ROS map-frame ``[..., (x, y)]`` -> BoxMap world ``[..., (x, -y)]``."""
        out = np.array(xy, dtype=np.float64)
        out[..., 1] *= -1
        return out

    world_to_ros = ros_to_world
    """BoxMap world -> ROS map frame (the same mirror)."""


def read_map(path, resolution: float | None = None) -> OccupancyMap:
    """Read a ROS map YAML, or a bare PGM/PNG (``resolution`` required then); see the module docstring.

    ``resolution`` overrides a YAML's. Every problem is a :class:`FormatError` naming the file.
    """
    p = Path(path)
    if resolution is not None:
        _check_resolution(path, resolution)
    if p.suffix.lower() in YAML_SUFFIXES:
        return _read_yaml(p, resolution)
    if resolution is None:
        raise FormatError(path, "a bare map image needs a resolution (metres per pixel, e.g. 0.05)")
    img = map_image.load_image(p)
    grid = map_image.classify(p, img)
    return OccupancyMap(grid, float(resolution), (0.0, 0.0), None, str(p), p.stem)


def _check_resolution(path, value) -> float:
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not (number and math.isfinite(value) and value > 0):
        raise FormatError(path, f"resolution must be a positive finite number of m/px, got {value!r}")
    return float(value)


def _load_yaml(path: Path) -> dict:
    if not path.is_file():
        raise FormatError(path, "no such file")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise FormatError(path, f"cannot read file: {e}") from None
    except yaml.YAMLError as e:
        raise FormatError(path, f"invalid YAML: {' '.join(str(e).split())}") from None
    if not isinstance(data, dict):
        raise FormatError(path, f"a map YAML is a mapping of keys, got {type(data).__name__}")
    return data


def _number(path, data: dict, key: str, default=None) -> float:
    if key not in data:
        if default is None:
            raise FormatError(path, f"missing key {key!r}")
        return float(default)
    v = data[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise FormatError(path, f"{key} must be a finite number, got {v!r}")
    return float(v)


def _read_yaml(path: Path, resolution: float | None) -> OccupancyMap:
    """Parse -> validate -> build a map from a ROS map YAML."""
    data = _load_yaml(path)
    image = data.get("image")
    if not isinstance(image, str) or not image:
        raise FormatError(path, "missing key 'image' (the map image's file name)")
    res = resolution if resolution is not None else _check_resolution(path, _number(path, data, "resolution"))
    origin = data.get("origin", [0.0, 0.0, 0.0])
    if not isinstance(origin, (list, tuple)) or len(origin) not in (2, 3) or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in origin
    ):
        raise FormatError(path, f"origin must be [x, y, yaw] in finite numbers, got {origin!r}")
    mode = data.get("mode", "trinary")
    img_path = path.parent / image
    img = map_image.load_image(img_path)
    grid = map_image.classify(
        path,
        img,
        mode=mode,
        negate=bool(_number(path, data, "negate", 0)),
        occupied_thresh=_number(path, data, "occupied_thresh", map_image.DEFAULT_OCCUPIED_THRESH),
        free_thresh=_number(path, data, "free_thresh", map_image.DEFAULT_FREE_THRESH),
    )
    rooms = None
    if data.get("rooms"):
        if not isinstance(data["rooms"], str):
            raise FormatError(path, f"rooms must name a label image, got {data['rooms']!r}")
        rooms = map_image.read_labels(path.parent / data["rooms"], grid.shape)
    ox, oy = float(origin[0]), float(origin[1])
    yaw = float(origin[2]) if len(origin) == 3 else 0.0
    return OccupancyMap(grid, res, (ox, -(oy + grid.shape[0] * res)), rooms, str(path), path.stem, yaw)


def write_map(m: OccupancyMap, path_yaml) -> Path:
    """Write ``m`` as ROS YAML + trinary PGM (``STEM.pgm``) + 16-bit ``STEM_rooms.png`` when it has labels.

    The YAML reads back with :func:`read_map` (and ROS ``map_server``) to the same grid, resolution and
    origin. Returns the YAML's path.
    """
    p = Path(path_yaml)
    if p.suffix.lower() not in YAML_SUFFIXES:
        raise FormatError(path_yaml, "a map is written as a .yaml file (its image beside it)")
    pgm = p.with_suffix(".pgm")
    map_image.write_pgm(m.grid, pgm)
    data = {
        "image": pgm.name,
        "resolution": m.resolution,
        "origin": [float(v) + 0.0 for v in m.ros_origin()],
        "negate": 0,
        "occupied_thresh": map_image.DEFAULT_OCCUPIED_THRESH,
        "free_thresh": map_image.DEFAULT_FREE_THRESH,
        "mode": "trinary",
    }
    if m.rooms is not None:
        rooms = p.with_name(p.stem + "_rooms.png")
        map_image.write_labels(m.rooms, rooms)
        data["rooms"] = rooms.name
    try:
        p.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None), encoding="utf-8")
    except OSError as e:
        raise FormatError(path_yaml, f"cannot write file: {e}") from None
    return p


def _cell_index(n_src: int, src_res: float, n_dst: int, dst_res: float) -> tuple[np.ndarray, np.ndarray]:
    """Target index of each source pixel centre, and the source pixel under each target cell's centre."""
    to_dst = np.floor((np.arange(n_src) + 0.5) * src_res / dst_res).astype(np.int64)
    to_src = np.floor((np.arange(n_dst) + 0.5) * dst_res / src_res).astype(np.int64)
    return np.minimum(to_dst, n_dst - 1), np.minimum(to_src, n_src - 1)


def resample(m: OccupancyMap, resolution: float) -> OccupancyMap:
    """``m`` on a grid of ``resolution`` m/px with the same origin, covering the same extent (rounded up).

    Occupancy: wall if any wall falls in the cell, else free if any free, else unknown; labels: majority
    (module docstring).
    """
    res = _check_resolution(m.path or "map", resolution)
    h, w = m.shape
    H, W = max(1, math.ceil(h * m.resolution / res - 1e-9)), max(1, math.ceil(w * m.resolution / res - 1e-9))
    r_dst, r_src = _cell_index(h, m.resolution, H, res)
    c_dst, c_src = _cell_index(w, m.resolution, W, res)
    cell = (r_dst[:, None] * W + c_dst[None, :]).ravel()
    filled = np.zeros(H * W, dtype=bool)
    filled[cell] = True
    # the codes are ordered UNKNOWN < FREE < OCCUPIED, so "wall if any, else free if any" is a maximum
    grid = np.zeros(H * W, dtype=np.uint8)
    np.maximum.at(grid, cell, m.grid.ravel())
    nearest = m.grid[np.ix_(r_src, c_src)].ravel()
    grid[~filled] = nearest[~filled]
    rooms = None
    if m.rooms is not None:
        rooms = _majority(cell, m.rooms.ravel(), H * W)
        near = m.rooms[np.ix_(r_src, c_src)].ravel()
        rooms[~filled] = near[~filled]
        rooms = rooms.reshape(H, W)
    return OccupancyMap(grid.reshape(H, W), res, m.origin, rooms, m.path, m.name, m.yaw)


def _majority(cell: np.ndarray, labels: np.ndarray, n_cells: int) -> np.ndarray:
    """The most frequent label per cell (ties: a room before 0, then the smaller label)."""
    labels = labels.astype(np.int64)
    span = int(labels.max()) + 1
    keys, counts = np.unique(cell.astype(np.int64) * span + labels, return_counts=True)
    kc, kl = keys // span, keys % span
    order = np.lexsort((kl, kl == 0, -counts, kc))
    kc, kl = kc[order], kl[order]
    first = np.ones(len(kc), dtype=bool)
    first[1:] = kc[1:] != kc[:-1]
    out = np.zeros(n_cells, dtype=np.int32)
    out[kc[first]] = kl[first]
    return out
